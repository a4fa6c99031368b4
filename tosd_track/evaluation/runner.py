"""Run a tracker over a sequence under the two protocols of the field.

* one-pass evaluation (OTB): initialise on frame 0 with the ground truth, then update on every
  frame;
* supervised (VOT2018 baseline): when the overlap with the ground truth drops to zero the frame
  is a failure (code 2), the tracker is re-initialised 5 frames later (code 1, the frames between
  are code 0), and burn-in is left to the scorer.

Any object with ``init(frame, box)`` and ``update(frame) -> result with .box`` can be run.
Frames are decoded one at a time; the returned times are seconds per frame (init included).

Every run, ``tosd-track track`` included, goes through one loop, :func:`run_frames`; a
protocol is a :class:`Schedule` saying on which frame the tracker is (re)initialised and when
its output ends tracking.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Generator, Iterable, Iterator
from contextlib import closing
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from ..datasets import Sequence
from ..execution.progress import FRAMES
from ..metrics.vot import FAILURE, INIT, REGION, UNKNOWN, Trajectory
from ..regions.raster import raster_overlap
from ..regions.shapes import polygons_to_boxes_area, polygons_to_boxes_minmax

__all__ = [
    "INIT_RULES",
    "SRE_PERTURBATIONS",
    "InitRule",
    "OnePassSchedule",
    "Schedule",
    "SingleTracker",
    "Step",
    "SupervisedSchedule",
    "init_box_at",
    "run_frames",
    "run_ope",
    "run_supervised",
    "sre_init_boxes",
]

Box = tuple[float, float, float, float]

#: How a supervised run turns a VOT polygon into the box a rectangle tracker starts from:
#: ``"vot"``, the polygon's bounding rectangle (min-max of its points), as the official VOT
#: toolkit converts it (vot-toolkit 0.7.4, ``Polygon.convert(RegionType.RECTANGLE)``), or
#: ``"pysot"``, pysot's area-preserving box (:func:`~tosd_track.regions.shapes.polygons_to_boxes_area`).
InitRule = Literal["vot", "pysot"]
INIT_RULES: tuple[InitRule, ...] = ("vot", "pysot")


class SingleTracker(Protocol):
    def init(self, frame: NDArray[np.uint8], box: tuple[float, float, float, float]) -> None: ...

    def update(self, frame: NDArray[np.uint8]) -> Any: ...


def prefetch_frames(seq: Sequence, depth: int = 4) -> Generator[NDArray[np.uint8], None, None]:
    """The sequence's frames, decoded ``depth`` ahead on a thread: for untimed runs (the lost
    flag's training), where decoding may overlap the tracker's work.

    OpenCV releases the GIL while it decodes, so decoding overlaps the tracker's work instead of
    adding to it; at most ``depth`` decoded frames wait in memory. The timed runs
    (:func:`run_ope`, :func:`run_supervised`, ``scripts/bench_lost_flag.py``) do not use it: taking the GIL back from the
    decoding thread delays the tracker by about a millisecond a frame, counted as its time.
    A decoding error is re-raised here, at the frame it belongs to. Closing the iterator early
    (``contextlib.closing``; a break, an error, Ctrl-C) stops the thread and waits for it: a
    daemon thread still inside OpenCV when the interpreter exits is unwound through C++ frames,
    and the process aborts (SIGABRT) instead of exiting cleanly.
    """
    q: queue.Queue[tuple[str, Any]] = queue.Queue(maxsize=depth)
    stop = threading.Event()

    def put(kind: str, item: Any) -> bool:
        # the main thread stops before the interpreter joins us: an exception that kept this
        # generator alive (unclosed) in a traceback must not leave us waiting on a full queue
        while not stop.is_set() and threading.main_thread().is_alive():
            try:
                q.put((kind, item), timeout=0.05)
                return True
            except queue.Full:
                continue
        return False

    def work() -> None:
        try:
            for frame in seq.iter_frames():
                if not put("frame", frame):
                    return
            put("end", None)
        except BaseException as exc:  # handed to the consumer
            put("error", exc)

    thread = threading.Thread(target=work, name=f"decode {seq.name}")
    thread.start()
    try:
        while True:
            kind, item = q.get()
            if kind == "end":
                return
            if kind == "error":
                raise item
            yield item
    finally:
        stop.set()
        thread.join()


class Schedule(Protocol):
    """A protocol's rules for one run: when to (re)initialise, when a result ends tracking."""

    def init_box(self, index: int) -> Box | None:
        """The box to initialise on frame ``index`` (while not tracking), or None to wait."""
        ...

    def observe(self, index: int, result: Any) -> bool:
        """Take the tracker's result on frame ``index``; False ends tracking (a failure)."""
        ...


@dataclass(frozen=True)
class Step:
    """One frame of a run: the tracker's result (None on an initialisation frame or a frame
    it did not track), whether it was initialised there, and the seconds that took."""

    index: int
    frame: NDArray[np.uint8]
    result: Any | None
    initialised: bool
    seconds: float


def run_frames(
    tracker: SingleTracker, frames: Iterable[NDArray[np.uint8]], schedule: Schedule
) -> Iterator[Step]:
    """The one tracker loop: every frame, initialise or update as ``schedule`` says."""
    tracking = False
    for i, frame in enumerate(frames):
        t0 = time.perf_counter()
        result, initialised = None, False
        if not tracking:
            box = schedule.init_box(i)
            if box is not None:
                tracker.init(frame, box)
                tracking = initialised = True
        else:
            result = tracker.update(frame)
            tracking = schedule.observe(i, result)
        FRAMES.tick()
        yield Step(i, frame, result, initialised, time.perf_counter() - t0)


class OnePassSchedule:
    """One-pass evaluation: initialise on frame 0 with ``box``, then track to the end."""

    def __init__(self, box: Box) -> None:
        self.box = box

    def init_box(self, index: int) -> Box | None:
        return self.box if index == 0 else None

    def observe(self, index: int, result: Any) -> bool:
        return True


class SupervisedSchedule:
    """VOT's supervised protocol: a frame with zero overlap (the toolkit's own pixel overlap;
    NaN, an unknown truth, is no failure) is a failure; the tracker is re-initialised ``skip``
    frames later, or on the first frame after that with a known ground truth. A polygon
    becomes the initial box by ``init`` (:data:`InitRule`: the VOT toolkit's bounding rectangle
    by default). The codes and regions of the run build up in :attr:`trajectory`."""

    def __init__(self, seq: Sequence, skip: int = 5, init: InitRule = "vot") -> None:
        if init not in INIT_RULES:
            raise ValueError(f"init must be 'vot' or 'pysot', got {init!r}")
        self.seq, self.skip, self.init = seq, skip, init
        n = len(seq)
        self.trajectory = Trajectory(np.full(n, UNKNOWN, dtype=np.int8), np.full((n, 4), np.nan))
        self._next_init = 0

    def init_box(self, index: int) -> Box | None:
        if index < self._next_init:
            return None
        box = init_box_at(self.seq, index, self.init)
        if box is not None:
            self.trajectory.codes[index] = INIT
        return box

    def observe(self, index: int, result: Any) -> bool:
        box = result.box
        gt = self.seq.regions[index : index + 1]
        if raster_overlap(np.array([box]), gt, self.seq.size, "vot")[0] == 0:
            self.trajectory.codes[index] = FAILURE
            self._next_init = index + self.skip
            return False
        self.trajectory.codes[index] = REGION
        self.trajectory.regions[index] = box
        return True


def _run_sequence(
    tracker: SingleTracker, seq: Sequence, schedule: Schedule
) -> Generator[Step, None, None]:
    # decoded here, between the timed calls (got10k's loop): a decoding thread would take
    # the interpreter's lock from the tracker mid-frame, and its wait would count as
    # tracking time (about 1 ms a frame here, 5-15 % of ours)
    yield from run_frames(tracker, seq.iter_frames(), schedule)


def run_ope(
    tracker: SingleTracker,
    seq: Sequence,
    init_box: Box | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """One-pass run: boxes ``(N, 4)`` and per-frame times ``(N,)`` in seconds.

    ``init_box`` (``x, y, w, h``) replaces the sequence's first box, e.g. a perturbed one
    (:func:`sre_init_boxes`); frame 0 then reports that box.
    """
    box = seq.init_box if init_box is None else init_box
    assert box is not None
    boxes = np.zeros((len(seq), 4))
    times = np.zeros(len(seq))
    with closing(_run_sequence(tracker, seq, OnePassSchedule(box))) as steps:
        for step in steps:
            boxes[step.index] = box if step.result is None else step.result.box
            times[step.index] = step.seconds
    return boxes, times


#: OTB's spatial robustness evaluation (Wu et al., CVPR 2013): 8 shifts of the first box by 10% of
#: its size (centre, left, right, up, down and the diagonals), then 4 scalings about its centre.
SRE_PERTURBATIONS: tuple[tuple[str, float, float, float], ...] = (
    ("shift left", -0.1, 0.0, 1.0),
    ("shift right", 0.1, 0.0, 1.0),
    ("shift up", 0.0, -0.1, 1.0),
    ("shift down", 0.0, 0.1, 1.0),
    ("shift up-left", -0.1, -0.1, 1.0),
    ("shift up-right", 0.1, -0.1, 1.0),
    ("shift down-left", -0.1, 0.1, 1.0),
    ("shift down-right", 0.1, 0.1, 1.0),
    ("scale 0.8", 0.0, 0.0, 0.8),
    ("scale 0.9", 0.0, 0.0, 0.9),
    ("scale 1.1", 0.0, 0.0, 1.1),
    ("scale 1.2", 0.0, 0.0, 1.2),
)


def sre_init_boxes(
    box: tuple[float, float, float, float] | NDArray[np.float64],
) -> list[tuple[float, float, float, float]]:
    """The 12 perturbed first boxes of :data:`SRE_PERTURBATIONS` for ``x, y, w, h``."""
    x, y, w, h = (float(v) for v in box)
    cx, cy = x + w / 2, y + h / 2
    out = []
    for _, dx, dy, s in SRE_PERTURBATIONS:
        nw, nh = w * s, h * s
        out.append((cx + dx * w - nw / 2, cy + dy * h - nh / 2, nw, nh))
    return out


def init_box_at(
    seq: Sequence, i: int, init: InitRule = "vot"
) -> tuple[float, float, float, float] | None:
    """The box a rectangle tracker starts from on frame ``i`` (None if its truth is unknown):
    a polygon's bounding rectangle (``init = "vot"``, the VOT toolkit's) or pysot's
    area-preserving box (``"pysot"``); a box as it is."""
    if seq.polygons is not None:
        to_box = polygons_to_boxes_minmax if init == "vot" else polygons_to_boxes_area
        b = to_box(seq.polygons[i : i + 1])[0]
    else:
        b = seq.boxes[i]
    if not np.isfinite(b).all() or b[2] <= 0 or b[3] <= 0:
        return None
    return (float(b[0]), float(b[1]), float(b[2]), float(b[3]))


def run_supervised(
    tracker: SingleTracker, seq: Sequence, skip: int = 5, init: InitRule = "vot"
) -> tuple[Trajectory, NDArray[np.float64]]:
    """Supervised run with re-initialisation ``skip`` frames after each failure, initialised
    by ``init`` (:data:`InitRule`)."""
    schedule = SupervisedSchedule(seq, skip, init)
    times = np.zeros(len(seq))
    with closing(_run_sequence(tracker, seq, schedule)) as steps:
        for step in steps:
            times[step.index] = step.seconds
    return schedule.trajectory, times
