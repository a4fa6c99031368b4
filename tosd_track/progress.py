"""A one-line progress display with frames per second, shown only on a terminal."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress"]


class Progress:
    """``with Progress(total, "tracking") as p: ... p.update()``; silent when not a terminal."""

    def __init__(
        self, total: int | None, label: str, stream: TextIO | None = None, every: float = 0.2
    ) -> None:
        self.total, self.label = total, label
        self.stream = stream or sys.stderr
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.count, self.every = 0, every
        self._t0 = self._last = time.perf_counter()

    def __enter__(self) -> Progress:
        return self

    def update(self, n: int = 1) -> None:
        self.count += n
        now = time.perf_counter()
        if self.enabled and now - self._last >= self.every:
            self._last = now
            self._draw(now)

    def _draw(self, now: float) -> None:
        fps = self.count / max(now - self._t0, 1e-9)
        total = f"/{self.total}" if self.total else ""
        self.stream.write(f"\r{self.label}: {self.count}{total} frames, {fps:.1f} fps ")
        self.stream.flush()

    def __exit__(self, *exc: object) -> None:
        if self.enabled:
            self._draw(time.perf_counter())
            self.stream.write("\n")
            self.stream.flush()
