"""A user's own tracker behind our interface: ``py:package.module:factory`` names, and the
``tosd_track.trackers`` entry points of installed packages.

The factory is a callable taking no argument that returns an object with ``init(frame, box)``
(``frame`` a H x W x 3 uint8 BGR image, ``box`` a tuple of four floats ``x, y, w, h`` in 0-based
pixels) and ``update(frame)``, which returns one of:

* a box: four numbers ``(x, y, w, h)`` (a tuple, a list or an array): score 1, never lost;
* ``(ok, box)`` as OpenCV's trackers do: ``ok`` False means lost (score 0, and the box is the
  last good one, as for the OpenCV peers);
* an object with a ``box`` attribute, and optionally ``score`` (default 1), ``lost`` (default
  False), ``mask`` and ``mask_offset`` (as :class:`~tosd_track.tracker.tosd_tracker.TrackResult`).

A box with a NaN or infinite value, a width or height that is not positive, or not four numbers
is a one-line :class:`BoxError` naming the tracker and the frame.
"""

from __future__ import annotations

import importlib
import math
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tosd_track.errors import BoxError, ConfigError
from tosd_track.tracker.tosd_tracker import TrackResult

__all__ = ["PluginTracker", "load_factory"]

Box = tuple[float, float, float, float]


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def load_factory(name: str, target: str, paths: Sequence[str] = ()) -> Callable[[], Any]:
    """The callable ``module:attr`` names (``paths`` put in front of ``sys.path`` first); a
    one-line :class:`ConfigError` naming tracker ``name`` where it does not import."""
    module, sep, attr = target.partition(":")
    if not sep or not module or not attr:
        raise ConfigError(f"tracker {name!r}: expected py:package.module:factory, got {target!r}")
    for p in reversed(paths):
        if p not in sys.path:
            sys.path.insert(0, p)
    try:
        obj: Any = importlib.import_module(module)
        for part in attr.split("."):
            obj = getattr(obj, part)
    except Exception as exc:  # a plugin's own import error, whatever it is, is one line
        raise ConfigError(f"tracker {name!r}: cannot load {target} ({_one_line(exc)})") from None
    if not callable(obj):
        raise ConfigError(f"tracker {name!r}: {target} is not callable")
    return obj


def _box(name: str, value: Any, frame: int) -> Box:
    """Four finite numbers with a positive width and height, else a one-line BoxError."""
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.size != 4 or np.ndim(value) != 1:
        raise BoxError(
            f"tracker {name!r}, frame {frame}: update returned {value!r}; expected a box "
            "(x, y, w, h), (ok, box) or an object with a box"
        )
    x, y, w, h = (float(v) for v in arr)
    if not all(math.isfinite(v) for v in (x, y, w, h)):
        raise BoxError(f"tracker {name!r}, frame {frame}: box {x, y, w, h} is not finite")
    if not (w > 0 and h > 0):
        raise BoxError(
            f"tracker {name!r}, frame {frame}: box {x, y, w, h} has a width or height <= 0"
        )
    return x, y, w, h


class PluginTracker:
    """A user's tracker object (made by its factory) as our trackers are: ``update`` returns a
    :class:`TrackResult` (see the module doc for what the object's ``update`` may return)."""

    def __init__(self, name: str, factory: Callable[[], Any]) -> None:
        self.name = name
        try:
            self.inner = factory()
        except Exception as exc:
            raise ConfigError(f"tracker {name!r}: its factory raised {_one_line(exc)}") from None
        for method in ("init", "update"):
            if not callable(getattr(self.inner, method, None)):
                raise ConfigError(
                    f"tracker {name!r}: the object its factory made "
                    f"({type(self.inner).__name__}) has no {method}() method"
                )
        self._box: Box = (0.0, 0.0, 0.0, 0.0)
        self._frame = 0

    def init(self, frame: NDArray[np.uint8], box: Sequence[float] | NDArray[np.floating]) -> None:
        """Start tracking ``box`` (``x, y, w, h`` pixels) on ``frame``."""
        self._box = tuple(float(v) for v in box)  # type: ignore[assignment]
        self._frame = 0
        self.inner.init(frame, self._box)

    def update(self, frame: NDArray[np.uint8]) -> TrackResult:
        """The object's answer for the next frame, checked."""
        self._frame += 1
        out = self.inner.update(frame)
        if hasattr(out, "box"):
            box = _box(self.name, out.box, self._frame)
            score = float(getattr(out, "score", 1.0))
            if not math.isfinite(score):
                raise BoxError(f"tracker {self.name!r}, frame {self._frame}: score {score}")
            lost = bool(getattr(out, "lost", False))
            mask = getattr(out, "mask", None)
            offset = tuple(int(v) for v in getattr(out, "mask_offset", (0, 0)))
            mask = None if mask is None else np.asarray(mask, dtype=bool)
            self._box = box
            return TrackResult(box, score, lost, box, mask, offset)  # type: ignore[arg-type]
        if (
            isinstance(out, tuple)
            and len(out) == 2
            and isinstance(out[0], bool | np.bool_)
            and np.ndim(out[1]) == 1
        ):
            ok = bool(out[0])
            if ok:
                self._box = _box(self.name, out[1], self._frame)
            return TrackResult(self._box, 1.0 if ok else 0.0, not ok, self._box)
        self._box = _box(self.name, out, self._frame)
        return TrackResult(self._box, 1.0, False, self._box)
