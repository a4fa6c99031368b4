"""One-pass evaluation (OTB): success and precision curves, SR/AUC, PR@20, normalized precision.

A thin front of :func:`~tosd_track.metrics.conventions.score_one_pass` under the ``got10k``
rules, the rules ``tosd-track score`` and ``bench`` use by default, so that ``track``, ``demo``,
the scripts, ``score`` and ``bench`` print the same figures for the same boxes. The
definitions (those of the got10k toolkit, which the tests check to 1e-9):

* success curve: fraction of frames whose IoU is **strictly greater** than each of the 21
  thresholds ``0, 0.05, ..., 1``; SR = AUC = the mean of that curve;
* precision curve: fraction of frames whose centre error is ``<=`` each of ``0, 1, ..., 50`` px;
  PR = the value at 20 px;
* normalized precision: the same with the centre error divided by the ground-truth size, over
  thresholds ``0, 0.01, ..., 0.5``; reported at 0.2 (pysot, LaSOT);
* the first frame is replaced by the ground truth (the tracker was given it); a NaN or
  zero-size prediction is a miss (IoU 0 or NaN, passes no success threshold; a NaN centre
  passes no precision threshold), as in got10k. Carrying the previous box forward instead is
  the LaSOT toolkit's rule, the named convention ``official:lasot``;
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

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .conventions import ConventionScore, score_one_pass
from .ope_rules import GOT10K, NORM_PRECISION_AT, PRECISION_AT, OPEScore

__all__ = [
    "IOU_THRESHOLDS",
    "NORM_PRECISION_AT",
    "NORM_PRECISION_THRESHOLDS",
    "PRECISION_AT",
    "PRECISION_THRESHOLDS",
    "OPEScore",
    "evaluate_ope",
    "score_sequence",
]

FloatArray = NDArray[np.float64]

IOU_THRESHOLDS: FloatArray = np.asarray(GOT10K.success_thresholds)
PRECISION_THRESHOLDS: FloatArray = np.asarray(GOT10K.precision_thresholds)  # px
NORM_PRECISION_THRESHOLDS: FloatArray = np.asarray(GOT10K.norm_precision_thresholds)


def evaluate_ope(
    predictions: Sequence[ArrayLike],
    ground_truth: Sequence[ArrayLike],
    names: Sequence[str] | None = None,
    attributes: Mapping[str, Sequence[str]] | None = None,
) -> ConventionScore:
    """Score one tracker on many sequences at once under the ``got10k`` rules.

    Args:
        predictions: per sequence, ``(N_i, 4)`` predicted boxes ``x, y, w, h`` (px).
        ground_truth: per sequence, ``(N_i, 4)`` ground-truth boxes (px).
        names: sequence names (default ``"0"``, ``"1"``...).
        attributes: sequence name -> its attribute names, for per-attribute figures.
    """
    return score_one_pass(predictions, ground_truth, GOT10K, names, attributes)


def score_sequence(pred: ArrayLike, gt: ArrayLike) -> OPEScore:
    """Score one tracker on one sequence (``got10k`` rules)."""
    return evaluate_ope([pred], [gt]).sequences["0"]
