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

Each convention is one :class:`~.vot_conventions.ScoringConvention` (:class:`VOTConvention`,
:class:`PysotConvention`), chosen once from its name; :func:`evaluate_vot` is the same loop for
both.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .trajectory import (
    FAILURE,
    INIT,
    REGION,
    UNKNOWN,
    VOT2018_INTERVAL,
    Convention,
    Overlap,
    Trajectory,
)
from .vot_conventions import (
    CONVENTIONS,
    Fragments,
    PysotConvention,
    ScoringConvention,
    SequenceParts,
    VOTConvention,
    burnin_mask,
    pairwise_overlaps,
    scoring_convention,
)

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
        ov = pairwise_overlaps(regions, gts, sizes, conv.name, overlap)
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
            keep = (codes == REGION) & ~burnin_mask(codes, burnin) & np.isfinite(ov)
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
