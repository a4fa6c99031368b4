"""Peer trackers behind the same interface as ours (``init(frame, box)``, ``update(frame)``).

Installed as ``tosd_track.peers`` (pyproject.toml's ``package-dir``): PyPI's unrelated
``trackers`` owns the top-level name.
"""

from .opencv import OPENCV_TRACKERS, OpenCVTracker

__all__ = ["OPENCV_TRACKERS", "OpenCVTracker"]
