"""Running a tracker under VOT's multistart protocol (VOT-ST2020 to 2022 ``baseline``).

As vot-toolkit 0.7.4's ``MultiStartExperiment.execute``: for every anchor of the sequence
(``anchor.value``; forward anchors first, then backward ones, each in frame order) the tracker is
initialised on the anchor frame with the ground truth as a rectangle tracker gets it (the
toolkit's rectangle of a mask or polygon, :func:`~tosd_track.evaluation.runner.init_box_at`) and updated on
every following frame, toward the last frame or back toward the first, with no reset. A run's
trajectory starts with the initialisation code ``1``; then each frame's box (``output =
"rectangle"``) or the tracker's mask where it has one and its box elsewhere (``"mask"``). Runs are
written as the toolkit's ``<seq>_<anchor:08d>.bin`` with the per-frame seconds in
``<seq>_<anchor:08d>_time.value`` and the tracker's confidence in ``..._confidence.value``.
:func:`run_from` makes one run from any frame; an unsupervised run is the run from frame 0.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ..datasets import Sequence
from ..errors import DatasetError
from ..files.atomic import atomic_write_bytes, atomic_write_text
from ..metrics.multistart import anchor_frames, run_frames
from ..regions.lists import RegionList, region_binary
from ..regions.masks import MaskRegion
from ..results.multistart import multistart_run_name
from .realtime import Realtime, RealtimeTracker, frame_interval
from .runner import OnePassSchedule, SingleTracker, init_box_at
from .runner import run_frames as run_schedule

__all__ = [
    "MultistartRun",
    "Output",
    "multistart_starts",
    "run_from",
    "run_multistart",
    "write_multistart_runs",
    "write_run",
]

#: what a run records per frame: the tracker's box, or its mask where it has one
Output = Literal["rectangle", "mask"]


@dataclass(frozen=True, eq=False)
class MultistartRun:
    """One run: its start frame (0-based), direction, trajectory, per-frame seconds and the
    tracker's per-frame confidence (NaN where it gives none: the initialisation frame)."""

    anchor: int
    reverse: bool
    regions: RegionList
    seconds: NDArray[np.float64]
    confidence: NDArray[np.float64]


def _frames(seq: Sequence, order: NDArray[np.int64]) -> Iterator[NDArray[np.uint8]]:
    for i in order:
        yield seq.frame(int(i))


def _region(result: Any, output: Output) -> NDArray[np.float64] | MaskRegion:
    mask = getattr(result, "mask", None)
    if output == "mask" and mask is not None:
        x, y = getattr(result, "mask_offset", (0, 0))
        return MaskRegion(x, y, np.asarray(mask, dtype=bool))
    return np.asarray(result.box, dtype=np.float64)


def run_from(
    tracker: SingleTracker,
    seq: Sequence,
    start: int = 0,
    reverse: bool = False,
    output: Output = "rectangle",
    realtime: Realtime | None = None,
    timer: Callable[[], float] = time.perf_counter,
) -> MultistartRun:
    """One run of ``tracker`` on ``seq``, initialised on frame ``start`` with the toolkit's
    rectangle of the ground truth and updated to the last frame (``reverse``: to the first).

    ``realtime`` applies the real-time rule (:mod:`tosd_track.evaluation.realtime`) with the frame interval
    of the sequence's ``fps`` metadata, timed by ``timer``. A start frame without a target is a
    :class:`DatasetError`.
    """
    if output not in ("rectangle", "mask"):
        raise ValueError(f"output must be 'rectangle' or 'mask', got {output!r}")
    box = init_box_at(seq, start, "vot")
    if box is None:
        raise DatasetError(f"sequence {seq.name}: frame {start} has no target to start from")
    runner: SingleTracker = tracker
    if realtime is not None:
        interval = frame_interval(realtime, seq.meta)
        runner = RealtimeTracker(tracker, interval, realtime.grace, timer)
    order = run_frames(len(seq), start, reverse)
    items: list[int | NDArray[np.float64] | MaskRegion] = []
    seconds = np.zeros(len(order))
    confidence = np.full(len(order), np.nan)
    for step in run_schedule(runner, _frames(seq, order), OnePassSchedule(box)):
        if step.result is None:
            items.append(1)
        else:
            items.append(_region(step.result, output))
            confidence[step.index] = float(getattr(step.result, "score", np.nan))
        seconds[step.index] = (
            runner.seconds if isinstance(runner, RealtimeTracker) else step.seconds
        )
    return MultistartRun(start, reverse, RegionList.build(items), seconds, confidence)


def multistart_starts(seq: Sequence) -> list[tuple[int, bool]]:
    """The runs of a multistart experiment on ``seq``: ``(anchor frame, reverse)``, forward
    anchors first, then backward ones (the toolkit's order). No anchors is a
    :class:`DatasetError`."""
    forward, backward = anchor_frames(seq.values.get("anchor", np.zeros(len(seq))))
    if not forward and not backward:
        raise DatasetError(f"sequence {seq.name}: no anchor frames (anchor.value) for multistart")
    return [(f, False) for f in forward] + [(b, True) for b in backward]


def run_multistart(
    tracker: SingleTracker,
    seq: Sequence,
    output: Output = "rectangle",
    realtime: Realtime | None = None,
    timer: Callable[[], float] = time.perf_counter,
) -> list[MultistartRun]:
    """Every anchor's run of ``tracker`` on ``seq`` (see the module docstring and
    :func:`run_from`). A sequence without anchors, or an anchor frame without a target, is a
    :class:`DatasetError`."""
    return [
        run_from(tracker, seq, a, reverse, output, realtime, timer)
        for a, reverse in multistart_starts(seq)
    ]


def _value_lines(values: NDArray[np.float64], fmt: str) -> str:
    """A ``.value`` file: one line per frame, blank where the value is NaN (as the toolkit
    writes a property a frame lacks)."""
    return "".join(f"{v:{fmt}}\n" if np.isfinite(v) else "\n" for v in values)


def write_run(folder: str | Path, name: str, run: MultistartRun) -> Path:
    """Write a run as the toolkit does: ``<name>.bin`` with ``<name>_time.value`` and
    ``<name>_confidence.value`` beside it, each atomically, the trajectory last (its presence
    means the run is complete)."""
    folder = Path(folder)
    atomic_write_text(folder / f"{name}_time.value", _value_lines(run.seconds, ".6f"))
    atomic_write_text(folder / f"{name}_confidence.value", _value_lines(run.confidence, ".6g"))
    path = folder / f"{name}.bin"
    atomic_write_bytes(path, region_binary(run.regions))
    return path


def write_multistart_runs(
    tracker_dir: str | Path, seq: Sequence, runs: list[MultistartRun], experiment: str = "baseline"
) -> list[Path]:
    """Write the runs in the toolkit's layout (``<experiment>/<seq>/<seq>_<anchor:08d>``)."""
    folder = Path(tracker_dir) / experiment / seq.name
    return [write_run(folder, multistart_run_name(seq.name, r.anchor), r) for r in runs]
