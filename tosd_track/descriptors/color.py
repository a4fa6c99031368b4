"""Colour descriptor (paper §3.2.3): normalized HSV statistics inside an object's mask.

Hue and saturation carry the chroma and are kept fine; value (brightness) is binned coarsely so
that a brightness or gamma change moves little mass, while a hue change moves all of it. Pixels
are weighted by an attention map (centre-weighted within the object), and the histogram is
square-rooted and L2-normalized, so that the cosine of two descriptors is the Bhattacharyya
coefficient of the histograms.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = ["color_descriptors", "hsv_bin_index"]


def hsv_bin_index(
    image: NDArray[np.uint8], bins: tuple[int, int, int], grey: bool
) -> NDArray[np.intp]:
    """Per-pixel histogram bin of a BGR image: ``(h * S + s) * V + v`` (grey: value only)."""
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
    hb, sb, vb = bins
    if grey:
        # a grey image has no hue or saturation: spend all bins on value
        return (hsv[..., 2].astype(np.intp) * (hb * sb * vb)) >> 8
    h = (hsv[..., 0].astype(np.intp) * hb) // 180
    s = (hsv[..., 1].astype(np.intp) * sb) >> 8
    v = (hsv[..., 2].astype(np.intp) * vb) >> 8
    return (h * sb + s) * vb + v


def _smooth(hist: NDArray[np.float64], axis: int, circular: bool) -> NDArray[np.float64]:
    """[1/4, 1/2, 1/4] smoothing along one axis: a shift by one bin keeps most of the overlap."""
    if hist.shape[axis] < 2:
        return hist
    lo, hi = np.roll(hist, 1, axis=axis), np.roll(hist, -1, axis=axis)
    if not circular:
        first: list[slice | int] = [slice(None)] * hist.ndim
        last: list[slice | int] = [slice(None)] * hist.ndim
        first[axis], last[axis] = 0, -1
        lo[tuple(first)] = hist[tuple(first)]
        hi[tuple(last)] = hist[tuple(last)]
    return 0.5 * hist + 0.25 * (lo + hi)


def color_descriptors(
    bin_index: NDArray[np.intp],
    masks: NDArray[np.bool_],
    weights: NDArray[np.float64],
    n_bins: int,
    bins: tuple[int, int, int] | None = None,
) -> NDArray[np.float64]:
    """Descriptors ``(K, n_bins)`` of K masks ``(K, H, W)`` over one bin-index image ``(H, W)``.

    ``weights`` ``(K, H, W)`` is the attention of each pixel for each candidate. With ``bins``
    (hue, saturation, value), the histogram is smoothed along each axis (hue circularly), so
    that a lighting change that moves saturation or value by one bin keeps the match high.
    """
    k = masks.shape[0]
    w = (weights * masks).reshape(k, -1)
    ids = np.arange(k)[:, None] * n_bins + bin_index.reshape(1, -1)
    hist: NDArray[np.float64] = (
        np.bincount(ids.ravel(), weights=w.ravel(), minlength=k * n_bins)
        .reshape(k, n_bins)
        .astype(np.float64)
    )
    if bins is not None and int(np.prod(bins)) == n_bins:
        h3 = _smooth(_smooth(_smooth(hist.reshape(k, *bins), 1, True), 2, False), 3, False)
        hist = h3.reshape(k, n_bins)
    elif bins is not None:
        hist = _smooth(hist, 1, False)
    hist = np.sqrt(hist / np.maximum(hist.sum(axis=1, keepdims=True), 1e-12))
    norm = np.linalg.norm(hist, axis=1, keepdims=True)
    return hist / np.maximum(norm, 1e-12)
