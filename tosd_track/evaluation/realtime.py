"""VOT's real-time experiment: a tracker slower than the video keeps its last answer.

As vot-toolkit 0.7.4's ``RealtimeTrackerRuntime`` (the ``realtime: {grace: 3}`` of the
VOT2020 to 2022 short-term stacks): the frames come at ``interval = 1 / fps`` seconds (the
sequence's ``fps`` metadata, else the experiment's default of 20). When the tracker takes
``t > interval`` on a frame, the first ``grace`` such frames after an initialisation are
forgiven; after that, the answer it gave is also the answer for the frames that arrive while it
is still busy: the next frames are not shown to the tracker while the time owed, ``t -
interval`` less ``interval`` per frame skipped, stays above ``interval``. A skipped frame is
recorded with 0 seconds.

The clock is a parameter (:attr:`RealtimeTracker.timer`), so a run can be replayed with
scripted times; with the wall clock the run depends on the machine's speed, by design.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from .runner import Box, SingleTracker

__all__ = ["HeldRegion", "Realtime", "RealtimeTracker", "frame_interval"]


@dataclass(frozen=True)
class Realtime:
    """The real-time modifier of an experiment: ``grace`` slow frames forgiven after each
    initialisation, ``fps`` the frame rate of a sequence without ``fps`` metadata."""

    grace: int = 3
    fps: float = 20.0

    def __post_init__(self) -> None:
        if not isinstance(self.grace, int) or self.grace < 0:
            raise ConfigError(f"realtime grace must be an integer >= 0, got {self.grace!r}")
        if not self.fps > 0:
            raise ConfigError(f"realtime fps must be > 0, got {self.fps!r}")


def frame_interval(realtime: Realtime, meta: Mapping[str, str]) -> float:
    """Seconds between frames: ``1 / fps`` from the sequence's metadata, else the default's."""
    raw = meta.get("fps")
    try:
        fps = float(raw) if raw is not None else realtime.fps
    except ValueError:
        raise ConfigError(f"sequence fps must be a number, got {raw!r}") from None
    if not fps > 0:
        raise ConfigError(f"sequence fps must be > 0, got {raw!r}")
    return 1.0 / fps


@dataclass(frozen=True)
class HeldRegion:
    """The answer repeated on a frame the busy tracker did not see: the initialisation box, or
    the earlier result's box and mask."""

    box: Box
    score: float = 0.0
    mask: NDArray[np.bool_] | None = None
    mask_offset: tuple[int, int] = (0, 0)


class RealtimeTracker:
    """``tracker`` under the real-time rule (see the module docstring); :attr:`seconds` is the
    time of the last call as the toolkit records it (0 on a skipped frame)."""

    def __init__(
        self,
        tracker: SingleTracker,
        interval: float,
        grace: int = 3,
        timer: Callable[[], float] = time.perf_counter,
    ) -> None:
        self.tracker, self.interval, self.grace, self.timer = tracker, interval, grace, timer
        self.seconds = 0.0
        self._countdown = 0
        self._owed = 0.0
        self._held: Any = None

    def _account(self, seconds: float, answer: Any) -> None:
        if seconds > self.interval:
            if self._countdown > 0:
                self._countdown -= 1
                self._owed = 0.0
            else:
                self._owed = seconds - self.interval
                self._held = answer

    def init(self, frame: NDArray[np.uint8], box: Box) -> None:
        self._countdown, self._held, self._owed = self.grace, None, 0.0
        t0 = self.timer()
        self.tracker.init(frame, box)
        self.seconds = self.timer() - t0
        # the server's answer to an initialisation: the box, confidence 1
        self._account(self.seconds, HeldRegion(tuple(float(v) for v in box), 1.0))  # type: ignore[arg-type]

    def update(self, frame: NDArray[np.uint8]) -> Any:
        if self._owed > self.interval:
            self._owed -= self.interval
            self.seconds = 0.0
            return self._held
        self._held, self._owed = None, 0.0
        t0 = self.timer()
        result = self.tracker.update(frame)
        self.seconds = self.timer() - t0
        self._account(self.seconds, result)
        return result
