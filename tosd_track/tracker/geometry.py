"""Working-frame geometry: frames and boxes checked at the edge, crops resampled around the
target so that it measures about ``template_px`` pixels across, and the way back.

Boxes are ``(x, y, w, h)`` float pixels, 0-based; a crop's pixel ``(u, v)`` maps to the frame
pixel ``centre + ((u, v) - (crop_size - 1) / 2) / scale``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from ..errors import BoxError, FrameError

__all__ = [
    "MAX_BOX_FRAMES",
    "MAX_FRAME_PIXELS",
    "Box",
    "WorkingGeometry",
    "affine_crop",
    "as_bgr",
    "check_box",
    "is_grey",
    "object_crop",
    "window_mask",
]

Box = tuple[float, float, float, float]

#: the largest frame the tracker takes (8K video is 33 megapixels); past it, a clear error
MAX_FRAME_PIXELS = 1 << 27
#: how far a box may exceed the frame: at most this many frame widths (heights) across
MAX_BOX_FRAMES = 4.0


def as_bgr(frame: NDArray[np.generic]) -> NDArray[np.uint8]:
    """``frame`` as H x W x 3 uint8 BGR (grey, H x W x 1 and BGRA are converted)."""
    arr = np.asarray(frame)
    if arr.dtype != np.uint8:
        raise FrameError(f"frame must be uint8, got {arr.dtype}")
    if arr.ndim >= 2 and arr.shape[0] * arr.shape[1] > MAX_FRAME_PIXELS:
        raise FrameError(
            f"frame {arr.shape[1]}x{arr.shape[0]} is over the {MAX_FRAME_PIXELS >> 20} megapixel limit"
        )
    if arr.ndim == 2:
        return np.asarray(cv2.cvtColor(arr, cv2.COLOR_GRAY2BGR), dtype=np.uint8)
    if arr.ndim == 3 and arr.shape[2] == 3:
        return arr.astype(np.uint8, copy=False)
    if arr.ndim == 3 and arr.shape[2] == 4:
        return np.asarray(cv2.cvtColor(arr, cv2.COLOR_BGRA2BGR), dtype=np.uint8)
    if arr.ndim == 3 and arr.shape[2] == 1:
        return np.asarray(cv2.cvtColor(arr[..., 0], cv2.COLOR_GRAY2BGR), dtype=np.uint8)
    raise FrameError(f"frame must be H x W, H x W x 3 or H x W x 4, got shape {arr.shape}")


def is_grey(img: NDArray[np.uint8]) -> bool:
    """Whether a BGR image is grey: its three channels are equal everywhere."""
    if img.ndim == 2 or img.shape[2] == 1:
        return True
    return bool(
        np.array_equal(img[..., 0], img[..., 1]) and np.array_equal(img[..., 1], img[..., 2])
    )


def check_box(box: object, shape: tuple[int, ...]) -> Box:
    """``box`` as four floats if it is a usable first box in a frame of ``shape``.

    Raises :class:`BoxError` for a box that is not 4 finite numbers, under one pixel, wholly
    outside the frame, or more than :data:`MAX_BOX_FRAMES` frames across (every buffer the
    tracker allocates is sized by the box or the frame, so the box is bounded).
    """
    H, W = shape[:2]
    try:
        x, y, w, h = (float(v) for v in np.asarray(box, dtype=np.float64).reshape(4))
    except (ValueError, TypeError):
        raise BoxError(f"box must be 4 numbers x, y, w, h; got {box!r}") from None
    b = (x, y, w, h)
    if not all(math.isfinite(v) for v in b):
        raise BoxError(f"box {b} has a non-finite value (image {W}x{H})")
    if w < 1 or h < 1:
        raise BoxError(f"box {b} is under one pixel wide or high (image {W}x{H})")
    if x >= W or y >= H or x + w <= 0 or y + h <= 0:
        raise BoxError(f"box {b} lies outside the image ({W}x{H})")
    if w > MAX_BOX_FRAMES * W or h > MAX_BOX_FRAMES * H:
        raise BoxError(f"box {b} is over {MAX_BOX_FRAMES:g} times the image ({W}x{H}) across")
    return b


def affine_crop(
    frame: NDArray[np.uint8], cx: float, cy: float, scale: float, size: tuple[int, int]
) -> NDArray[np.uint8]:
    """Resample ``frame`` around ``(cx, cy)`` by ``scale`` (crop pixels per frame pixel) into a
    ``size = (W, H)`` crop; outside the frame, its border is replicated."""
    w, h = size
    m = np.array([[scale, 0, (w - 1) / 2 - scale * cx], [0, scale, (h - 1) / 2 - scale * cy]])
    out = cv2.warpAffine(frame, m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return np.asarray(out, dtype=np.uint8)


def object_crop(
    frame: NDArray[np.uint8], box: NDArray[np.float64] | Box, px: int, context: float = 2.5
) -> tuple[NDArray[np.uint8], NDArray[np.float64]]:
    """The object in ``box`` resampled to about ``px`` pixels across, with ``context`` times its
    size around it (odd crop sides), and its window ``(x, y, w, h)`` in the crop."""
    x, y, w, h = (float(v) for v in box)
    f = px / math.sqrt(w * h)
    size = (int(round(w * f * context)) | 1, int(round(h * f * context)) | 1)
    crop = affine_crop(frame, x + w / 2, y + h / 2, f, size)
    win = np.array([(size[0] - 1) / 2 - w * f / 2, (size[1] - 1) / 2 - h * f / 2, w * f, h * f])
    return crop, win


def window_mask(shape: tuple[int, ...], win: NDArray[np.float64]) -> NDArray[np.bool_]:
    """An ``shape[:2]`` mask, True inside the window ``win`` (rounded to whole pixels)."""
    m = np.zeros(shape[:2], dtype=bool)
    x0, y0 = int(round(win[0])), int(round(win[1]))
    m[max(y0, 0) : y0 + int(win[3]), max(x0, 0) : x0 + int(win[2])] = True
    return m


@dataclass(frozen=True)
class WorkingGeometry:
    """The target's working frame, fixed at ``init``.

    Attributes:
        shape: the frames' shape ``(H, W, 3)``.
        size0: the first box's ``(w, h)`` in frame pixels; the box at scale ``s`` is ``s`` times it.
        f: working pixels per frame pixel at scale 1.
        tw, th: the target's size in working pixels (at least 4).
    """

    shape: tuple[int, ...]
    size0: tuple[float, float]
    f: float
    tw: int
    th: int

    @classmethod
    def from_box(
        cls, shape: tuple[int, ...], box: Box, template_px: int, max_upsample: float = math.inf
    ) -> WorkingGeometry:
        """The geometry of a target first seen in ``box``: resampled to ``template_px`` pixels
        across, but enlarged at most ``max_upsample`` times (a small target's upsampled
        pixels add cost, not information)."""
        _, _, w, h = box
        f = min(template_px / math.sqrt(w * h), max_upsample)
        return cls(shape, (w, h), f, max(int(round(w * f)), 4), max(int(round(h * f)), 4))

    def check_frame(self, frame: NDArray[np.generic]) -> NDArray[np.uint8]:
        """``frame`` as BGR, the size of the first one (a clear error otherwise)."""
        img = as_bgr(frame)
        if img.shape != self.shape:
            raise FrameError(
                f"frame size changed from {self.shape[1]}x{self.shape[0]} to {img.shape[1]}x{img.shape[0]}"
            )
        return img

    def box(self, cx: float, cy: float, scale: float) -> Box:
        """The box of the target centred on ``(cx, cy)`` at ``scale``."""
        w, h = self.size0[0] * scale, self.size0[1] * scale
        return (cx - w / 2, cy - h / 2, w, h)

    def search_crop(
        self, img: NDArray[np.uint8], cx: float, cy: float, scale: float, factor: float
    ) -> tuple[NDArray[np.uint8], NDArray[np.float64]]:
        """The search region, ``factor`` target sizes across in working pixels (odd sides),
        and the target's window in it."""
        pad = (factor - 1) * math.sqrt(self.tw * self.th)
        ws, hs = int(round(self.tw + pad)) | 1, int(round(self.th + pad)) | 1
        crop = affine_crop(img, cx, cy, self.f / scale, (ws, hs))
        win = np.array([(ws - 1) / 2 - self.tw / 2, (hs - 1) / 2 - self.th / 2, self.tw, self.th])
        return crop, win

    def windows(self, peaks: list[tuple[int, int]]) -> NDArray[np.float64]:
        """Target-sized windows ``(K, 4)`` centred on working pixels ``(x, y)``."""
        return np.array(
            [[px - self.tw / 2, py - self.th / 2, self.tw, self.th] for px, py in peaks]
        )

    def to_frame(
        self, peak: tuple[int, int], crop_shape: tuple[int, ...], cx: float, cy: float, scale: float
    ) -> tuple[float, float]:
        """Frame pixel of the working pixel ``peak`` of a search crop centred on ``(cx, cy)``."""
        fe = self.f / scale
        hc, wc = crop_shape[:2]
        return cx + (peak[0] - (wc - 1) / 2) / fe, cy + (peak[1] - (hc - 1) / 2) / fe

    def frame_mask(
        self, mask: NDArray[np.bool_], win: NDArray[np.float64], box: Box
    ) -> tuple[NDArray[np.bool_] | None, tuple[int, int]]:
        """A candidate's working-pixel mask resampled onto the part of ``box`` inside the
        frame, and its top-left corner; bounded by the frame's size however large the box."""
        x0, y0 = int(round(win[0])), int(round(win[1]))
        sub = mask[max(y0, 0) : y0 + self.th, max(x0, 0) : x0 + self.tw].astype(np.uint8)
        bx, by = int(round(box[0])), int(round(box[1]))
        mw, mh = max(int(round(box[2])), 1), max(int(round(box[3])), 1)
        xa, ya = max(bx, 0), max(by, 0)
        xb, yb = min(bx + mw, self.shape[1]), min(by + mh, self.shape[0])
        if not sub.size or xa >= xb or ya >= yb:
            return None, (bx, by)
        # nearest-neighbour sampling as if resized to the whole box, over its visible part only
        cols = ((np.arange(xa, xb) - bx) * sub.shape[1] // mw).clip(0, sub.shape[1] - 1)
        rows = ((np.arange(ya, yb) - by) * sub.shape[0] // mh).clip(0, sub.shape[0] - 1)
        return sub[np.ix_(rows, cols)].astype(bool), (xa, ya)
