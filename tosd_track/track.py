"""``tosd-track track``: follow one object through a video, a folder of frames or a dataset
sequence, writing the boxes (CSV and OTB format) and an annotated video."""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .annotate import VideoWriter, draw_result
from .config import TrackerConfig
from .datasets import load_otb_sequence, load_vot_sequence, open_frames
from .errors import BoxError, FrameError
from .outputs import StagedFiles, output_folder
from .progress import Progress
from .runner import OnePassSchedule, run_frames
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
    """Where :func:`track` wrote, and how it went."""

    csv: Path
    otb: Path
    video: Path | None
    frames: int
    lost_frames: int
    fps: float


def _source(path: Path) -> tuple[Iterable[NDArray[np.uint8]], Box | None, float, str]:
    """Frames, the default initial box (sequence folders), fps and a name for the outputs."""
    if path.is_dir():
        if list(path.glob("groundtruth_rect*.txt")) and (path / "img").is_dir():
            seq = load_otb_sequence(path)[0]
            return seq.iter_frames(), seq.init_box, 30.0, seq.name
        if (path / "groundtruth.txt").is_file():
            seq = load_vot_sequence(path)
            return seq.iter_frames(), seq.init_box, 30.0, seq.name
    src = open_frames(path)
    return src, None, src.fps, path.stem if path.is_file() else path.name


def track(
    source: str | Path,
    box: Box | None = None,
    config: str | Path | TrackerConfig = "fusion",
    out: str | Path = "out/track",
    video: bool = True,
    progress: bool = True,
) -> TrackOutput:
    """Track the object in ``box`` (default: a sequence folder's first ground-truth box).

    Writes ``<out>/<name>.csv`` (frame, x, y, w, h, score, lost; frames 0-based), the OTB
    result ``<out>/<name>.txt`` and, with ``video``, ``<out>/<name>.mp4``.
    """
    frames, default_box, fps, name = _source(Path(source))
    if box is None:
        if default_box is None:
            raise BoxError(f"{source}: give the initial box with --box x,y,w,h")
        box = default_box
    tracker = Tracker(config)
    boxes: list[Box] = []
    lost = 0
    spent = 0.0
    # the outputs replace any earlier ones only once all of them are complete
    with output_folder(out) as folder, StagedFiles() as staged:
        csv_path, otb_path = folder / f"{name}.csv", folder / f"{name}.txt"
        video_path = folder / f"{name}.mp4"
        writer = VideoWriter(staged.path(video_path), fps) if video else None
        try:
            with (
                staged.path(csv_path).open("w", newline="") as f,
                Progress(None, f"tracking {name}") as bar,
            ):
                rows = csv.writer(f)
                rows.writerow(["frame", "x", "y", "w", "h", "score", "lost"])
                for step in run_frames(tracker, frames, OnePassSchedule(box)):
                    i, frame, res = step.index, step.frame, step.result
                    spent += step.seconds
                    b, score, is_lost = (
                        (box, 1.0, False) if res is None else (res.box, res.score, res.lost)
                    )
                    lost += is_lost
                    boxes.append(b)
                    rows.writerow([i, *(f"{v:.2f}" for v in b), f"{score:.4f}", int(is_lost)])
                    if writer is not None:
                        writer.write(draw_result(frame, res, i, box))
                    if progress:
                        bar.update()
        finally:
            if writer is not None:
                writer.close()
        if not boxes:
            raise FrameError(f"{source}: no frames to track")
        staged.path(otb_path).write_text(
            "".join(f"{x:.4f},{y:.4f},{w:.4f},{h:.4f}\n" for x, y, w, h in boxes)
        )
    return TrackOutput(
        csv_path,
        otb_path,
        video_path if video else None,
        len(boxes),
        lost,
        len(boxes) / spent if spent else float("nan"),
    )
