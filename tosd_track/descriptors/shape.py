"""Shape descriptor (paper §3.2.1–3.2.2): a centre-rooted graph of salient points in polar
coordinates, weak edges pruned, aggregated into a fixed-length, rotation-invariant vector.

* salient points: corners inside the mask (:mod:`.keypoints`: OpenCV Shi-Tomasi by default),
  plus mask-contour samples (so a textureless object still has a shape), each with an
  importance weight;
* centre pooling: the object centre is the importance-weighted mean of the points (attention),
  not the plain mean;
* centre -> point edges: ``(r, theta)`` with ``r`` normalized by the object's RMS radius,
  accumulated in a polar histogram; a rotation of the object is a circular shift along
  ``theta``, removed by taking the magnitude of the FFT along that axis;
* point -> point edges: each point's nearest neighbours, weighted by the product of the two
  points' importances (relevance); edges below ``prune`` x the strongest are dropped (the GAFF
  idea of filtering weak relations); their ``(delta r, delta theta)`` (rotation invariant by
  construction) go into a second histogram.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .keypoints import detect_salient_points

__all__ = ["attention_centre", "salient_points", "shape_descriptors"]


def salient_points(
    grey: NDArray[np.uint8], mask: NDArray[np.bool_], n_points: int, detector: str = "gftt"
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Up to ``n_points`` salient points ``(P, 2)`` (x, y) of one mask and their weights ``(P,)``.

    Interior points of ``detector`` then contour samples; see
    :func:`~tosd_track.descriptors.keypoints.detect_salient_points` (the batched form).
    """
    pts, wts = detect_salient_points(grey, mask[None], n_points, detector)
    keep = wts[0] > 0
    return pts[0][keep], wts[0][keep]


def attention_centre(
    points: NDArray[np.float64], weights: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Importance-weighted centres ``(K, 2)`` of padded point sets ``(K, P, 2)``, ``(K, P)``."""
    s = np.maximum(weights.sum(axis=1, keepdims=True), 1e-12)
    return (points * weights[..., None]).sum(axis=1) / s


def shape_descriptors(
    points: NDArray[np.float64],
    weights: NDArray[np.float64],
    radial_bins: int = 4,
    angular_bins: int = 8,
    neighbors: int = 3,
    prune: float = 0.2,
) -> NDArray[np.float64]:
    """Rotation-invariant shape descriptors ``(K, D)``, L2-normalized, of padded point sets.

    ``points`` ``(K, P, 2)``, ``weights`` ``(K, P)`` (0 marks padding). Candidates with fewer
    than 3 points get a zero descriptor.
    """
    k, p = weights.shape
    centre = attention_centre(points, weights)
    d = points - centre[:, None, :]
    r = np.hypot(d[..., 0], d[..., 1])
    wsum = np.maximum(weights.sum(axis=1, keepdims=True), 1e-12)
    scale = np.sqrt((weights * r**2).sum(axis=1, keepdims=True) / wsum) + 1e-9
    rn = r / scale
    theta = np.arctan2(d[..., 1], d[..., 0])
    # centre -> point edges: polar histogram, rotation removed by |FFT| along theta
    rb = np.clip((rn / 2.0 * radial_bins).astype(int), 0, radial_bins - 1)
    # soft angular binning: each point splits its weight between the two nearest angular bins,
    # so that a rotation by any angle (not only by whole bins) is close to a circular shift
    tf = (theta + np.pi) / (2 * np.pi) * angular_bins - 0.5
    t0 = np.floor(tf).astype(int)
    frac = tf - t0
    base = (np.arange(k)[:, None] * radial_bins + rb) * angular_bins
    ids = np.concatenate([base + t0 % angular_bins, base + (t0 + 1) % angular_bins], axis=1)
    wsoft = np.concatenate([weights * (1 - frac), weights * frac], axis=1)
    polar = np.bincount(
        ids.ravel(), weights=wsoft.ravel(), minlength=k * radial_bins * angular_bins
    )
    polar = polar.reshape(k, radial_bins, angular_bins) / wsum[:, :, None]
    polar_inv = np.abs(np.fft.rfft(polar, axis=2)).reshape(k, -1)
    # point -> point edges to the nearest neighbours, weighted by relevance, weak ones pruned
    nn = min(neighbors, max(p - 1, 0))
    if nn > 0:
        dist = np.linalg.norm(points[:, :, None, :] - points[:, None, :, :], axis=-1)
        valid = (weights[:, :, None] > 0) & (weights[:, None, :] > 0)
        dist = np.where(valid, dist, np.inf)
        dist[:, np.arange(p), np.arange(p)] = np.inf
        nbr = np.argsort(dist, axis=2)[:, :, :nn]  # (K, P, nn)
        wj = np.take_along_axis(np.broadcast_to(weights[:, None, :], (k, p, p)), nbr, axis=2)
        rel = weights[:, :, None] * wj
        ok = np.isfinite(np.take_along_axis(dist, nbr, axis=2))
        rel = np.where(ok, rel, 0.0)
        rel = np.where(rel >= prune * rel.max(axis=(1, 2), keepdims=True), rel, 0.0)
        rj = np.take_along_axis(np.broadcast_to(rn[:, None, :], (k, p, p)), nbr, axis=2)
        tj = np.take_along_axis(np.broadcast_to(theta[:, None, :], (k, p, p)), nbr, axis=2)
        dr = np.clip(((rj - rn[:, :, None]) + 1.0) / 2.0 * 4, 0, 3.999).astype(int)
        dt = np.abs(np.angle(np.exp(1j * (tj - theta[:, :, None]))))
        dtb = np.clip(dt / np.pi * 4, 0, 3.999).astype(int)
        eid = (np.arange(k)[:, None, None] * 4 + dr) * 4 + dtb
        pair: NDArray[np.float64] = (
            np.bincount(eid.ravel(), weights=rel.ravel(), minlength=k * 16)
            .reshape(k, 16)
            .astype(np.float64)
        )
        pair = pair / np.maximum(pair.sum(axis=1, keepdims=True), 1e-12)
    else:
        pair = np.zeros((k, 16))
    # blocks: radial profile (the DC of the polar histogram), the angular harmonics relative to
    # their magnitudes (the rotation-invariant layout), and the pruned point -> point relations
    spec = polar_inv.reshape(k, radial_bins, -1)
    radial = spec[:, :, 0]
    harmonics = spec[:, :, 1:].reshape(k, -1)

    def unit(a: NDArray[np.float64]) -> NDArray[np.float64]:
        return a / np.maximum(np.linalg.norm(a, axis=1, keepdims=True), 1e-12)

    desc = np.concatenate([0.3 * unit(radial), unit(harmonics), 0.3 * unit(pair)], axis=1)
    desc[(weights > 0).sum(axis=1) < 3] = 0.0
    norm = np.linalg.norm(desc, axis=1, keepdims=True)
    return desc / np.maximum(norm, 1e-12)
