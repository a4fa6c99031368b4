"""Tracker names used on the command line and in benchmark definitions.

* ``tosd:<config>``: our tracker with a configuration from ``configs/`` (``tosd:fusion``,
  ``tosd:shape``, ``tosd:color``) or a TOML path (``tosd:path/to/mine.toml``);
* ``cv:<name>``: an OpenCV peer from :mod:`tosd_track.peers.opencv`, installed from the
  repository folder ``trackers/`` (``cv:CSRT``, ``cv:KCF``, ``cv:MOSSE``, ``cv:MedianFlow``
  from the contrib build, ``cv:MIL`` from the base build).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .errors import ConfigError
from .tracker.config import available_configs, load_config

__all__ = ["known_trackers", "make_tracker", "validate_tracker_name"]


def known_trackers() -> list[str]:
    from .peers.opencv import OPENCV_TRACKERS

    return [f"tosd:{c}" for c in available_configs()] + [f"cv:{n}" for n in OPENCV_TRACKERS]


def _split(name: str) -> tuple[str, str]:
    kind, sep, arg = name.partition(":")
    if not sep or not arg or kind not in ("tosd", "cv"):
        raise ConfigError(f"unknown tracker {name!r}; known: {', '.join(known_trackers())}")
    return kind, arg


def validate_tracker_name(name: str) -> str:
    """Check a tracker name (and load its config) once, at the edge; returns it unchanged."""
    kind, arg = _split(name)
    if kind == "tosd":
        if not Path(arg).suffix and arg not in available_configs():
            raise ConfigError(f"unknown tracker {name!r}; known: {', '.join(known_trackers())}")
        try:
            load_config(arg)
        except ConfigError as exc:
            raise ConfigError(f"tracker {name!r}: {exc}") from None
    else:
        from .peers.opencv import OPENCV_TRACKERS

        if arg.lower() not in {n.lower() for n in OPENCV_TRACKERS}:
            raise ConfigError(f"unknown tracker {name!r}; known: {', '.join(known_trackers())}")
    return name


def make_tracker(name: str) -> Any:
    """A fresh tracker for a registry name."""
    kind, arg = _split(name)
    if kind == "tosd":
        from .tracker.tosd_tracker import Tracker

        return Tracker(arg)
    from .peers.opencv import OPENCV_TRACKERS, OpenCVTracker

    proper = {n.lower(): n for n in OPENCV_TRACKERS}.get(arg.lower(), arg)
    return OpenCVTracker(proper)
