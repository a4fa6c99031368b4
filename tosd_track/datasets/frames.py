"""Frame sources for tracking arbitrary input: a video file, a folder of images, a camera or a
stream.

Frames are decoded one at a time, so memory stays bounded whatever the length of the input.

:func:`open_frames` takes

* a folder of images (or a sequence folder's ``img/`` or ``color/``);
* a video file (any container OpenCV reads);
* a camera index: an all-digit input that is not an existing path (``0``: the first camera);
* a URL that OpenCV's FFmpeg back end opens: ``http://``, ``https://``, ``rtsp://``, ``rtmp://``,
  ``udp://``, ``tcp://`` or ``file://``. The URL is kept verbatim (messages name it as given).

A camera and a network stream are *live*: they are read once, their length is unknown, and
there is no first ground-truth box (``tosd-track track`` needs ``--box``).

A video that ends before the frame count its container claims (a truncated file, locally or
over HTTP) is read to where it ends, with a warning naming both counts.
"""

from __future__ import annotations

import contextlib
import math
import re
import warnings
from collections.abc import Iterator
from pathlib import Path, PurePosixPath
from urllib.parse import unquote, urlsplit

import cv2
import numpy as np
from numpy.typing import NDArray

from ..errors import FrameError
from .sequence import IMAGE_SUFFIXES, read_image

__all__ = [
    "STREAM_SCHEMES",
    "FolderSource",
    "VideoSource",
    "file_url_path",
    "is_live",
    "open_frames",
    "quiet_opencv",
    "source_name",
]

#: URL schemes passed to OpenCV's FFmpeg back end as they are (``file`` is not live).
STREAM_SCHEMES = ("http", "https", "rtsp", "rtsps", "rtmp", "udp", "tcp", "file")
_URL = re.compile(r"^([A-Za-z][A-Za-z0-9+.-]*)://")
_TIMEOUT_MS = 10_000  # to open a stream, and to wait for each of its frames
#: containers that keep their index (``moov``) at the end unless written with ``+faststart``
_INDEXED = (".mp4", ".m4v", ".mov", ".3gp")
_INDEX_HINT = (
    " (an MP4 over HTTP needs its index at the start, e.g. `ffmpeg -i IN -c copy -movflags "
    "+faststart OUT`, or a server that answers range requests)"
)


def _scheme(source: str) -> str | None:
    m = _URL.match(source)
    return m.group(1).lower() if m and m.group(1).lower() in STREAM_SCHEMES else None


def _camera(source: str | Path | int) -> int | None:
    if isinstance(source, int):
        return source
    if isinstance(source, str) and source.isdigit() and not Path(source).exists():
        return int(source)
    return None


def is_live(source: str | Path | int) -> bool:
    """True for a camera index or a network stream (not a file, a folder or a ``file://`` URL)."""
    if _camera(source) is not None:
        return True
    return isinstance(source, str) and _scheme(source) not in (None, "file")


def source_name(source: str | Path | int) -> str:
    """A file-name-safe name for the outputs of ``source``: the file's or folder's name, the last
    part of a URL's path (``stream`` without one), ``camera0`` for camera 0."""
    cam = _camera(source)
    if cam is not None:
        return f"camera{cam}"
    if isinstance(source, str) and _scheme(source):
        parts = urlsplit(source)
        name = PurePosixPath(unquote(parts.path)).stem or parts.hostname or ""
    else:
        assert not isinstance(source, int)
        p = Path(source)
        name = p.stem if p.is_file() else p.name
    name = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._")
    return name or "stream"


def file_url_path(source: str) -> Path | None:
    """The local path of a ``file://`` URL (None for any other URL)."""
    parts = urlsplit(source)
    if parts.scheme.lower() != "file" or parts.netloc not in ("", "localhost"):
        return None
    return Path(unquote(parts.path))


@contextlib.contextmanager
def quiet_opencv() -> Iterator[None]:
    """OpenCV's own log lines (its camera and stream back ends', its DNN module's) kept out of
    stderr, beside which we raise one-line errors."""
    level = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
    try:
        yield
    finally:
        cv2.utils.logging.setLogLevel(level)


class VideoSource:
    """Frames of a video file, a camera or a stream, decoded with OpenCV.

    Attributes:
        label: the source as messages name it (a path, the URL verbatim, ``camera 0``).
        live: a camera or a network stream: read once (the capture opened here is kept for it),
            length unknown.
        total: the number of frames where the container says (files), else None.
        claimed: the number of frames the container claims, streams included (None where it
            does not say); fewer decoded frames give a warning.
        size: ``(width, height)`` of the first frame.
        fps: the source's frame rate (30 where it does not say).
    """

    def __init__(self, source: str | Path | int) -> None:
        cam = _camera(source)
        self.source: str | Path | int = source
        self.live = is_live(source)
        self._held: tuple[cv2.VideoCapture, NDArray[np.uint8]] | None = None
        if cam is not None:
            self.label = f"camera {cam}"
        elif isinstance(source, str) and _scheme(source):
            self.label = source  # verbatim: Path() would fold the '//' of a URL
            local = file_url_path(source)
            if local is not None and not local.is_file():
                raise FrameError(f"{self.label}: video file not found")
        else:
            assert not isinstance(source, int)
            self.path = Path(source)
            self.label = str(self.path)
            if not self.path.is_file():
                raise FrameError(f"{self.path}: video file not found")
        cap = self._open()
        ok = cap.isOpened()
        frame = cap.read()[1] if ok else None
        if frame is None:
            cap.release()
            if not ok and cam is not None:
                raise FrameError(f"{self.label}: cannot open the camera")
            hint = _INDEX_HINT if self._over_http() else ""
            if not ok and self.live:
                raise FrameError(f"{self.label}: cannot open the stream{hint}")
            raise FrameError(f"{self.label}: cannot decode video{hint}")
        self.size = (int(frame.shape[1]), int(frame.shape[0]))
        fps = float(cap.get(cv2.CAP_PROP_FPS))
        self.fps = fps if math.isfinite(fps) and 0 < fps <= 1000 else 30.0
        count = float(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        n = int(count) if math.isfinite(count) and 0 < count < 1 << 40 else 0
        self.claimed = n or None
        self.total = n if n > 0 and not self.live else None
        if self.live:
            self._held = (cap, np.asarray(frame, dtype=np.uint8))
        else:
            cap.release()

    def _open(self) -> cv2.VideoCapture:
        with quiet_opencv():
            cam = _camera(self.source)
            if cam is not None:
                return cv2.VideoCapture(cam)
            if isinstance(self.source, str) and _scheme(self.source):
                params = [
                    cv2.CAP_PROP_OPEN_TIMEOUT_MSEC,
                    _TIMEOUT_MS,
                    cv2.CAP_PROP_READ_TIMEOUT_MSEC,
                    _TIMEOUT_MS,
                ]
                return cv2.VideoCapture(self.source, cv2.CAP_FFMPEG, params)
            return cv2.VideoCapture(str(self.path))

    def _over_http(self) -> bool:
        """An HTTP(S) URL of a container that may keep its index at its end."""
        if not isinstance(self.source, str) or _scheme(self.source) not in ("http", "https"):
            return False
        return PurePosixPath(urlsplit(self.source).path).suffix.lower() in _INDEXED

    def __iter__(self) -> Iterator[NDArray[np.uint8]]:
        n = 0
        if self._held is not None:
            (cap, first), self._held = self._held, None
            n += 1
            yield first
        elif self.live:
            raise FrameError(f"{self.label}: a live source can be read only once")
        else:
            cap = self._open()
        try:
            while True:
                ok, frame = cap.read()
                if not ok:
                    break
                n += 1
                yield np.asarray(frame, dtype=np.uint8)
        finally:
            cap.release()
        if self.claimed is not None and n < self.claimed:
            warnings.warn(
                f"{self.label}: only {n} of the {self.claimed} frames its container claims could "
                "be decoded (a truncated or damaged file?); tracked those",
                stacklevel=2,
            )

    def close(self) -> None:
        """Release a live source's capture if it was never read."""
        if self._held is not None:
            self._held[0].release()
            self._held = None


class FolderSource:
    """Images of a folder in name order (natural order for numbered names)."""

    live = False

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.label = str(self.path)
        if not self.path.is_dir():
            raise FrameError(f"{self.path}: folder not found")
        files = [p for p in self.path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES]
        if not files:
            raise FrameError(f"{self.path}: no image files")
        self.files = sorted(
            files, key=lambda p: (len(p.stem), p.stem) if p.stem.isdigit() else (0, p.stem)
        )
        first = read_image(self.files[0])
        self.size = (int(first.shape[1]), int(first.shape[0]))
        self.fps = 30.0
        self.total: int | None = len(self.files)

    def __iter__(self) -> Iterator[NDArray[np.uint8]]:
        for p in self.files:
            yield read_image(p)

    def close(self) -> None:
        pass


def open_frames(source: str | Path | int) -> VideoSource | FolderSource:
    """A frame source for an image folder, a video file, a camera index or a stream URL (see
    the module doc)."""
    if _camera(source) is not None or (isinstance(source, str) and _scheme(source)):
        return VideoSource(source)
    assert not isinstance(source, int)
    p = Path(source)
    if p.is_dir():
        img = p / "img"
        color = p / "color"
        return FolderSource(img if img.is_dir() else color if color.is_dir() else p)
    return VideoSource(p)
