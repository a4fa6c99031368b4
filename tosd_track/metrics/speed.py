"""Tracking speed."""

from __future__ import annotations

import math

__all__ = ["frames_per_second"]


def frames_per_second(frames: int, seconds: float) -> float:
    """The one definition of speed in tosd-track: frames / the seconds the tracker spent on
    them (decoding and writing excluded); NaN without any time. ``track``'s summary and
    progress bar, ``bench``'s per-run lines and the reports' ``fps`` all use it."""
    return frames / seconds if math.isfinite(seconds) and seconds > 0 else float("nan")
