"""Frame sources for tracking arbitrary input: a video file or a folder of images.

Frames are decoded one at a time, so memory stays bounded whatever the length of the input.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from ..errors import FrameError
from .sequence import IMAGE_SUFFIXES, read_image

__all__ = ["FolderSource", "VideoSource", "open_frames"]


class VideoSource:
    """Frames of a video file decoded with OpenCV (any container OpenCV reads)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise FrameError(f"{self.path}: video file not found")
        cap = cv2.VideoCapture(str(self.path))
        ok = cap.isOpened()
        frame = cap.read()[1] if ok else None
        cap.release()
        if frame is None:
            raise FrameError(f"{self.path}: cannot decode video")
        self.size = (int(frame.shape[1]), int(frame.shape[0]))

    def __iter__(self) -> Iterator[NDArray[np.uint8]]:
        cap = cv2.VideoCapture(str(self.path))
        try:
            while True:
                ok, frame = cap.read()
                if not ok:
                    return
                yield np.asarray(frame, dtype=np.uint8)
        finally:
            cap.release()

    @property
    def fps(self) -> float:
        cap = cv2.VideoCapture(str(self.path))
        fps = float(cap.get(cv2.CAP_PROP_FPS)) or 30.0
        cap.release()
        return fps


class FolderSource:
    """Images of a folder in name order (natural order for numbered names)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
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

    def __iter__(self) -> Iterator[NDArray[np.uint8]]:
        for p in self.files:
            yield read_image(p)


def open_frames(path: str | Path) -> VideoSource | FolderSource:
    """A frame source for a video file or an image folder."""
    p = Path(path)
    if p.is_dir():
        img = p / "img"
        color = p / "color"
        return FolderSource(img if img.is_dir() else color if color.is_dir() else p)
    return VideoSource(p)
