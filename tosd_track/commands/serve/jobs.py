"""Tracking jobs of ``serve``: one thread each, from a start frame and a box drawn there to the
input's end, a stop, or a frame that cannot be read.

A job that continues another (``after``) keeps that job's frames before its start: the
result is one track per input whose frames are either *tracked* or *set by hand* (the frames
where a box was drawn and the tracker (re)initialised), exactly as ``track`` run from each of
those frames with that box would give them.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Generator
from dataclasses import dataclass
from itertools import count, islice
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...errors import BoxError, ConfigError, FrameError, TosdError
from ...evaluation.runner import OnePassSchedule, run_frames
from ...metrics.ope import score_sequence
from ...registry import make_tracker, validate_tracker_name
from ..annotate import draw_result
from ..track import CSV_HEADER, csv_row
from .inputs import Clip, encode_jpeg

__all__ = ["Job", "Row", "check_box"]


def _csv_args(r: Row) -> tuple[int, Box, float, bool]:
    return r.frame, r.box, r.score, r.lost


Box = tuple[float, float, float, float]
_ids = count(1)


@dataclass(frozen=True)
class Row:
    """Frame ``frame``'s box (0-based pixels, x,y,w,h), score, lost flag, whether it was set by
    hand, and the tracker's result (None on a hand-set frame; it holds the mask)."""

    frame: int
    box: Box
    score: float
    lost: bool
    hand: bool
    result: Any = None


def check_box(value: Any, size: tuple[int, int]) -> Box:
    """``[x, y, w, h]`` as four finite floats with w, h > 0 that overlap a frame of ``size``
    (width, height); :class:`BoxError` naming the box otherwise."""
    if not isinstance(value, (list, tuple)) or len(value) != 4:
        raise BoxError(f"box {value!r}: expected [x, y, w, h]")
    try:
        x, y, w, h = (float(v) for v in value)
    except (TypeError, ValueError):
        raise BoxError(f"box {value!r}: expected four numbers [x, y, w, h]") from None
    if any(isinstance(v, bool) for v in value) or not all(map(math.isfinite, (x, y, w, h))):
        raise BoxError(f"box {value!r}: expected four finite numbers [x, y, w, h]")
    if w <= 0 or h <= 0:
        raise BoxError(f"box {value!r}: width and height must be positive")
    width, height = size
    if width and (x >= width or y >= height or x + w <= 0 or y + h <= 0):
        raise BoxError(f"box {value!r}: outside the frame ({width} x {height} pixels)")
    return (x, y, w, h)


class Job:
    """Track ``clip`` with ``tracker`` (a registry name) from frame ``start``, initialised with
    ``box`` there; the frames of ``after`` (a finished or stopped job on the same clip) before
    ``start`` come first. ``max_frames`` bounds the frames this job tracks.

    ``state``: ``running``, ``done`` (the input ended), ``stopped`` (:meth:`stop`) or
    ``failed`` (``error`` says why in words; the frames before it are kept).
    """

    id: str
    clip: Clip
    state: str

    def __init__(
        self,
        clip: Clip,
        input_name: str,
        box: Box,
        tracker: str,
        start: int = 0,
        after: Job | None = None,
        max_frames: int | None = None,
    ) -> None:
        validate_tracker_name(tracker)
        if start < 0 or (clip.total is not None and start >= clip.total):
            raise ConfigError(
                f"start {start}: {input_name} has frames 0 to {(clip.total or 1) - 1}"
            )
        if clip.live and start:
            raise ConfigError(f"start {start}: a live stream starts at its frame 0")
        if max_frames is not None and max_frames < 1:
            raise ConfigError(f"max_frames {max_frames}: must be at least 1")
        if after is not None:
            if after.clip is not clip:
                raise ConfigError(f"after {after.id}: that job tracked another input")
            if after.state == "running":
                raise ConfigError(f"after {after.id}: stop it first")
            if start > after.end:
                raise ConfigError(
                    f"start {start}: job {after.id} ends at frame {after.end - 1}; "
                    "continue from a frame it reached"
                )
        self.id = str(next(_ids))
        self.clip, self.input, self.box, self.tracker = clip, input_name, box, tracker
        self.start, self.after, self.max_frames = start, after, max_frames
        kept = [] if after is None else [r for r in after.rows() if r.frame < start]
        self._rows: list[Row] = kept
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.state, self.error = "running", ""
        self.seconds = 0.0  # tracking seconds of this job's frames
        self._last: tuple[int, NDArray[np.uint8], Any] | None = None
        self._tracker = make_tracker(tracker)
        self._thread = threading.Thread(target=self._run, name=f"job {self.id}", daemon=True)
        self._thread.start()

    # -- the work ----------------------------------------------------------------------------

    def _frames(self) -> Generator[NDArray[np.uint8], None, None]:
        inp = self.clip.open()
        frames = iter(inp.frames)
        try:
            end = None if self.max_frames is None else self.start + self.max_frames
            yield from islice(frames, self.start, end)
        finally:
            close = getattr(frames, "close", None)
            if callable(close):
                close()
            if inp.close is not None:
                inp.close()

    def _run(self) -> None:
        frames = self._frames()
        steps = run_frames(self._tracker, frames, OnePassSchedule(self.box))
        try:
            for step in steps:
                i, res = self.start + step.index, step.result
                if res is None:
                    row = Row(i, self.box, 1.0, False, True)
                else:
                    row = Row(i, tuple(res.box), float(res.score), bool(res.lost), False, res)
                with self._lock:
                    self._rows.append(row)
                    self.seconds += step.seconds
                    self._last = (i, step.frame, res)
                if self._stop.is_set():
                    self._finish("stopped")
                    return
            self._finish("done")
        except TosdError as exc:
            self._finish("failed", f"frame {self.start + self.frames_done}: {exc}")
        except Exception as exc:  # a tracker's own failure: said on the page, the server stays
            self._finish("failed", f"frame {self.start + self.frames_done}: {exc!r}")
        finally:
            getattr(steps, "close", lambda: None)()
            frames.close()

    def _finish(self, state: str, error: str = "") -> None:
        with self._lock:
            if not self._rows or self._rows[-1].frame < self.start:
                error = error or f"{self.input}: no frames to track from frame {self.start}"
                state = "failed"
            self.state, self.error = state, error

    def stop(self) -> None:
        """Ask the job to stop after the frame under way."""
        self._stop.set()

    def join(self, timeout: float | None = None) -> bool:
        self._thread.join(timeout)
        return not self._thread.is_alive()

    # -- what it holds -----------------------------------------------------------------------

    def rows(self) -> list[Row]:
        with self._lock:
            return list(self._rows)

    @property
    def frames_done(self) -> int:
        with self._lock:
            return sum(1 for r in self._rows if r.frame >= self.start)

    @property
    def end(self) -> int:
        """One past the last frame held."""
        with self._lock:
            return self._rows[-1].frame + 1 if self._rows else 0

    def csv_text(self) -> str:
        """The rows as ``track`` writes its CSV (same columns, same formatting)."""
        lines = [",".join(CSV_HEADER)]
        for r in self.rows():
            lines.append(
                ",".join(str(v) for v in csv_row(r.frame, r.box, r.score, r.lost, self.clip.gt))
            )
        return "\r\n".join(lines) + "\r\n"

    def frame_jpeg(self, i: int) -> bytes:
        """Frame ``i`` with this job's box (and mask, lost flag) drawn as ``track``'s video does."""
        with self._lock:
            last = self._last
            row = next((r for r in reversed(self._rows) if r.frame == i), None)
        if row is None:
            raise FrameError(f"job {self.id}: no frame {i}")
        if last is not None and last[0] == i:
            frame = last[1]
        else:
            frame = self.clip.frame(i)
        return encode_jpeg(draw_result(frame, row.result, i, row.box if row.hand else None))

    def state_json(self) -> dict[str, Any]:
        """The state as the API answers it: frames done (this job's), total (of this job, None
        when unknown), fps, ETA (s), the frames held, the hand-set ones and, with a ground
        truth, SR and PR@20 so far; once it is no longer running, every box held and, with a
        ground truth, the IoU of each frame."""
        rows = self.rows()
        with self._lock:
            state, error, seconds = self.state, self.error, self.seconds
        done = sum(1 for r in rows if r.frame >= self.start)
        total = None if self.clip.total is None else self.clip.total - self.start
        if total is not None and self.max_frames is not None:
            total = min(total, self.max_frames)
        fps = done / seconds if seconds > 0 else 0.0
        eta = (total - done) / fps if total is not None and fps > 0 and state == "running" else None
        out: dict[str, Any] = {
            "id": self.id,
            "input": self.input,
            "tracker": self.tracker,
            "state": state,
            "error": error,
            "start": self.start,
            "after": None if self.after is None else self.after.id,
            "frames_done": done,
            "total": total,
            "fps": round(fps, 2),
            "eta_s": None if eta is None else round(eta, 1),
            "first": rows[0].frame if rows else None,
            "last": rows[-1].frame if rows else None,
            "hand": [r.frame for r in rows if r.hand],
            "box": list(rows[-1].box) if rows else None,
            "lost": bool(rows[-1].lost) if rows else False,
        }
        if state != "running":  # the lists once, not at every poll of a long run
            out["boxes"] = [[round(float(v), 2) for v in r.box] for r in rows]
        gt = self.clip.gt
        if gt is not None and rows and rows[0].frame == 0:
            n = min(len(rows), len(gt))
            scored = score_sequence(np.array([r.box for r in rows[:n]]), gt[:n])
            ious = [] if state == "running" else [csv_row(*_csv_args(r), gt)[-1] for r in rows[:n]]
            out["sr"], out["pr"] = round(scored.sr, 4), round(scored.pr, 4)
            if state != "running":
                out["iou"] = [None if v == "" else float(v) for v in ious]
        return out
