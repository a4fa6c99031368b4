"""``tosd-track track``: follow one object through a video, a folder of frames, a dataset
sequence, a camera or a stream, writing the boxes (CSV and OTB format) and an annotated video.

Ctrl-C (SIGINT) ends a run cleanly: the frame being tracked is finished, and the CSV, the OTB
file and the video are written for the frames tracked so far, complete and consistent (they
replace earlier outputs, as at the end of the input). A live source (camera, stream) has no
other end than Ctrl-C or ``max_frames``, so there it is a normal end (the command exits 0); for
a file, a folder or a sequence the outputs cover only part of the input (the command exits
130). A second Ctrl-C aborts at once: nothing is written and earlier outputs stay, as on any
error.
"""

from __future__ import annotations

import contextlib
import csv
import math
import signal
import threading
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from itertools import islice
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .annotate import VideoWriter, draw_result
from .config import TrackerConfig
from .datasets import load_otb_sequence, load_vot_sequence, open_frames
from .datasets.frames import is_live, source_name
from .errors import BoxError, ConfigError, FrameError
from .metrics.ope import score_sequence
from .metrics.overlap import box_iou
from .outputs import StagedFiles, output_folder
from .progress import Progress
from .results.otb import otb_result_text
from .runner import OnePassSchedule, Step, init_box_at, run_frames
from .scoring import frames_per_second
from .tracker import Tracker

__all__ = ["TrackOutput", "parse_box", "track"]

Box = tuple[float, float, float, float]


def parse_box(text: str) -> Box:
    """``"x,y,w,h"`` (commas or spaces) as four floats; a clear error otherwise."""
    parts = [p for p in text.replace(",", " ").split() if p]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise BoxError(f"--box {text!r}: expected four numbers x,y,w,h") from None
    if len(values) != 4:
        raise BoxError(f"--box {text!r}: expected four numbers x,y,w,h, got {len(values)}")
    if not all(math.isfinite(v) for v in values) or values[2] <= 0 or values[3] <= 0:
        raise BoxError(f"--box {text!r}: width and height must be positive finite numbers")
    return values


@dataclass(frozen=True)
class TrackOutput:
    """Where :func:`track` wrote, and how it went.

    ``fps`` is frames / tracking seconds (:func:`~tosd_track.scoring.frames_per_second`);
    ``sr`` (success AUC) and ``pr`` (precision at 20 px) are scored against the ground truth of
    a sequence folder (None without one); ``interrupted``: Ctrl-C ended the run; ``live``: the
    source was a camera or a stream; ``codec``: the video's (``h264``, or ``mp4v`` without
    PyAV's H.264 encoder).
    """

    csv: Path
    otb: Path
    video: Path | None
    frames: int
    lost_frames: int
    fps: float
    sr: float | None = None
    pr: float | None = None
    interrupted: bool = False
    live: bool = False
    codec: str | None = None


@dataclass
class _Input:
    frames: Iterable[NDArray[np.uint8]]
    box: Box | None  # a sequence folder's first ground-truth box
    fps: float
    name: str
    total: int | None
    gt: NDArray[np.float64] | None = None  # (N, 4) ground-truth boxes of a sequence folder
    close: Callable[[], None] | None = None


def _source(source: str | Path | int) -> _Input:
    """Frames, the default initial box and the ground truth (sequence folders), fps, a name for
    the outputs and the length where known."""
    path = Path(source) if not isinstance(source, int) else None
    if path is not None and not is_live(source) and path.is_dir():
        seq = None
        if list(path.glob("groundtruth_rect*.txt")) and (path / "img").is_dir():
            seq = load_otb_sequence(path)[0]
        elif (path / "groundtruth.txt").is_file():
            seq = load_vot_sequence(path)
        if seq is not None:
            # a VOT polygon: the bounding rectangle, as the VOT toolkit gives a rectangle tracker
            first = init_box_at(seq, 0)
            return _Input(seq.iter_frames(), first, 30.0, seq.name, len(seq), seq.boxes)
    src = open_frames(source)
    return _Input(src, None, src.fps, source_name(source), src.total, close=src.close)


@contextlib.contextmanager
def _sigint_stops() -> Iterator[threading.Event]:
    """While the block runs, a first Ctrl-C sets the event (the loop ends after its frame), a
    second one raises KeyboardInterrupt. Only in the main thread (signals are delivered there)."""
    stop = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        if stop.is_set():
            raise KeyboardInterrupt
        stop.set()

    old = signal.signal(signal.SIGINT, handler)
    try:
        yield stop
    finally:
        signal.signal(signal.SIGINT, old if old is not None else signal.default_int_handler)


def _valid(gt: NDArray[np.float64]) -> bool:
    return bool(np.isfinite(gt).all() and gt[2] > 0 and gt[3] > 0)


def track(
    source: str | Path | int,
    box: Box | None = None,
    config: str | Path | TrackerConfig = "fusion",
    out: str | Path = "out/track",
    video: bool = True,
    progress: bool = True,
    max_frames: int | None = None,
) -> TrackOutput:
    """Track the object in ``box`` (default: a sequence folder's first ground-truth box).

    ``source``: a video file, a folder of frames, an OTB/VOT sequence folder, a camera index
    (an int, or an all-digit string that is not an existing path) or a stream URL (``http://``,
    ``https://``, ``rtsp://``, ``file://``...); a live one (camera, stream) needs ``box``.
    ``max_frames`` stops after that many frames (the first included). Ctrl-C: see the module doc.

    Writes ``<out>/<name>.csv`` (frame, x, y, w, h, score, lost, iou; frames 0-based; ``iou``
    with the ground truth of a sequence folder, empty where there is none), the OTB result
    ``<out>/<name>.txt`` and, with ``video``, ``<out>/<name>.mp4`` (H.264).
    """
    live = is_live(source)
    if live and box is None:
        what = f"camera {source}" if str(source).isdigit() else str(source)
        raise BoxError(f"{what}: a live source (camera or stream) needs --box x,y,w,h")
    if max_frames is not None and max_frames < 1:
        raise ConfigError(f"--max-frames {max_frames}: must be at least 1")
    inp = _source(source)
    try:
        return _track(inp, source, box, config, out, video, progress, max_frames, live)
    finally:
        if inp.close is not None:
            inp.close()


@dataclass
class _Tally:
    """What the frames of a run added up to."""

    boxes: list[Box] = field(default_factory=list)
    lost: int = 0
    spent: float = 0.0  # tracking seconds
    interrupted: bool = False


def _record(
    steps: Iterator[Step],
    first: Box,
    gt: NDArray[np.float64] | None,
    rows: Any,
    writer: VideoWriter | None,
    bar: Progress,
    stop: threading.Event,
) -> _Tally:
    """Write a CSV row (and a video frame) per step, until the frames end or ``stop`` is set."""
    tally = _Tally()
    rows.writerow(["frame", "x", "y", "w", "h", "score", "lost", "iou"])
    for step in steps:
        i, frame, res = step.index, step.frame, step.result
        tally.spent += step.seconds
        b, score, is_lost = (first, 1.0, False) if res is None else (res.box, res.score, res.lost)
        tally.lost += is_lost
        tally.boxes.append(b)
        iou = ""
        if gt is not None and i < len(gt) and _valid(gt[i]):
            iou = f"{float(box_iou(np.array(b), gt[i])[0]):.4f}"
        rows.writerow([i, *(f"{v:.2f}" for v in b), f"{score:.4f}", int(is_lost), iou])
        if writer is not None:
            writer.write(draw_result(frame, res, i, first))
        bar.update(seconds=step.seconds)
        if stop.is_set():
            tally.interrupted = True
            break
    return tally


def _track(
    inp: _Input,
    source: str | Path | int,
    box: Box | None,
    config: str | Path | TrackerConfig,
    out: str | Path,
    video: bool,
    progress: bool,
    max_frames: int | None,
    live: bool,
) -> TrackOutput:
    if box is None:
        if inp.box is None:
            raise BoxError(f"{source}: give the initial box with --box x,y,w,h")
        box = inp.box
    name, gt = inp.name, inp.gt
    total = inp.total if max_frames is None else min(inp.total or max_frames, max_frames)
    tracker = Tracker(config)
    # the outputs replace any earlier ones only once all of them are complete
    with (
        _sigint_stops() as stop,
        output_folder(out) as folder,
        StagedFiles() as staged,
    ):
        csv_path, otb_path = folder / f"{name}.csv", folder / f"{name}.txt"
        video_path = folder / f"{name}.mp4"
        writer = VideoWriter(staged.path(video_path), inp.fps) if video else None
        frames = iter(inp.frames)
        steps = run_frames(tracker, islice(frames, max_frames), OnePassSchedule(box))
        try:
            with (
                staged.path(csv_path).open("w", newline="") as f,
                Progress(total, f"tracking {name}", enabled=None if progress else False) as bar,
            ):
                tally = _record(steps, box, gt, csv.writer(f), writer, bar, stop)
        finally:
            for it in (steps, frames):  # the decoder stops (a camera is released) at once
                close = getattr(it, "close", None)
                if callable(close):
                    close()
            if writer is not None:
                writer.close()
        if not tally.boxes:
            if stop.is_set():
                raise KeyboardInterrupt
            raise FrameError(f"{source}: no frames to track")
        staged.path(otb_path).write_text(otb_result_text(tally.boxes))
    boxes, lost, spent, interrupted = tally.boxes, tally.lost, tally.spent, tally.interrupted
    codec = writer.codec if writer is not None else None
    sr = pr = None
    if gt is not None:
        scored = score_sequence(np.array(boxes), gt[: len(boxes)])
        sr, pr = scored.sr, scored.pr
    return TrackOutput(
        csv_path,
        otb_path,
        video_path if video else None,
        len(boxes),
        lost,
        frames_per_second(len(boxes), spent),
        sr,
        pr,
        interrupted,
        live,
        codec,
    )
