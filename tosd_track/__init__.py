"""tosd-track: single-object tracking with TOSD object descriptors, and an OTB/VOT toolkit.

Conventions: boxes are ``(x, y, w, h)`` float pixels, 0-based, taken as the datasets give them
(see :mod:`tosd_track.regions`); frames are H x W x 3 uint8 BGR as OpenCV reads them.
"""

from .errors import (
    BoxError,
    ConfigError,
    DatasetError,
    FrameError,
    ResultFormatError,
    TosdError,
    TrackerStateError,
)
from .tracker import Tracker, TrackResult

__version__ = "0.1.0"

__all__ = [
    "BoxError",
    "ConfigError",
    "DatasetError",
    "FrameError",
    "ResultFormatError",
    "TosdError",
    "TrackResult",
    "Tracker",
    "TrackerStateError",
    "__version__",
]
