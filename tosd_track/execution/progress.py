"""Progress bars (tqdm), shown only when the stream (stderr) is a terminal.

The one place progress is made: ``tosd-track track`` shows a bar over frames (with the total and
an ETA where the length is known, a running count for a live source), ``bench`` a bar over the
frames of all its runs with the per-run lines printed above it. The speed a bar shows is
:func:`~tosd_track.evaluation.scoring.frames_per_second` of the frames and the tracking seconds it was
given, so that the last speed a bar shows is the one the command's summary prints.
"""

from __future__ import annotations

import math
import os
import sys
from typing import Any, TextIO

from tqdm import tqdm

from ..metrics.speed import frames_per_second

__all__ = ["FRAMES", "FrameCounter", "Progress", "attach_frame_counter"]

_KNOWN = (
    "{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} {unit} [{elapsed}<{remaining}{postfix}]"
)
_UNKNOWN = "{desc}: {n_fmt} {unit} [{elapsed}{postfix}]"


def _width(stream: TextIO) -> int:
    try:
        return os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, OSError, ValueError):
        return 0


#: slots of a shared count: each process adds into the slot of its pid
SLOTS = 256


class FrameCounter:
    """Frames tracked so far, counted by the one tracker loop (:func:`~tosd_track.evaluation.runner.run_frames`),
    in this process and in the worker processes that share the count (:meth:`share`), so that
    ``bench`` can show progress while a long sequence runs.

    The shared count takes no lock: a worker killed while holding one (SIGKILL, the OOM killer)
    would leave every other process, the parent included, blocked on it for good. Each process
    adds into its own slot of a shared array (its pid modulo :data:`SLOTS`) and the count is
    their sum; two processes whose pids share a slot may at worst lose a tick of the progress
    bar when they add at the same instant.
    """

    def __init__(self) -> None:
        self._shared: Any = None  # a multiprocessing RawArray of SLOTS counts, when shared
        self._local = 0

    def share(self, context: Any) -> Any:
        """A count shared with worker processes of ``context``; hand it to them with
        :func:`attach_frame_counter`."""
        shared = context.RawArray("q", SLOTS)
        shared[os.getpid() % SLOTS] = self.value
        self._shared = shared
        return shared

    def tick(self) -> None:
        if self._shared is None:
            self._local += 1
        else:
            self._shared[os.getpid() % SLOTS] += 1

    @property
    def value(self) -> int:
        return int(sum(self._shared)) if self._shared is not None else self._local


#: this process's count
FRAMES = FrameCounter()


def attach_frame_counter(shared: Any) -> None:
    """In a worker process: count into the parent's shared count."""
    FRAMES._shared = shared


class _Bar(tqdm):
    # no monitor thread: bench forks worker processes while a bar is open
    monitor_interval = 0


class Progress:
    """``with Progress(total, "tracking clip") as p: ... p.update(seconds=step.seconds)``.

    ``total`` is None where the length is unknown (no percentage, no ETA). ``unit`` names what
    is counted; :meth:`update` advances the bar by ``n`` and adds ``frames`` (default ``n``)
    and ``seconds`` of tracking to the speed shown. Silent (no output at all) when ``stream``
    (default stderr) is not a terminal or ``enabled`` is False.
    """

    def __init__(
        self,
        total: int | None,
        label: str,
        stream: TextIO | None = None,
        unit: str = "frames",
        enabled: bool | None = None,
    ) -> None:
        self.total, self.label = total, label
        self.stream = stream or sys.stderr
        if enabled is None:
            enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.enabled = enabled
        self.count, self.frames, self.seconds = 0, 0, 0.0
        self._bar: Any = None
        if enabled:
            sized = _width(self.stream) > 0
            self._bar = _Bar(
                total=total,
                desc=label,
                unit=unit,
                file=self.stream,
                bar_format=_KNOWN if total else _UNKNOWN,
                # a terminal that tells no size (0 x 0: a bare pseudo-terminal) gets 100 x 24
                dynamic_ncols=sized,
                ncols=None if sized else 100,
                nrows=None if sized else 24,
                mininterval=0.2,
                leave=True,
            )

    @property
    def fps(self) -> float:
        """Frames per tracking second so far (NaN before any time)."""
        return frames_per_second(self.frames, self.seconds)

    def __enter__(self) -> Progress:
        return self

    def update(self, n: int = 1, seconds: float = 0.0, frames: int | None = None) -> None:
        self.count += n
        self.frames += n if frames is None else frames
        self.seconds += seconds
        if self._bar is not None:
            self._bar.set_postfix_str(self._speed(), refresh=False)
            self._bar.update(n)

    def show_count(self, count: int) -> None:
        """Move the bar to ``count`` (from another thread: a live count of frames)."""
        if self._bar is not None and count > self._bar.n:
            self._bar.update(min(count, self.total or count) - self._bar.n)

    def set_label(self, label: str) -> None:
        self.label = label
        if self._bar is not None:
            self._bar.set_description_str(label, refresh=False)

    def write(self, line: str) -> None:
        """A line above the bar (just the line, on ``stream``, when there is no bar)."""
        if self._bar is not None:
            self._bar.write(line, file=self.stream)
        else:
            print(line, file=self.stream)

    def _speed(self) -> str:
        fps = self.fps
        return f"{fps:.0f} fps" if math.isfinite(fps) else ""

    def close(self) -> None:
        if self._bar is not None:
            self._bar.set_postfix_str(self._speed(), refresh=False)
            self._bar.close()
            self._bar = None

    def __exit__(self, *exc: object) -> None:
        self.close()
