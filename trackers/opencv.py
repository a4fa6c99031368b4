"""OpenCV's trackers: MIL (base build), CSRT, KCF, MOSSE, MedianFlow (contrib build).

When OpenCV reports a failure the adapter keeps the last box: OpenCV's ``(0, 0, 0, 0)`` would
otherwise be scored as a jump to the image corner.
"""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np
from numpy.typing import NDArray

from tosd_track.errors import ConfigError
from tosd_track.tracker.tosd_tracker import TrackResult

__all__ = ["OPENCV_TRACKERS", "OpenCVTracker"]


def _factory(name: str) -> Callable[[], object] | None:
    legacy = getattr(cv2, "legacy", None)
    for mod, attr in (
        (cv2, f"Tracker{name}_create"),
        (cv2, f"Tracker{name}"),
        (legacy, f"Tracker{name}_create"),
        (legacy, f"Tracker{name}"),
    ):
        obj = getattr(mod, attr, None) if mod is not None else None
        if obj is not None:
            return obj.create if hasattr(obj, "create") else obj  # type: ignore[no-any-return]
    return None


OPENCV_TRACKERS = ("CSRT", "KCF", "MOSSE", "MedianFlow", "MIL")


class OpenCVTracker:
    """An OpenCV tracker by name (``"CSRT"``, ``"KCF"``, ``"MOSSE"``, ``"MedianFlow"``, ``"MIL"``)."""

    def __init__(self, name: str) -> None:
        if name not in OPENCV_TRACKERS:
            raise ConfigError(
                f"unknown OpenCV tracker {name!r}; known: {', '.join(OPENCV_TRACKERS)}"
            )
        factory = _factory(name)
        if factory is None:
            raise ConfigError(
                f"OpenCV tracker {name} is not in this cv2 build: install opencv-contrib-python-headless "
                "alone (see README, 'OpenCV and the peer trackers')"
            )
        self.name = name
        self._factory = factory
        self._box: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)

    def init(self, frame: NDArray[np.uint8], box: tuple[float, float, float, float]) -> None:
        self._tracker = self._factory()
        self._box = tuple(float(v) for v in box)  # type: ignore[assignment]
        x, y, w, h = self._box
        # OpenCV wants integer boxes; MOSSE/legacy accept floats, the new API needs ints
        self._tracker.init(
            frame, (int(round(x)), int(round(y)), max(int(round(w)), 1), max(int(round(h)), 1))
        )  # type: ignore[attr-defined]

    def update(self, frame: NDArray[np.uint8]) -> TrackResult:
        ok, box = self._tracker.update(frame)  # type: ignore[attr-defined]
        if ok and box[2] > 0 and box[3] > 0:
            self._box = tuple(float(v) for v in box)  # type: ignore[assignment]
        return TrackResult(self._box, 1.0 if ok else 0.0, not ok, self._box)

    def reset(self) -> None:
        self._box = (0.0, 0.0, 0.0, 0.0)
