"""Pixel-level region overlap as the VOT toolkit and the pysot toolkit compute it.

Both toolkits rasterise regions to whole pixels with a scan-line algorithm and count pixels;
exact geometric areas (:func:`tosd_track.metrics.overlap.region_overlap`) differ from theirs by up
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
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["raster_overlap"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
_BIG = np.int64(1) << 40
_CHUNK_ROWS = 1 << 15


def _round_vot(a: FloatArray) -> FloatArray:
    return np.round(a)  # numpy rounds half to even, as the toolkit's numba code does


def _round_c(a: FloatArray) -> FloatArray:
    a32 = a.astype(np.float32).astype(np.float64)
    return np.where(a32 >= 0, np.floor(a32 + 0.5), np.ceil(a32 - 0.5))


def _polygon_spans(
    px: FloatArray,
    py: FloatArray,
    row_pair: IntArray,
    row_y: IntArray,
    width: IntArray,
    convention: Literal["vot", "pysot"],
) -> tuple[IntArray, IntArray, NDArray[np.bool_]]:
    """Scan-line spans of rounded polygons: per row, up to K/2 disjoint inclusive spans.

    ``px``, ``py`` are ``(N, K)`` vertex coordinates already relative to each window; rows are
    given by their pair index and their y within the window.
    """
    # per edge (vertex i and the previous vertex j = i - 1): the rows it crosses or touches are
    # exactly [min(yi, yj), max(yi, yj)] (the five scan-line conditions of both toolkits reduce
    # to that on rounded coordinates), and its node is x_i + (y - y_i) / (y_j - y_i) * (x_j - x_i)
    # truncated toward zero
    pxj, pyj = np.roll(px, 1, axis=1), np.roll(py, 1, axis=1)
    lo_e, hi_e = np.minimum(np.trunc(py), np.trunc(pyj)), np.maximum(np.trunc(py), np.trunc(pyj))
    r_e = pyj - py
    flat = r_e == 0
    r_safe = np.where(flat, 1.0, r_e)
    k_e = pxj - px
    y = row_y[:, None].astype(np.float64)
    hit = (y >= lo_e[row_pair]) & (y <= hi_e[row_pair])
    xs = px[row_pair]
    # the toolkits' order of operations, ((y - y_i) / r) * k, so that truncation agrees
    node = np.trunc(xs + (y - py[row_pair]) / r_safe[row_pair] * k_e[row_pair])
    if convention == "vot":
        node = np.where(flat[row_pair], xs, node)
    else:
        hit &= ~flat[row_pair]
    nodes = np.where(hit, node, np.inf)
    nodes.sort(axis=1)
    n = hit.sum(axis=1)
    w = width[row_pair]
    kk = nodes.shape[1]
    n_slots = max(kk // 2, 1)
    starts = np.zeros((len(row_y), n_slots), dtype=np.int64)
    ends = np.zeros((len(row_y), n_slots), dtype=np.int64)
    valid = np.zeros((len(row_y), n_slots), dtype=bool)
    # fast path, most rows: two nodes, one span
    two = n == 2
    a = np.where(two, nodes[:, 0], 0).astype(np.int64)
    b = np.where(two, nodes[:, 1 % kk], 0).astype(np.int64)
    ok = two & (a < w) & (b >= 0)
    if convention == "pysot":
        ok &= a != b  # equal nodes are skipped, and with them the row
    starts[:, 0], ends[:, 0], valid[:, 0] = np.maximum(a, 0), np.minimum(b, w - 1), ok
    # rows through vertices (three or more nodes): the toolkits' fill loop, step by step
    rows = np.flatnonzero(n > 2)
    if len(rows):
        sub = np.where(np.isfinite(nodes[rows]), nodes[rows], 0).astype(np.int64)
        ns, ws = n[rows], w[rows]
        m = len(rows)
        i = np.zeros(m, dtype=np.int64)
        active = np.ones(m, dtype=bool)
        st = np.zeros((m, kk), dtype=np.int64)
        en = np.zeros((m, kk), dtype=np.int64)
        va = np.zeros((m, kk), dtype=bool)
        ar = np.arange(m)
        for step in range(kk):
            cond = active & (i < ns - 1)
            active = cond
            if not cond.any():
                break
            a_s = sub[ar, np.minimum(i, kk - 1)]
            b_s = sub[ar, np.minimum(i + 1, kk - 1)]
            if convention == "vot":
                brk = cond & (a_s >= ws)
                dup = cond & ~brk & (a_s == b_s) & (i < ns - 2)
            else:
                dup = cond & (a_s == b_s)
                brk = cond & ~dup & (a_s >= ws)
            active &= ~brk
            go = cond & ~brk & ~dup
            st[:, step] = np.maximum(a_s, 0)
            en[:, step] = np.minimum(b_s, ws - 1)
            va[:, step] = go & (b_s >= 0)
            i = i + dup + 2 * go
        st, en, va = _merge(st, en, va)
        order = np.argsort(~va, axis=1, kind="stable")[:, :n_slots]
        starts[rows] = np.take_along_axis(st, order, axis=1)
        ends[rows] = np.take_along_axis(en, order, axis=1)
        valid[rows] = np.take_along_axis(va, order, axis=1)
    return starts, ends, valid


def _merge(
    starts: IntArray, ends: IntArray, valid: NDArray[np.bool_]
) -> tuple[IntArray, IntArray, NDArray[np.bool_]]:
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
    return starts, ends, valid


def _length(starts: IntArray, ends: IntArray, valid: NDArray[np.bool_]) -> IntArray:
    return np.where(valid, ends - starts + 1, 0).sum(axis=1)


def _intersection(
    a: tuple[IntArray, IntArray, NDArray[np.bool_]], b: tuple[IntArray, IntArray, NDArray[np.bool_]]
) -> IntArray:
    lo = np.maximum(a[0][:, :, None], b[0][:, None, :])
    hi = np.minimum(a[1][:, :, None], b[1][:, None, :])
    ok = a[2][:, :, None] & b[2][:, None, :]
    return np.where(ok, np.maximum(hi - lo + 1, 0), 0).sum(axis=(1, 2))


def _as_polygon(r: FloatArray) -> FloatArray:
    if r.shape[1] != 4:
        return r
    x, y, w, h = r.T
    return np.stack([x, y, x + w, y, x + w, y + h, x, y + h], axis=1)


def raster_overlap(
    pred: ArrayLike, gt: ArrayLike, bounds: ArrayLike, convention: Literal["vot", "pysot"] = "vot"
) -> FloatArray:
    """Overlaps of region pairs counted in pixels, as the chosen toolkit counts them.

    ``pred``/``gt``: ``(N, 4)`` rectangles or ``(N, 2K)`` polygons; ``bounds``: the image
    ``(width, height)`` (one, or one per row) as the toolkit is given it. Rows with NaN give NaN.
    """
    p = np.atleast_2d(np.asarray(pred, dtype=np.float64))
    g = np.atleast_2d(np.asarray(gt, dtype=np.float64))
    n = len(p)
    if len(g) != n:
        raise ValueError(f"{n} predicted regions but {len(g)} ground-truth regions")
    wh = np.broadcast_to(np.asarray(bounds, dtype=np.float64), (n, 2))
    nan = np.isnan(p).any(axis=1) | np.isnan(g).any(axis=1)
    p, g = np.nan_to_num(p), np.nan_to_num(g)
    out = np.zeros(n)
    if convention == "vot":
        regs = []
        for r in (p, g):
            rr = _round_vot(r)
            if r.shape[1] == 4:
                b = np.stack(
                    [rr[:, 0], rr[:, 1], rr[:, 0] + rr[:, 2] - 1, rr[:, 1] + rr[:, 3] - 1], axis=1
                )
            else:
                xs, ys = rr[:, 0::2], rr[:, 1::2]
                b = np.stack(
                    [
                        np.round(xs.min(1)),
                        np.round(ys.min(1)),
                        np.round(xs.max(1)),
                        np.round(ys.max(1)),
                    ],
                    axis=1,
                )
            regs.append((rr, b))
        (pr, pb), (gr, gb) = regs
        rect = (p.shape[1] == 4, g.shape[1] == 4)
        u = np.stack(
            [
                np.minimum(pb[:, 0], gb[:, 0]),
                np.minimum(pb[:, 1], gb[:, 1]),
                np.maximum(pb[:, 2], gb[:, 2]),
                np.maximum(pb[:, 3], gb[:, 3]),
            ],
            axis=1,
        )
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
        todo = ~empty_both & ~outside & ~nan
        out[empty_both] = 1.0
        origin = rb[:, :2]
        width = (rb[:, 2] - rb[:, 0] + 1).astype(np.int64)
        height = (rb[:, 3] - rb[:, 1] + 1).astype(np.int64)
    else:
        pp, gp = _as_polygon(p), _as_polygon(g)
        pr, gr = _round_c(pp), _round_c(gp)
        rect = (p.shape[1] == 4, g.shape[1] == 4)  # pr/gr hold their rounded corners
        b32 = wh.astype(np.float32).astype(np.float64)

        def pbounds(poly: FloatArray) -> FloatArray:
            q = poly.astype(np.float32).astype(np.float64)
            xs, ys = q[:, 0::2], q[:, 1::2]
            lb = np.stack(
                [np.floor(xs.min(1)), np.floor(ys.min(1)), np.ceil(xs.max(1)), np.ceil(ys.max(1))],
                axis=1,
            )
            return np.stack(
                [
                    np.maximum(lb[:, 0], 0),
                    np.maximum(lb[:, 1], 0),
                    np.minimum(lb[:, 2], b32[:, 0]),
                    np.minimum(lb[:, 3], b32[:, 1]),
                ],
                axis=1,
            )

        pb, gb = pbounds(pp), pbounds(gp)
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
        todo = ~tiny & ~(bo == 0) & ~nan
        origin = np.stack([x0, y0], axis=1)
    all_idx = np.flatnonzero(todo)
    # chunks of about _CHUNK_ROWS scan lines keep the temporaries in cache
    bounds_at = np.searchsorted(
        np.cumsum(height[all_idx]),
        np.arange(_CHUNK_ROWS, max(int(height[all_idx].sum()), 1), _CHUNK_ROWS),
    )
    for idx in np.split(all_idx, bounds_at):
        if not len(idx):
            continue
        hh, ww, org = height[idx], width[idx], origin[idx]
        row_pair = np.repeat(np.arange(len(idx)), hh)
        row_y = np.arange(hh.sum()) - np.repeat(np.cumsum(hh) - hh, hh)
        spans = []
        for r, is_rect in ((pr[idx], rect[0]), (gr[idx], rect[1])):
            if convention == "vot" and is_rect:
                rel_l = r[:, 0] - org[:, 0]
                rel_t = r[:, 1] - org[:, 1]
                rel_r = r[:, 0] + r[:, 2] - 1 - org[:, 0]
                rel_b = r[:, 1] + r[:, 3] - 1 - org[:, 1]
                absr = org[:, 0] + ww - 1
                hit = ~(
                    (r[:, 0] > absr)
                    | (r[:, 0] + r[:, 2] - 1 < org[:, 0])
                    | (r[:, 1] > org[:, 1] + hh - 1)
                    | (r[:, 1] + r[:, 3] - 1 < org[:, 1])
                )
                left = np.maximum(0, rel_l)[row_pair]
                right = np.minimum(np.minimum(absr, rel_r), ww - 1)[row_pair]
                top = np.maximum(0, rel_t)[row_pair]
                bottom = rel_b[row_pair]
                v = hit[row_pair] & (row_y >= top) & (row_y <= bottom) & (right >= left)
                spans.append(
                    (
                        left[:, None].astype(np.int64),
                        right[:, None].astype(np.int64),
                        v[:, None],
                    )
                )
            elif is_rect:
                # pysot rasterises a rectangle as the polygon of its rounded corners: its
                # vertical edges give the nodes x0 and x1 on rows y0..y1, horizontal edges none,
                # and equal nodes are skipped (a zero-width rectangle is empty)
                xl, xr = r[:, 0] - org[:, 0], r[:, 2] - org[:, 0]
                yt, yb = r[:, 1] - org[:, 1], r[:, 5] - org[:, 1]
                a, b = np.minimum(xl, xr)[row_pair], np.maximum(xl, xr)[row_pair]
                t, btm = np.minimum(yt, yb)[row_pair], np.maximum(yt, yb)[row_pair]
                w_r = ww[row_pair]
                v = (row_y >= t) & (row_y <= btm) & (t != btm) & (a != b) & (a < w_r) & (b >= 0)
                spans.append(
                    (
                        np.maximum(a, 0)[:, None].astype(np.int64),
                        np.minimum(b, w_r - 1)[:, None].astype(np.int64),
                        v[:, None],
                    )
                )
            else:
                px = r[:, 0::2] - org[:, :1]
                py = r[:, 1::2] - org[:, 1:2]
                spans.append(_polygon_spans(px, py, row_pair, row_y, ww, convention))
        la = np.bincount(row_pair, weights=_length(*spans[0]), minlength=len(idx))
        lb = np.bincount(row_pair, weights=_length(*spans[1]), minlength=len(idx))
        li = np.bincount(row_pair, weights=_intersection(spans[0], spans[1]), minlength=len(idx))
        union = la + lb - li
        with np.errstate(invalid="ignore", divide="ignore"):
            if convention == "vot":
                out[idx] = np.where(union > 0, li / np.where(union > 0, union, 1), 0.0)
            else:
                # region.c returns a C float
                out[idx] = (li / union).astype(np.float32)
    out[nan] = np.nan
    return out
