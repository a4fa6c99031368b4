"""tosd-track: single-object tracking with TOSD object descriptors, and an OTB/VOT toolkit.

Conventions: boxes are ``(x, y, w, h)`` float pixels, 0-based, taken as the datasets give them
(see :mod:`tosd_track.regions.shapes`); frames are H x W x 3 uint8 BGR as OpenCV reads them.

The tracker classes (:class:`Tracker`, :class:`TrackResult`, :class:`TrackerCV`) are imported
on first use, so that ``import tosd_track`` (and ``tosd-track --help``) does not load OpenCV,
scipy or torch.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .errors import (
    BoxError,
    ConfigError,
    DatasetError,
    FrameError,
    ResultFormatError,
    TosdError,
    TrackerStateError,
)
from .version import __version__

if TYPE_CHECKING:
    from .integrations.opencv import TrackerCV
    from .tracker.tosd_tracker import Tracker, TrackResult


__all__ = [
    "BoxError",
    "ConfigError",
    "DatasetError",
    "FrameError",
    "ResultFormatError",
    "TosdError",
    "TrackResult",
    "Tracker",
    "TrackerCV",
    "TrackerStateError",
    "__version__",
]

_LAZY = {
    "Tracker": "tracker.tosd_tracker",
    "TrackResult": "tracker.tosd_tracker",
    "TrackerCV": "integrations.opencv",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
