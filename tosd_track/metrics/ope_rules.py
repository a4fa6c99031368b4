"""The rules of one-pass scoring, one instance per toolkit, read off each toolkit's code
(:class:`OPERules`; the presets ``got10k``, ``pysot``, ``pytracking``, ``official:lasot``,
``official:trackingnet``, ``official:got10k``), and :func:`one_pass_rules` to pick one by name.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError

__all__ = [
    "CONVENTIONS",
    "GOT10K",
    "GOT10K_OFFICIAL",
    "LASOT",
    "NORM_PRECISION_AT",
    "OFFICIAL",
    "PRECISION_AT",
    "PYSOT",
    "PYTRACKING",
    "TRACKINGNET",
    "BoolArray",
    "FloatArray",
    "OPERules",
    "OPEScore",
    "Outcome",
    "Validity",
    "one_pass_rules",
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
