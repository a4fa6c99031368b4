"""Describing object candidates: shape, colour and fused descriptors of masks, batched.

This is the descriptor stage of the tracker (frames -> segmentation -> **descriptors** ->
matching), also used on its own by ``scripts/bench_descriptors.py``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .fusion import CUES, CueInput, cue_weights, fuse
from .settings import DescriptorConfig

__all__ = ["ObjectDescriptors", "describe_masks", "window_attention"]


@dataclass(frozen=True, eq=False)
class ObjectDescriptors:
    """Unit descriptors of K objects: one ``(K, D_c)`` per cue of ``names`` (``parts``, in the
    configuration's order) and the ``fused`` one ``(K, D)``."""

    names: tuple[str, ...]
    parts: tuple[NDArray[np.float64], ...]
    fused: NDArray[np.float64]

    def part(self, name: str) -> NDArray[np.float64]:
        """The descriptors of cue ``name``, or the fused ones (``"fused"``)."""
        return self.fused if name == "fused" else self.parts[self.names.index(name)]

    @property
    def stacked(self) -> tuple[NDArray[np.float64], ...]:
        """The cues' descriptors, then the fused ones."""
        return (*self.parts, self.fused)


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
    cfg: DescriptorConfig,
    grey_image: bool = False,
) -> ObjectDescriptors:
    """Descriptors of objects given as masks ``(K, H, W)`` over one image.

    Args:
        grey: the image in grey levels (salient points).
        bin_index: per-pixel HSV bin (:func:`~tosd_track.descriptors.hsv_bin_index`).
        masks: the objects' masks.
        windows: ``(K, 4)`` boxes ``x, y, w, h`` of the objects; the colour attention is a
            Gaussian centred on each box (an object's outskirts are often background).
        cfg: the configuration (its cues, their sizes and weights).
        grey_image: the image has no colour (value-only bins, no smoothing across hue).
    """
    att = window_attention(grey.shape, windows)
    seen = CueInput(grey, bin_index, masks, att, cfg, grey_image)
    weights = cue_weights(cfg)
    parts = tuple(
        CUES[name].describe(seen) if w > 0 else np.zeros((len(windows), 1))
        for name, w in zip(cfg.cues, weights, strict=True)
    )
    return ObjectDescriptors(cfg.cues, parts, fuse(parts, weights))
