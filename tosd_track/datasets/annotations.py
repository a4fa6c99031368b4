"""Pieces the dataset-folder readers share: numbered image files, box files with unknown (NaN)
rows, per-frame flag and level files, and the frames of a numbered range.

Boxes are ``x, y, w, h`` as the files give them (no pixel shift, see :mod:`tosd_track.regions.shapes`);
errors name the file and, for a malformed line, its 1-based number.
"""

from __future__ import annotations

import struct
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import DatasetError
from ..files.textio import parse_number_lines
from .sequence import IMAGE_SUFFIXES, read_image

__all__ = [
    "frame_range",
    "image_size",
    "numbered_images",
    "read_box_file",
    "read_per_frame",
]


def numbered_images(folder: Path) -> dict[int, Path]:
    """Image files of ``folder`` whose name is a number (``00000001.jpg``, ``0.jpg``), by number."""
    try:
        entries = list(folder.iterdir())
    except OSError as exc:
        raise DatasetError(f"{folder}: cannot list images ({exc.strerror or exc})") from None
    return {
        int(p.stem): p for p in entries if p.suffix.lower() in IMAGE_SUFFIXES and p.stem.isdigit()
    }


def frame_range(images: Mapping[int, Path], start: int, count: int, what: str) -> list[Path]:
    """The images numbered ``start .. start + count - 1``; a missing one is a
    :class:`DatasetError` naming ``what`` (the sequence and its ground-truth file)."""
    numbers = range(start, start + count)
    missing = [n for n in numbers if n not in images]
    if missing:
        have = sum(1 for n in images if n >= start)
        raise DatasetError(
            f"{what}: {count} ground-truth boxes from image {start} but {have} images from "
            f"there; first missing image number {missing[0]}"
        )
    return [images[n] for n in numbers]


def _header_size(path: Path) -> tuple[int, int] | None:
    """``(width, height)`` from a PNG's or a JPEG's header, without decoding it; None where
    the header does not say for sure (another format, an EXIF block, whose orientation OpenCV
    applies when it decodes)."""
    try:
        with path.open("rb") as f:
            head = f.read(1 << 16)
    except OSError:
        return None
    if head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR":
        w, h = struct.unpack(">II", head[16:24])
        return int(w), int(h)
    i = 2 if head[:2] == b"\xff\xd8" else len(head)
    while i + 9 <= len(head) and head[i] == 0xFF:
        marker = head[i + 1]
        if marker == 0xFF:  # fill byte
            i += 1
            continue
        if marker == 0xE1 and head[i + 4 : i + 8] == b"Exif":
            return None
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):  # a start of frame
            h, w = struct.unpack(">HH", head[i + 5 : i + 9])
            return int(w), int(h)
        i += 2 + int.from_bytes(head[i + 2 : i + 4], "big")
    return None


def image_size(path: Path) -> tuple[int, int]:
    """``(width, height)`` of an image in pixels, as :func:`~.sequence.read_image` decodes it.

    A PNG's or a plain JPEG's header is enough (a 1,400-sequence dataset loads without
    decoding a frame of each); other images are decoded.
    """
    size = _header_size(path)
    if size is not None and min(size) > 0:
        return size
    h, w = read_image(path).shape[:2]
    return int(w), int(h)


def read_box_file(path: Path) -> NDArray[np.float64]:
    """``(N, 4)`` boxes ``x, y, w, h``, one line each (commas, tabs or spaces; ``NaN`` rows are
    unknown frames). An empty file is a :class:`DatasetError`."""
    rows = parse_number_lines(path, DatasetError, lambda n: n == 4, "4 values x,y,w,h")
    if not rows:
        raise DatasetError(f"{path}: ground-truth file is empty")
    return np.stack(rows)


def read_per_frame(path: Path, n_frames: int) -> NDArray[np.float64]:
    """One number per frame: one per line (GOT-10k ``*.label``) or all on one line, separated by
    commas (LaSOT ``full_occlusion.txt``). The count must be ``n_frames``."""
    rows = parse_number_lines(path, DatasetError, lambda n: n >= 1, "numbers")
    one_line = len(rows) == 1 and n_frames != 1
    values = np.concatenate(rows) if rows else np.zeros(0)
    if not one_line and any(len(r) != 1 for r in rows):
        bad = next(i for i, r in enumerate(rows, 1) if len(r) != 1)
        raise DatasetError(f"{path}:{bad}: expected one value per line, got {len(rows[bad - 1])}")
    if len(values) != n_frames:
        raise DatasetError(f"{path}: {len(values)} values but the sequence has {n_frames} frames")
    if not np.isfinite(values).all():
        bad = int(np.argmax(~np.isfinite(values))) + 1
        where = f"{path}:1: value {bad}" if one_line else f"{path}:{bad}"
        raise DatasetError(f"{where}: expected a number, got {values[bad - 1]}")
    return values
