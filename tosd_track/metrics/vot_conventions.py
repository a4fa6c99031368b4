"""The two toolkits' ways of scoring a supervised run: the official VOT toolkit's and pysot's.

Each convention is one :class:`ScoringConvention` (:class:`VOTConvention`,
:class:`PysotConvention`), chosen once from its name (:func:`scoring_convention`); the loop
that uses them is :func:`~tosd_track.metrics.vot.evaluate_vot`.
"""

from __future__ import annotations

import warnings
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..regions.overlap import region_overlap
from ..regions.raster import raster_overlap
from .trajectory import INIT, REGION, Convention, Overlap, Trajectory

__all__ = [
    "CONVENTIONS",
    "Fragments",
    "PysotConvention",
    "ScoringConvention",
    "SequenceParts",
    "VOTConvention",
    "burnin_mask",
    "pairwise_overlaps",
    "scoring_convention",
]

FloatArray = NDArray[np.float64]


@dataclass(eq=False)
class Fragments:
    """EAO fragments: overlaps from an initialization on, whether each ended in a failure (it
    then counts 0 past its end), and its weight in the curve."""

    overlaps: list[FloatArray] = field(default_factory=list)
    failed: list[bool] = field(default_factory=list)
    weights: list[float] = field(default_factory=list)

    def extend(self, other: Fragments) -> None:
        self.overlaps += other.overlaps
        self.failed += other.failed
        self.weights += other.weights


@dataclass(frozen=True, eq=False)
class SequenceParts:
    """What a convention makes of one sequence's runs.

    Attributes:
        accuracy: the sequence's accuracy.
        n_frames: the frames it counts for.
        fragments: its EAO fragments.
        frame_overlaps: per-frame overlaps the dataset's accuracy pools (pysot; else empty).
    """

    accuracy: float
    n_frames: int
    fragments: Fragments
    frame_overlaps: FloatArray


def burnin_mask(codes: NDArray[np.int8], burnin: int) -> NDArray[np.bool_]:
    """True on the ``burnin`` frames starting at each initialization."""
    n = len(codes)
    mark = np.zeros(n + 1, dtype=np.int64)
    inits = np.flatnonzero(codes == INIT)
    np.add.at(mark, inits, 1)
    np.add.at(mark, np.minimum(inits + burnin, n), -1)
    return np.cumsum(mark)[:n] > 0


def _truncated(traj: Trajectory, n: int) -> Trajectory:
    return Trajectory(traj.codes[:n], traj.regions[:n])


def pairwise_overlaps(
    regions: FloatArray,
    gt: FloatArray,
    bounds: ArrayLike,
    convention: Convention,
    overlap: Overlap,
) -> FloatArray:
    """Per-frame overlaps (NaN on special frames and unknown ground truth)."""
    if overlap == "exact":
        return region_overlap(regions, gt, bounds)
    return raster_overlap(regions, gt, bounds, convention)


def _reaches(regions: FloatArray, limit: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Frames whose region extends past ``limit`` = ``(w - 1, h - 1)`` per row."""
    if regions.shape[1] == 4:
        xs, ys = regions[:, [0, 2]].sum(axis=1), regions[:, [1, 3]].sum(axis=1)
    else:
        xs, ys = regions[:, 0::2].max(axis=1), regions[:, 1::2].max(axis=1)
    with np.errstate(invalid="ignore"):
        return (np.ceil(xs) > limit[:, 0]) | (np.ceil(ys) > limit[:, 1])


class ScoringConvention(ABC):
    """What one toolkit does its own way; :func:`evaluate_vot` runs the rest."""

    name: ClassVar[Convention]

    def mismatch(self, runs: Sequence[Trajectory], gt_len: int) -> str | None:
        """Why a sequence whose runs and ground truth differ in length is not scored, or None."""
        return None

    def eao_overlaps(
        self,
        regions: FloatArray,
        gts: FloatArray,
        sizes: FloatArray,
        overlaps: FloatArray,
        overlap: Overlap,
    ) -> FloatArray:
        """The overlaps EAO uses, from ``overlaps`` (bounded by the image ``(w, h)``)."""
        return overlaps

    @abstractmethod
    def sequence(
        self,
        runs: Sequence[Trajectory],
        gt_len: int,
        overlaps: Sequence[FloatArray],
        eao_overlaps: Sequence[FloatArray],
        burnin: int,
        skipping: int,
    ) -> SequenceParts:
        """A sequence's accuracy and EAO fragments from its runs' per-frame overlaps."""

    @abstractmethod
    def accuracy(self, parts: Sequence[SequenceParts]) -> float:
        """The dataset's accuracy from its sequences'."""

    @abstractmethod
    def start_curve(self, curve: FloatArray) -> None:
        """Set the EAO curve's first point, in place."""

    @abstractmethod
    def eao_window(self, curve: FloatArray, interval: tuple[int, int]) -> FloatArray:
        """The part of the EAO curve averaged into the EAO score."""


class VOTConvention(ScoringConvention):
    """The official VOT toolkit (0.7.4; ``vot.analysis.supervised``)."""

    name = "vot"

    def mismatch(self, runs: Sequence[Trajectory], gt_len: int) -> str | None:
        bad = [len(t) for t in runs if len(t) != gt_len]
        return f"{bad[0]} result lines for {gt_len} ground-truth frames" if bad else None

    def sequence(
        self,
        runs: Sequence[Trajectory],
        gt_len: int,
        overlaps: Sequence[FloatArray],
        eao_overlaps: Sequence[FloatArray],
        burnin: int,
        skipping: int,
    ) -> SequenceParts:
        accs: list[float] = []
        frags = Fragments()
        for traj, ov in zip(runs, overlaps, strict=True):
            t = _truncated(traj, gt_len)
            keep = (t.codes == REGION) & ~burnin_mask(t.codes, burnin) & np.isfinite(ov)
            accs.append(float(ov[keep].mean()) if keep.any() else 0.0)
            frags.extend(self.fragments(t, ov))
        return SequenceParts(float(np.mean(accs)), gt_len, frags, np.zeros(0))

    @staticmethod
    def fragments(traj: Trajectory, overlaps: FloatArray) -> Fragments:
        """``[init, failure)`` for each initialization, the last one to the end."""
        ov = np.nan_to_num(overlaps, nan=0.0)  # the toolkit's overlap of a special region is 0
        fails, inits = traj.failures, traj.inits
        if len(fails) == 0:
            return Fragments([ov], [False], [1.0])
        frags = [ov[inits[i] : fails[i]] for i in range(min(len(fails), len(inits)))]
        failed = [True] * len(frags)
        if len(inits) > len(fails):
            frags.append(ov[inits[-1] :])
            failed.append(False)
        return Fragments(frags, failed, [1.0] * len(frags))

    def accuracy(self, parts: Sequence[SequenceParts]) -> float:
        """The sequences' accuracies weighted by their lengths."""
        lengths = np.array([s.n_frames for s in parts], dtype=np.float64)
        accs = np.array([s.accuracy for s in parts])
        return float((accs * lengths).sum() / lengths.sum())

    def start_curve(self, curve: FloatArray) -> None:
        """Left as computed: the initialization frames' overlap, 0 (a special region)."""

    def eao_window(self, curve: FloatArray, interval: tuple[int, int]) -> FloatArray:
        low, high = interval
        return curve[low : high + 1]


class PysotConvention(ScoringConvention):
    """The pysot toolkit."""

    name = "pysot"

    def eao_overlaps(
        self,
        regions: FloatArray,
        gts: FloatArray,
        sizes: FloatArray,
        overlaps: FloatArray,
        overlap: Overlap,
    ) -> FloatArray:
        """Bounded by ``(w - 1, h - 1)``: only the frames whose regions reach past it change."""
        out = overlaps.copy()
        reach = _reaches(regions, sizes - 1) | _reaches(gts, sizes - 1)
        if reach.any():
            out[reach] = pairwise_overlaps(
                regions[reach], gts[reach], sizes[reach] - 1, self.name, overlap
            )
        return out

    def sequence(
        self,
        runs: Sequence[Trajectory],
        gt_len: int,
        overlaps: Sequence[FloatArray],
        eao_overlaps: Sequence[FloatArray],
        burnin: int,
        skipping: int,
    ) -> SequenceParts:
        seq_ov: list[FloatArray] = []
        frags = Fragments()
        for traj, ov, ov_eao in zip(runs, overlaps, eao_overlaps, strict=True):
            ov_acc = ov.copy()
            ov_acc[burnin_mask(_truncated(traj, gt_len).codes, burnin)] = np.nan
            seq_ov.append(ov_acc)
            # failures beyond the ground truth still count (pysot reads every line)
            f = self.fragments(traj, ov_eao, gt_len, skipping)
            frags.extend(Fragments(f.overlaps, f.failed, [x / len(runs) for x in f.weights]))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            mean_ov = np.nanmean(np.stack(seq_ov), axis=0)
            acc = float(np.nanmean(mean_ov)) if np.isfinite(mean_ov).any() else 0.0
        return SequenceParts(acc, len(mean_ov), frags, mean_ov)

    @staticmethod
    def fragments(traj: Trajectory, overlaps: FloatArray, gt_len: int, skipping: int) -> Fragments:
        """``[start, failure + skipping]``, each start ``skipping`` frames after a failure."""
        n = len(overlaps)
        fails = traj.failures
        if len(fails) == 0:
            return Fragments([overlaps], [False], [1.0])
        points = [0] + [int(f) + skipping for f in fails if f + skipping <= n]
        out = Fragments()
        for i, p in enumerate(points):
            if i != len(points) - 1:
                nxt = points[i + 1]
                out.overlaps.append(overlaps[p : nxt + 1])
                out.failed.append(True)
                out.weights.append(len(range(p, min(nxt + 1, gt_len))) / (nxt - p + 1))
            else:
                out.overlaps.append(overlaps[p:])
                out.failed.append(False)
                out.weights.append((n - p) / (gt_len - p + 1e-16))
        return out

    def accuracy(self, parts: Sequence[SequenceParts]) -> float:
        """``nanmean`` over all sequences' frames pooled."""
        allov = np.concatenate([s.frame_overlaps for s in parts])
        return float(np.nanmean(allov)) if np.isfinite(allov).any() else 0.0

    def start_curve(self, curve: FloatArray) -> None:
        curve[0] = 1.0

    def eao_window(self, curve: FloatArray, interval: tuple[int, int]) -> FloatArray:
        low, high = interval
        return curve[low - 1 : high]  # one index off


CONVENTIONS: Mapping[str, ScoringConvention] = {"vot": VOTConvention(), "pysot": PysotConvention()}


def scoring_convention(convention: Convention | ScoringConvention) -> ScoringConvention:
    """The strategy of a convention name (a strategy is returned as is)."""
    if isinstance(convention, ScoringConvention):
        return convention
    if convention not in CONVENTIONS:
        raise ValueError(f"unknown convention {convention!r}: expected 'vot' or 'pysot'")
    return CONVENTIONS[convention]
