"""VOT's unsupervised experiment (one run from the first frame, no reset): ``average_accuracy``.

As vot-toolkit 0.7.4 (``vot.analysis.accuracy``: ``gather_overlaps``, ``SequenceAccuracy``,
``AverageAccuracy``) computes it: the overlaps of a run with the ground truth (the toolkit's,
:func:`~tosd_track.regions.mask_raster.toolkit_overlaps`, bounded by the image) leave out, frame
by frame and in this order of tests, a frame whose ground truth is unknown (code 0); a frame the
tracker reported unknown (code 0); the ``burnin`` frames from an initialisation (code 1) on; a
failure (code 2). A sequence's accuracy is the mean over its runs of each run's mean kept
overlap (a run with none adds 0); ``average_accuracy`` weights the sequences by their lengths.
The VOT2020 to 2022 stacks use ``burnin = 1``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from ..regions.lists import SPECIAL, RegionList
from ..regions.mask_raster import toolkit_overlaps

__all__ = ["average_accuracy", "kept_frames", "sequence_accuracy"]


def kept_frames(trajectory: RegionList, ground_truth: RegionList, burnin: int) -> NDArray[np.bool_]:
    """Which frames count for accuracy (see the module docstring)."""
    n = len(trajectory)
    gt_unknown = (ground_truth.kinds == SPECIAL) & (ground_truth.codes == 0)
    special = trajectory.kinds == SPECIAL
    keep = ~gt_unknown & ~(special & np.isin(trajectory.codes, (0, 2)))
    # an initialisation is only seen where the ground truth is known (the toolkit's elif chain)
    inits = np.flatnonzero(special & (trajectory.codes == 1) & ~gt_unknown)
    mark = np.zeros(n + 1, dtype=np.int64)
    np.add.at(mark, inits, 1)
    np.add.at(mark, np.minimum(inits + burnin, n), -1)
    return keep & ~(np.cumsum(mark)[:n] > 0)


def sequence_accuracy(
    runs: Sequence[RegionList], ground_truth: RegionList, size: tuple[int, int], burnin: int = 10
) -> float:
    """``SequenceAccuracy``: the mean over runs of each run's mean kept overlap."""
    total = 0.0
    for traj in runs:
        if len(traj) != len(ground_truth):
            raise ValueError(f"a run of {len(traj)} frames for {len(ground_truth)} frames")
        ov = toolkit_overlaps(traj, ground_truth, size)[kept_frames(traj, ground_truth, burnin)]
        total += float(ov.mean()) if len(ov) else 0.0
    return total / len(runs)


def average_accuracy(accuracies: Sequence[float], lengths: Sequence[int]) -> float:
    """``AverageAccuracy`` (weighted): the sequences' accuracies weighted by their lengths."""
    a = np.asarray(accuracies, dtype=np.float64)
    w = np.asarray(lengths, dtype=np.float64)
    return float((a * w).sum() / w.sum())
