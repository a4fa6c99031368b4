"""VOT's long-term analyses: tracking precision, recall and F-score over confidence thresholds.

As vot-toolkit 0.7.4 (``vot.analysis.longterm``: ``determine_thresholds``,
``compute_tpr_curves``, ``PrecisionRecallCurve`` (``pr_curve``), ``FScoreCurve`` (``f_curve``),
``PrecisionRecall`` (``average_tpr``); the ``longterm`` experiment of the ``vot2018/longterm``
to ``vot2022/longterm`` stacks, one repetition, ``resolution = 100``, ``beta = 1``) computes them:

* thresholds: all of a tracker's per-frame confidences over all sequences, NaN dropped, sorted
  from high to low; ``resolution - 2`` of them picked evenly (or all, if there are few), with
  ``+inf`` first and ``-inf`` last;
* per sequence and threshold ``t``: the frames with confidence ``>= t`` (a frame with no
  confidence counts as 0, NaN never); precision is their mean overlap with the ground truth
  (:func:`~tosd_track.regions.mask_raster.toolkit_overlaps`, bounded by the image: 1 where both
  the ground truth and the report are empty, so a frame where the target is absent and the
  tracker reports nothing counts as a perfect one), 1 if there is none; recall is their summed
  overlap over the number of frames whose ground truth is not a special code (target visible);
* the curves are the plain means over sequences (and over runs within a sequence);
* ``F = (1 + b^2) P R / (b^2 R + P)`` per threshold (the toolkit pairs the two the other way
  round; with ``b = 1`` that is ``2PR / (P + R)``); the figures are the highest F (the first
  threshold reaching it, Python's ``max``) and P and R at that threshold.

Ignore masks (the sequence's ``_ignore`` object) are not supported.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..regions.lists import SPECIAL, RegionList
from ..regions.mask_raster import toolkit_overlaps

__all__ = [
    "LongtermScore",
    "determine_thresholds",
    "evaluate_longterm",
    "f_curve",
    "pr_curve",
    "precision_recall",
    "tpr_curves",
]

FloatArray = NDArray[np.float64]


def determine_thresholds(scores: ArrayLike, resolution: int = 100) -> FloatArray:
    """Thresholds from all confidences (``determine_thresholds``), high to low, ``+inf`` first
    and ``-inf`` last: ``resolution`` of them, fewer when there are few scores."""
    s = np.asarray(scores, dtype=np.float64).ravel()
    s = -np.sort(-s[~np.isnan(s)], kind="stable")
    if len(s) > resolution - 2:
        delta = math.floor(len(s) / (resolution - 2))
        idx = np.round(np.linspace(delta, len(s) - delta, num=resolution - 2)).astype(int)
        s = s[idx]
    return np.concatenate([[math.inf], s, [-math.inf]])


def tpr_curves(
    overlaps: ArrayLike, confidence: ArrayLike, n_visible: int, thresholds: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """One run's precision and recall per threshold (``compute_tpr_curves``): over the frames
    with confidence ``>= t``, the mean overlap (1 if none) and the summed overlap over
    ``n_visible`` (0 if none)."""
    ov = np.asarray(overlaps, dtype=np.float64)
    conf = np.asarray(confidence, dtype=np.float64)
    if ov.shape != conf.shape:
        raise ValueError(f"{len(ov)} overlaps against {len(conf)} confidences")
    keep = ~np.isnan(conf)
    order = np.argsort(conf[keep], kind="stable")
    c, o = conf[keep][order], ov[keep][order]
    # suffix sums: tail[k] = sum of o[k:]
    tail = np.concatenate([np.cumsum(o[::-1])[::-1], [0.0]])
    start = np.searchsorted(c, np.asarray(thresholds, dtype=np.float64), side="left")
    count = len(c) - start
    total = tail[start]
    with np.errstate(divide="ignore", invalid="ignore"):
        precision = np.where(count > 0, total / np.maximum(count, 1), 1.0)
        recall = np.where(count > 0, total / np.float64(n_visible), 0.0)
    return precision, recall


def pr_curve(precisions: ArrayLike, recalls: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """``PrecisionRecallCurve``: the per-sequence curves ``(S, T)`` averaged over sequences."""
    p = np.asarray(precisions, dtype=np.float64)
    r = np.asarray(recalls, dtype=np.float64)
    return p.mean(axis=0), r.mean(axis=0)


def f_curve(precision: ArrayLike, recall: ArrayLike, beta: float = 1.0) -> FloatArray:
    """``FScoreCurve``: ``(1 + b^2) P R / (b^2 R + P)`` per threshold (NaN where both are 0)."""
    p = np.asarray(precision, dtype=np.float64)
    r = np.asarray(recall, dtype=np.float64)
    b2 = beta * beta
    with np.errstate(divide="ignore", invalid="ignore"):
        return ((1 + b2) * r * p) / (b2 * r + p)


def precision_recall(
    precision: ArrayLike, recall: ArrayLike, beta: float = 1.0
) -> tuple[float, float, float]:
    """``PrecisionRecall`` (``average_tpr``): ``(precision, recall, F)`` at the threshold of the
    highest F, the first one reaching it (as Python's ``max`` and ``list.index`` pick it)."""
    p = np.asarray(precision, dtype=np.float64)
    r = np.asarray(recall, dtype=np.float64)
    f = f_curve(p, r, beta)
    best = 0 if np.isnan(f[0]) or np.isnan(f).all() else int(np.nanargmax(f))
    return float(p[best]), float(r[best]), float(f[best])


@dataclass(frozen=True)
class LongtermScore:
    """A tracker's long-term figures: the ``average_tpr`` point, the curves (one value per
    threshold, high threshold first) and the per-sequence curves by name."""

    precision: float
    recall: float
    f: float
    thresholds: FloatArray
    pr_precision: FloatArray
    pr_recall: FloatArray
    f_curve: FloatArray
    sequences: dict[str, tuple[FloatArray, FloatArray]]


def evaluate_longterm(
    runs: Sequence[Sequence[tuple[RegionList, FloatArray]]],
    ground_truths: Sequence[RegionList],
    sizes: Sequence[tuple[int, int]],
    names: Sequence[str],
    resolution: int = 100,
    beta: float = 1.0,
) -> LongtermScore:
    """Score one tracker: per sequence its runs as ``(trajectory, confidence)`` (confidence 0
    where the tracker gave none), the ground truth and the image size ``(width, height)``."""
    scores = [c for seq_runs in runs for _, c in seq_runs]
    thresholds = determine_thresholds(np.concatenate(scores) if scores else [], resolution)
    per_seq: dict[str, tuple[FloatArray, FloatArray]] = {}
    for seq_runs, gt, size, name in zip(runs, ground_truths, sizes, names, strict=True):
        n_visible = int((gt.kinds != SPECIAL).sum())
        curves = []
        for traj, conf in seq_runs:
            if len(traj) != len(gt) or len(conf) != len(gt):
                raise ValueError(
                    f"sequence {name}: a run of {len(traj)} frames and {len(conf)} "
                    f"confidences for {len(gt)} frames"
                )
            curves.append(tpr_curves(toolkit_overlaps(traj, gt, size), conf, n_visible, thresholds))
        per_seq[name] = (
            np.mean([p for p, _ in curves], axis=0),
            np.mean([r for _, r in curves], axis=0),
        )
    p, r = pr_curve([v[0] for v in per_seq.values()], [v[1] for v in per_seq.values()])
    pr, re, f = precision_recall(p, r, beta)
    return LongtermScore(pr, re, f, thresholds, p, r, f_curve(p, r, beta), per_seq)
