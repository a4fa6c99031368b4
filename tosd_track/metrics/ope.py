"""One-pass evaluation (OTB): success and precision curves, SR/AUC, PR@20, normalized precision.

Definitions (those of the got10k toolkit, which the tests check to 1e-9):

* success curve: fraction of frames whose IoU is **strictly greater** than each of the 21
  thresholds ``0, 0.05, ..., 1``; SR = AUC = the mean of that curve;
* precision curve: fraction of frames whose centre error is ``<=`` each of ``0, 1, ..., 50`` px;
  PR = the value at 20 px;
* normalized precision: the same with the centre error divided by the ground-truth size, over
  thresholds ``0, 0.01, ..., 0.5``; reported at 0.2 (pysot, LaSOT);
* the first frame is replaced by the ground truth (the tracker was given it); a NaN or zero-size
  prediction is replaced by the previous prediction;
* frames whose ground truth is invalid stay in the denominator and are scored by the same
  formulas, as in got10k: OTB's ``[0,0,0,0]`` last frames of Board and Twinnings get IoU 0 and
  a centre error measured from (-0.5, -0.5), i.e. misses for any sensible prediction; NaN ground
  truth passes no threshold. (pysot counts ``[0,0,0,0]`` frames as precision *hits*, which is
  why its PR@20 for SiamFC on OTB100 is 0.7717 where got10k's and ours is 0.7716.)
* overall figures average the sequences' curves, each sequence weighing the same; per-attribute
  figures average the sequences that carry the attribute.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .overlap import box_iou, center_error, normalized_center_error

__all__ = [
    "IOU_THRESHOLDS",
    "NORM_PRECISION_THRESHOLDS",
    "PRECISION_THRESHOLDS",
    "OPEScore",
    "clean_predictions",
    "evaluate_ope",
    "score_sequence",
]

FloatArray = NDArray[np.float64]

IOU_THRESHOLDS: FloatArray = np.linspace(0, 1, 21)
PRECISION_THRESHOLDS: FloatArray = np.arange(0, 51, dtype=np.float64)
NORM_PRECISION_THRESHOLDS: FloatArray = np.arange(0, 51, dtype=np.float64) / 100
PRECISION_AT = 20  # px
NORM_PRECISION_AT = 20  # index of 0.2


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


def clean_predictions(pred: ArrayLike, gt: ArrayLike) -> FloatArray:
    """Predictions with frame 0 set to the ground truth and NaN/zero-size boxes carried forward."""
    p = np.array(pred, dtype=np.float64, copy=True).reshape(-1, 4)
    g = np.asarray(gt, dtype=np.float64).reshape(-1, 4)
    if len(p) != len(g):
        raise ValueError(f"{len(p)} predicted boxes for {len(g)} ground-truth boxes")
    if len(p) == 0:
        return p
    p[0] = g[0]
    bad = ~(np.isfinite(p).all(axis=1) & (p[:, 2] > 0) & (p[:, 3] > 0))
    bad[0] = False
    if bad.any():
        # index of the last good row at or before each row
        idx = np.where(~bad, np.arange(len(p)), 0)
        np.maximum.accumulate(idx, out=idx)
        p = p[idx]
    return p


def _frame_metrics(pred: FloatArray, gt: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    # No special case for invalid ground truth: like got10k, an all-zero box simply gives
    # IoU 0 and a centre error from (-0.5, -0.5); NaN gives NaN, which passes no threshold.
    with np.errstate(invalid="ignore", divide="ignore"):
        return box_iou(pred, gt), center_error(pred, gt), normalized_center_error(pred, gt)


def _curves(
    values: FloatArray,
    thresholds: FloatArray,
    seq_id: NDArray[np.intp],
    n_seq: int,
    lengths: NDArray[np.intp],
    greater: bool,
) -> FloatArray:
    """Per-sequence curves: the fraction of each sequence's frames with ``value > t`` (success)
    or ``value <= t`` (precision), for every threshold ``t``.

    O(frames): each value is binned once by the number of thresholds below it (exactly the
    comparisons ``>``/``<=`` would make), then the bins are counted per sequence and
    accumulated along the thresholds.
    """
    k = len(thresholds)
    values = np.where(np.isnan(values), -np.inf if greater else np.inf, values)
    below = np.searchsorted(thresholds, values, side="left")  # thresholds strictly below value
    counts = np.bincount(seq_id * (k + 1) + below, minlength=n_seq * (k + 1)).reshape(n_seq, k + 1)
    if greater:  # value > t_j  <=>  j < below
        hits = np.cumsum(counts[:, ::-1], axis=1)[:, ::-1][:, 1:]
    else:  # value <= t_j  <=>  below <= j
        hits = np.cumsum(counts, axis=1)[:, :k]
    return hits / lengths[:, None]


def evaluate_ope(
    predictions: Sequence[ArrayLike],
    ground_truth: Sequence[ArrayLike],
    names: Sequence[str] | None = None,
    attributes: Mapping[str, Sequence[str]] | None = None,
) -> OPEScore:
    """Score one tracker on many sequences at once (vectorised over all frames).

    Args:
        predictions: per sequence, ``(N_i, 4)`` predicted boxes.
        ground_truth: per sequence, ``(N_i, 4)`` ground-truth boxes.
        names: sequence names (default ``"0"``, ``"1"``...).
        attributes: sequence name -> its attribute names, for per-attribute figures.
    """
    if len(predictions) != len(ground_truth):
        raise ValueError(
            f"{len(predictions)} predicted sequences for {len(ground_truth)} ground truths"
        )
    names = list(names) if names is not None else [str(i) for i in range(len(predictions))]
    if not names:
        raise ValueError("no sequences to score")
    gts = [np.asarray(g, dtype=np.float64).reshape(-1, 4) for g in ground_truth]
    preds = [clean_predictions(p, g) for p, g in zip(predictions, gts, strict=True)]
    lengths = np.array([len(g) for g in gts])
    if (lengths == 0).any():
        raise ValueError(f"sequence {names[int(np.argmin(lengths))]} has no frames")
    seq_id = np.repeat(np.arange(len(names)), lengths)
    iou, ce, nce = _frame_metrics(np.concatenate(preds), np.concatenate(gts))
    n = len(names)
    succ = _curves(iou, IOU_THRESHOLDS, seq_id, n, lengths, greater=True)
    prec = _curves(ce, PRECISION_THRESHOLDS, seq_id, n, lengths, greater=False)
    nprec = _curves(nce, NORM_PRECISION_THRESHOLDS, seq_id, n, lengths, greater=False)
    per_seq = {
        n: OPEScore(succ[i], prec[i], nprec[i], int(lengths[i])) for i, n in enumerate(names)
    }
    per_attr: dict[str, OPEScore] = {}
    if attributes:
        all_attrs = sorted({a for n in names for a in attributes.get(n, ())})
        for a in all_attrs:
            idx = [i for i, n in enumerate(names) if a in attributes.get(n, ())]
            per_attr[a] = OPEScore(
                succ[idx].mean(axis=0),
                prec[idx].mean(axis=0),
                nprec[idx].mean(axis=0),
                int(lengths[idx].sum()),
            )
    return OPEScore(
        succ.mean(axis=0),
        prec.mean(axis=0),
        nprec.mean(axis=0),
        int(lengths.sum()),
        sequences=per_seq,
        attributes=per_attr,
    )


def score_sequence(pred: ArrayLike, gt: ArrayLike) -> OPEScore:
    """Score one tracker on one sequence."""
    return evaluate_ope([pred], [gt]).sequences["0"]
