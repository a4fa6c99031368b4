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
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigError, DatasetError, ResultFormatError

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

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
Outcome = Literal["formula", "miss", "hit"]
Validity = Literal["none", "positive_size", "positive_corner", "positive_centre"]


PRECISION_AT = 20  # px: PR is read at 20 pixels
NORM_PRECISION_AT = 20  # index of 0.2 on the normalized thresholds


@dataclass(frozen=True, eq=False)
class OPEScore:
    """One-pass-evaluation figures of one tracker, for one sequence or averaged over many."""

    success_curve: FloatArray
    precision_curve: FloatArray
    norm_precision_curve: FloatArray
    n_frames: int
    sequences: Mapping[str, OPEScore] = field(default_factory=dict)
    attributes: Mapping[str, OPEScore] = field(default_factory=dict)

    @property
    def sr(self) -> float:
        """Success rate = area under the success curve (mean over the 21 thresholds)."""
        return float(np.mean(self.success_curve))

    auc = sr

    @property
    def sr50(self) -> float:
        """Fraction of frames with IoU > 0.5."""
        return float(self.success_curve[10])

    @property
    def pr(self) -> float:
        """Precision at 20 pixels."""
        return float(self.precision_curve[PRECISION_AT])

    @property
    def norm_pr(self) -> float:
        """Normalized precision at 0.2."""
        return float(self.norm_precision_curve[NORM_PRECISION_AT])


def _numpy_steps(stop: float, step: float) -> tuple[float, ...]:
    """``np.arange(0, stop, step)`` / ``np.linspace``: ``i * step``."""
    n = int(round(stop / step))
    return tuple(float(v) for v in np.arange(n + 1) * step)


def _torch_steps(stop: float, step: float, lanes: int = 4) -> tuple[float, ...]:
    """``torch.arange(0, stop + step, step, dtype=float64)`` as torch 2.x computes it on an AVX2
    CPU: vectorised in blocks of ``lanes``, ``(step * block_start) + step * lane``; 0.65 and 0.75
    come out one bit above numpy's (checked against torch on this machine)."""
    n = int(round(stop / step))
    return tuple(float(step * (i - i % lanes) + step * (i % lanes)) for i in range(n + 1))


def _matlab_colon(stop: float, step: float) -> tuple[float, ...]:
    """MATLAB's ``0:step:stop``: the first half counted up from 0, the second down from ``stop``."""
    n = int(round(stop / step))
    return tuple(float(i * step if i <= n // 2 else stop - (n - i) * step) for i in range(n + 1))


@dataclass(frozen=True)
class OPERules:
    """The rules of one-pass scoring of one toolkit. Pixels are 0-based, boxes ``x, y, w, h``.

    Attributes:
        name: the convention's name (``--convention``).
        source: the code the rules were read from.
        first_frame: ``gt`` (prediction replaced by the ground truth), ``as_is`` or
            ``excluded`` (not scored, not counted).
        nan_prediction: a row with a non-finite value: ``miss`` (scores nothing), ``previous``
            (the previous row, when the ground-truth row is finite) or ``error``.
        empty_prediction: a prediction with ``w <= 0`` or ``h <= 0``: ``as_is`` or ``previous``.
        negative_size: ``error`` when a prediction has ``w < 0`` or ``h < 0``.
        round_boxes: round both boxes to integers (half to even) first.
        clip_to_image: clip both boxes to the image ``[0, W] x [0, H]`` before the IoU.
        absent: frames whose target is absent: ``scored`` (as any frame), ``miss`` (left out of
            the numerator, kept in the denominator) or ``excluded`` (left out of both).
        unknown_gt: NaN ground-truth rows: ``formula`` (NaN measures, a miss), ``invalid``
            (treated as invalid ground truth), ``excluded`` or ``error``.
        success_valid, precision_valid: the ground-truth validity test for success and for
            both precisions: ``none``, ``positive_size`` (``w, h > 0``), ``positive_corner``
            (``x, y, w, h > 0``: a box touching x = 0 or y = 0 is invalid) or
            ``positive_centre`` (centre ``x + (w-1)/2``, ``y + (h-1)/2`` both > 0).
        invalid_success, invalid_precision, invalid_norm_precision: what an invalid frame
            scores: ``formula`` (as any frame), ``miss`` or ``hit`` (passes every threshold).
        plus_one: IoU of pixel-inclusive boxes (``x2 = x + w - 1``, widths ``+ 1``).
        iou_eps: added to the union (got10k); clip_iou: clip the IoU to [0, 1].
        centre_offset: centre = ``x + (w + centre_offset) / 2``; norm_eps: added to the
            ground-truth size that divides the normalized error.
        normalize: ``centres`` (both centres divided by the ground-truth size, then
            subtracted) or ``difference`` (``((d / w) * d) / w`` per axis, TrackingNet); equal
            but for the last bit, which decides ties at the thresholds on integer boxes.
        success_thresholds, success_inclusive: IoU thresholds, compared with ``>`` (``>=``
            when inclusive).
        precision_thresholds, norm_precision_thresholds: pixel / normalized thresholds,
            compared with ``<=``.
        auc: ``mean`` (mean of the curve) or ``trapz`` (trapezoids over ``x`` in [0, 1]);
            ``trapz`` also gives the precisions as areas (TrackingNet).
        pr_at, norm_pr_at: the thresholds PR and normalized PR are read at (``mean``).
        pooling: ``sequence`` (mean of per-sequence curves) or ``frame`` (all frames pooled).
    """

    name: str
    source: str
    first_frame: Literal["gt", "as_is", "excluded"] = "gt"
    nan_prediction: Literal["miss", "previous", "error"] = "miss"
    empty_prediction: Literal["as_is", "previous"] = "as_is"
    negative_size: Literal["as_is", "error"] = "as_is"
    round_boxes: bool = False
    clip_to_image: bool = False
    absent: Literal["scored", "miss", "excluded"] = "scored"
    unknown_gt: Literal["formula", "invalid", "excluded", "error"] = "formula"
    success_valid: Validity = "none"
    precision_valid: Validity = "none"
    invalid_success: Outcome = "formula"
    invalid_precision: Outcome = "formula"
    invalid_norm_precision: Outcome = "formula"
    plus_one: bool = False
    iou_eps: float = 0.0
    clip_iou: bool = False
    centre_offset: float = -1.0
    norm_eps: float = 0.0
    normalize: Literal["centres", "difference"] = "centres"
    success_thresholds: tuple[float, ...] = _numpy_steps(1.0, 0.05)
    success_inclusive: bool = False
    precision_thresholds: tuple[float, ...] = _numpy_steps(50.0, 1.0)
    norm_precision_thresholds: tuple[float, ...] = tuple(np.arange(51) / 100)
    auc: Literal["mean", "trapz"] = "mean"
    pr_at: float = 20.0
    norm_pr_at: float = 0.2
    pooling: Literal["sequence", "frame"] = "sequence"

    def replace(self, **changes: object) -> OPERules:
        """These rules with some fields changed."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]


GOT10K = OPERules(
    "got10k",
    "got10k 0.1.3 ExperimentOTB.report, utils/metrics.py (normalized precision as pysot's)",
    iou_eps=float(np.finfo(float).eps),
    clip_iou=True,
    norm_eps=1e-16,
)
PYSOT = OPERules(
    "pysot",
    "STVIR/pysot toolkit/evaluation/ope_benchmark.py, toolkit/utils/statistics.py",
    first_frame="as_is",
    absent="miss",
    unknown_gt="invalid",
    success_valid="positive_size",
    precision_valid="positive_centre",
    invalid_success="miss",
    invalid_precision="hit",
    invalid_norm_precision="hit",
    clip_iou=True,
    norm_eps=1e-16,
)
PYTRACKING = OPERules(
    "pytracking",
    "visionml/pytracking pytracking/analysis/extract_results.py (calc_seq_err_robust)",
    nan_prediction="error",
    empty_prediction="previous",
    negative_size="error",
    absent="miss",
    unknown_gt="error",
    success_valid="positive_corner",
    precision_valid="positive_corner",
    invalid_success="miss",
    invalid_precision="miss",
    invalid_norm_precision="hit",
    plus_one=True,
    success_thresholds=_torch_steps(1.0, 0.05),
)
LASOT = OPERules(
    "official:lasot",
    "HengLan/LaSOT_Evaluation_Toolkit utils/calc_seq_err_robust.m, utils/eval_tracker.m",
    nan_prediction="previous",
    empty_prediction="previous",
    absent="miss",
    unknown_gt="invalid",
    success_valid="positive_corner",
    precision_valid="positive_corner",
    invalid_success="miss",
    invalid_precision="hit",
    invalid_norm_precision="hit",
    plus_one=True,
    success_thresholds=_matlab_colon(1.0, 0.05),
)
TRACKINGNET = OPERules(
    "official:trackingnet",
    "SilvioGiancola/TrackingNet-devkit metrics.py",
    round_boxes=True,
    plus_one=True,
    centre_offset=1.0,
    normalize="difference",
    success_thresholds=tuple(np.linspace(0, 1, 21)),
    success_inclusive=True,
    precision_thresholds=tuple(np.linspace(0, 50, 21)),
    norm_precision_thresholds=tuple(np.linspace(0, 0.5, 21)),
    auc="trapz",
)
GOT10K_OFFICIAL = OPERules(
    "official:got10k",
    "got10k 0.1.3 ExperimentGOT10k.report (val): AO, SR over frames 2.., absent frames excluded",
    first_frame="excluded",
    nan_prediction="error",
    clip_to_image=True,
    absent="excluded",
    iou_eps=float(np.finfo(float).eps),
    clip_iou=True,
    norm_eps=1e-16,
    success_thresholds=tuple(np.linspace(0, 1, 101)),
    pooling="frame",
)

#: every named convention
CONVENTIONS: Mapping[str, OPERules] = {
    r.name: r for r in (GOT10K, PYSOT, PYTRACKING, LASOT, TRACKINGNET, GOT10K_OFFICIAL)
}
#: benchmark -> its own code's rules (``--convention official``)
OFFICIAL: Mapping[str, str] = {
    "lasot": "official:lasot",
    "trackingnet": "official:trackingnet",
    "got10k": "official:got10k",
}


def one_pass_rules(convention: str, benchmark: str = "otb") -> OPERules:
    """The rules of ``convention`` on ``benchmark`` (``otb``, ``uav123``, ``lasot``...).

    ``official`` is the benchmark's own code (:data:`OFFICIAL`); toolkits with per-dataset
    branches get them: got10k's ``ExperimentUAV123`` leaves NaN ground-truth frames out,
    pytracking's ``uav`` counts invalid frames as precision hits and accepts NaN ground truth;
    on UAV123 pysot and pytracking know no absent flags (their loaders carry none), so a NaN
    row there is invalid ground truth, not an absent frame.
    """
    if convention == "official":
        if benchmark not in OFFICIAL:
            known = ", ".join(sorted(OFFICIAL))
            raise ConfigError(
                f"no official one-pass rules known for {benchmark!r} (known: {known}); "
                "use --convention got10k, pysot or pytracking"
            )
        convention = OFFICIAL[benchmark]
    if convention not in CONVENTIONS:
        known = ", ".join(["official", *CONVENTIONS])
        raise ConfigError(f"unknown one-pass convention {convention!r} (known: {known})")
    rules = CONVENTIONS[convention]
    uav = benchmark.startswith("uav")
    if convention == "got10k" and uav:
        return rules.replace(unknown_gt="excluded")
    if convention == "pytracking" and uav:
        # its UAV sequences carry no target_visible: a NaN row is only invalid ground truth
        return rules.replace(unknown_gt="invalid", invalid_precision="hit", absent="scored")
    if convention == "pysot" and uav:
        # pysot's UAVVideo has no ``absent``: a NaN row is invalid ground truth (a precision hit)
        return rules.replace(absent="scored")
    return rules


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
