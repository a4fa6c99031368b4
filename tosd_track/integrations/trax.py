"""TraX server: the official VOT toolkit runs our tracker through it.

    python -m tosd_track.integrations.trax        # or: tosd-track trax --config fusion

The configuration comes from ``--config`` or the ``TOSD_TRACK_CONFIG`` environment variable
(default ``fusion``); ``--tracker NAME`` (or ``TOSD_TRACK_TRACKER``) serves any registry name
instead (``cv:Nano --models DIR``, ``py:package.module:factory``, an entry point's name). The server accepts rectangles, polygons and masks (a polygon or a mask is
converted to its bounding rectangle as the VOT toolkit converts regions for rectangle trackers,
so a mask-initialised session starts from the box a rectangle-only one would)
and image paths. A client that initialises with a mask (vot-toolkit 0.7.4 on mask ground truth,
VOT2020 and later: libtrax sends the region in its own type when the server lists it) is answered
with the tracker's mask of each frame, and with its box as a rectangle where it has none (as
our multistart runner's ``output="mask"`` records runs); any other client is answered with rectangles. Each
answer carries the match score as the ``confidence`` property.

A session that goes wrong (a region or image type that was not offered, a box outside the image,
an unreadable frame, a broken protocol, a client that goes away) ends with a TraX quit message
that gives the reason, one line on stderr and exit status 2. A client that keeps the server
waiting longer than ``--timeout`` seconds (``TOSD_TRACK_TRAX_TIMEOUT``, default 60) for its next
message ends the server the same way.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from ..datasets.sequence import read_image
from ..errors import BoxError, ConfigError, FrameError, TosdError
from ..tracker.config import TrackerConfig
from ..tracker.geometry import Box
from ..tracker.tosd_tracker import Tracker, TrackResult

__all__ = ["DEFAULT_TIMEOUT", "TraxError", "main", "mask_box", "result_mask", "serve"]

DEFAULT_TIMEOUT = 60.0
TIMEOUT_ENV = "TOSD_TRACK_TRAX_TIMEOUT"


class TraxError(TosdError):
    """The TraX client broke the protocol, went away, or kept the server waiting too long."""


def mask_box(mask: np.ndarray, offset: tuple[int, int] = (0, 0)) -> Box:
    """A mask's box as vot-toolkit 0.7.4 gives it to a rectangle tracker (``Mask.convert``): the
    first set column and row plus ``offset``, and the last minus the first (a box one pixel
    narrower and lower than the set pixels, as for the toolkit's polygons). A mask with no set
    pixel raises :class:`BoxError`."""
    ys, xs = np.nonzero(np.asarray(mask))
    if xs.size == 0:
        raise BoxError("the mask region holds no pixel of the target")
    x0, y0 = int(xs.min()) + offset[0], int(ys.min()) + offset[1]
    return float(x0), float(y0), float(xs.max() - xs.min()), float(ys.max() - ys.min())


def result_mask(
    res: TrackResult, shape: tuple[int, int]
) -> tuple[np.ndarray, tuple[int, int]] | None:
    """The tracker's mask of a frame cut to the frame (a ``shape`` ``(H, W)`` one) and to its set
    pixels, as ``uint8`` with its top-left corner; None when it has no pixel in the frame."""
    if res.mask is None or not res.mask.any():
        return None
    full = res.full_mask(shape)
    ys, xs = np.nonzero(full)
    if xs.size == 0:
        return None
    x0, y0 = int(xs.min()), int(ys.min())
    crop = full[y0 : int(ys.max()) + 1, x0 : int(xs.max()) + 1]
    return np.ascontiguousarray(crop, dtype=np.uint8), (x0, y0)


def _box(region: Any) -> Box:
    import trax

    if region.type == trax.Region.RECTANGLE:
        x, y, w, h = region.bounds()
        return float(x), float(y), float(w), float(h)
    if region.type == trax.Region.POLYGON:
        pts = np.array(list(region), dtype=np.float64)
        x0, y0 = pts.min(axis=0)
        x1, y1 = pts.max(axis=0)
        return float(x0), float(y0), float(x1 - x0), float(y1 - y0)
    if region.type == trax.Region.MASK:
        return mask_box(region.array(), region.offset())
    raise BoxError(f"unsupported region type {region.type!r} (expected rectangle, polygon or mask)")


def _region(trax: Any, res: TrackResult, shape: tuple[int, int], as_mask: bool) -> Any:
    """The TraX region that answers a frame: the tracker's mask when the client initialised with a
    mask and the tracker has one for the frame, else its box as a rectangle."""
    if as_mask:
        mask = result_mask(res, shape)
        if mask is not None:
            return trax.Mask.create(mask[0], x=mask[1][0], y=mask[1][1])
    return trax.Rectangle.create(*res.box)


def _frame(images: dict[Any, Any]) -> np.ndarray:
    import trax

    image = images.get(trax.ImageChannel.COLOR)
    kind = None if image is None else image.type
    kind = kind() if callable(kind) else kind  # a method on vot-trax's FileImage, else a property
    if image is None or kind != trax.Image.PATH:
        raise FrameError(f"unsupported image type {kind!r} (expected a color image path)")
    path = Path(str(image.path()))
    if not path.is_file():  # said here: OpenCV would add a warning line of its own
        raise FrameError(f"{path}: image file not found")
    return read_image(path)


def _timeout(seconds: float | None) -> float:
    """The wait limit: the argument, else the environment variable, else the default."""
    raw: object = seconds
    if raw is None:
        raw = os.environ.get(TIMEOUT_ENV, DEFAULT_TIMEOUT)
    try:
        value = float(raw)  # type: ignore[arg-type]
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        where = f"{TIMEOUT_ENV}={raw!r}" if seconds is None else f"--timeout {raw!r}"
        raise ConfigError(f"{where}: the TraX timeout must be a positive number of seconds")
    return value


class _Watchdog:
    """Ends the process when the client keeps the server waiting too long.

    vot-trax's ``Server`` takes no timeout and waits for the client inside its C library, where no
    Python exception reaches it; a thread that watches the clock and exits the process is the one
    way to bound that wait. Nothing is sent to the client then: it is not reading, and a write
    could block the exit.
    """

    def __init__(self, seconds: float) -> None:
        self.seconds = seconds
        self._cond = threading.Condition()
        self._what: str | None = None
        self._deadline = 0.0
        threading.Thread(target=self._watch, name="trax-watchdog", daemon=True).start()

    @contextmanager
    def waiting(self, what: str) -> Iterator[None]:
        """Bound the block's time talking to the client."""
        with self._cond:
            self._what, self._deadline = what, time.monotonic() + self.seconds
            self._cond.notify()
        try:
            yield
        finally:
            with self._cond:
                self._what = None

    def _watch(self) -> None:
        with self._cond:
            while True:
                left = self._deadline - time.monotonic()
                if self._what is None or left > 0:
                    self._cond.wait(None if self._what is None else left)
                    continue
                print(
                    f"tosd-track: error: TraX client silent for {self.seconds:g} s ({self._what})",
                    file=sys.stderr,
                    flush=True,
                )
                os._exit(2)


def _client_error(exc: Exception) -> TraxError:
    """The one-line reason for a failed wait, without vot-trax's prefix."""
    reason = str(exc).removeprefix("Exception when waiting for command: ").strip()
    if reason in ("", "Unknown"):  # what libtrax says at the end of the input stream
        return TraxError("the TraX client closed the connection without a quit message")
    return TraxError(f"the TraX client broke the protocol: {reason}")


def _session(trax: Any, server: Any, tracker: Any, watchdog: _Watchdog) -> None:
    """Answer requests until the client quits; a bad request raises a TosdError."""
    as_mask = False
    while True:
        with watchdog.waiting("waiting for a request"):
            try:
                request = server.wait()
            except trax.TraxException as exc:
                raise _client_error(exc) from None
        if request.type == trax.TraxStatus.QUIT:
            return
        frame = _frame(request.image)
        if request.type == trax.TraxStatus.INITIALIZE:
            if not request.objects:
                raise BoxError("the TraX initialize request holds no region")
            region = request.objects[0][0]
            as_mask = region.type == trax.Region.MASK
            box = _box(region)
            tracker.init(frame, box)
            res = TrackResult(box, 1.0, False, box)
        else:
            res = tracker.update(frame)
        answer = _region(trax, res, frame.shape[:2], as_mask)
        with watchdog.waiting("sending the state"):
            try:
                server.status([(answer, {"confidence": float(res.score)})])
            except trax.TraxException as exc:
                raise TraxError(f"cannot answer the TraX client: {exc}") from None


def serve(
    config: str | TrackerConfig = "fusion",
    timeout: float | None = None,
    tracker: str | None = None,
    models: str | Path | None = None,
) -> None:
    """Serve one TraX session until the client quits; a failed session raises a TosdError.

    ``timeout`` bounds each wait for the client (seconds; default ``TOSD_TRACK_TRAX_TIMEOUT`` or
    60); past it the process prints one line and exits with status 2. ``tracker``: serve a
    registry name (:mod:`tosd_track.registry`; ``models``: the learned peers' model folder)
    instead of our tracker with ``config``; it is made, and checked, before the session starts.
    """
    try:
        import trax
    except ImportError:
        raise ConfigError(
            "the TraX server needs the vot-trax package: pip install 'tosd-track[vot]'"
        ) from None
    import cv2

    seconds = _timeout(timeout)
    if tracker is None:
        made: Any = Tracker(config)
    else:
        from ..registry import make_tracker, validate_tracker_name

        made = make_tracker(validate_tracker_name(tracker, models), models)
    # stderr carries the one line that says why a session ended; OpenCV's own notes stay out
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
    watchdog = _Watchdog(seconds)
    with watchdog.waiting("starting the session"):
        try:
            # not as a context manager: vot-trax's ``__exit__`` prints a traceback and quits a
            # second time, and its ``quit`` drops the handle, so that second quit fails
            server = trax.Server(
                [trax.Region.RECTANGLE, trax.Region.POLYGON, trax.Region.MASK],
                [trax.Image.PATH],
                ["color"],
                tracker_name="tosd-track",
                tracker_family="TOSD",
            )
        except trax.TraxException as exc:
            raise TraxError(f"cannot start the TraX session: {exc}") from None
    reason: str | None = None
    try:
        _session(trax, server, made, watchdog)
    except BaseException as exc:  # the client hears why before the error goes on
        reason = str(exc) or type(exc).__name__
        raise
    finally:
        with watchdog.waiting("ending the session"):
            try:
                server.quit(reason=reason)  # exactly once
            except trax.TraxException:
                pass  # the client has gone: nobody to tell


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m tosd_track.integrations.trax [--config NAME | --tracker NAME] [--models DIR]
    [--timeout S]`` (``--tracker`` defaults to ``$TOSD_TRACK_TRACKER``)."""
    ap = argparse.ArgumentParser(prog="python -m tosd_track.integrations.trax")
    ap.add_argument("--config", default=os.environ.get("TOSD_TRACK_CONFIG", "fusion"))
    ap.add_argument("--tracker", default=os.environ.get("TOSD_TRACK_TRACKER") or None)
    ap.add_argument("--models", help="the learned OpenCV peers' model folder")
    ap.add_argument("--timeout", type=float, help=f"seconds to wait for the client ({TIMEOUT_ENV})")
    args = ap.parse_args(argv)
    try:
        serve(args.config, timeout=args.timeout, tracker=args.tracker, models=args.models)
    except TosdError as exc:
        print(f"tosd-track: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
