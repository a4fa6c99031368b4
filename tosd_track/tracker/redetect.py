"""Re-acquisition of a lost target: the whole frame searched with the class-free candidates and
the template descriptors (the paper's object-level matching), at a bounded cost per frame.

The frame at the working scale is cut into tiles, each the size of the widest search gate
(``max_search_factor`` target sizes across), overlapping by one target size so that an object
on a seam lies whole in one of them; a lost frame searches at most ``redetect_tiles`` of them,
in turn, so that the whole frame is covered every ``ceil(n_tiles / redetect_tiles)`` lost frames
and no frame costs more than ``1 + redetect_tiles`` widest gates, whatever the frame's size.
A tile's winner takes the target back only when it is confident (the update bar of the
hysteresis) and unambiguous (``distractor_margin`` above every candidate a target size away),
so that an occluded target is not 're-acquired' on a look-alike.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .appearance import ColourModel
from .config import TrackerConfig
from .cues import CueFusion
from .geometry import WorkingGeometry
from .proposals import DenseMatcher
from .search import Candidates, Matcher

__all__ = ["Redetector", "accepts", "tile_centres"]


def _axis(extent: float, side: float, step: float) -> list[float]:
    """Centres of tiles ``side`` long, ``step`` apart, covering ``[0, extent]`` (frame px)."""
    if side >= extent:
        return [extent / 2]
    n = math.ceil((extent - side) / step) + 1
    return [side / 2 + k * (extent - side) / (n - 1) for k in range(n)]


def tile_centres(
    geometry: WorkingGeometry, scale: float, factor: float
) -> list[tuple[float, float]]:
    """Frame-pixel centres of the search crops (``factor`` target sizes across at ``scale``)
    that cover the whole frame, rows first, overlapping by one target size."""
    fe = geometry.f / scale
    pad = (factor - 1) * math.sqrt(geometry.tw * geometry.th)
    side_x, side_y = (geometry.tw + pad) / fe, (geometry.th + pad) / fe
    step_x, step_y = side_x - geometry.tw / fe, side_y - geometry.th / fe
    H, W = geometry.shape[:2]
    return [(cx, cy) for cy in _axis(H, side_y, step_y) for cx in _axis(W, side_x, step_x)]


class Redetector:
    """Which tiles a lost frame searches, and the search: after ``redetect_after`` lost frames,
    ``redetect_tiles`` tiles a frame in turn (0 of either: never)."""

    def __init__(self, cfg: TrackerConfig, matcher: Matcher) -> None:
        self.after, self.per_frame = cfg.redetect_after, cfg.redetect_tiles
        self.factor, self.margin = cfg.max_search_factor, cfg.distractor_margin
        self.matcher = matcher
        self._next = 0

    def search(
        self,
        img: NDArray[np.uint8],
        models: tuple[ColourModel, DenseMatcher, CueFusion],
        n_lost: int,
        scale: float,
        bar: float,
        local: Candidates,
    ) -> tuple[Candidates, tuple[float, float]] | None:
        """This frame's tiles searched for the target lost ``n_lost`` frames: the best tile
        winner that :func:`accepts` and beats the ``local`` search, with its tile's centre."""
        geo = self.matcher.geometry
        found: tuple[Candidates, tuple[float, float]] | None = None
        best = local.confidence
        for cx, cy in self.tiles(n_lost, geo, scale, self.factor):
            crop, _ = geo.search_crop(img, cx, cy, scale, self.factor)
            cand = self.matcher.evaluate(crop, *models, None)
            ok = accepts(cand.confidence, cand.margin(geo.tw, geo.th), bar, self.margin)
            if ok and cand.confidence > best:
                found, best = (cand, (cx, cy)), cand.confidence
        return found

    def tiles(
        self, n_lost: int, geometry: WorkingGeometry, scale: float, factor: float
    ) -> list[tuple[float, float]]:
        """The tile centres to search this frame (none while tracked or lost only briefly)."""
        if self.after <= 0 or self.per_frame <= 0 or n_lost < self.after:
            self._next = 0
            return []
        every = tile_centres(geometry, scale, factor)
        picked = [
            every[(self._next + k) % len(every)] for k in range(min(self.per_frame, len(every)))
        ]
        self._next = (self._next + len(picked)) % len(every)
        return picked


def accepts(confidence: float, margin: float, bar: float, distractor_margin: float) -> bool:
    """Whether a tile's winner is confident and unambiguous enough to take the target back."""
    return bool(np.isfinite(confidence)) and confidence >= bar and margin >= distractor_margin
