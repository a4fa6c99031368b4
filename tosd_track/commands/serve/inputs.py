"""What ``serve`` may open: paths inside its INPUT folder (never outside it), stream URLs, and
the opened inputs ("clips") with random access to their frames for the page's slider."""

from __future__ import annotations

import os
import threading
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

import cv2
import numpy as np
from numpy.typing import NDArray

from ...datasets.frames import STREAM_SCHEMES, is_live
from ...datasets.sequence import IMAGE_SUFFIXES, read_image
from ...errors import FrameError, InputPathError
from ..track import TrackInput, open_input

__all__ = ["Clip", "Entry", "list_folder", "resolve_input"]

#: video file suffixes a folder listing offers (any file OpenCV decodes can still be opened)
VIDEO_SUFFIXES = (".mp4", ".m4v", ".mov", ".avi", ".mkv", ".webm", ".mpg", ".mpeg", ".wmv")
#: stream schemes a job may name (``file://`` is not one: it would reach outside INPUT)
NETWORK_SCHEMES = tuple(s for s in STREAM_SCHEMES if s != "file")


def _inside(path: Path, root: Path) -> bool:
    return path == root or root in path.parents


def resolve_input(root: Path, name: str, uploads: Path | None = None) -> str | Path:
    """The file or folder ``name`` (relative to ``root``, ``/``-separated) names, or a network
    stream URL as given. Raises :class:`InputPathError` for an absolute path, a ``..`` part, a
    ``file://`` URL, a path whose real location (symbolic links followed) is outside ``root``,
    or one that does not exist. ``upload:NAME`` names a file in ``uploads``."""
    name = name.strip()
    if "://" in name:
        scheme = name.split("://", 1)[0].lower()
        if scheme in NETWORK_SCHEMES and is_live(name):
            return name
        raise InputPathError(
            f"{name}: only network streams ({', '.join(NETWORK_SCHEMES)}) can be opened by URL"
        )
    base = root
    if name.startswith("upload:") and uploads is not None:
        base, name = uploads, name[len("upload:") :]
    if not name or "\0" in name:
        raise InputPathError(f"{name!r}: not a path")
    pure = PurePosixPath(name.replace("\\", "/"))
    if pure.is_absolute() or (len(name) > 1 and name[1] == ":"):
        raise InputPathError(f"{name}: an absolute path; name a path inside {root}")
    if ".." in pure.parts:
        raise InputPathError(f"{name}: '..' is not allowed; name a path inside {root}")
    real_base = base.resolve()
    path = (real_base / Path(*pure.parts)).resolve()
    if not _inside(path, real_base):
        raise InputPathError(f"{name}: leads outside {root} (a symbolic link?); refused")
    if not path.exists():
        raise InputPathError(f"{name}: no such file or folder in {root}")
    return path


@dataclass(frozen=True)
class Entry:
    """One entry of a folder listing: ``path`` relative to INPUT (``/``-separated) and its kind:
    ``sequence`` (OTB or VOT), ``frames`` (a folder of images), ``folder`` or ``video``."""

    name: str
    path: str
    kind: str


def kind_of(p: Path) -> str | None:
    if p.is_file():
        return "video" if p.suffix.lower() in VIDEO_SUFFIXES else None
    if not p.is_dir():
        return None
    if (any(p.glob("groundtruth_rect*.txt")) and (p / "img").is_dir()) or (
        p / "groundtruth.txt"
    ).is_file():
        return "sequence"
    try:
        with os.scandir(p) as it:
            images = any(e.name.lower().endswith(IMAGE_SUFFIXES) for e in it)
    except OSError:
        return None
    return "frames" if images else "folder"


def list_folder(root: Path, rel: str = "") -> list[Entry]:
    """The videos, sequences, frame folders and sub-folders directly in ``rel`` (inside
    ``root``; hidden entries and links out of ``root`` left out), sorted by name."""
    folder = root.resolve() if not rel else resolve_input(root, rel)
    if not isinstance(folder, Path) or not folder.is_dir():
        raise InputPathError(f"{rel}: not a folder in {root}")
    real_root = root.resolve()
    out: list[Entry] = []
    for p in sorted(folder.iterdir(), key=lambda q: q.name.lower()):
        if p.name.startswith(".") or not _inside(p.resolve(), real_root):
            continue
        kind = kind_of(p)
        if kind is not None:
            path = p.resolve().relative_to(real_root).as_posix() if p.is_symlink() else None
            out.append(Entry(p.name, path or p.relative_to(real_root).as_posix(), kind))
    return out


class Clip:
    """An opened input with its frames at hand by index (0-based), for the page.

    ``name``, ``total`` (None for a live stream), ``fps``, ``size`` (width, height), ``gt`` (a
    sequence's (N, 4) boxes, x,y,w,h) and ``first_box`` come from :func:`open_input`. A
    video is decoded forwards from where it was last read (reopened to go back); the last
    frames asked for are kept as JPEG. A live stream has no frames here (only a job's).
    """

    def __init__(self, source: str | Path) -> None:
        self.source = source
        self.live = is_live(source)
        inp = open_input(source)
        try:
            self.name, self.total, self.fps = inp.name, inp.total, inp.fps
            self.gt = inp.gt
            self.first_box = inp.box
            self.files: tuple[Path, ...] = inp.frame_files
            self._init = inp.init
            first = None if self.live else next(iter(inp.frames), None)
        finally:
            if inp.close is not None:
                inp.close()
        if first is None and not self.live:
            raise FrameError(f"{source}: no frames")
        self.size = (0, 0) if first is None else (int(first.shape[1]), int(first.shape[0]))
        self._lock = threading.Lock()
        self._cap: cv2.VideoCapture | None = None
        self._pos = 0  # the index of the frame the open capture reads next
        self._jpegs: OrderedDict[int, bytes] = OrderedDict()

    def init_box(self, i: int) -> tuple[float, float, float, float] | None:
        """A sequence's ground-truth box at frame ``i`` (None elsewhere)."""
        return self._init(i)

    def open(self) -> TrackInput:
        """The input opened afresh, as :func:`~tosd_track.commands.track.track` reads it."""
        return open_input(self.source)

    def frame(self, i: int) -> NDArray[np.uint8]:
        """Frame ``i``; :class:`FrameError` where there is none."""
        if self.live or i < 0 or (self.total is not None and i >= self.total):
            raise FrameError(f"{self.source}: no frame {i}")
        if self.files:
            return read_image(self.files[i])
        with self._lock:
            if self._cap is None or i < self._pos:
                if self._cap is not None:
                    self._cap.release()
                self._cap, self._pos = cv2.VideoCapture(str(self.source)), 0
            while True:
                ok, img = self._cap.read()
                if not ok:
                    raise FrameError(f"{self.source}: frame {i} cannot be decoded")
                self._pos += 1
                if self._pos > i:
                    return np.asarray(img, dtype=np.uint8)

    def jpeg(self, i: int) -> bytes:
        """Frame ``i`` as JPEG (the last 64 asked for are kept)."""
        with self._lock:
            hit = self._jpegs.get(i)
        if hit is not None:
            return hit
        data = encode_jpeg(self.frame(i))
        with self._lock:
            self._jpegs[i] = data
            while len(self._jpegs) > 64:
                self._jpegs.popitem(last=False)
        return data

    def close(self) -> None:
        with self._lock:
            if self._cap is not None:
                self._cap.release()
                self._cap = None


def encode_jpeg(img: NDArray[np.uint8]) -> bytes:
    ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 90])
    if not ok:  # pragma: no cover - OpenCV encodes any uint8 image
        raise FrameError("a frame cannot be encoded as JPEG")
    return bytes(buf.tobytes())
