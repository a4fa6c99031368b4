"""Region conventions and conversions.

Conventions used throughout tosd-track:

* A **box** is ``(x, y, w, h)`` in float pixels: ``(x, y)`` is the top-left corner, ``w`` and ``h``
  the width and height. The box covers the continuous area ``[x, x + w) x [y, y + h)``; overlaps
  are computed on that area with no ``+1`` (as the pysot and got10k toolkits do).
* Coordinates are **taken as given** by the dataset files. OTB's ground truth was annotated in
  1-based MATLAB pixels; like pysot and got10k we do not shift it, so a box read from an OTB file
  and a box written by a tracker are compared in the same frame of reference.
* A **polygon** is a flat array ``(x1, y1, x2, y2, ...)`` with at least 3 points (VOT).
* Arrays of regions are batched along the first axis: boxes ``(N, 4)``, polygons ``(N, 2K)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "box_center",
    "boxes_to_polygons",
    "init_box",
    "polygons_to_boxes_area",
    "polygons_to_boxes_minmax",
    "regions_to_polygons",
]

FloatArray = NDArray[np.float64]


def _as_polygons(polygons: ArrayLike) -> FloatArray:
    arr = np.asarray(polygons, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.shape[-1] < 6 or arr.shape[-1] % 2:
        raise ValueError(f"polygons need an even number >= 6 of values, got {arr.shape[-1]}")
    return arr


def polygons_to_boxes_minmax(polygons: ArrayLike) -> FloatArray:
    """Axis-aligned bounding boxes ``(N, 4)`` of polygons ``(N, 2K)`` (min-max of the corners).

    Rows with a NaN coordinate give a NaN box.
    """
    p = _as_polygons(polygons)
    xs, ys = p[:, 0::2], p[:, 1::2]
    x0, y0 = xs.min(axis=1), ys.min(axis=1)
    return np.stack([x0, y0, xs.max(axis=1) - x0, ys.max(axis=1) - y0], axis=1)


def polygons_to_boxes_area(polygons: ArrayLike) -> FloatArray:
    """Area-preserving axis-aligned boxes of 4-point polygons, as the pysot toolkit initialises.

    The box is centred on the mean of the corners and scaled so that its area is that of the
    rotated rectangle ``|p1 - p2| * |p2 - p3|``; pysot then adds 1 to each side and places the
    top-left corner at ``c - (s - 1) / 2``, which we reproduce exactly. Polygons with other than 4
    points fall back to the min-max box.
    """
    p = _as_polygons(polygons)
    if p.shape[1] != 8:
        return polygons_to_boxes_minmax(p)
    xs, ys = p[:, 0::2], p[:, 1::2]
    cx, cy = xs.mean(axis=1), ys.mean(axis=1)
    x1, x2 = xs.min(axis=1), xs.max(axis=1)
    y1, y2 = ys.min(axis=1), ys.max(axis=1)
    a1 = np.linalg.norm(p[:, 0:2] - p[:, 2:4], axis=1) * np.linalg.norm(
        p[:, 2:4] - p[:, 4:6], axis=1
    )
    a2 = (x2 - x1) * (y2 - y1)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.sqrt(a1 / a2)
    w = s * (x2 - x1) + 1
    h = s * (y2 - y1) + 1
    return np.stack([cx - (w - 1) / 2, cy - (h - 1) / 2, w, h], axis=1)


def init_box(region: ArrayLike) -> tuple[float, float, float, float]:
    """The box a tracker is initialised with from one region *as annotated*.

    4 values are a box, taken as is; a 4-point polygon gives pysot's area-preserving box; any
    other polygon (3, 5, ... points) its min-max box. Pass the region as read, never a row padded
    to a common width (``regions_to_polygons`` pads a triangle to 4 points by repeating its last
    corner, which the 4-point formula would misread as a quadrilateral).
    """
    r = np.asarray(region, dtype=np.float64).reshape(-1)
    if len(r) == 4:
        return (float(r[0]), float(r[1]), float(r[2]), float(r[3]))
    x, y, w, h = polygons_to_boxes_area(r)[0]
    return (float(x), float(y), float(w), float(h))


def boxes_to_polygons(boxes: ArrayLike) -> FloatArray:
    """4-point polygons ``(N, 8)`` (clockwise in image coordinates, from top-left) of boxes."""
    b = np.atleast_2d(np.asarray(boxes, dtype=np.float64))
    x0, y0 = b[:, 0], b[:, 1]
    x1, y1 = x0 + b[:, 2], y0 + b[:, 3]
    return np.stack([x0, y0, x1, y0, x1, y1, x0, y1], axis=1)


def box_center(boxes: ArrayLike) -> FloatArray:
    """Centres ``(N, 2)`` of boxes in the toolkits' convention ``x + (w - 1) / 2``.

    The ``- 1`` is the OTB/got10k convention; it cancels in every centre *difference*, so it
    changes no precision score, but it keeps printed centres identical to theirs.
    """
    b = np.atleast_2d(np.asarray(boxes, dtype=np.float64))
    return b[:, :2] + (b[:, 2:4] - 1) / 2


def regions_to_polygons(rows: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """Stack VOT region rows into ``(N, 2K)`` polygons; rectangles become 4 corners, unknown NaN.

    Shorter polygons are padded to the common width (at least 8) by repeating their last point:
    the area and the min-max box are unchanged, the point count is not (see
    :func:`~tosd_track.regions.shapes.init_box`).
    """
    width = max([8] + [len(r) for r in rows if len(r) >= 6])
    out = np.full((len(rows), width), np.nan)
    for i, r in enumerate(rows):
        if len(r) == 4:
            out[i, :8] = boxes_to_polygons(r)[0]
        elif len(r) >= 6:
            out[i, : len(r)] = r
            # pad shorter polygons by repeating their last point (area unchanged)
            out[i, len(r) :] = np.tile(r[-2:], (width - len(r)) // 2)
    return out
