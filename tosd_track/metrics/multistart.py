"""VOT multistart (anchor) evaluation, VOT-ST2020 to 2022 ``baseline`` and ``realtime``.

A tracker is started at every anchor frame of a sequence (``anchor.value``: ``> 0`` forward to
the last frame, ``< 0`` backward to the first) and runs without resets; each run is one
trajectory whose first entry is the initialisation (a special region, overlap 0). As vot-toolkit
0.7.4 (``vot.analysis.multistart``) computes it, with its defaults ``grace = 10`` and
``threshold = 0.1``:

* a run *fails* at the first of ``grace`` consecutive frames whose overlap is ``<= threshold``
  while the ground truth is not empty (the initialisation frame counts among them); ``progress``
  is that frame, or the run's length when it never fails;
* per sequence, accuracy is the sum of the runs' overlaps before their failures over the sum of
  their ``progress``, robustness the sum of ``progress`` over the sum of the runs' lengths;
  ``multistart_average_ar`` weights accuracy by the sum of ``progress`` and robustness by the
  sequence's length;
* for EAO a failed run's overlaps are 0 from its failure on; per sequence, ``phi[j]`` (``1 <= j <
  high``) is the mean over runs of the run's mean overlap over its frames ``1 .. j``, a run
  shorter than ``j + 1`` frames counting only if it failed, then with its overlap sum over
  ``j - 1`` (the toolkit's divisor); ``multistart_eao_curve`` is the mean of the sequences'
  ``phi[j]`` weighted by how many runs counted, and ``multistart_eao_score`` the mean of the
  curve from ``low`` to ``high`` (VOT2020: 115 and 755; the curve has ``high`` points, so the
  last one averaged is ``high - 1``).

Overlaps are the toolkit's (:func:`~tosd_track.regions.mask_raster.toolkit_overlaps`), bounded
by the image.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DatasetError, ResultFormatError
from ..regions.lists import RegionList
from ..regions.mask_raster import region_is_empty, toolkit_overlaps

__all__ = [
    "VOT2020_EAO_INTERVAL",
    "MultistartScore",
    "SequenceMultistart",
    "anchor_frames",
    "evaluate_multistart",
    "failure_frame",
    "multistart_average_ar",
    "multistart_eao_curve",
    "multistart_eao_score",
    "multistart_sequence",
    "run_frames",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: ``multistart_eao_score``'s ``low`` and ``high`` in the VOT2020 to 2022 short-term stacks
VOT2020_EAO_INTERVAL = (115, 755)


def anchor_frames(anchor: ArrayLike) -> tuple[list[int], list[int]]:
    """Forward (``> 0``) and backward (``< 0``) anchor frames (0-based) of ``anchor.value``."""
    a = np.asarray(anchor, dtype=np.float64)
    return np.flatnonzero(a > 0).tolist(), np.flatnonzero(a < 0).tolist()


def run_frames(n_frames: int, anchor: int, reverse: bool) -> IntArray:
    """The sequence frames one run sees, in order: ``anchor .. n - 1``, or ``anchor .. 0``."""
    if reverse:
        return np.arange(anchor, -1, -1, dtype=np.int64)
    return np.arange(anchor, n_frames, dtype=np.int64)


def failure_frame(
    overlaps: ArrayLike, gt_empty: ArrayLike, grace: int = 10, threshold: float = 0.1
) -> int:
    """Where a run fails: the first of ``grace`` consecutive frames with overlap ``<= threshold``
    on a non-empty ground truth; the run's length if there is none (or ``grace`` is 0)."""
    ov = np.asarray(overlaps, dtype=np.float64)
    low = (ov <= threshold) & ~np.asarray(gt_empty, dtype=bool)
    if grace <= 0 or len(low) < grace:
        return len(ov)
    c = np.concatenate([[0], np.cumsum(low)])
    full = np.flatnonzero(c[grace:] - c[:-grace] == grace)
    return int(full[0]) if len(full) else len(ov)


@dataclass(frozen=True, eq=False)
class SequenceMultistart:
    """One sequence's figures.

    Attributes:
        accuracy: overlap sum before failures over ``progress`` sum (0 if no progress).
        robustness: ``progress`` sum over the runs' frames.
        progress: the sum of the runs' ``progress`` (accuracy's weight).
        n_frames: the sequence's frames (robustness's weight).
        phi: ``(high,)`` the sequence's EAO curve; ``active``: how many runs count at each point.
    """

    accuracy: float
    robustness: float
    progress: int
    n_frames: int
    phi: FloatArray
    active: FloatArray


def _eao_partial(
    overlaps: Sequence[FloatArray], success: Sequence[bool], high: int
) -> tuple[FloatArray, FloatArray]:
    """The toolkit's ``compute_eao_partial``: ``phi`` and ``active`` over ``0 .. high - 1``."""
    phi = np.zeros(high)
    active = np.zeros(high)
    j = np.arange(1, high)
    for o, ok in zip(overlaps, success, strict=True):
        n = len(o)
        csum = np.concatenate([[0.0], np.cumsum(o[1:])])  # csum[k]: sum of o[1 .. k]
        inside = j < n
        phi[1:][inside] += csum[j[inside]] / j[inside]
        active[1:][inside] += 1
        if not ok:
            after = ~inside
            with np.errstate(divide="ignore", invalid="ignore"):
                phi[1:][after] += csum[n - 1] / (j[after] - 1)
            active[1:][after] += 1
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(active > 0, phi / np.where(active > 0, active, 1), 0.0), active


def multistart_sequence(
    overlaps: Sequence[ArrayLike],
    gt_empty: Sequence[ArrayLike],
    n_frames: int,
    high: int = VOT2020_EAO_INTERVAL[1],
    grace: int = 10,
    threshold: float = 0.1,
) -> SequenceMultistart:
    """A sequence's figures from its runs' overlaps and their frames' ground-truth emptiness."""
    progress_sum = 0
    acc_sum = 0.0
    total = 0
    eao_overlaps: list[FloatArray] = []
    success: list[bool] = []
    for ov_raw, empty in zip(overlaps, gt_empty, strict=True):
        ov = np.asarray(ov_raw, dtype=np.float64)
        progress = failure_frame(ov, empty, grace, threshold)
        progress_sum += progress
        acc_sum += float(ov[:progress].sum())
        total += len(ov)
        eao_overlaps.append(np.where(np.arange(len(ov)) < progress, ov, 0.0))
        success.append(progress >= len(ov))
    phi, active = _eao_partial(eao_overlaps, success, high)
    return SequenceMultistart(
        accuracy=acc_sum / progress_sum if progress_sum > 0 else 0.0,
        robustness=progress_sum / total if total else 0.0,
        progress=progress_sum,
        n_frames=n_frames,
        phi=phi,
        active=active,
    )


def multistart_average_ar(sequences: Sequence[SequenceMultistart]) -> tuple[float, float]:
    """``multistart_average_ar``: accuracy weighted by progress, robustness by length."""
    acc = np.array([s.accuracy for s in sequences])
    rob = np.array([s.robustness for s in sequences])
    wa = np.array([s.progress for s in sequences], dtype=np.float64)
    wr = np.array([s.n_frames for s in sequences], dtype=np.float64)
    return float((acc * wa).sum() / wa.sum()), float((rob * wr).sum() / wr.sum())


def multistart_eao_curve(sequences: Sequence[SequenceMultistart]) -> FloatArray:
    """``multistart_eao_curve``: the sequences' ``phi`` weighted by their ``active`` counts."""
    phi = np.stack([s.phi for s in sequences])
    active = np.stack([s.active for s in sequences])
    w = active.sum(axis=0)
    num = (phi * active).sum(axis=0)
    return np.where(w > 0, num / np.where(w > 0, w, 1), 0.0)


def multistart_eao_score(
    curve: ArrayLike, interval: tuple[int, int] = VOT2020_EAO_INTERVAL
) -> float:
    """``multistart_eao_score``: the mean of ``curve[low : high + 1]`` (a curve of ``high``
    points ends at ``high - 1``)."""
    low, high = interval
    return float(np.mean(np.asarray(curve, dtype=np.float64)[low : high + 1]))


@dataclass(frozen=True, eq=False)
class MultistartScore:
    """One tracker's multistart figures over a dataset."""

    eao: float
    accuracy: float
    robustness: float
    eao_curve: FloatArray
    interval: tuple[int, int]
    sequences: Mapping[str, SequenceMultistart] = field(default_factory=dict)


def evaluate_multistart(
    runs: Sequence[Mapping[int, RegionList]],
    ground_truth: Sequence[RegionList],
    anchors: Sequence[ArrayLike],
    sizes: Sequence[tuple[int, int]],
    names: Sequence[str],
    interval: tuple[int, int] = VOT2020_EAO_INTERVAL,
    grace: int = 10,
    threshold: float = 0.1,
) -> MultistartScore:
    """Score one tracker's multistart runs (per sequence: anchor frame -> trajectory).

    A sequence without anchors is a :class:`DatasetError`, a missing run or one whose length is
    not its frames' a :class:`ResultFormatError`, each naming the sequence.
    """
    high = interval[1]
    scores: dict[str, SequenceMultistart] = {}
    for name, seq_runs, gt, anchor, size in zip(
        names, runs, ground_truth, anchors, sizes, strict=True
    ):
        forward, backward = anchor_frames(anchor)
        if not forward and not backward:
            raise DatasetError(f"sequence {name}: no anchor frames (anchor.value) for multistart")
        empty = region_is_empty(gt)
        overlaps, gt_empty = [], []
        for a, reverse in [(f, False) for f in forward] + [(b, True) for b in backward]:
            frames = run_frames(len(gt), a, reverse)
            if a not in seq_runs:
                raise ResultFormatError(f"sequence {name}: no run from anchor frame {a}")
            traj = seq_runs[a]
            if len(traj) != len(frames):
                raise ResultFormatError(
                    f"sequence {name}: the run from anchor {a} has {len(traj)} frames, "
                    f"expected {len(frames)}"
                )
            overlaps.append(toolkit_overlaps(traj, gt.subset(frames), size))
            gt_empty.append(empty[frames])
        scores[name] = multistart_sequence(overlaps, gt_empty, len(gt), high, grace, threshold)
    seqs = list(scores.values())
    curve = multistart_eao_curve(seqs)
    accuracy, robustness = multistart_average_ar(seqs)
    return MultistartScore(
        eao=multistart_eao_score(curve, interval),
        accuracy=accuracy,
        robustness=robustness,
        eao_curve=curve,
        interval=interval,
        sequences=scores,
    )
