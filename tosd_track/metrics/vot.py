"""VOT supervised (reset-based) evaluation: accuracy, robustness, failures and EAO.

A *trajectory* is what a tracker wrote for one run on one sequence, one entry per frame: a
region, or a special code ``1`` (initialization), ``2`` (failure) or ``0`` (skipped/unknown).

Two conventions are implemented; ``"vot"`` (the default) follows the official VOT toolkit
(vot-toolkit 0.7/0.9, ``vot.analysis.supervised``), ``"pysot"`` the pysot toolkit:

================  ==================================================  =================================================
                  ``vot``                                             ``pysot``
================  ==================================================  =================================================
overlap bounds    image ``(w, h)``                                    ``(w, h)`` for accuracy, ``(w-1, h-1)`` for EAO
accuracy          per sequence: mean overlap over frames that are     all sequences' frames pooled: ``nanmean`` of the
                  not special, not in the 10 frames from each         overlaps, the init frame and the 9 after it
                  initialization and whose ground truth is known;     excluded
                  then the sequences' means weighted by length
EAO curve         fragments ``[init, failure)``; ``curve[0] = 0``      fragments ``[start, failure + 5]``; ``curve[0] = 1``
EAO score         mean of ``curve[low : high + 1]``                   mean of ``curve[low - 1 : high]`` (one index off)
length mismatch   the sequence is not scored (a warning says so)      truncated to the shorter; failures counted on all
                                                                      lines
================  ==================================================  =================================================

In both, ``robustness`` is ``100 * failures / frames`` (what pysot prints as "Robustness") and
``failures`` the total count (mean over repetitions); the VOT toolkit's own "R", the
length-weighted mean number of failures per sequence, is ``failures_per_sequence``.
Overlaps are counted in pixels as each toolkit rasterises regions (:mod:`.raster`), so the
figures are the toolkits' own; ``overlap="exact"`` uses geometric areas instead.

Each convention is one :class:`ScoringConvention` (:class:`VOTConvention`,
:class:`PysotConvention`), chosen once from its name; :func:`evaluate_vot` is the same loop for
both.
"""

from __future__ import annotations

import warnings
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..regions.overlap import region_overlap
from ..regions.raster import raster_overlap
from ..regions.shapes import regions_to_polygons

__all__ = [
    "CONVENTIONS",
    "FAILURE",
    "INIT",
    "REGION",
    "UNKNOWN",
    "Convention",
    "Fragments",
    "PysotConvention",
    "ScoringConvention",
    "SequenceParts",
    "SequenceVOTScore",
    "TagScore",
    "Trajectory",
    "VOTConvention",
    "VOTScore",
    "eao_curve",
    "evaluate_vot",
    "scoring_convention",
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


@dataclass(frozen=True, eq=False)
class SequenceVOTScore:
    """Figures of one tracker on one sequence (means over repetitions)."""

    accuracy: float
    failures: float
    n_frames: int
    eao: float

    @property
    def robustness(self) -> float:
        return 100.0 * self.failures / self.n_frames if self.n_frames else float("nan")


@dataclass(frozen=True)
class TagScore:
    """Figures of one tracker on the frames that carry one per-frame tag (``occlusion``,
    ``camera_motion``...), as VOT's per-attribute analysis counts them: ``accuracy`` the mean
    overlap over the tagged frames that count for accuracy (tracked, outside the burn-in),
    pooled over sequences; ``failures`` the failures on tagged frames (mean over repetitions,
    summed over sequences); ``n_frames`` the tagged frames."""

    accuracy: float
    failures: float
    n_frames: int

    @property
    def robustness(self) -> float:
        """``100 * failures / tagged frames``."""
        return 100.0 * self.failures / self.n_frames if self.n_frames else float("nan")


@dataclass(frozen=True, eq=False)
class VOTScore:
    """Figures of one tracker over a dataset (``tags``: per tag, where the sequences have
    per-frame tags)."""

    accuracy: float
    failures: float
    n_frames: int
    eao: float
    eao_curve: FloatArray
    failures_per_sequence: float
    convention: Convention
    interval: tuple[int, int]
    sequences: Mapping[str, SequenceVOTScore] = field(default_factory=dict)
    skipped: Mapping[str, str] = field(default_factory=dict)
    tags: Mapping[str, TagScore] = field(default_factory=dict)

    @property
    def robustness(self) -> float:
        """``100 * failures / frames``."""
        return 100.0 * self.failures / self.n_frames if self.n_frames else float("nan")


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


def _burnin_mask(codes: NDArray[np.int8], burnin: int) -> NDArray[np.bool_]:
    """True on the ``burnin`` frames starting at each initialization."""
    n = len(codes)
    mark = np.zeros(n + 1, dtype=np.int64)
    inits = np.flatnonzero(codes == INIT)
    np.add.at(mark, inits, 1)
    np.add.at(mark, np.minimum(inits + burnin, n), -1)
    return np.cumsum(mark)[:n] > 0


def _truncated(traj: Trajectory, n: int) -> Trajectory:
    return Trajectory(traj.codes[:n], traj.regions[:n])


def _overlaps(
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
            keep = (t.codes == REGION) & ~_burnin_mask(t.codes, burnin) & np.isfinite(ov)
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
            out[reach] = _overlaps(regions[reach], gts[reach], sizes[reach] - 1, self.name, overlap)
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
            ov_acc[_burnin_mask(_truncated(traj, gt_len).codes, burnin)] = np.nan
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


def _batched_overlaps(
    pairs: Sequence[tuple[FloatArray, FloatArray, tuple[float, float]]],
    conv: ScoringConvention,
    overlap: Overlap,
) -> tuple[list[FloatArray], list[FloatArray]]:
    """Overlaps of many (regions, ground truth, image size) pairs, one pass per region shape.

    Returns the overlaps bounded by the image ``(w, h)`` and the convention's EAO overlaps.
    """
    out: list[FloatArray] = [np.zeros(0)] * len(pairs)
    out_eao: list[FloatArray] = [np.zeros(0)] * len(pairs)
    groups: dict[tuple[int, int], list[int]] = {}
    for i, (r, g, _) in enumerate(pairs):
        groups.setdefault((r.shape[1], g.shape[1]), []).append(i)
    for members in groups.values():
        regions = np.concatenate([pairs[i][0] for i in members])
        gts = np.concatenate([pairs[i][1] for i in members])
        sizes = np.concatenate(
            [np.tile(np.asarray(pairs[i][2], float), (len(pairs[i][0]), 1)) for i in members]
        )
        ov = _overlaps(regions, gts, sizes, conv.name, overlap)
        ov_eao = conv.eao_overlaps(regions, gts, sizes, ov, overlap)
        ends = np.cumsum([len(pairs[i][0]) for i in members])[:-1]
        for i, part, part_eao in zip(
            members, np.split(ov, ends), np.split(ov_eao, ends), strict=True
        ):
            out[i], out_eao[i] = part, part_eao
    return out, out_eao


def eao_curve(
    fragments: Sequence[FloatArray],
    failed: Sequence[bool],
    weights: Sequence[float],
    convention: Convention | ScoringConvention = "vot",
) -> FloatArray:
    """Expected-average-overlap curve from fragments (overlaps from an initialization on).

    ``curve[L]`` is the weighted mean, over fragments that are long enough or failed, of the
    fragment's mean overlap over its frames ``1..L`` (frame 0 is the initialization), a failed
    fragment counting 0 after its end.
    """
    conv = scoring_convention(convention)
    if not fragments:
        return np.zeros(0)
    length = max(len(f) for f in fragments)
    o = np.zeros((len(fragments), length))
    mask = np.zeros((len(fragments), length), dtype=bool)
    for i, (f, fail) in enumerate(zip(fragments, failed, strict=True)):
        o[i, : len(f)] = np.nan_to_num(f, nan=0.0)
        mask[i, :] = True if fail else False
        mask[i, : len(f)] = True
    w = np.asarray(weights, dtype=np.float64)[:, None]
    csum = np.cumsum(o, axis=1)
    j = np.arange(length)
    means = np.zeros_like(o)
    means[:, 1:] = (csum[:, 1:] - o[:, :1]) / j[None, 1:]
    means[:, 0] = o[:, 0]
    wm = w * mask
    with np.errstate(invalid="ignore", divide="ignore"):
        curve = (wm * means).sum(axis=0) / wm.sum(axis=0)
    conv.start_curve(curve)
    return curve


def _eao(frags: Fragments, conv: ScoringConvention) -> FloatArray:
    return eao_curve(frags.overlaps, frags.failed, frags.weights, conv)


def _eao_score(curve: FloatArray, interval: tuple[int, int], conv: ScoringConvention) -> float:
    part = conv.eao_window(curve, interval)
    part = part[np.isfinite(part)]
    return float(part.mean()) if len(part) else float("nan")


@dataclass(frozen=True, eq=False)
class _Sequence:
    name: str
    runs: Sequence[Trajectory]
    gt: FloatArray
    size: tuple[int, int]

    def pairs(self) -> list[tuple[FloatArray, FloatArray, tuple[float, float]]]:
        """Per run, its regions and the ground truth, cut to the shorter, and the image size."""
        n = len(self.gt)
        return [
            (t.regions[: min(len(t), n)], self.gt[: min(len(t), n)], self.size) for t in self.runs
        ]


def _admit(
    conv: ScoringConvention,
    names: Sequence[str],
    trajectories: Sequence[Sequence[Trajectory]],
    ground_truth: Sequence[ArrayLike],
    sizes: Sequence[tuple[int, int]],
) -> tuple[list[_Sequence], dict[str, str]]:
    """The sequences to score, and why the others are not (each warned of)."""
    todo: list[_Sequence] = []
    skipped: dict[str, str] = {}
    for name, runs, gt_raw, size in zip(names, trajectories, ground_truth, sizes, strict=True):
        gt = np.atleast_2d(np.asarray(gt_raw, dtype=np.float64))
        if not runs:
            skipped[name] = "no results"
            continue
        reason = conv.mismatch(runs, len(gt))
        if reason is not None:
            skipped[name] = reason
            # stacklevel 3: the caller of evaluate_vot
            warnings.warn(f"sequence {name}: {reason}; not scored", stacklevel=3)
            continue
        todo.append(_Sequence(name, runs, gt, size))
    return todo, skipped


def evaluate_vot(
    trajectories: Sequence[Sequence[Trajectory]],
    ground_truth: Sequence[ArrayLike],
    sizes: Sequence[tuple[int, int]],
    names: Sequence[str] | None = None,
    convention: Convention = "vot",
    interval: tuple[int, int] = VOT2018_INTERVAL,
    burnin: int = 10,
    skipping: int = 5,
    overlap: Overlap = "raster",
    tags: Sequence[Mapping[str, NDArray[np.bool_]]] | None = None,
) -> VOTScore:
    """Score one tracker's supervised runs over a dataset.

    Args:
        trajectories: per sequence, its repetitions (usually one).
        ground_truth: per sequence, ``(N, 4)`` boxes or ``(N, 2K)`` polygons (NaN: unknown).
        sizes: per sequence, the image ``(width, height)``.
        names: sequence names.
        convention: ``"vot"`` (official toolkit) or ``"pysot"``; see the module docstring.
        interval: EAO interval ``(low, high)``: VOT2018 ``(100, 356)``, VOT2016 ``(108, 371)``,
            VOT2019 ``(46, 291)``.
        burnin: frames from each initialization excluded from accuracy.
        skipping: frames between a failure and the re-initialization (pysot EAO only; the VOT
            toolkit reads the initializations from the trajectory).
        overlap: ``"raster"`` counts pixels exactly as the convention's toolkit does (its figures
            to the last digit); ``"exact"`` uses geometric areas.
        tags: per sequence, its per-frame tags (tag -> ``(N,)`` bool); gives
            :attr:`VOTScore.tags`.
    """
    conv = scoring_convention(convention)
    names = list(names) if names is not None else [str(i) for i in range(len(ground_truth))]
    todo, skipped = _admit(conv, names, trajectories, ground_truth, sizes)
    ovs, ovs_eao = _batched_overlaps([p for s in todo for p in s.pairs()], conv, overlap)
    parts: dict[str, SequenceParts] = {}
    scores: dict[str, SequenceVOTScore] = {}
    k = 0
    for s in todo:
        m = len(s.runs)
        seq = conv.sequence(s.runs, len(s.gt), ovs[k : k + m], ovs_eao[k : k + m], burnin, skipping)
        k += m
        parts[s.name] = seq
        scores[s.name] = SequenceVOTScore(
            accuracy=seq.accuracy,
            failures=float(np.mean([len(t.failures) for t in s.runs])),
            n_frames=seq.n_frames,
            eao=_eao_score(_eao(seq.fragments, conv), interval, conv),
        )
    if not scores:
        raise ValueError(
            "no sequence could be scored: " + "; ".join(f"{k}: {v}" for k, v in skipped.items())
        )
    score = _dataset_score(conv, parts, scores, skipped, interval)
    if tags is None:
        return score
    by_name = dict(zip(names, tags, strict=True))
    return replace(score, tags=_tag_scores(todo, ovs, by_name, burnin))


def _tag_scores(
    todo: Sequence[_Sequence],
    overlaps: Sequence[FloatArray],
    tags: Mapping[str, Mapping[str, NDArray[np.bool_]]],
    burnin: int,
) -> dict[str, TagScore]:
    """Per tag: the overlap sum and count, failures and frames over the tagged frames."""
    acc: dict[str, list[float]] = {}  # tag -> [overlap sum, overlap count, failures, frames]
    k = 0
    for s in todo:
        seq_tags = tags.get(s.name, {})
        for t in s.runs:
            ov = overlaps[k]
            k += 1
            n = len(ov)
            codes = t.codes[:n]
            keep = (codes == REGION) & ~_burnin_mask(codes, burnin) & np.isfinite(ov)
            for tag, flags in seq_tags.items():
                on = np.zeros(n, dtype=bool)
                m = min(n, len(flags))
                on[:m] = np.asarray(flags[:m], dtype=bool)
                a = acc.setdefault(tag, [0.0, 0.0, 0.0, 0.0])
                a[0] += float(ov[keep & on].sum())
                a[1] += float((keep & on).sum())
                a[2] += float(((codes == FAILURE) & on).sum()) / len(s.runs)
                a[3] += float(on.sum()) / len(s.runs)
    return {
        tag: TagScore(a[0] / a[1] if a[1] else float("nan"), a[2], int(round(a[3])))
        for tag, a in sorted(acc.items())
    }


def _dataset_score(
    conv: ScoringConvention,
    parts: Mapping[str, SequenceParts],
    scores: Mapping[str, SequenceVOTScore],
    skipped: Mapping[str, str],
    interval: tuple[int, int],
) -> VOTScore:
    """The dataset's figures from its sequences'."""
    lengths = np.array([s.n_frames for s in scores.values()], dtype=np.float64)
    fails = np.array([s.failures for s in scores.values()])
    frags = Fragments()
    for seq in parts.values():
        frags.extend(seq.fragments)
    curve = _eao(frags, conv)
    return VOTScore(
        accuracy=conv.accuracy(list(parts.values())),
        failures=float(fails.sum()),
        n_frames=int(lengths.sum()),
        eao=_eao_score(curve, interval, conv),
        eao_curve=curve,
        failures_per_sequence=float((fails * lengths).sum() / lengths.sum()),
        convention=conv.name,
        interval=interval,
        sequences=scores,
        skipped=skipped,
    )
