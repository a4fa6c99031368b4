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
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..datasets.vot import regions_to_polygons
from .overlap import region_overlap
from .raster import raster_overlap

__all__ = [
    "FAILURE",
    "INIT",
    "REGION",
    "UNKNOWN",
    "Convention",
    "SequenceVOTScore",
    "Trajectory",
    "VOTScore",
    "eao_curve",
    "evaluate_vot",
]

FloatArray = NDArray[np.float64]
Convention = Literal["vot", "pysot"]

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


@dataclass(frozen=True, eq=False)
class VOTScore:
    """Figures of one tracker over a dataset."""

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

    @property
    def robustness(self) -> float:
        """``100 * failures / frames``."""
        return 100.0 * self.failures / self.n_frames if self.n_frames else float("nan")


def _burnin_mask(codes: NDArray[np.int8], burnin: int) -> NDArray[np.bool_]:
    """True on the ``burnin`` frames starting at each initialization."""
    n = len(codes)
    mark = np.zeros(n + 1, dtype=np.int64)
    inits = np.flatnonzero(codes == INIT)
    np.add.at(mark, inits, 1)
    np.add.at(mark, np.minimum(inits + burnin, n), -1)
    return np.cumsum(mark)[:n] > 0


Overlap = Literal["raster", "exact"]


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


def _batched_overlaps(
    pairs: Sequence[tuple[FloatArray, FloatArray, tuple[float, float]]],
    convention: Convention,
    overlap: Overlap,
) -> tuple[list[FloatArray], list[FloatArray]]:
    """Overlaps of many (regions, ground truth, image size) pairs, one pass per region shape.

    Returns the overlaps bounded by the image ``(w, h)`` and, for the pysot convention, its EAO
    overlaps bounded by ``(w - 1, h - 1)``: that bound changes only the frames where a region
    reaches past it, so only those are recomputed (for ``vot`` the second list is the first).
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
        ov = _overlaps(regions, gts, sizes, convention, overlap)
        ov_eao = ov
        if convention == "pysot":
            ov_eao = ov.copy()
            reach = _reaches(regions, sizes - 1) | _reaches(gts, sizes - 1)
            if reach.any():
                ov_eao[reach] = _overlaps(
                    regions[reach], gts[reach], sizes[reach] - 1, convention, overlap
                )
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
    convention: Convention = "vot",
) -> FloatArray:
    """Expected-average-overlap curve from fragments (overlaps from an initialization on).

    ``curve[L]`` is the weighted mean, over fragments that are long enough or failed, of the
    fragment's mean overlap over its frames ``1..L`` (frame 0 is the initialization), a failed
    fragment counting 0 after its end.
    """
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
    if convention == "pysot":
        curve[0] = 1.0
    return curve


def _eao_score(curve: FloatArray, interval: tuple[int, int], convention: Convention) -> float:
    low, high = interval
    part = curve[low : high + 1] if convention == "vot" else curve[low - 1 : high]
    part = part[np.isfinite(part)]
    return float(part.mean()) if len(part) else float("nan")


def _fragments_vot(traj: Trajectory, overlaps: FloatArray) -> tuple[list[FloatArray], list[bool]]:
    ov = np.nan_to_num(overlaps, nan=0.0)  # the toolkit's overlap of a special region is 0
    fails, inits = traj.failures, traj.inits
    if len(fails) == 0:
        return [ov], [False]
    frags = [ov[inits[i] : fails[i]] for i in range(min(len(fails), len(inits)))]
    failed = [True] * len(frags)
    if len(inits) > len(fails):
        frags.append(ov[inits[-1] :])
        failed.append(False)
    return frags, failed


def _fragments_pysot(
    traj: Trajectory, overlaps: FloatArray, gt_len: int, skipping: int
) -> tuple[list[FloatArray], list[bool], list[float]]:
    n = len(overlaps)
    fails = traj.failures
    if len(fails) == 0:
        return [overlaps], [False], [1.0]
    points = [0] + [int(f) + skipping for f in fails if f + skipping <= n]
    frags, failed, weights = [], [], []
    for i, p in enumerate(points):
        if i != len(points) - 1:
            frags.append(overlaps[p : points[i + 1] + 1])
            failed.append(True)
            weights.append(len(range(p, min(points[i + 1] + 1, gt_len))) / (points[i + 1] - p + 1))
        else:
            frags.append(overlaps[p:])
            failed.append(False)
            weights.append((n - p) / (gt_len - p + 1e-16))
    return frags, failed, weights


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
    """
    if convention not in ("vot", "pysot"):
        raise ValueError(f"unknown convention {convention!r}: expected 'vot' or 'pysot'")
    names = list(names) if names is not None else [str(i) for i in range(len(ground_truth))]
    seq_scores: dict[str, SequenceVOTScore] = {}
    skipped: dict[str, str] = {}
    all_frags: list[FloatArray] = []
    all_failed: list[bool] = []
    all_weights: list[float] = []
    pooled: list[FloatArray] = []
    pooled_len = 0
    # which sequences are scored, and every run's overlaps in one batched pass
    todo: list[tuple[str, Sequence[Trajectory], FloatArray, tuple[int, int]]] = []
    for name, runs, gt_raw, size in zip(names, trajectories, ground_truth, sizes, strict=True):
        gt = np.atleast_2d(np.asarray(gt_raw, dtype=np.float64))
        if not runs:
            skipped[name] = "no results"
            continue
        bad = [len(t) for t in runs if len(t) != len(gt)]
        if bad and convention == "vot":
            skipped[name] = f"{bad[0]} result lines for {len(gt)} ground-truth frames"
            warnings.warn(f"sequence {name}: {skipped[name]}; not scored", stacklevel=2)
            continue
        todo.append((name, runs, gt, size))
    pairs = [
        (t.regions[: min(len(t), len(gt))], gt[: min(len(t), len(gt))], size)
        for _, runs, gt, size in todo
        for t in runs
    ]
    ov_ar, ov_eao_all = _batched_overlaps(pairs, convention, overlap)
    ovs, ovs_eao = iter(ov_ar), iter(ov_eao_all)
    for name, runs, gt, _ in todo:
        accs, fails, seq_frags, seq_failed, seq_w, seq_ov = [], [], [], [], [], []
        for traj in runs:
            fails.append(len(traj.failures))
            n = min(len(traj), len(gt))
            t = Trajectory(traj.codes[:n], traj.regions[:n])
            ov = next(ovs)
            if convention == "vot":
                keep = (t.codes == REGION) & ~_burnin_mask(t.codes, burnin) & np.isfinite(ov)
                accs.append(float(ov[keep].mean()) if keep.any() else 0.0)
                f, d = _fragments_vot(t, ov)
                seq_frags += f
                seq_failed += d
                seq_w += [1.0] * len(f)
            else:
                ov_eao = next(ovs_eao)
                ov_acc = ov.copy()
                ov_acc[_burnin_mask(t.codes, burnin)] = np.nan
                seq_ov.append(ov_acc)
                # failures beyond the ground truth still count (pysot reads every line)
                f, d, w = _fragments_pysot(traj, ov_eao, len(gt), skipping)
                seq_frags += f
                seq_failed += d
                seq_w += [x / len(runs) for x in w]
        if convention == "vot":
            acc = float(np.mean(accs))
            n_frames = len(gt)
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                mean_ov = np.nanmean(np.stack(seq_ov), axis=0)
            pooled.append(mean_ov)
            n_frames = len(mean_ov)
            pooled_len += n_frames
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                acc = float(np.nanmean(mean_ov)) if np.isfinite(mean_ov).any() else 0.0
        curve = eao_curve(seq_frags, seq_failed, seq_w, convention)
        seq_scores[name] = SequenceVOTScore(
            accuracy=acc,
            failures=float(np.mean(fails)),
            n_frames=n_frames,
            eao=_eao_score(curve, interval, convention),
        )
        all_frags += seq_frags
        all_failed += seq_failed
        all_weights += seq_w
    if not seq_scores:
        raise ValueError(
            "no sequence could be scored: " + "; ".join(f"{k}: {v}" for k, v in skipped.items())
        )
    lengths = np.array([s.n_frames for s in seq_scores.values()], dtype=np.float64)
    fails_arr = np.array([s.failures for s in seq_scores.values()])
    if convention == "vot":
        accs_arr = np.array([s.accuracy for s in seq_scores.values()])
        accuracy = float((accs_arr * lengths).sum() / lengths.sum())
    else:
        allov = np.concatenate(pooled)
        accuracy = float(np.nanmean(allov)) if np.isfinite(allov).any() else 0.0
    curve = eao_curve(all_frags, all_failed, all_weights, convention)
    return VOTScore(
        accuracy=accuracy,
        failures=float(fails_arr.sum()),
        n_frames=int(lengths.sum()),
        eao=_eao_score(curve, interval, convention),
        eao_curve=curve,
        failures_per_sequence=float((fails_arr * lengths).sum() / lengths.sum()),
        convention=convention,
        interval=interval,
        sequences=seq_scores,
        skipped=skipped,
    )
