"""Drawing tracking results on frames, and writing them as a video."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from .errors import FrameError
from .tracker import TrackResult

__all__ = ["VideoWriter", "draw_result"]

_GREEN, _RED, _GREY = (60, 200, 60), (40, 40, 230), (170, 170, 170)


def draw_result(
    frame: NDArray[np.uint8],
    result: TrackResult | None,
    index: int,
    init_box: tuple[float, float, float, float] | None = None,
) -> NDArray[np.uint8]:
    """A copy of ``frame`` with the box (green; red when lost), the prediction (grey), the
    object's mask (tinted) and a caption with the frame number and score."""
    img = frame.copy()
    if result is None:  # the initialisation frame
        assert init_box is not None
        _rect(img, init_box, _GREEN, 2)
        _caption(img, f"#{index}  init", _GREEN)
        return img
    if result.mask is not None:
        m = result.full_mask(img.shape[:2])
        img[m] = (0.6 * img[m] + 0.4 * np.array(_GREEN)).astype(np.uint8)
    _rect(img, result.predicted_box, _GREY, 1)
    colour = _RED if result.lost else _GREEN
    _rect(img, result.box, colour, 2)
    state = "LOST" if result.lost else f"score {result.score:.2f}"
    _caption(img, f"#{index}  {state}", colour)
    return img


def _rect(
    img: NDArray[np.uint8],
    box: tuple[float, float, float, float],
    colour: tuple[int, int, int],
    thickness: int,
) -> None:
    x, y, w, h = box
    if all(np.isfinite(box)):
        cv2.rectangle(
            img,
            (int(round(x)), int(round(y))),
            (int(round(x + w)), int(round(y + h))),
            colour,
            thickness,
        )


def _caption(img: NDArray[np.uint8], text: str, colour: tuple[int, int, int]) -> None:
    cv2.rectangle(img, (0, 0), (8 + 9 * len(text), 22), (0, 0, 0), -1)
    cv2.putText(img, text, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv2.LINE_AA)


class VideoWriter:
    """MP4 (``mp4v``) writer that opens on the first frame; raises a clear error if it cannot."""

    def __init__(self, path: str | Path, fps: float = 30.0) -> None:
        self.path, self.fps = Path(path), fps
        self._writer: cv2.VideoWriter | None = None

    def write(self, frame: NDArray[np.uint8]) -> None:
        if self._writer is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            h, w = frame.shape[:2]
            self._writer = cv2.VideoWriter(
                str(self.path), cv2.VideoWriter.fourcc(*"mp4v"), self.fps, (w, h)
            )
            if not self._writer.isOpened():
                raise FrameError(f"{self.path}: cannot open a video writer (mp4v)")
        self._writer.write(frame)

    def close(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None
