"""An OpenCV-style face on :class:`~tosd_track.tracker.tosd_tracker.Tracker`, for code written against
``cv2.TrackerCSRT`` and its kin.

OpenCV 4.x::

    tracker = cv2.TrackerCSRT.create()
    tracker.init(frame, (x, y, w, h))
    ok, (x, y, w, h) = tracker.update(frame)

tosd-track, the same three lines::

    tracker = tosd_track.TrackerCV.create()          # or TrackerCV.create("color"), ...
    tracker.init(frame, (x, y, w, h))
    ok, (x, y, w, h) = tracker.update(frame)

As in OpenCV 4.x, the box that ``update`` returns is a tuple of four ints (rounded to the nearest
pixel) and ``ok`` is False when the target is lost (the box is then the motion model's
prediction, where OpenCV leaves it undefined). The full result (float box, score, mask) of the
last ``update`` is :attr:`TrackerCV.last_result`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..tracker.config import TrackerConfig
from ..tracker.tosd_tracker import Tracker, TrackResult

__all__ = ["TrackerCV"]


class TrackerCV:
    """:class:`~tosd_track.tracker.tosd_tracker.Tracker` behind OpenCV's ``init`` / ``update`` calls.

    Args:
        config: a configuration name (``"fusion"``, ``"shape"``, ``"color"``), a TOML path or a
            :class:`~tosd_track.tracker.config.TrackerConfig`.
        tracker: instead, any registry name (:mod:`tosd_track.registry`: ``"cv:Nano"``,
            ``"py:package.module:factory"``...); ``models``: the learned peers' model folder.
    """

    def __init__(
        self,
        config: str | Path | TrackerConfig = "fusion",
        tracker: str | None = None,
        models: str | Path | None = None,
    ) -> None:
        if tracker is None:
            self.tracker: Any = Tracker(config)
        else:
            from ..registry import make_tracker, validate_tracker_name

            self.tracker = make_tracker(validate_tracker_name(tracker, models), models)
        #: the :class:`~tosd_track.tracker.tosd_tracker.TrackResult` of the last :meth:`update`
        self.last_result: TrackResult | None = None

    @classmethod
    def create(
        cls,
        config: str | Path | TrackerConfig = "fusion",
        tracker: str | None = None,
        models: str | Path | None = None,
    ) -> TrackerCV:
        """A new tracker, as ``cv2.TrackerCSRT.create()`` makes one."""
        return cls(config, tracker, models)

    def init(
        self,
        frame: NDArray[np.generic],
        box: tuple[float, float, float, float] | NDArray[np.floating],
    ) -> None:
        """Start tracking the object in ``box`` (``x, y, w, h`` pixels, ints or floats)."""
        self.last_result = None
        self.tracker.init(frame, box)

    def update(self, frame: NDArray[np.generic]) -> tuple[bool, tuple[int, int, int, int]]:
        """``(ok, (x, y, w, h))``: ok is False when the target is lost; the box in ints."""
        res = self.tracker.update(frame)
        self.last_result = res
        x, y, w, h = (int(round(v)) for v in res.box)
        return (not res.lost, (x, y, w, h))
