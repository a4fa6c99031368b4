"""One-pass scoring under each toolkit's rules: got10k, pysot, pytracking, the benchmarks' own code.

The toolkits agree on the idea (success = IoU above thresholds, precision = centre error below
thresholds, averaged over sequences) and disagree on details that move the figures: which
frames count, what becomes of a NaN or empty prediction, the validity test of a ground-truth
box, the threshold values and how the area under a curve is taken. :class:`OPERules` writes
those details down as data, one instance per toolkit, read off each toolkit's code:

* ``got10k``: got10k 0.1.3 ``ExperimentOTB.report`` (``utils/metrics.py``); the default;
* ``pysot``: STVIR/pysot ``toolkit/evaluation/ope_benchmark.py`` and ``utils/statistics.py``;
* ``pytracking``: visionml/pytracking ``pytracking/analysis/extract_results.py`` (defaults:
  ``exclude_invalid_frames=False``), with its per-dataset branches (``uav``, ``lasot``);
* ``official:lasot``: the LaSOT MATLAB toolkit (``calc_seq_err_robust.m``, ``eval_tracker.m``);
* ``official:trackingnet``: the TrackingNet devkit ``metrics.py``;
* ``official:got10k``: GOT-10k's evaluation (got10k ``ExperimentGOT10k.report``, ``val``).

:func:`score_one_pass` scores arrays under a rule set: predictions and ground truth ``(N, 4)``
``x, y, w, h`` per sequence (NaN rows: unknown), and per sequence an optional ``absent`` mask
(the target out of view or fully occluded: ``Sequence.tags["absent"]``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from collections.abc import Sequence as Seq
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DatasetError, ResultFormatError
from .ope_rules import (
    CONVENTIONS,
    OFFICIAL,
    BoolArray,
    FloatArray,
    OPERules,
    OPEScore,
    Validity,
    one_pass_rules,
)

__all__ = [
    "CONVENTIONS",
    "OFFICIAL",
    "ConventionScore",
    "OPERules",
    "OPEScore",
    "one_pass_rules",
    "refusal",
    "score_one_pass",
]


@dataclass(frozen=True, eq=False)
class ConventionScore(OPEScore):
    """:class:`OPEScore` whose headline figures follow a convention's rules.

    Attributes:
        convention: the rules' name.
        auc_rule: ``mean`` or ``trapz`` (:attr:`OPERules.auc`).
        pr_index, norm_pr_index: where PR and normalized PR are read on their curves.
        ao: average overlap, the mean IoU of the counted frames (misses as 0; GOT-10k's AO).
        sr50_value, sr75: fraction of counted frames with IoU above 0.5 / 0.75.
    """

    convention: str = "got10k"
    auc_rule: str = "mean"
    pr_index: int = 20
    norm_pr_index: int = 20
    ao: float = math.nan
    sr50_value: float = math.nan
    sr75: float = math.nan

    def _area(self, curve: FloatArray) -> float:
        return float(np.trapezoid(curve, x=np.linspace(0, 1, len(curve))))

    @property
    def sr(self) -> float:
        """Success AUC: the curve's mean, or its trapezoid area (TrackingNet)."""
        if self.auc_rule == "trapz":
            return self._area(self.success_curve)
        return float(np.mean(self.success_curve))

    auc = sr

    @property
    def sr50(self) -> float:
        return self.sr50_value

    @property
    def pr(self) -> float:
        """Precision at 20 px, or the area under the precision curve (TrackingNet)."""
        if self.auc_rule == "trapz":
            return self._area(self.precision_curve)
        return float(self.precision_curve[self.pr_index])

    @property
    def norm_pr(self) -> float:
        """Normalized precision at 0.2, or the area under its curve (TrackingNet)."""
        if self.auc_rule == "trapz":
            return self._area(self.norm_precision_curve)
        return float(self.norm_precision_curve[self.norm_pr_index])


@dataclass(frozen=True)
class _Frames:
    """Per-frame values of all sequences concatenated; ``seq`` the sequence of each frame."""

    iou: FloatArray
    ce: FloatArray
    nce: FloatArray
    seq: NDArray[np.intp]
    n_seq: int


def _fill_previous(p: FloatArray, replace: BoolArray) -> FloatArray:
    """Rows flagged ``replace`` take the last unflagged row above them (never flag a first row)."""
    if not replace.any():
        return p
    idx = np.where(~replace, np.arange(len(p)), 0)
    np.maximum.accumulate(idx, out=idx)
    return p[idx]


def _check(p: FloatArray, rules: OPERules, starts: NDArray[np.intp], names: Seq[str]) -> None:
    """The conventions that refuse NaN or negative boxes (pytracking, GOT-10k) refuse them here."""
    bad = np.zeros(len(p), bool)
    what = ""
    if rules.nan_prediction == "error":
        bad |= ~np.isfinite(p).all(axis=1)
        what = "NaN"
    if rules.negative_size == "error":
        bad |= (p[:, 2] < 0) | (p[:, 3] < 0)
        what = f"{what} or negative size" if what else "negative size"
    if bad.any():
        i = int(np.argmax(bad))
        s = int(np.searchsorted(starts, i, side="right") - 1)
        raise ResultFormatError(
            f"sequence {names[s]}, frame {i - starts[s] + 1}: prediction {p[i].tolist()} "
            f"({what} boxes are not allowed by the {rules.name} convention)"
        )


def refusal(pred: ArrayLike, gt: ArrayLike, rules: OPERules, name: str = "0") -> str | None:
    """Why ``rules`` refuse to score this sequence (a NaN or negative prediction, NaN ground
    truth where the convention raises), as one line; None when they score it."""
    p = np.asarray(pred, dtype=np.float64).reshape(-1, 4)
    g = np.asarray(gt, dtype=np.float64).reshape(-1, 4)
    if rules.round_boxes:
        p = np.round(p)
    try:
        _check(p, rules, np.zeros(1, np.intp), [name])
    except ResultFormatError as exc:
        return str(exc)
    if rules.unknown_gt == "error" and not np.isfinite(g).all():
        i = int(np.argmax(~np.isfinite(g).all(axis=1)))
        return f"sequence {name}, frame {i + 1}: ground truth is NaN (not allowed by {rules.name})"
    return None


def _prepare(
    p: FloatArray, g: FloatArray, rules: OPERules, starts: NDArray[np.intp], names: Seq[str]
) -> tuple[FloatArray, FloatArray]:
    """Predictions and ground truth after rounding, refusals, carried-forward rows, frame 1."""
    if rules.round_boxes:
        p, g = np.round(p), np.round(g)
    _check(p, rules, starts, names)
    replace = np.zeros(len(p), bool)
    if rules.nan_prediction == "previous":
        replace |= ~np.isfinite(p).all(axis=1)
    if rules.empty_prediction == "previous":
        replace |= (p[:, 2] <= 0) | (p[:, 3] <= 0)
    # LaSOT and pytracking keep a bad row whose ground truth is unknown; the first row is the
    # one each copies from, before it is itself set to the ground truth
    replace &= np.isfinite(g).all(axis=1)
    replace[starts] = False
    p = _fill_previous(p, replace)
    if rules.first_frame == "gt":
        p = p.copy()
        p[starts] = g[starts]
    return p, g


def _iou(p: FloatArray, g: FloatArray, rules: OPERules) -> FloatArray:
    if rules.plus_one:  # x2 = x + w - 1, widths + 1 (LaSOT, pytracking, TrackingNet)
        w = np.minimum(p[:, 0] + p[:, 2] - 1, g[:, 0] + g[:, 2] - 1)
        w = np.maximum(w - np.maximum(p[:, 0], g[:, 0]) + 1, 0)
        h = np.minimum(p[:, 1] + p[:, 3] - 1, g[:, 1] + g[:, 3] - 1)
        h = np.maximum(h - np.maximum(p[:, 1], g[:, 1]) + 1, 0)
    else:
        w = np.maximum(
            np.minimum(p[:, 0] + p[:, 2], g[:, 0] + g[:, 2]) - np.maximum(p[:, 0], g[:, 0]), 0
        )
        h = np.maximum(
            np.minimum(p[:, 1] + p[:, 3], g[:, 1] + g[:, 3]) - np.maximum(p[:, 1], g[:, 1]), 0
        )
    inter = w * h
    iou = inter / (p[:, 2] * p[:, 3] + g[:, 2] * g[:, 3] - inter + rules.iou_eps)
    return np.clip(iou, 0.0, 1.0) if rules.clip_iou else iou


def _clip(b: FloatArray, bound: FloatArray) -> FloatArray:
    """got10k's ``rect_iou(bound=...)``: x in [0, W], w in [0, W - x] (and y, h)."""
    b = b.copy()
    b[:, :2] = np.clip(b[:, :2], 0, bound)
    b[:, 2:] = np.clip(b[:, 2:], 0, bound - b[:, :2])
    return b


def _valid(g: FloatArray, test: Validity) -> BoolArray:
    if test == "positive_size":
        return (g[:, 2] > 0) & (g[:, 3] > 0)
    if test == "positive_corner":
        return (g > 0).sum(axis=1) == 4
    if test == "positive_centre":  # pysot: the gt centre (x + (w-1)/2) on the positive side
        return ((g[:, :2] + (g[:, 2:] - 1) / 2) > 0).sum(axis=1) == 2
    return np.ones(len(g), bool)


def _apply(values: FloatArray, where: BoolArray, outcome: str, success: bool) -> None:
    """A miss passes no threshold and a hit every one (``>`` for success, ``<=`` otherwise)."""
    if outcome == "formula" or not where.any():
        return
    miss = -np.inf if success else np.inf
    values[where] = miss if outcome == "miss" else -miss


def _frames(
    preds: Seq[FloatArray],
    gts: Seq[FloatArray],
    rules: OPERules,
    absent: Seq[BoolArray],
    sizes: Seq[tuple[float, float]] | None,
    names: Seq[str],
) -> _Frames:
    lengths = np.array([len(g) for g in gts])
    starts = np.r_[0, np.cumsum(lengths)[:-1]].astype(np.intp)
    seq = np.repeat(np.arange(len(gts)), lengths)
    p, g = _prepare(np.concatenate(preds), np.concatenate(gts), rules, starts, names)
    gone = np.concatenate(absent)
    unknown = ~np.isfinite(g).all(axis=1)
    if rules.unknown_gt == "error" and unknown.any():
        i = int(np.argmax(unknown))
        raise ResultFormatError(
            f"sequence {names[seq[i]]}, frame {i - starts[seq[i]] + 1}: ground truth is NaN "
            f"(not allowed by the {rules.name} convention on this benchmark)"
        )
    with np.errstate(invalid="ignore", divide="ignore"):
        if rules.clip_to_image:
            if sizes is None:
                raise ValueError(f"the {rules.name} convention needs the image sizes")
            bound = np.asarray(sizes, dtype=np.float64).reshape(-1, 2)[seq]
            iou = _iou(_clip(p, bound), _clip(g, bound), rules)
        else:
            iou = _iou(p, g, rules)
        cp = p[:, :2] + (p[:, 2:] + rules.centre_offset) / 2
        cg = g[:, :2] + (g[:, 2:] + rules.centre_offset) / 2
        ce = np.sqrt(np.sum((cp - cg) ** 2, axis=1))
        wh = g[:, 2:] + rules.norm_eps
        if rules.normalize == "difference":
            d = cg - cp
            nce = np.sqrt(np.sum(d / wh * d / wh, axis=1))
        else:
            nce = np.sqrt(np.sum((cp / wh - cg / wh) ** 2, axis=1))
    treat_unknown = unknown if rules.unknown_gt == "invalid" else np.zeros(len(g), bool)
    bad_s = ~_valid(g, rules.success_valid) | treat_unknown
    bad_p = ~_valid(g, rules.precision_valid) | treat_unknown
    _apply(iou, bad_s, rules.invalid_success, True)
    _apply(ce, bad_p, rules.invalid_precision, False)
    _apply(nce, bad_p, rules.invalid_norm_precision, False)
    if rules.absent == "miss":  # after validity: an absent frame is a miss whatever its box
        for values, success in ((iou, True), (ce, False), (nce, False)):
            _apply(values, gone, "miss", success)
    keep = np.ones(len(g), bool)
    if rules.absent == "excluded":
        keep &= ~gone
    if rules.unknown_gt == "excluded":
        keep &= ~unknown
    if rules.first_frame == "excluded":
        keep[starts] = False
    return _Frames(iou[keep], ce[keep], nce[keep], seq[keep], len(gts))


def _hits(
    values: FloatArray, thresholds: tuple[float, ...], f: _Frames, op: str
) -> NDArray[np.int64]:
    """Per sequence, per threshold, the frames with ``value > t``, ``>= t`` or ``<= t``.

    O(frames): each value is binned by how many thresholds lie below it (the comparisons
    themselves, made once), the bins are counted per sequence and accumulated.
    """
    th = np.asarray(thresholds)
    k = len(th)
    low = op in (">", ">=")
    values = np.where(np.isnan(values), -np.inf if low else np.inf, values)
    side: Literal["left", "right"] = "right" if op == ">=" else "left"
    below = np.searchsorted(th, values, side=side)  # thresholds t with t < v (t <= v for >=)
    counts = np.bincount(f.seq * (k + 1) + below, minlength=f.n_seq * (k + 1))
    counts = counts.reshape(f.n_seq, k + 1)
    if low:  # v > t_j (or >=)  <=>  j < below
        return np.cumsum(counts[:, ::-1], axis=1)[:, ::-1][:, 1:]
    return np.cumsum(counts, axis=1)[:, :k]  # v <= t_j  <=>  below <= j


def _index(thresholds: tuple[float, ...], at: float) -> int:
    return int(np.argmin(np.abs(np.asarray(thresholds) - at)))


@dataclass(frozen=True)
class _PerSequence:
    """Hit counts per sequence (rows) and threshold, and per-sequence frame sums."""

    succ: NDArray[np.int64]
    prec: NDArray[np.int64]
    nprec: NDArray[np.int64]
    counted: NDArray[np.int64]
    overlap: FloatArray
    above50: FloatArray
    above75: FloatArray


def _per_sequence(f: _Frames, rules: OPERules) -> _PerSequence:
    op = ">=" if rules.success_inclusive else ">"
    iou = f.iou
    with np.errstate(invalid="ignore"):
        ok = np.where(np.isfinite(iou) & (iou > 0), iou, 0.0)
        above50 = (iou >= 0.5) if rules.success_inclusive else (iou > 0.5)
        above75 = (iou >= 0.75) if rules.success_inclusive else (iou > 0.75)
    n = f.n_seq

    def total(w: FloatArray | BoolArray) -> FloatArray:
        return np.bincount(f.seq, weights=w.astype(np.float64), minlength=n).astype(np.float64)

    return _PerSequence(
        _hits(iou, rules.success_thresholds, f, op),
        _hits(f.ce, rules.precision_thresholds, f, "<="),
        _hits(f.nce, rules.norm_precision_thresholds, f, "<="),
        np.bincount(f.seq, minlength=n),
        total(ok),
        total(above50),
        total(above75),
    )


def _aggregate(
    ps: _PerSequence, idx: NDArray[np.intp], rules: OPERules, n_frames: int
) -> ConventionScore:
    """The figures of the sequences ``idx``: mean of their curves, or their frames pooled."""
    counted = ps.counted[idx].astype(np.float64)

    def combine(x: NDArray[np.float64] | NDArray[np.int64]) -> FloatArray:
        x = np.asarray(x[idx], dtype=np.float64)
        if rules.pooling == "frame":
            return x.sum(axis=0) / counted.sum()
        per = x / (counted[:, None] if x.ndim == 2 else counted)
        return np.asarray(per.mean(axis=0), dtype=np.float64)

    return ConventionScore(
        combine(ps.succ),
        combine(ps.prec),
        combine(ps.nprec),
        n_frames,
        convention=rules.name,
        auc_rule=rules.auc,
        pr_index=_index(rules.precision_thresholds, rules.pr_at),
        norm_pr_index=_index(rules.norm_precision_thresholds, rules.norm_pr_at),
        ao=float(combine(ps.overlap)),
        sr50_value=float(combine(ps.above50)),
        sr75=float(combine(ps.above75)),
    )


def _each_sequence(
    ps: _PerSequence, rules: OPERules, names: Seq[str], lengths: Seq[int]
) -> dict[str, OPEScore]:
    """Every sequence's own figures (what :func:`_aggregate` gives one sequence, in one pass)."""
    c = ps.counted.astype(np.float64)
    curves = [x / c[:, None] for x in (ps.succ, ps.prec, ps.nprec)]
    ao, a50, a75 = (ps.overlap / c).tolist(), (ps.above50 / c).tolist(), (ps.above75 / c).tolist()
    pr_i = _index(rules.precision_thresholds, rules.pr_at)
    npr_i = _index(rules.norm_precision_thresholds, rules.norm_pr_at)
    return {
        n: ConventionScore(
            curves[0][i],
            curves[1][i],
            curves[2][i],
            lengths[i],
            convention=rules.name,
            auc_rule=rules.auc,
            pr_index=pr_i,
            norm_pr_index=npr_i,
            ao=ao[i],
            sr50_value=a50[i],
            sr75=a75[i],
        )
        for i, n in enumerate(names)
    }


def score_one_pass(
    predictions: Seq[ArrayLike],
    ground_truth: Seq[ArrayLike],
    rules: OPERules,
    names: Seq[str] | None = None,
    attributes: Mapping[str, Seq[str]] | None = None,
    absent: Seq[ArrayLike | None] | None = None,
    sizes: Seq[tuple[float, float]] | None = None,
) -> ConventionScore:
    """Score one tracker on many sequences under ``rules`` (vectorised over all frames).

    Args:
        predictions, ground_truth: per sequence ``(N_i, 4)`` boxes (equal lengths).
        rules: the convention (:data:`CONVENTIONS`, :func:`one_pass_rules`).
        names: sequence names (default ``"0"``, ``"1"``...).
        attributes: sequence name -> its attributes, for per-attribute figures.
        absent: per sequence a boolean mask ``(N_i,)`` of frames without the target, or None.
        sizes: per sequence the image ``(width, height)`` (needed by ``clip_to_image``).

    A sequence with no counted frame is a :class:`~tosd_track.errors.DatasetError`; a
    prediction the rules refuse (NaN for pytracking) a
    :class:`~tosd_track.errors.ResultFormatError` naming sequence and frame.
    """
    names = list(names) if names is not None else [str(i) for i in range(len(predictions))]
    if len(predictions) != len(ground_truth) or len(names) != len(ground_truth):
        raise ValueError(
            f"{len(predictions)} predicted sequences for {len(ground_truth)} ground truths"
        )
    if not names:
        raise ValueError("no sequences to score")
    gts = [np.asarray(g, dtype=np.float64).reshape(-1, 4) for g in ground_truth]
    preds = [np.asarray(p, dtype=np.float64).reshape(-1, 4) for p in predictions]
    for n, p, g in zip(names, preds, gts, strict=True):
        if len(p) != len(g) or len(g) == 0:
            raise ValueError(
                f"sequence {n}: {len(p)} predicted boxes for {len(g)} ground-truth boxes"
            )
    masks = [
        np.zeros(len(g), bool) if a is None else np.asarray(a, dtype=bool).reshape(len(g))
        for g, a in zip(gts, absent if absent is not None else [None] * len(gts), strict=True)
    ]
    ps = _per_sequence(_frames(preds, gts, rules, masks, sizes, names), rules)
    if (ps.counted == 0).any():
        raise DatasetError(
            f"sequence {names[int(np.argmin(ps.counted))]}: no frame counts under the "
            f"{rules.name} convention (every frame absent or excluded)"
        )
    lengths = [len(g) for g in gts]
    per_seq = _each_sequence(ps, rules, names, lengths)
    per_attr: dict[str, OPEScore] = {}
    for a in sorted({a for n in names for a in (attributes or {}).get(n, ())}):
        idx = np.array([i for i, n in enumerate(names) if a in (attributes or {}).get(n, ())])
        per_attr[a] = _aggregate(ps, idx, rules, int(sum(lengths[i] for i in idx)))
    overall = _aggregate(ps, np.arange(len(names)), rules, int(sum(lengths)))
    return dataclasses.replace(overall, sequences=per_seq, attributes=per_attr)
