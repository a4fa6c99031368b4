"""Tracker names used on the command line and in benchmark definitions.

* ``tosd:<config>``: our tracker with a configuration from ``configs/`` (``tosd:fusion``,
  ``tosd:shape``, ``tosd:color``) or a TOML path (``tosd:path/to/mine.toml``);
* ``cv:<name>``: an OpenCV peer from :mod:`tosd_track.peers.opencv`, installed from the
  repository folder ``trackers/`` (``cv:CSRT``, ``cv:KCF``, ``cv:MOSSE``, ``cv:MedianFlow``
  from the contrib build, ``cv:MIL`` from the base build), or one of OpenCV's learned trackers
  (``cv:Nano``, ``cv:Vit``, ``cv:DaSiamRPN``: :mod:`tosd_track.peers.learned`, whose model
  files come from ``models``);
* ``py:<package.module>:<factory>``: a user's tracker (:mod:`tosd_track.peers.plugins`), the
  module looked for in ``paths`` (default: the current folder) and then ``sys.path``;
* the name of an entry point in the group ``tosd_track.trackers`` of an installed package
  (``"acme:fast" = "acme.trackers:make"`` is ``acme:fast``), found without importing it; one
  whose name starts with a built-in prefix (``tosd:``, ``cv:``, ``py:``) is refused.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .errors import ConfigError
from .tracker.config import available_configs, load_config

__all__ = [
    "ENTRY_POINT_GROUP",
    "entry_point_names",
    "known_trackers",
    "listed_entry_point_names",
    "make_tracker",
    "validate_tracker_name",
]

#: the entry-point group whose names are trackers
ENTRY_POINT_GROUP = "tosd_track.trackers"
_PREFIXES = ("tosd", "cv", "py")
_TARGET = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*:[A-Za-z_]\w*(\.[A-Za-z_]\w*)*$")


def _entry_points() -> dict[str, Any]:
    """The group's entry points by name (importlib.metadata reads the installed packages'
    metadata only: no plugin is imported)."""
    from importlib.metadata import entry_points

    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def _clashes(name: str) -> bool:
    return name.partition(":")[0] in _PREFIXES


def entry_point_names() -> list[str]:
    """The trackers installed packages declare (sorted), those with a built-in prefix left out."""
    return sorted(n for n in _entry_points() if not _clashes(n))


def listed_entry_point_names() -> list[str]:
    """:func:`entry_point_names` as ``--help`` lists them: read from the ``entry_points.txt`` of
    the ``*.dist-info`` and ``*.egg-info`` folders on ``sys.path``, without importlib.metadata
    (whose import alone costs ``--help`` a tenth of a second)."""
    import sys

    names: set[str] = set()
    for folder in sys.path:
        try:
            entries = [e for e in os.scandir(folder or ".") if e.name.endswith(_INFO)]
        except OSError:
            continue
        for entry in entries:
            try:
                text = Path(entry.path, "entry_points.txt").read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError):
                continue
            names.update(_group_names(text))
    return sorted(n for n in names if not _clashes(n))


_INFO = (".dist-info", ".egg-info")


def _group_names(text: str) -> list[str]:
    """The names in the ``[tosd_track.trackers]`` section of an ``entry_points.txt``."""
    found, inside = [], False
    for raw in text.splitlines():
        line = raw.strip()
        if line.startswith("["):
            inside = line == f"[{ENTRY_POINT_GROUP}]"
        elif inside and "=" in line and not line.startswith(("#", ";")):
            found.append(line.partition("=")[0].strip())
    return found


def known_trackers() -> list[str]:
    """Every tracker name that needs no argument: ``tosd:`` configs, ``cv:`` peers, then the
    installed entry points (``py:module:factory`` names come on top)."""
    from .peers.learned import LEARNED_TRACKERS
    from .peers.opencv import OPENCV_TRACKERS

    cv = [*OPENCV_TRACKERS, *LEARNED_TRACKERS]
    return [
        *(f"tosd:{c}" for c in available_configs()),
        *(f"cv:{n}" for n in cv),
        *entry_point_names(),
    ]


def _unknown(name: str) -> ConfigError:
    return ConfigError(
        f"unknown tracker {name!r}; known: {', '.join(known_trackers())}, or "
        "py:package.module:factory"
    )


def _split(name: str) -> tuple[str, str]:
    """``(kind, argument)``: kind ``tosd``, ``cv``, ``py`` or ``entry`` (the name itself)."""
    eps = _entry_points()
    if name in eps:
        if _clashes(name):
            dist = getattr(eps[name], "dist", None)
            by = f" (package {dist.name})" if dist is not None else ""
            raise ConfigError(
                f"entry point {name!r} of group {ENTRY_POINT_GROUP}{by} clashes with the "
                f"built-in prefix '{name.partition(':')[0]}:'; the package must rename it"
            )
        return "entry", name
    kind, sep, arg = name.partition(":")
    if not sep or not arg or kind not in _PREFIXES:
        raise _unknown(name)
    return kind, arg


def validate_tracker_name(name: str, models: str | Path | None = None) -> str:
    """Check a tracker name once, at the edge: a ``tosd:`` config is loaded, a learned ``cv:``
    peer's model files are found and loaded (``models``: the ``--models`` folder), a ``py:``
    name must read ``package.module:factory``; returns the name unchanged. A plugin is imported
    only when made (:func:`make_tracker`)."""
    kind, arg = _split(name)
    if kind == "tosd":
        if not Path(arg).suffix and arg not in available_configs():
            raise _unknown(name)
        try:
            load_config(arg)
        except ConfigError as exc:
            raise ConfigError(f"tracker {name!r}: {exc}") from None
    elif kind == "cv":
        from .peers.learned import LEARNED_TRACKERS, check_models
        from .peers.opencv import OPENCV_TRACKERS

        proper = {n.lower(): n for n in (*OPENCV_TRACKERS, *LEARNED_TRACKERS)}.get(arg.lower())
        if proper is None:
            raise _unknown(name)
        if proper in LEARNED_TRACKERS:
            check_models(proper, models)
    elif kind == "py" and not _TARGET.match(arg):
        raise ConfigError(f"tracker {name!r}: expected py:package.module:factory")
    return name


def make_tracker(
    name: str, models: str | Path | None = None, paths: Sequence[str] | None = None
) -> Any:
    """A fresh tracker for a registry name; ``models``: the learned peers' model folder (None:
    ``$TOSD_TRACK_MODELS``, then the user config file); ``paths``: folders a ``py:`` module is
    looked for in first (None: the current folder, as ``python -m`` does)."""
    kind, arg = _split(name)
    if kind == "tosd":
        from .tracker.tosd_tracker import Tracker

        return Tracker(arg)
    if kind == "cv":
        from .peers.learned import LEARNED_TRACKERS, LearnedTracker
        from .peers.opencv import OPENCV_TRACKERS, OpenCVTracker

        proper = {n.lower(): n for n in (*OPENCV_TRACKERS, *LEARNED_TRACKERS)}.get(arg.lower(), arg)
        if proper in LEARNED_TRACKERS:
            return LearnedTracker(proper, models)
        return OpenCVTracker(proper)
    from .peers.plugins import PluginTracker, load_factory

    if kind == "py":
        validate_tracker_name(name)
        return PluginTracker(name, load_factory(name, arg, paths or (os.getcwd(),)))
    ep = _entry_points()[arg]
    try:
        factory = ep.load()
    except Exception as exc:  # a plugin's own import error, whatever it is, is one line
        text = " ".join(str(exc).split())
        raise ConfigError(
            f"tracker {name!r}: its entry point {ep.value} failed to load "
            f"({type(exc).__name__}: {text})"
        ) from None
    if not callable(factory):
        raise ConfigError(f"tracker {name!r}: its entry point {ep.value} is not callable")
    return PluginTracker(name, factory)
