"""The descriptor's cues by name, and their fusion (paper §3.2.4) into one normalized vector.

A cue describes each candidate's object mask by one unit vector; :data:`CUES` holds them by name
(``"shape"``: the salient-point graph's polar histogram, ``"color"``: the HSV histogram) and a
configuration's ``cues`` picks among them. :func:`register_cue` adds one.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .color import color_descriptors
from .keypoints import detect_salient_points
from .shape import shape_descriptors

if TYPE_CHECKING:
    from .settings import DescriptorConfig

__all__ = ["CUES", "Cue", "CueInput", "cue_weights", "fuse", "register_cue", "similarity"]


@dataclass(frozen=True, eq=False)
class CueInput:
    """What a cue sees of one crop: its grey levels ``(H, W)``, per-pixel HSV bins ``(H, W)``,
    the candidates' object masks ``(K, H, W)`` and Gaussian window attention ``(K, H, W)``, the
    configuration, and whether the video is grey."""

    grey: NDArray[np.uint8]
    bin_index: NDArray[np.intp]
    masks: NDArray[np.bool_]
    attention: NDArray[np.float64]
    config: DescriptorConfig
    grey_image: bool


@dataclass(frozen=True)
class Cue:
    """A named cue: ``describe`` gives the candidates' unit descriptors ``(K, D)``; ``weight``
    its weight in the fused descriptor under a configuration (a cue of weight 0 is not
    computed: its descriptor is a zero column)."""

    name: str
    describe: Callable[[CueInput], NDArray[np.float64]]
    weight: Callable[[DescriptorConfig], float]


def _shape(x: CueInput) -> NDArray[np.float64]:
    cfg = x.config
    pts, wts = detect_salient_points(x.grey, x.masks, cfg.shape_points, cfg.salient_detector)
    return shape_descriptors(
        pts,
        wts,
        cfg.shape_radial_bins,
        cfg.shape_angular_bins,
        cfg.shape_neighbors,
        cfg.shape_prune,
    )


def _color(x: CueInput) -> NDArray[np.float64]:
    bins = x.config.color_bins
    return color_descriptors(
        x.bin_index, x.masks, x.attention, int(np.prod(bins)), None if x.grey_image else bins
    )


#: the cues a configuration may name, by name
CUES: dict[str, Cue] = {
    "shape": Cue("shape", _shape, lambda cfg: cfg.w_shape),
    "color": Cue("color", _color, lambda cfg: cfg.w_color),
}


def register_cue(cue: Cue) -> None:
    """Make ``cue`` available to configurations by its name (replacing a cue of that name)."""
    CUES[cue.name] = cue


def cue_weights(config: DescriptorConfig) -> NDArray[np.float64]:
    """The weights ``(C,)`` of the configuration's cues, in its order."""
    return np.array([CUES[name].weight(config) for name in config.cues], dtype=np.float64)


def fuse(
    parts: Sequence[NDArray[np.float64]], weights: Sequence[float] | Any
) -> NDArray[np.float64]:
    """``[sqrt(w_1) d_1, sqrt(w_2) d_2, ...]``, L2-normalized: for unit inputs the cosine of two
    fused descriptors is ``sum(w_i cos_i) / sum(w_i)``."""
    f = np.concatenate([np.sqrt(w) * d for d, w in zip(parts, weights, strict=True)], axis=1)
    return f / np.maximum(np.linalg.norm(f, axis=1, keepdims=True), 1e-12)


def similarity(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cosine similarity in [0, 1] of rows of ``a`` ``(K, D)`` with one descriptor ``b`` ``(D,)``."""
    return np.clip(a @ b, 0.0, 1.0)
