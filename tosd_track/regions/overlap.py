"""Overlap and distance measures between batches of regions (pure functions over arrays).

Boxes are ``(N, 4)`` ``x, y, w, h`` in the continuous convention (no ``+1``), as in the pysot and
got10k toolkits; polygons are ``(N, 2K)``. See :mod:`tosd_track.regions.shapes` for the conventions.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .shapes import box_center, boxes_to_polygons

__all__ = [
    "box_iou",
    "center_error",
    "clip_polygons",
    "normalized_center_error",
    "polygon_area",
    "region_overlap",
]

FloatArray = NDArray[np.float64]
_EPS = np.finfo(float).eps


def _boxes(a: ArrayLike) -> FloatArray:
    arr = np.asarray(a, dtype=np.float64)
    return arr[None, :] if arr.ndim == 1 else arr


def box_iou(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Intersection over union of box pairs, in [0, 1].

    Computed as got10k does (``inter / (union + eps)``, clipped to [0, 1]), so that our figures
    equal got10k's to the last digit; pairs with an empty union give 0.
    """
    a, b = _boxes(a), _boxes(b)
    x1 = np.maximum(a[:, 0], b[:, 0])
    y1 = np.maximum(a[:, 1], b[:, 1])
    x2 = np.minimum(a[:, 0] + a[:, 2], b[:, 0] + b[:, 2])
    y2 = np.minimum(a[:, 1] + a[:, 3], b[:, 1] + b[:, 3])
    inter = np.maximum(x2 - x1, 0) * np.maximum(y2 - y1, 0)
    union = a[:, 2] * a[:, 3] + b[:, 2] * b[:, 3] - inter
    return np.clip(inter / (union + _EPS), 0.0, 1.0)


def center_error(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Euclidean distance in pixels between box centres."""
    d = box_center(_boxes(a)) - box_center(_boxes(b))
    return np.sqrt(np.sum(d * d, axis=1))


def normalized_center_error(pred: ArrayLike, gt: ArrayLike) -> FloatArray:
    """Centre distance with each axis divided by the ground-truth width/height (pysot, LaSOT)."""
    gt = _boxes(gt)
    wh = gt[:, 2:4] + 1e-16
    d = box_center(_boxes(pred)) / wh - box_center(gt) / wh
    return np.sqrt(np.sum(d * d, axis=1))


def polygon_area(points: FloatArray, count: NDArray[np.intp] | None = None) -> FloatArray:
    """Unsigned areas of polygons ``(N, K, 2)``; with ``count``, only the first ``count[i]``
    vertices of row ``i`` are used."""
    n, k = points.shape[:2]
    if count is None:
        count = np.full(n, k, dtype=np.intp)
    idx = np.arange(k)[None, :]
    nxt = np.where(idx + 1 < count[:, None], idx + 1, 0)
    q = np.take_along_axis(points, nxt[..., None], axis=1)
    cross = points[..., 0] * q[..., 1] - points[..., 1] * q[..., 0]
    cross = np.where(idx < count[:, None], cross, 0.0)
    return np.abs(cross.sum(axis=1)) / 2


def clip_polygons(subject: FloatArray, clip: FloatArray) -> tuple[FloatArray, NDArray[np.intp]]:
    """Sutherland-Hodgman clipping of polygons ``(N, K, 2)`` by *convex* polygons ``(N, M, 2)``.

    Vectorised over the batch: returns the clipped vertices ``(N, K', 2)`` and the number of
    valid vertices per row (the valid ones come first, in order). Either orientation works.
    """
    n = subject.shape[0]
    pts = subject
    count = np.full(n, subject.shape[1], dtype=np.intp)
    cc = clip[..., 0] * np.roll(clip[..., 1], -1, axis=1) - clip[..., 1] * np.roll(
        clip[..., 0], -1, axis=1
    )
    orient = np.where(cc.sum(axis=1) >= 0, 1.0, -1.0)[:, None]
    for e in range(clip.shape[1]):
        a = clip[:, e, :][:, None, :]
        b = clip[:, (e + 1) % clip.shape[1], :][:, None, :]
        k = pts.shape[1]
        valid = np.arange(k)[None, :] < count[:, None]
        # distance sign of every vertex to the edge's line; > 0 inside
        d = orient * (
            (b[..., 0] - a[..., 0]) * (pts[..., 1] - a[..., 1])
            - (b[..., 1] - a[..., 1]) * (pts[..., 0] - a[..., 0])
        )
        idx = np.arange(k)[None, :]
        nxt = np.where(idx + 1 < count[:, None], idx + 1, 0)
        q = np.take_along_axis(pts, nxt[..., None], axis=1)
        dq = np.take_along_axis(d, nxt, axis=1)
        inside = (d >= 0) & valid
        crossing = ((d >= 0) != (dq >= 0)) & valid
        denom = np.where(crossing, d - dq, 1.0)
        t = (d / denom)[..., None]
        inter = pts + t * (q - pts)
        out = np.stack([pts, inter], axis=2).reshape(n, 2 * k, 2)
        keep = np.stack([inside, crossing], axis=2).reshape(n, 2 * k)
        order = np.argsort(~keep, axis=1, kind="stable")
        count = keep.sum(axis=1)
        width = max(int(count.max(initial=0)), 1)
        pts = np.take_along_axis(out, order[:, :width, None], axis=1)
    return pts, count


def _rect_corners(boxes: FloatArray) -> FloatArray:
    return boxes_to_polygons(boxes).reshape(-1, 4, 2)


def _intersect_boxes(a: FloatArray, b: FloatArray) -> FloatArray:
    x1 = np.maximum(a[:, 0], b[:, 0])
    y1 = np.maximum(a[:, 1], b[:, 1])
    x2 = np.minimum(a[:, 0] + a[:, 2], b[:, 0] + b[:, 2])
    y2 = np.minimum(a[:, 1] + a[:, 3], b[:, 1] + b[:, 3])
    return np.stack([x1, y1, np.maximum(x2 - x1, 0), np.maximum(y2 - y1, 0)], axis=1)


def region_overlap(pred: ArrayLike, gt: ArrayLike, bounds: ArrayLike | None = None) -> FloatArray:
    """Overlap (IoU) of VOT regions, optionally bounded by the image ``(width, height)``.

    ``pred`` and ``gt`` are ``(N, 4)`` boxes or ``(N, 2K)`` polygons; ``bounds`` is one ``(width, height)`` or one per row ``(N, 2)``. The areas are computed
    exactly (polygon clipping), where the VOT toolkit rasterises to pixels; the ground-truth
    polygon must be convex when both sides are polygons (VOT's rotated rectangles are). Rows with
    a NaN on either side give NaN; two empty regions give 0.
    """
    p = np.atleast_2d(np.asarray(pred, dtype=np.float64))
    g = np.atleast_2d(np.asarray(gt, dtype=np.float64))
    n = len(p)
    if len(g) != n:
        raise ValueError(f"{n} predicted regions but {len(g)} ground-truth regions")
    nan = np.isnan(p).any(axis=1) | np.isnan(g).any(axis=1)
    p = np.nan_to_num(p)
    g = np.nan_to_num(g)
    big = 1e12
    if bounds is None:
        bound = np.tile([-big, -big, 2 * big, 2 * big], (n, 1))
    else:
        wh = np.broadcast_to(np.asarray(bounds, dtype=np.float64), (n, 2))
        bound = np.concatenate([np.zeros((n, 2)), wh], axis=1)

    def clipped(r: FloatArray) -> tuple[FloatArray, NDArray[np.intp] | None, FloatArray]:
        """A region ∩ bounds as (polygon points, count) or a box; and its area."""
        if r.shape[1] == 4:
            b = _intersect_boxes(r, bound)
            return _rect_corners(b), None, b[:, 2] * b[:, 3]
        pts, cnt = clip_polygons(r.reshape(n, -1, 2), _rect_corners(bound))
        return pts, cnt, polygon_area(pts, cnt)

    if p.shape[1] == 4 and g.shape[1] == 4:
        pb, gb = _intersect_boxes(p, bound), _intersect_boxes(g, bound)
        inter = _intersect_boxes(pb, gb)
        ia, pa, ga = inter[:, 2] * inter[:, 3], pb[:, 2] * pb[:, 3], gb[:, 2] * gb[:, 3]
    else:
        # clip the general side by the convex side (a rectangle when there is one)
        if p.shape[1] == 4:
            convex, general = p, g
        else:
            convex, general = g, p
        c_pts, c_cnt, c_area = clipped(convex)
        g_pts, g_cnt, g_area = clipped(general)
        if c_cnt is not None:
            # pad the convex clip polygon by repeating its last valid vertex (a zero-length edge)
            idx = np.minimum(np.arange(c_pts.shape[1])[None, :], np.maximum(c_cnt - 1, 0)[:, None])
            c_pts = np.take_along_axis(c_pts, idx[..., None], axis=1)
        if g_cnt is not None:
            idx = np.minimum(np.arange(g_pts.shape[1])[None, :], np.maximum(g_cnt - 1, 0)[:, None])
            g_pts = np.take_along_axis(g_pts, idx[..., None], axis=1)
        i_pts, i_cnt = clip_polygons(g_pts, c_pts)
        ia = polygon_area(i_pts, i_cnt)
        pa, ga = (c_area, g_area) if p.shape[1] == 4 else (g_area, c_area)
    # the intersection cannot exceed either area; guard against round-off in the clipping
    ia = np.minimum(ia, np.minimum(pa, ga))
    union = pa + ga - ia
    with np.errstate(invalid="ignore", divide="ignore"):
        iou = np.where(union > 0, ia / np.where(union > 0, union, 1.0), 0.0)
    iou = np.clip(iou, 0.0, 1.0)
    iou[nan] = np.nan
    return iou
