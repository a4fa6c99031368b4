"""Pixel-level region overlap as the VOT toolkit and the pysot toolkit compute it.

Both toolkits rasterise regions to whole pixels with a scan-line algorithm and count pixels;
exact geometric areas (:func:`tosd_track.regions.overlap.region_overlap`) differ from theirs by up
to about 0.01 in accuracy on VOT2018. To reproduce their figures we implement the same
rasterisation here, written from their documented behaviour and vectorised over all frames:
rather than drawing masks, every region is turned into per-row pixel spans, and the overlap is
counted span against span.

``convention="vot"`` (vot-toolkit 0.7–0.9, ``vot.region.raster``):
  coordinates rounded half-to-even; a rectangle covers pixels ``x .. x+w-1``; polygon scan lines
  take a node for every edge crossing or touching the row (horizontal edges too); the raster
  window is the union of both regions' pixel bounds clipped to ``[0, W-1] x [0, H-1]``; two
  empty regions overlap 1.
``convention="pysot"`` (pysot toolkit's ``region.c``, non-legacy rasterisation):
  a rectangle is the polygon of its corners ``x .. x+w``; coordinates (stored as float32) rounded
  half away from zero; horizontal edges give no node; the window is the union of both regions'
  floor/ceil bounds clipped to ``[0, W] x [0, H]`` (inclusive, so ``W + 1`` columns); regions
  whose bounding boxes do not overlap score 0.

Every difference between the two lives in one :class:`RasterRules` subclass per toolkit
(:class:`VOTRaster`, :class:`PysotRaster`); the scan-line machinery is shared.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, ClassVar, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["RASTER_RULES", "PysotRaster", "RasterRules", "VOTRaster", "raster_overlap"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]
NumArray = NDArray[np.number[Any]]
_BIG = np.int64(1) << 40
_CHUNK_ROWS = 1 << 15


class Spans(NamedTuple):
    """Per scan line, up to S disjoint inclusive pixel spans ``starts .. ends`` where ``valid``."""

    starts: IntArray
    ends: IntArray
    valid: BoolArray


@dataclass(frozen=True, eq=False)
class ScanRows:
    """The scan lines of a chunk of pairs: each line's pair (index in the chunk) and its y."""

    pair: IntArray
    y: IntArray

    @classmethod
    def of(cls, heights: IntArray) -> ScanRows:
        pair = np.repeat(np.arange(len(heights)), heights)
        y = np.arange(heights.sum()) - np.repeat(np.cumsum(heights) - heights, heights)
        return cls(pair, y)


@dataclass(frozen=True, eq=False)
class Window:
    """Where each pair is rasterised, and the overlaps of the pairs that need no counting.

    ``pred``/``gt`` are the regions as the rules rasterise them (rounded), ``origin`` the
    window's top-left pixel, ``width``/``height`` its size, ``todo`` the pairs to count and
    ``out`` the overlaps of the others (and 0 for the pairs to count).
    """

    pred: FloatArray
    gt: FloatArray
    origin: FloatArray
    width: IntArray
    height: IntArray
    todo: BoolArray
    out: FloatArray


def _one_span(left: FloatArray, right: FloatArray, valid: BoolArray) -> Spans:
    return Spans(left[:, None].astype(np.int64), right[:, None].astype(np.int64), valid[:, None])


class RasterRules(ABC):
    """How one toolkit rounds regions, places the raster window and fills scan lines."""

    name: ClassVar[Literal["vot", "pysot"]]
    #: a horizontal edge on a scan line gives a node (at its vertex)
    flat_edges_give_nodes: ClassVar[bool]
    #: a scan line whose two nodes are equal is empty
    equal_nodes_empty: ClassVar[bool]

    @abstractmethod
    def window(self, p: FloatArray, g: FloatArray, wh: FloatArray) -> Window:
        """Rounded regions and raster windows of pairs ``p``, ``g`` (NaN already zeroed)."""

    @abstractmethod
    def rectangle_spans(
        self, r: FloatArray, origin: FloatArray, width: IntArray, height: IntArray, rows: ScanRows
    ) -> Spans:
        """Spans of rounded rectangles ``r`` (as :meth:`window` returned them)."""

    @abstractmethod
    def fill_step(
        self, cond: BoolArray, a: IntArray, b: IntArray, i: IntArray, n: IntArray, w: IntArray
    ) -> tuple[BoolArray, BoolArray]:
        """One step of the fill loop over nodes ``a = x[i]``, ``b = x[i + 1]`` of the rows
        where ``cond``: which rows stop (``brk``) and which skip one node (``dup``)."""

    @abstractmethod
    def ratio(self, inter: NumArray, union: NumArray) -> NDArray[np.floating[Any]]:
        """Overlap from the pixel counts."""


def vot_union_window(
    pb: NDArray[Any], gb: NDArray[Any], wh: NDArray[Any]
) -> tuple[BoolArray, NDArray[Any], BoolArray]:
    """The VOT toolkit's raster window of two regions' bounds ``(x0, y0, x1, y1)`` (inclusive)
    in an image of ``wh = (width, height)`` per pair: whether their union is empty, the union
    clipped to the image ``rb``, and whether that is empty (the pair lies outside)."""
    u = np.concatenate([np.minimum(pb[:, :2], gb[:, :2]), np.maximum(pb[:, 2:], gb[:, 2:])], axis=1)
    empty_both = (u[:, 0] >= u[:, 2]) | (u[:, 1] >= u[:, 3])
    rb = np.stack(
        [
            np.maximum(0, u[:, 0]),
            np.maximum(0, u[:, 1]),
            np.minimum(wh[:, 0] - 1, u[:, 2]),
            np.minimum(wh[:, 1] - 1, u[:, 3]),
        ],
        axis=1,
    )
    outside = (rb[:, 0] >= rb[:, 2]) | (rb[:, 1] >= rb[:, 3])
    return empty_both, rb, outside


class VOTRaster(RasterRules):
    """vot-toolkit 0.7–0.9, ``vot.region.raster``."""

    name = "vot"
    flat_edges_give_nodes = True
    equal_nodes_empty = False

    def window(self, p: FloatArray, g: FloatArray, wh: FloatArray) -> Window:
        pr, gr = np.round(p), np.round(g)  # numpy rounds half to even, as the toolkit's numba
        empty_both, rb, outside = vot_union_window(_vot_bounds(pr), _vot_bounds(gr), wh)
        return Window(
            pred=pr,
            gt=gr,
            origin=rb[:, :2],
            width=(rb[:, 2] - rb[:, 0] + 1).astype(np.int64),
            height=(rb[:, 3] - rb[:, 1] + 1).astype(np.int64),
            todo=~empty_both & ~outside,
            out=np.where(empty_both, 1.0, 0.0),
        )

    def rectangle_spans(
        self, r: FloatArray, origin: FloatArray, width: IntArray, height: IntArray, rows: ScanRows
    ) -> Spans:
        # a rectangle covers pixels x .. x + w - 1, y .. y + h - 1
        ox, oy = origin[:, 0], origin[:, 1]
        absr = ox + width - 1
        hit = ~(
            (r[:, 0] > absr)
            | (r[:, 0] + r[:, 2] - 1 < ox)
            | (r[:, 1] > oy + height - 1)
            | (r[:, 1] + r[:, 3] - 1 < oy)
        )
        at = rows.pair
        left = np.maximum(0, r[:, 0] - ox)[at]
        right = np.minimum(np.minimum(absr, r[:, 0] + r[:, 2] - 1 - ox), width - 1)[at]
        top = np.maximum(0, r[:, 1] - oy)[at]
        bottom = (r[:, 1] + r[:, 3] - 1 - oy)[at]
        return _one_span(
            left, right, hit[at] & (rows.y >= top) & (rows.y <= bottom) & (right >= left)
        )

    def fill_step(
        self, cond: BoolArray, a: IntArray, b: IntArray, i: IntArray, n: IntArray, w: IntArray
    ) -> tuple[BoolArray, BoolArray]:
        brk = cond & (a >= w)
        dup = cond & ~brk & (a == b) & (i < n - 2)
        return brk, dup

    def ratio(self, inter: NumArray, union: NumArray) -> NDArray[np.floating[Any]]:
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(union > 0, inter / np.where(union > 0, union, 1), 0.0)


class PysotRaster(RasterRules):
    """pysot toolkit's ``region.c``, non-legacy rasterisation."""

    name = "pysot"
    flat_edges_give_nodes = False
    equal_nodes_empty = True

    def window(self, p: FloatArray, g: FloatArray, wh: FloatArray) -> Window:
        pp, gp = _as_polygon(p), _as_polygon(g)
        b32 = _f32(wh)
        pb, gb = _pysot_bounds(pp, b32), _pysot_bounds(gp, b32)
        x0 = np.minimum(pb[:, 0], gb[:, 0])
        y0 = np.minimum(pb[:, 1], gb[:, 1])
        width = (np.trunc(np.maximum(pb[:, 2], gb[:, 2]) - x0) + 1).astype(np.int64)
        height = (np.trunc(np.maximum(pb[:, 3], gb[:, 3]) - y0) + 1).astype(np.int64)
        a1 = (pb[:, 2] - pb[:, 0]) * (pb[:, 3] - pb[:, 1])
        a2 = (gb[:, 2] - gb[:, 0]) * (gb[:, 3] - gb[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            tiny = (a1 / a2 < 1e-10) | (a2 / a1 < 1e-10) | (width < 1) | (height < 1)
            il, it = np.maximum(pb[:, 0], gb[:, 0]), np.maximum(pb[:, 1], gb[:, 1])
            ir, ib = np.minimum(pb[:, 2], gb[:, 2]), np.minimum(pb[:, 3], gb[:, 3])
            inter = (ir - il) * (ib - it)
            bo = np.maximum(0, inter / (a1 + a2 - inter))
        return Window(
            pred=_round_c(pp),  # a rectangle's rounded corners
            gt=_round_c(gp),
            origin=np.stack([x0, y0], axis=1),
            width=width,
            height=height,
            todo=~tiny & ~(bo == 0),
            out=np.zeros(len(p)),
        )

    def rectangle_spans(
        self, r: FloatArray, origin: FloatArray, width: IntArray, height: IntArray, rows: ScanRows
    ) -> Spans:
        # the polygon of the rounded corners: its vertical edges give the nodes x0 and x1 on rows
        # y0..y1, horizontal edges none, and equal nodes are skipped (zero width is empty)
        xl, xr = r[:, 0] - origin[:, 0], r[:, 2] - origin[:, 0]
        yt, yb = r[:, 1] - origin[:, 1], r[:, 5] - origin[:, 1]
        at = rows.pair
        a, b = np.minimum(xl, xr)[at], np.maximum(xl, xr)[at]
        t, btm = np.minimum(yt, yb)[at], np.maximum(yt, yb)[at]
        w_r = width[at]
        v = (rows.y >= t) & (rows.y <= btm) & (t != btm) & (a != b) & (a < w_r) & (b >= 0)
        return _one_span(np.maximum(a, 0), np.minimum(b, w_r - 1), v)

    def fill_step(
        self, cond: BoolArray, a: IntArray, b: IntArray, i: IntArray, n: IntArray, w: IntArray
    ) -> tuple[BoolArray, BoolArray]:
        dup = cond & (a == b)
        brk = cond & ~dup & (a >= w)
        return brk, dup

    def ratio(self, inter: NumArray, union: NumArray) -> NDArray[np.floating[Any]]:
        with np.errstate(invalid="ignore", divide="ignore"):
            return (inter / union).astype(np.float32)  # region.c returns a C float


RASTER_RULES: dict[str, RasterRules] = {"vot": VOTRaster(), "pysot": PysotRaster()}


def _f32(a: FloatArray) -> FloatArray:
    return a.astype(np.float32).astype(np.float64)


def _round_c(a: FloatArray) -> FloatArray:
    a32 = _f32(a)
    return np.where(a32 >= 0, np.floor(a32 + 0.5), np.ceil(a32 - 0.5))


def _as_polygon(r: FloatArray) -> FloatArray:
    if r.shape[1] != 4:
        return r
    x, y, w, h = r.T
    return np.stack([x, y, x + w, y, x + w, y + h, x, y + h], axis=1)


def _vot_bounds(rr: FloatArray) -> FloatArray:
    """Pixel bounds ``(left, top, right, bottom)`` of rounded VOT regions."""
    if rr.shape[1] == 4:
        return np.stack(
            [rr[:, 0], rr[:, 1], rr[:, 0] + rr[:, 2] - 1, rr[:, 1] + rr[:, 3] - 1], axis=1
        )
    xs, ys = rr[:, 0::2], rr[:, 1::2]
    return np.stack(
        [np.round(xs.min(1)), np.round(ys.min(1)), np.round(xs.max(1)), np.round(ys.max(1))],
        axis=1,
    )


def _pysot_bounds(poly: FloatArray, b32: FloatArray) -> FloatArray:
    """Floor/ceil bounds of float32 polygons, clipped to ``[0, W] x [0, H]``."""
    q = _f32(poly)
    xs, ys = q[:, 0::2], q[:, 1::2]
    return np.stack(
        [
            np.maximum(np.floor(xs.min(1)), 0),
            np.maximum(np.floor(ys.min(1)), 0),
            np.minimum(np.ceil(xs.max(1)), b32[:, 0]),
            np.minimum(np.ceil(ys.max(1)), b32[:, 1]),
        ],
        axis=1,
    )


def _scan_nodes(
    px: FloatArray, py: FloatArray, rows: ScanRows, rules: RasterRules
) -> tuple[FloatArray, IntArray]:
    """Per scan line, the sorted x of the polygon's nodes (``inf`` past the last) and their count.

    Per edge (vertex i and the previous vertex j = i - 1): the rows it crosses or touches are
    exactly ``[min(yi, yj), max(yi, yj)]`` (the five scan-line conditions of both toolkits reduce
    to that on rounded coordinates), and its node is ``x_i + (y - y_i) / (y_j - y_i) * (x_j - x_i)``
    truncated toward zero.
    """
    pxj, pyj = np.roll(px, 1, axis=1), np.roll(py, 1, axis=1)
    lo_e, hi_e = np.minimum(np.trunc(py), np.trunc(pyj)), np.maximum(np.trunc(py), np.trunc(pyj))
    r_e = pyj - py
    flat = r_e == 0
    r_safe = np.where(flat, 1.0, r_e)
    k_e = pxj - px
    at = rows.pair
    y = rows.y[:, None].astype(np.float64)
    hit = (y >= lo_e[at]) & (y <= hi_e[at])
    xs = px[at]
    # the toolkits' order of operations, ((y - y_i) / r) * k, so that truncation agrees
    node = np.trunc(xs + (y - py[at]) / r_safe[at] * k_e[at])
    if rules.flat_edges_give_nodes:
        node = np.where(flat[at], xs, node)
    else:
        hit &= ~flat[at]
    nodes = np.where(hit, node, np.inf)
    nodes.sort(axis=1)
    return nodes, hit.sum(axis=1)


def _polygon_spans(
    px: FloatArray, py: FloatArray, rows: ScanRows, width: IntArray, rules: RasterRules
) -> Spans:
    """Scan-line spans of rounded polygons: per row, up to K/2 disjoint inclusive spans.

    ``px``, ``py`` are ``(N, K)`` vertex coordinates already relative to each window.
    """
    nodes, n = _scan_nodes(px, py, rows, rules)
    w = width[rows.pair]
    kk = nodes.shape[1]
    n_slots = max(kk // 2, 1)
    starts = np.zeros((len(rows.y), n_slots), dtype=np.int64)
    ends = np.zeros((len(rows.y), n_slots), dtype=np.int64)
    valid = np.zeros((len(rows.y), n_slots), dtype=bool)
    # fast path, most rows: two nodes, one span
    two = n == 2
    a = np.where(two, nodes[:, 0], 0).astype(np.int64)
    b = np.where(two, nodes[:, 1 % kk], 0).astype(np.int64)
    ok = two & (a < w) & (b >= 0)
    if rules.equal_nodes_empty:
        ok &= a != b
    starts[:, 0], ends[:, 0], valid[:, 0] = np.maximum(a, 0), np.minimum(b, w - 1), ok
    # rows through vertices (three or more nodes): the toolkits' fill loop, step by step
    many = np.flatnonzero(n > 2)
    if len(many):
        st, en, va = _fill_spans(nodes[many], n[many], w[many], rules, n_slots)
        starts[many], ends[many], valid[many] = st, en, va
    return Spans(starts, ends, valid)


def _fill_spans(
    nodes: FloatArray, n: IntArray, w: IntArray, rules: RasterRules, n_slots: int
) -> Spans:
    """The toolkits' fill loop on rows of three or more nodes, merged into ``n_slots`` spans."""
    sub = np.where(np.isfinite(nodes), nodes, 0).astype(np.int64)
    m, kk = sub.shape
    i = np.zeros(m, dtype=np.int64)
    active = np.ones(m, dtype=bool)
    st = np.zeros((m, kk), dtype=np.int64)
    en = np.zeros((m, kk), dtype=np.int64)
    va = np.zeros((m, kk), dtype=bool)
    ar = np.arange(m)
    for step in range(kk):
        cond = active & (i < n - 1)
        active = cond
        if not cond.any():
            break
        a_s = sub[ar, np.minimum(i, kk - 1)]
        b_s = sub[ar, np.minimum(i + 1, kk - 1)]
        brk, dup = rules.fill_step(cond, a_s, b_s, i, n, w)
        active &= ~brk
        go = cond & ~brk & ~dup
        st[:, step] = np.maximum(a_s, 0)
        en[:, step] = np.minimum(b_s, w - 1)
        va[:, step] = go & (b_s >= 0)
        i = i + dup + 2 * go
    st, en, va = _merge(st, en, va)
    order = np.argsort(~va, axis=1, kind="stable")[:, :n_slots]
    return Spans(
        np.take_along_axis(st, order, axis=1),
        np.take_along_axis(en, order, axis=1),
        np.take_along_axis(va, order, axis=1),
    )


def _merge(starts: IntArray, ends: IntArray, valid: BoolArray) -> Spans:
    """Merge spans that touch or overlap; spans arrive sorted by start, left to right."""
    starts, ends, valid = starts.copy(), ends.copy(), valid.copy()
    last_end = np.full(len(starts), -_BIG)
    last_idx = np.full(len(starts), -1)
    for s in range(starts.shape[1]):
        v = valid[:, s]
        join = v & (last_idx >= 0) & (starts[:, s] <= last_end)
        rows = np.flatnonzero(join)
        if len(rows):
            li = last_idx[rows]
            starts[rows, s] = np.minimum(starts[rows, s], starts[rows, li])
            ends[rows, s] = np.maximum(ends[rows, s], ends[rows, li])
            valid[rows, li] = False
        last_end = np.where(v, np.maximum(ends[:, s], np.where(join, last_end, -_BIG)), last_end)
        last_idx = np.where(v, s, last_idx)
    return Spans(starts, ends, valid)


def _length(s: Spans) -> IntArray:
    return np.where(s.valid, s.ends - s.starts + 1, 0).sum(axis=1)


def _intersection(a: Spans, b: Spans) -> IntArray:
    lo = np.maximum(a.starts[:, :, None], b.starts[:, None, :])
    hi = np.minimum(a.ends[:, :, None], b.ends[:, None, :])
    ok = a.valid[:, :, None] & b.valid[:, None, :]
    return np.where(ok, np.maximum(hi - lo + 1, 0), 0).sum(axis=(1, 2))


def _chunks(idx: IntArray, height: IntArray) -> Iterator[IntArray]:
    """``idx`` in consecutive chunks of about ``_CHUNK_ROWS`` scan lines (temporaries in cache)."""
    cuts = np.searchsorted(
        np.cumsum(height[idx]), np.arange(_CHUNK_ROWS, max(int(height[idx].sum()), 1), _CHUNK_ROWS)
    )
    for part in np.split(idx, cuts):
        if len(part):
            yield part


def _region_spans(
    r: FloatArray, is_rect: bool, win: Window, idx: IntArray, rows: ScanRows, rules: RasterRules
) -> Spans:
    """Spans of the rounded regions ``r`` (rows ``idx`` of the window) on the chunk's lines."""
    org, ww = win.origin[idx], win.width[idx]
    if is_rect:
        return rules.rectangle_spans(r, org, ww, win.height[idx], rows)
    return _polygon_spans(r[:, 0::2] - org[:, :1], r[:, 1::2] - org[:, 1:2], rows, ww, rules)


def _count(
    win: Window, rect: tuple[bool, bool], idx: IntArray, rules: RasterRules
) -> NDArray[np.floating[Any]]:
    """Overlaps of the pairs ``idx``: pixels shared over pixels covered, line by line."""
    rows = ScanRows.of(win.height[idx])
    sa = _region_spans(win.pred[idx], rect[0], win, idx, rows, rules)
    sb = _region_spans(win.gt[idx], rect[1], win, idx, rows, rules)
    la = np.bincount(rows.pair, weights=_length(sa), minlength=len(idx))
    lb = np.bincount(rows.pair, weights=_length(sb), minlength=len(idx))
    li = np.bincount(rows.pair, weights=_intersection(sa, sb), minlength=len(idx))
    return rules.ratio(li, la + lb - li)


def raster_overlap(
    pred: ArrayLike, gt: ArrayLike, bounds: ArrayLike, convention: Literal["vot", "pysot"] = "vot"
) -> FloatArray:
    """Overlaps of region pairs counted in pixels, as the chosen toolkit counts them.

    ``pred``/``gt``: ``(N, 4)`` rectangles or ``(N, 2K)`` polygons; ``bounds``: the image
    ``(width, height)`` (one, or one per row) as the toolkit is given it. Rows with NaN give NaN.
    """
    if convention not in RASTER_RULES:
        raise ValueError(f"unknown convention {convention!r}: expected 'vot' or 'pysot'")
    rules = RASTER_RULES[convention]
    p = np.atleast_2d(np.asarray(pred, dtype=np.float64))
    g = np.atleast_2d(np.asarray(gt, dtype=np.float64))
    n = len(p)
    if len(g) != n:
        raise ValueError(f"{n} predicted regions but {len(g)} ground-truth regions")
    wh = np.broadcast_to(np.asarray(bounds, dtype=np.float64), (n, 2))
    nan = np.isnan(p).any(axis=1) | np.isnan(g).any(axis=1)
    win = rules.window(np.nan_to_num(p), np.nan_to_num(g), wh)
    rect = (p.shape[1] == 4, g.shape[1] == 4)
    out = win.out
    for idx in _chunks(np.flatnonzero(win.todo & ~nan), win.height):
        out[idx] = _count(win, rect, idx, rules)
    out[nan] = np.nan
    return out
