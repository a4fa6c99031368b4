"""Drawing tracking results on frames, and writing them as a video."""

from __future__ import annotations

import contextlib
import math
import warnings
from fractions import Fraction
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from ..errors import FrameError
from ..tracker.tosd_tracker import TrackResult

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
    """An MP4 writer that opens on the first frame; raises a clear error if it cannot.

    The video is H.264 (yuv420p, PyAV's libx264), which browsers, phones and every player
    decode. H.264 in yuv420p needs even sizes: a frame with an odd width or height gets one
    more column or row, a copy of its last one. Without PyAV or its H.264 encoder the video is
    MPEG-4 Part 2 (``mp4v``, OpenCV), with a warning saying so: fewer players (no browser)
    play that. :attr:`codec` says which was written (``"h264"`` or ``"mp4v"``).
    """

    def __init__(self, path: str | Path, fps: float = 30.0) -> None:
        self.path, self.fps = Path(path), fps
        self.codec: str | None = None
        self.frames = 0
        self._size: tuple[int, int] | None = None
        self._av: Any = None  # (container, stream) with PyAV
        self._cv: cv2.VideoWriter | None = None

    def write(self, frame: NDArray[np.uint8]) -> None:
        frame = _even(frame)
        if self._size is None:
            self._open(frame)  # writes it
        else:
            if (frame.shape[1], frame.shape[0]) != self._size:  # a source that changed size
                frame = np.asarray(
                    cv2.resize(frame, self._size, interpolation=cv2.INTER_AREA), dtype=np.uint8
                )
            self._put(frame)
        self.frames += 1

    def _put(self, frame: NDArray[np.uint8]) -> None:
        if self._av is not None:
            import av

            container, stream = self._av
            vf = av.VideoFrame.from_ndarray(np.ascontiguousarray(frame), format="bgr24")
            for packet in stream.encode(vf):
                container.mux(packet)
        else:
            assert self._cv is not None
            self._cv.write(frame)

    def _open(self, first: NDArray[np.uint8]) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._size = (int(first.shape[1]), int(first.shape[0]))
        why = self._open_h264(first)
        if why is None:
            return
        warnings.warn(
            f"{self.path.name}: {why}; writing MPEG-4 Part 2 (mp4v) with OpenCV instead, which "
            "browsers and some players do not play (pip install 'av>=12' for H.264)",
            stacklevel=3,
        )
        self._cv = cv2.VideoWriter(
            str(self.path), cv2.VideoWriter.fourcc(*"mp4v"), self.fps, self._size
        )
        if not self._cv.isOpened():
            raise FrameError(f"{self.path}: cannot open a video writer (mp4v)")
        self.codec = "mp4v"
        self._cv.write(first)

    def _open_h264(self, first: NDArray[np.uint8]) -> str | None:
        """Open the PyAV writer and encode ``first``; the reason if that fails."""
        try:
            import av
        except ImportError:
            return "PyAV is not installed"
        encoder = next((c for c in _H264_ENCODERS if c in av.codecs_available), None)
        if encoder is None:
            return "PyAV has no H.264 encoder"
        assert self._size is not None
        container = None
        try:
            container = av.open(
                str(self.path), "w", format="mp4", options={"movflags": "+faststart"}
            )
            stream: Any = container.add_stream(encoder, rate=_rate(self.fps))
            stream.width, stream.height = self._size
            stream.pix_fmt = "yuv420p"
            if encoder == "libx264":
                stream.options = {"preset": "veryfast", "crf": "23"}
            self._av = (container, stream)
            self._put(first)  # an encoder that cannot open fails here
        except (av.FFmpegError, ValueError) as exc:
            self._av = None
            if container is not None:
                with contextlib.suppress(Exception):
                    container.close()
            return f"the H.264 encoder ({encoder}) failed ({exc})"
        self.codec = "h264"
        return None

    def close(self) -> None:
        if self._av is not None:
            container, stream = self._av
            self._av = None
            try:
                for packet in stream.encode(None):  # flush the encoder
                    container.mux(packet)
            finally:
                container.close()
        if self._cv is not None:
            self._cv.release()
            self._cv = None


_H264_ENCODERS = ("libx264", "h264")


def _rate(fps: float) -> Fraction:
    f = fps if math.isfinite(fps) and fps > 0 else 30.0
    return Fraction(f).limit_denominator(1001)


def _even(frame: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """``frame`` with one more row and/or column (copies of the last) where a size is odd."""
    h, w = frame.shape[:2]
    if h % 2 == 0 and w % 2 == 0:
        return frame
    return np.asarray(
        cv2.copyMakeBorder(frame, 0, h % 2, 0, w % 2, cv2.BORDER_REPLICATE), dtype=np.uint8
    )
