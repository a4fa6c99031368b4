"""Peer trackers behind the same interface as ours (``init(frame, box)``, ``update(frame)``):
OpenCV's classical ones (:mod:`.opencv`), its learned ones with their model files
(:mod:`.learned`) and a user's own (:mod:`.plugins`), the last two imported only when used.

Installed as ``tosd_track.peers`` (pyproject.toml's ``package-dir``): PyPI's unrelated
``trackers`` owns the top-level name.
"""

from .opencv import OPENCV_TRACKERS, OpenCVTracker

__all__ = ["OPENCV_TRACKERS", "OpenCVTracker"]
