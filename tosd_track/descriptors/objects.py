"""Describing object candidates: shape, colour and fused descriptors of masks, batched.

This is the descriptor stage of the tracker (frames -> segmentation -> **descriptors** ->
matching), also used on its own by ``scripts/bench_descriptors.py``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..config import TrackerConfig
from .color import color_descriptors
from .fusion import fuse
from .keypoints import detect_salient_points
from .shape import shape_descriptors

__all__ = ["ObjectDescriptors", "describe_masks", "window_attention"]


class ObjectDescriptors(NamedTuple):
    """Unit descriptors of K objects: ``shape`` ``(K, Ds)``, ``color`` ``(K, Dc)``, ``fused``
    (a tuple, so that a cue can be picked by index: 0 shape, 1 colour, 2 fused)."""

    shape: NDArray[np.float64]
    color: NDArray[np.float64]
    fused: NDArray[np.float64]


def window_attention(shape: tuple[int, int], windows: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per-object pixel attention ``(K, H, W)``: a Gaussian centred on each box ``x, y, w, h``
    with half its size as standard deviation (an object's outskirts are often background)."""
    h, w = shape
    cx = windows[:, 0] + windows[:, 2] / 2
    cy = windows[:, 1] + windows[:, 3] / 2
    # separable: the 2-D Gaussian is the outer product of one along x and one along y
    gx = np.exp(-0.5 * ((np.arange(w)[None] - cx[:, None]) / (0.5 * windows[:, 2, None])) ** 2)
    gy = np.exp(-0.5 * ((np.arange(h)[None] - cy[:, None]) / (0.5 * windows[:, 3, None])) ** 2)
    return gy[:, :, None] * gx[:, None, :]


def describe_masks(
    grey: NDArray[np.uint8],
    bin_index: NDArray[np.intp],
    masks: NDArray[np.bool_],
    windows: NDArray[np.float64],
    cfg: TrackerConfig,
    grey_image: bool = False,
) -> ObjectDescriptors:
    """Descriptors of objects given as masks ``(K, H, W)`` over one image.

    Args:
        grey: the image in grey levels (salient points).
        bin_index: per-pixel HSV bin (:func:`~tosd_track.descriptors.hsv_bin_index`).
        masks: the objects' masks.
        windows: ``(K, 4)`` boxes ``x, y, w, h`` of the objects; the colour attention is a
            Gaussian centred on each box (an object's outskirts are often background).
        cfg: the configuration (descriptor sizes and weights).
        grey_image: the image has no colour (value-only bins, no smoothing across hue).
    """
    k = len(windows)
    n_bins = int(np.prod(cfg.color_bins))
    att = window_attention(grey.shape, windows)
    if cfg.w_color > 0:
        color = color_descriptors(
            bin_index, masks, att, n_bins, None if grey_image else cfg.color_bins
        )
    else:
        color = np.zeros((k, 1))
    if cfg.w_shape > 0:
        pts, wts = detect_salient_points(grey, masks, cfg.shape_points, cfg.salient_detector)
        shape = shape_descriptors(
            pts,
            wts,
            cfg.shape_radial_bins,
            cfg.shape_angular_bins,
            cfg.shape_neighbors,
            cfg.shape_prune,
        )
    else:
        shape = np.zeros((k, 1))
    return ObjectDescriptors(shape, color, fuse(shape, color, cfg.w_shape, cfg.w_color))
