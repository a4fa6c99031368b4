"""Peer trackers behind the same interface as ours (``init(frame, box)``, ``update(frame)``)."""

from .opencv import OPENCV_TRACKERS, OpenCVTracker

__all__ = ["OPENCV_TRACKERS", "OpenCVTracker"]
