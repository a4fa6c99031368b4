"""A ``got10k.trackers.Tracker`` running our tracker, so got10k's experiments run it unchanged.

    from got10k.experiments import ExperimentOTB
    from tosd_track.integrations.got10k import TOSDGot10k

    ExperimentOTB("path/to/OTB", version=2015).run(TOSDGot10k("fusion"))

got10k 0.1.3 downloads missing datasets from its experiment constructors; with a complete local
copy of OTB-2015 its ``OTB(root, 2015, download=False)`` dataset checks the folders and reads
them without a download (see the README's "Evaluate with the official toolkits").
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..errors import ConfigError
from ..tracker.config import TrackerConfig
from ..tracker.tosd_tracker import Tracker

try:
    from got10k.trackers import Tracker as _Got10kTracker
except ImportError as exc:  # pragma: no cover
    raise ConfigError(
        "the got10k adapter needs the got10k package: pip install 'tosd-track[got10k]'"
    ) from exc

__all__ = ["TOSDGot10k"]


def _to_bgr(image: Any) -> np.ndarray:
    """A PIL image (RGB, as got10k opens frames) as H x W x 3 uint8 BGR."""
    arr = np.asarray(image.convert("RGB") if hasattr(image, "convert") else image, dtype=np.uint8)
    return cv2.cvtColor(arr, cv2.COLOR_RGB2BGR) if arr.ndim == 3 else arr


class TOSDGot10k(_Got10kTracker):
    """got10k tracker interface: ``init(PIL image, box)``, ``update(PIL image) -> box``.

    ``tracker``: any registry name (:mod:`tosd_track.registry`; ``models``: the learned peers'
    model folder) instead of our tracker with ``config``.
    """

    def __init__(
        self,
        config: str | TrackerConfig = "fusion",
        name: str | None = None,
        tracker: str | None = None,
        models: str | Path | None = None,
    ) -> None:
        if tracker is None:
            self._tracker: Any = Tracker(config)
            default = f"TOSD-{self._tracker.config.name}"
        else:
            from ..registry import make_tracker, validate_tracker_name

            self._tracker = make_tracker(validate_tracker_name(tracker, models), models)
            default = tracker.replace(":", "-").replace("/", "_")
        super().__init__(name=name or default, is_deterministic=True)

    def init(self, image: Any, box: Any) -> None:
        self._tracker.init(_to_bgr(image), np.asarray(box, dtype=np.float64))

    def update(self, image: Any) -> np.ndarray:
        return np.array(self._tracker.update(_to_bgr(image)).box, dtype=np.float64)
