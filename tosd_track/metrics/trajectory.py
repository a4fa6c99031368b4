"""VOT supervised runs: a trajectory's per-frame codes and regions.

A *trajectory* is what a tracker wrote for one run on one sequence, one entry per frame: a
region, or a special code ``1`` (initialization), ``2`` (failure) or ``0`` (skipped/unknown).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..regions.shapes import regions_to_polygons

__all__ = [
    "FAILURE",
    "INIT",
    "REGION",
    "UNKNOWN",
    "VOT2018_INTERVAL",
    "Convention",
    "Overlap",
    "Trajectory",
]

FloatArray = NDArray[np.float64]
Convention = Literal["vot", "pysot"]
Overlap = Literal["raster", "exact"]

REGION = -1
UNKNOWN = 0
INIT = 1
FAILURE = 2

VOT2018_INTERVAL = (100, 356)


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One supervised run on one sequence.

    Attributes:
        codes: ``(N,)`` int8: ``REGION`` (-1) where the frame has a region, else 0, 1 or 2.
        regions: ``(N, D)`` float64 regions (``D = 4``: boxes ``x, y, w, h``; ``D >= 6``:
            polygons), NaN on special frames.
    """

    codes: NDArray[np.int8]
    regions: FloatArray

    def __post_init__(self) -> None:
        if len(self.codes) != len(self.regions):
            raise ValueError(f"{len(self.codes)} codes for {len(self.regions)} regions")

    def __len__(self) -> int:
        return len(self.codes)

    @classmethod
    def from_rows(cls, rows: Sequence[ArrayLike]) -> Trajectory:
        """From per-frame rows: a 1-value row is a code, longer rows are regions."""
        arrs = [np.atleast_1d(np.asarray(r, dtype=np.float64)) for r in rows]
        codes = np.array([int(a[0]) if len(a) == 1 else REGION for a in arrs], dtype=np.int8)
        if all(len(a) in (1, 4) for a in arrs):
            regions = np.full((len(arrs), 4), np.nan)
            for i, a in enumerate(arrs):
                if len(a) == 4:
                    regions[i] = a
        else:
            regions = regions_to_polygons([a if len(a) > 1 else np.array([np.nan]) for a in arrs])
        return cls(codes, regions)

    @property
    def failures(self) -> NDArray[np.intp]:
        return np.flatnonzero(self.codes == FAILURE)

    @property
    def inits(self) -> NDArray[np.intp]:
        return np.flatnonzero(self.codes == INIT)
