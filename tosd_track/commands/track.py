"""``tosd-track track``: follow one object through a video, a folder of frames, a dataset
sequence, a camera or a stream, writing the boxes (CSV and OTB format) and an annotated video.

Ctrl-C (SIGINT) ends a run cleanly: the frame being tracked is finished, and the CSV, the OTB
file and the video are written for the frames tracked so far, complete and consistent (they
replace earlier outputs, as at the end of the input). A live source (camera, stream) has no
other end than Ctrl-C or ``max_frames``, so there it is a normal end (the command exits 0); for
a file, a folder or a sequence the outputs cover only part of the input (the command exits
130). A second Ctrl-C aborts at once: nothing is written and earlier outputs stay, as on any
error. SIGTERM and SIGHUP (a ``kill``, a closed terminal) end a run the same way (the command
then exits 143 or 129 for a file).

A frame that cannot be read, or whose size differs from the first one's, ends the run the same
way too: the outputs hold the frames before it, and the error (exit status 2) names the frame's
file. The outputs never replace an input, nor a file tosd-track did not write (unless
``force``; see :mod:`tosd_track.files.outputs`).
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

from ..datasets import load_otb_sequence, load_vot_sequence, open_frames
from ..datasets.frames import FolderSource, file_url_path, is_live, source_name
from ..datasets.sequence import Sequence
from ..errors import BoxError, ConfigError, FrameError
from ..evaluation.runner import OnePassSchedule, Step, init_box_at, run_frames
from ..execution.progress import Progress
from ..files.outputs import OutputManifest, StagedFiles, output_folder, refuse_inputs
from ..metrics.ope import score_sequence
from ..metrics.speed import frames_per_second
from ..regions.overlap import box_iou
from ..results.otb import otb_result_text
from ..tracker.config import TrackerConfig
from ..tracker.tosd_tracker import Tracker
from .annotate import VideoWriter, draw_result

__all__ = ["CSV_HEADER", "TrackInput", "TrackOutput", "csv_row", "open_input", "parse_box", "track"]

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
    bad = [n for n, v in zip("xy", values[:2], strict=True) if not math.isfinite(v)]
    if bad:
        got = ", ".join(f"{v:g}" for v in values[:2] if not math.isfinite(v))
        raise BoxError(f"--box {text!r}: {' and '.join(bad)} must be finite, got {got}")
    bad = [n for n, v in zip(("width", "height"), values[2:], strict=True) if not v > 0]
    bad += [n for n, v in zip(("width", "height"), values[2:], strict=True) if v == math.inf]
    if bad:
        raise BoxError(
            f"--box {text!r}: {' and '.join(dict.fromkeys(bad))} must be positive and finite"
        )
    return values


@dataclass(frozen=True)
class TrackOutput:
    """Where :func:`track` wrote, and how it went.

    ``fps`` is frames / tracking seconds (:func:`~tosd_track.evaluation.scoring.frames_per_second`);
    ``sr`` (success AUC) and ``pr`` (precision at 20 px) are scored against the ground truth of
    a sequence folder (None without one); ``interrupted``: Ctrl-C ended the run; ``live``: the
    source was a camera or a stream; ``codec``: the video's (``h264``, or ``mp4v`` without
    PyAV's H.264 encoder); ``stop_signal``: the signal that ended an interrupted run
    (``signal.SIGINT``, ``SIGTERM`` or ``SIGHUP``).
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
    stop_signal: int | None = None


@dataclass
class TrackInput:
    """An opened input: its frames (read once, in order), the default initial box, fps, the
    outputs' name, the length where known and, for a sequence folder, the ground truth
    (0-based pixels, x,y,w,h). ``init(i)`` is a sequence's ground-truth box at frame ``i``
    as a tracker starts from it (None where unknown); ``frame_files`` a frame folder's or a
    sequence's image files, in order (empty for a video, a camera or a stream)."""

    frames: Iterable[NDArray[np.uint8]]
    box: Box | None  # a sequence folder's first ground-truth box
    fps: float
    name: str
    total: int | None
    gt: NDArray[np.float64] | None = None  # (N, 4) ground-truth boxes of a sequence folder
    close: Callable[[], None] | None = None
    files: Callable[[], Iterable[Path]] = tuple  # the input's files (outputs never replace them)
    label: Callable[[int], str] = str  # frame i as a message names it (its file)
    what: str = ""  # the source as messages name it
    init: Callable[[int], Box | None] = lambda i: None
    frame_files: tuple[Path, ...] = ()


def _folder_files(folder: Path, frames: Iterable[str | Path]) -> Iterator[Path]:
    """The files directly in ``folder`` (annotations) and every frame file."""
    with contextlib.suppress(OSError):
        yield from (p for p in folder.iterdir() if p.is_file())
    yield from (Path(f) for f in frames)


def _video_path(source: str | Path) -> Path | None:
    """The local file of a video path or a ``file://`` URL."""
    if isinstance(source, str) and "://" in source:
        return file_url_path(source)
    return Path(source)


def _init_at(seq: Sequence) -> Callable[[int], Box | None]:
    """The box a tracker starts from at frame ``i`` of ``seq`` (None where unknown)."""
    return lambda i: init_box_at(seq, i) if 0 <= i < len(seq) else None


def open_input(source: str | Path | int) -> TrackInput:
    """Open what :func:`track` reads (see there); a :class:`FrameError` where it cannot be
    read. Frames are decoded as they are iterated; call ``close`` where set."""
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
            frames = seq.frames
            return TrackInput(
                seq.iter_frames(),
                first,
                30.0,
                seq.name,
                len(seq),
                seq.boxes,
                files=lambda: _folder_files(path, frames),
                label=lambda i: str(frames[i]),
                init=_init_at(seq),
                frame_files=tuple(Path(f) for f in frames),
            )
    src = open_frames(source)
    inp = TrackInput(src, None, src.fps, source_name(source), src.total, close=src.close)
    if isinstance(src, FolderSource):
        folder, files = src.path, src.files
        inp.files = lambda: _folder_files(folder, files)
        inp.label = lambda i: str(files[i])
        inp.frame_files = tuple(files)
    else:
        video = None if isinstance(source, int) or is_live(source) else _video_path(source)
        inp.files = lambda: () if video is None else (video,)
        inp.label = lambda i: f"{src.label}: frame {i}"
    return inp


#: the signals that end a run with complete outputs (SIGHUP: where the platform has it)
STOP_SIGNALS: tuple[signal.Signals, ...] = tuple(
    getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)
)


class _Stop(threading.Event):
    """Set by the first stop signal; ``signum`` is that signal."""

    signum: int | None = None


@contextlib.contextmanager
def _signals_stop() -> Iterator[_Stop]:
    """While the block runs, a first SIGINT (Ctrl-C), SIGTERM or SIGHUP sets the event (the loop
    ends after its frame), a second one raises KeyboardInterrupt. Only in the main thread
    (signals are delivered there)."""
    stop = _Stop()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        if stop.is_set():
            raise KeyboardInterrupt
        stop.signum = signum
        stop.set()

    old = {s: signal.signal(s, handler) for s in STOP_SIGNALS}
    try:
        yield stop
    finally:
        for s, h in old.items():
            default = signal.default_int_handler if s == signal.SIGINT else signal.SIG_DFL
            signal.signal(s, h if h is not None else default)


def _valid(gt: NDArray[np.float64]) -> bool:
    return bool(np.isfinite(gt).all() and gt[2] > 0 and gt[3] > 0)


#: the columns of the CSV :func:`track` writes
CSV_HEADER = ("frame", "x", "y", "w", "h", "score", "lost", "iou")


def csv_row(
    i: int, box: Box, score: float, lost: bool, gt: NDArray[np.float64] | None
) -> list[str | int]:
    """Frame ``i``'s CSV row: the box (2 decimals), score, lost (0/1) and the IoU with the
    ground truth ``gt`` (N, 4) where it is known there (else empty)."""
    iou = ""
    if gt is not None and i < len(gt) and _valid(gt[i]):
        iou = f"{float(box_iou(np.array(box), gt[i])[0]):.4f}"
    return [i, *(f"{v:.2f}" for v in box), f"{score:.4f}", int(lost), iou]


def track(
    source: str | Path | int,
    box: Box | None = None,
    config: str | Path | TrackerConfig = "fusion",
    out: str | Path = "out/track",
    video: bool = True,
    progress: bool = True,
    max_frames: int | None = None,
    force: bool = False,
    start: int = 0,
    tracker: str | None = None,
    models: str | Path | None = None,
) -> TrackOutput:
    """Track the object in ``box`` from frame ``start`` (0-based; default box: a sequence
    folder's ground truth there).

    The tracker is ours with ``config``, or, with ``tracker``, any registry name
    (:mod:`tosd_track.registry`: ``tosd:...``, ``cv:CSRT``, ``cv:Nano`` with its model files in
    ``models``, ``py:package.module:factory``, an installed entry point's name), made and
    checked before anything is written.

    ``source``: a video file, a folder of frames, an OTB/VOT sequence folder, a camera index
    (an int, or an all-digit string that is not an existing path) or a stream URL (``http://``,
    ``https://``, ``rtsp://``, ``file://``...); a live one (camera, stream) needs ``box``.
    ``max_frames`` stops after that many frames (the first included); the frames before
    ``start`` are read and skipped. Ctrl-C: see the module doc.

    Writes ``<out>/<name>.csv`` (frame, x, y, w, h, score, lost, iou; frames 0-based; ``iou``
    with the ground truth of a sequence folder, empty where there is none), the OTB result
    ``<out>/<name>.txt`` and, with ``video``, ``<out>/<name>.mp4`` (H.264). An existing file
    at one of these paths that tosd-track did not write is refused unless ``force``; an input
    is never replaced. A frame that cannot be read mid-way raises :class:`FrameError` after the
    outputs for the frames before it are written.
    """
    live = is_live(source)
    if live and box is None:
        what = f"camera {source}" if str(source).isdigit() else str(source)
        raise BoxError(f"{what}: a live source (camera or stream) needs --box x,y,w,h")
    if max_frames is not None and max_frames < 1:
        raise ConfigError(f"--max-frames {max_frames}: must be at least 1")
    if start < 0:
        raise ConfigError(f"--start {start}: must be at least 0")
    made = _make(config, tracker, models)
    inp = open_input(source)
    inp.what = str(source)
    try:
        if inp.total is not None and start >= inp.total:
            raise ConfigError(f"--start {start}: {source} has {inp.total} frames")
        return _track(inp, source, box, made, out, video, progress, max_frames, live, force, start)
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
    error: FrameError | None = None  # the unreadable or resized frame that ended the run
    codec: str | None = None  # the video's


def _record(
    steps: Iterator[Step],
    first: Box,
    gt: NDArray[np.float64] | None,
    rows: Any,
    writer: VideoWriter | None,
    bar: Progress,
    stop: threading.Event,
    start: int = 0,
) -> _Tally:
    """Write a CSV row (and a video frame) per step, until the frames end, ``stop`` is set or a
    frame cannot be tracked (:class:`FrameError`, kept in the tally)."""
    tally = _Tally()
    rows.writerow(CSV_HEADER)
    while True:
        try:
            step = next(steps)
        except StopIteration:
            break
        except FrameError as exc:
            tally.error = exc
            break
        i, frame, res = step.index + start, step.frame, step.result
        tally.spent += step.seconds
        b, score, is_lost = (first, 1.0, False) if res is None else (res.box, res.score, res.lost)
        tally.lost += is_lost
        tally.boxes.append(b)
        rows.writerow(csv_row(i, b, score, is_lost, gt))
        if writer is not None:
            writer.write(draw_result(frame, res, i, first))
        bar.update(seconds=step.seconds)
        if stop.is_set():
            tally.interrupted = True
            break
    return tally


def _make(
    config: str | Path | TrackerConfig, tracker: str | None, models: str | Path | None
) -> Any:
    """Our tracker with ``config``, or the registry's ``tracker`` (checked: model files, names)."""
    if tracker is None:
        return Tracker(config)
    from ..registry import make_tracker, validate_tracker_name

    return make_tracker(validate_tracker_name(tracker, models), models)


def _track(
    inp: TrackInput,
    source: str | Path | int,
    box: Box | None,
    tracker: Any,
    out: str | Path,
    video: bool,
    progress: bool,
    max_frames: int | None,
    live: bool,
    force: bool,
    start: int = 0,
) -> TrackOutput:
    if box is None:
        box = inp.box if start == 0 else inp.init(start)
        if box is None:
            raise BoxError(f"{source}: give the initial box with --box x,y,w,h")
    name, gt = inp.name, inp.gt
    # the outputs replace any earlier ones only once all of them are complete
    with _signals_stop() as stop, output_folder(out) as folder:
        csv_path, otb_path = folder / f"{name}.csv", folder / f"{name}.txt"
        video_path = folder / f"{name}.mp4"
        finals = [csv_path, otb_path, *([video_path] if video else [])]
        refuse_inputs(finals, inp.files())
        manifest = OutputManifest(folder)
        manifest.refuse_foreign(finals, force)
        tally = _run(
            inp, tracker, box, gt, finals, manifest, video, progress, max_frames, stop, start
        )
    boxes, lost, spent, interrupted = tally.boxes, tally.lost, tally.spent, tally.interrupted
    if tally.error is not None:
        n = len(boxes)
        raise FrameError(
            f"{_frame_message(inp, start + n, tally.error)}; the outputs in {folder} hold the {n} frames "
            "before it"
        )
    codec = tally.codec
    sr = pr = None
    if gt is not None:
        scored = score_sequence(np.array(boxes), gt[start : start + len(boxes)])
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
        stop.signum if interrupted else None,
    )


def _frame_message(inp: TrackInput, index: int, exc: FrameError) -> str:
    """``exc``'s message, led by frame ``index``'s file where it does not name it already."""
    msg, where = str(exc), inp.label(index)
    return msg if msg.startswith(where) else f"{where}: {msg}"


def _run(
    inp: TrackInput,
    tracker: Any,
    box: Box,
    gt: NDArray[np.float64] | None,
    finals: list[Path],
    manifest: OutputManifest,
    video: bool,
    progress: bool,
    max_frames: int | None,
    stop: _Stop,
    start: int = 0,
) -> _Tally:
    """Track into staged files that replace ``finals`` (CSV, OTB text, video) once complete."""
    csv_path, otb_path = finals[:2]
    left = None if inp.total is None else inp.total - start
    total = left if max_frames is None else min(left or max_frames, max_frames)
    with StagedFiles(manifest, inp.name) as staged:
        writer = VideoWriter(staged.path(finals[2]), inp.fps) if video else None
        frames = iter(inp.frames)
        end = None if max_frames is None else start + max_frames
        steps = run_frames(tracker, islice(frames, start, end), OnePassSchedule(box))
        try:
            with (
                staged.path(csv_path).open("w", newline="") as f,
                Progress(total, f"tracking {inp.name}", enabled=None if progress else False) as bar,
            ):
                tally = _record(steps, box, gt, csv.writer(f), writer, bar, stop, start)
        finally:
            for it in (steps, frames):  # the decoder stops (a camera is released) at once
                close = getattr(it, "close", None)
                if callable(close):
                    close()
            if writer is not None:
                writer.close()
        if not tally.boxes:
            if tally.error is not None:
                raise FrameError(_frame_message(inp, start, tally.error))
            if stop.is_set():
                raise KeyboardInterrupt
            raise FrameError(f"{inp.what}: no frames to track")
        staged.path(otb_path).write_text(otb_result_text(tally.boxes))
    tally.codec = writer.codec if writer is not None else None
    return tally
