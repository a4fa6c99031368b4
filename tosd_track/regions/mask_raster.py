"""Pixel overlaps between any two VOT toolkit regions, masks included, as the toolkit counts them.

vot-toolkit 0.7.4's ``vot.region.raster.calculate_overlaps(first, second, bounds)``, frame by
frame: every region has pixel bounds (a rectangle's rounded ``x .. x + w - 1``, a polygon's
rounded min-max, a mask's set pixels plus its offset, an empty mask its offset, a special region
``(0, 0, 0, 0)``); two regions whose joint bounds span no more than one row or column overlap 1;
the raster window is the joint bounds clipped to the image ``[0, W-1] x [0, H-1]``, and a window
one pixel wide or tall gives 0; otherwise both regions are rasterised in the window and the
overlap is the pixels they share over the pixels either covers (0 when none).

Pairs of rectangles and polygons go to :func:`~tosd_track.regions.raster.raster_overlap`. Pairs
with a mask are counted here on per-row pixel spans: rectangles and polygons give theirs from the
same scan-line machinery, a mask gives its runs of set pixels (found once per mask), and the
shared pixels of two sets of spans are counted in one sorted sweep over all rows of all pairs.
The toolkit stores coordinates as float32; they are rounded from float32 here too.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .lists import MASK, POLYGON, RECTANGLE, SPECIAL, RegionList
from .masks import MaskRegion
from .raster import ScanRows, VOTRaster, _polygon_spans, raster_overlap, vot_union_window

__all__ = ["polygon_mask", "region_bounds", "region_is_empty", "toolkit_overlaps"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

_RULES = VOTRaster()


def _f32_round(a: FloatArray) -> FloatArray:
    return np.asarray(np.round(a.astype(np.float32).astype(np.float64)), dtype=np.float64)


def region_bounds(regions: RegionList) -> IntArray:
    """``(N, 4)`` pixel bounds ``(left, top, right, bottom)`` of each region, the toolkit's
    ``_region_bounds`` (see the module docstring)."""
    out = np.zeros((len(regions), 4), dtype=np.int64)
    p = _f32_round(np.nan_to_num(regions.params[:, :4]))
    rect = regions.kinds == RECTANGLE
    out[rect] = np.stack(
        [p[rect, 0], p[rect, 1], p[rect, 0] + p[rect, 2] - 1, p[rect, 1] + p[rect, 3] - 1], axis=1
    ).astype(np.int64)
    poly = regions.kinds == POLYGON
    if poly.any():
        q = _f32_round(regions.params[poly])
        xs, ys = q[:, 0::2], q[:, 1::2]
        out[poly] = np.stack(
            [np.nanmin(xs, 1), np.nanmin(ys, 1), np.nanmax(xs, 1), np.nanmax(ys, 1)], axis=1
        ).astype(np.int64)
    if len(regions.mask_frames):
        out[regions.mask_frames] = regions.mask_runs.bounds
    return out


def region_is_empty(regions: RegionList) -> NDArray[np.bool_]:
    """Per frame, whether the region is empty as the toolkit's ``is_empty`` says: a special
    region; a rectangle without positive width and height; a polygon whose float32 points span
    no width or no height; a mask per :meth:`~tosd_track.regions.masks.MaskRegion.is_empty`."""
    out = np.ones(len(regions), dtype=bool)
    p = regions.params.astype(np.float32)
    rect = regions.kinds == RECTANGLE
    out[rect] = ~((p[rect, 2] > 0) & (p[rect, 3] > 0))
    poly = regions.kinds == POLYGON
    if poly.any():
        xs, ys = p[poly, 0::2], p[poly, 1::2]
        flat = (np.nanmin(ys, 1) == np.nanmax(ys, 1)) | (np.nanmin(xs, 1) == np.nanmax(xs, 1))
        out[poly] = flat
    if len(regions.mask_frames):
        out[regions.mask_frames] = regions.mask_runs.empty
    return out


class _Flat:
    """Pixel spans as flat arrays: global scan row (over all pairs), first and last column."""

    def __init__(self) -> None:
        self.rows: list[IntArray] = []
        self.x0: list[IntArray] = []
        self.x1: list[IntArray] = []

    def add(self, rows: IntArray, x0: IntArray, x1: IntArray) -> None:
        self.rows.append(rows)
        self.x0.append(x0)
        self.x1.append(x1)

    def arrays(self) -> tuple[IntArray, IntArray, IntArray]:
        if not self.rows:
            z = np.zeros(0, dtype=np.int64)
            return z, z, z
        return np.concatenate(self.rows), np.concatenate(self.x0), np.concatenate(self.x1)


def _shape_spans(
    regions: RegionList,
    frames: IntArray,
    origin: IntArray,
    width: IntArray,
    height: IntArray,
    row0: IntArray,
    flat: _Flat,
) -> None:
    """Spans of the rectangles and polygons among ``frames`` in their pairs' windows."""
    kinds = regions.kinds[frames]
    nv = regions.n_values[frames]
    for kind, k in {(int(a), int(b)) for a, b in zip(kinds, nv, strict=True)}:
        if kind not in (RECTANGLE, POLYGON):
            continue
        sel = np.flatnonzero((kinds == kind) & (nv == k))
        r = _f32_round(regions.params[frames[sel], :k])
        org = origin[sel].astype(np.float64)
        rows = ScanRows.of(height[sel])
        if kind == RECTANGLE:
            spans = _RULES.rectangle_spans(r, org, width[sel], height[sel], rows)
        else:
            spans = _polygon_spans(
                r[:, 0::2] - org[:, :1], r[:, 1::2] - org[:, 1:2], rows, width[sel], _RULES
            )
        line, slot = np.nonzero(spans.valid)
        g = row0[sel][rows.pair[line]] + rows.y[line]
        flat.add(g, spans.starts[line, slot], spans.ends[line, slot])


def _mask_spans(
    regions: RegionList,
    frames: IntArray,
    origin: IntArray,
    width: IntArray,
    height: IntArray,
    row0: IntArray,
    flat: _Flat,
) -> None:
    """Runs of the masks among ``frames`` clipped to their pairs' windows (the toolkit's
    ``copy_mask``)."""
    sel = np.flatnonzero(regions.kinds[frames] == MASK)
    if not len(sel):
        return
    runs = regions.mask_runs.take(np.searchsorted(regions.mask_frames, frames[sel]))
    pair = np.repeat(sel, np.diff(runs.start))
    y = runs.row - origin[pair, 1]
    x0 = np.maximum(runs.x0 - origin[pair, 0], 0)
    x1 = np.minimum(runs.x1 - origin[pair, 0], width[pair] - 1)
    keep = (y >= 0) & (y < height[pair]) & (x1 >= x0)
    flat.add(row0[pair[keep]] + y[keep], x0[keep], x1[keep])


def _shared(
    a: tuple[IntArray, IntArray, IntArray], b: tuple[IntArray, IntArray, IntArray]
) -> tuple[IntArray, IntArray]:
    """Per span of one set (its scan row, and its pixels that the other set's spans cover).

    Each set's spans are disjoint within a row; with one integer key per pixel (row major),
    the other set, sorted, gives ``cover(k)``, its pixels before key ``k``, by a binary search,
    and a span ``[s, e]`` shares ``cover(e + 1) - cover(s)`` pixels with it.
    """
    if not len(a[0]) or not len(b[0]):
        return a[0], np.zeros(len(a[0]), dtype=np.int64)
    span = int(max(a[2].max(), b[2].max())) + 2
    keys = [(r * span + x0, r * span + x1 + 1) for r, x0, x1 in (a, b)]
    ordered = [bool((k[0][1:] >= k[0][:-1]).all()) for k in keys]
    rows = a[0]
    if ordered[0] and not ordered[1]:  # search the sorted one
        keys.reverse()
        rows = b[0]
    (qs, qe), (bs, be) = keys
    if not (ordered[0] or ordered[1]):
        order = np.argsort(bs, kind="stable")
        bs, be = bs[order], be[order]
    before = np.concatenate([[0], np.cumsum(be - bs)])

    def cover(k: IntArray) -> IntArray:
        j = np.searchsorted(bs, k, side="right") - 1
        jj = np.maximum(j, 0)
        return np.where(j >= 0, before[jj] + np.minimum(k, be[jj]) - bs[jj], 0)

    return rows, cover(qe) - cover(qs)


def _masked(
    first: RegionList, second: RegionList, idx: IntArray, rb: IntArray
) -> NDArray[np.floating[Any]]:
    """Overlaps of the pairs ``idx`` (one of them a mask) in their raster windows ``rb``."""
    origin = rb[idx, :2]
    width = rb[idx, 2] - rb[idx, 0] + 1
    height = rb[idx, 3] - rb[idx, 1] + 1
    row0 = np.cumsum(height) - height
    pair_of_row = np.repeat(np.arange(len(idx)), height)
    spans = []
    for regions in (first, second):
        flat = _Flat()
        _shape_spans(regions, idx, origin, width, height, row0, flat)
        _mask_spans(regions, idx, origin, width, height, row0, flat)
        spans.append(flat.arrays())
    n = len(idx)
    la, lb = (np.bincount(pair_of_row[s[0]], weights=s[2] - s[1] + 1, minlength=n) for s in spans)
    rows, seg = _shared(spans[0], spans[1])
    inter = np.bincount(pair_of_row[rows], weights=seg, minlength=n) if len(rows) else np.zeros(n)
    union = la + lb - inter
    return np.where(union > 0, inter / np.where(union > 0, union, 1), 0.0)


def _plain(
    first: RegionList, second: RegionList, idx: IntArray, wh: IntArray, out: FloatArray
) -> None:
    """Rectangle and polygon pairs, grouped by their number of values."""
    na, nb = first.n_values[idx], second.n_values[idx]
    for ka, kb in {(int(a), int(b)) for a, b in zip(na, nb, strict=True)}:
        sel = idx[(na == ka) & (nb == kb)]
        pa = first.params[sel, :ka].astype(np.float32).astype(np.float64)
        pb = second.params[sel, :kb].astype(np.float32).astype(np.float64)
        out[sel] = raster_overlap(pa, pb, wh[sel], "vot")


def toolkit_overlaps(first: RegionList, second: RegionList, bounds: ArrayLike) -> FloatArray:
    """Per frame, the overlap of ``first[i]`` and ``second[i]`` in the image ``bounds``
    ``(width, height)`` (one, or one per frame), exactly as vot-toolkit 0.7.4's
    ``calculate_overlaps`` (see the module docstring)."""
    n = len(first)
    if len(second) != n:
        raise ValueError(f"{n} regions against {len(second)}")
    wh = np.broadcast_to(np.asarray(bounds, dtype=np.int64), (n, 2))
    ba, bb = region_bounds(first), region_bounds(second)
    empty_both, rb, outside = vot_union_window(ba, bb, wh)
    out = np.where(empty_both, 1.0, 0.0)
    # a special region rasterises to nothing: it shares no pixel with anything
    todo = ~empty_both & ~outside & (first.kinds != SPECIAL) & (second.kinds != SPECIAL)
    has_mask = (first.kinds == MASK) | (second.kinds == MASK)
    plain = np.flatnonzero(todo & ~has_mask)
    if len(plain):
        _plain(first, second, plain, wh, out)
    masked = np.flatnonzero(todo & has_mask)
    if len(masked):
        out[masked] = _masked(first, second, masked, rb)
    return out


def polygon_mask(polygon: ArrayLike, width: int, height: int) -> MaskRegion:
    """The pixels of a polygon ``(x1, y1, x2, y2, ...)`` in a ``width x height`` image, as the
    toolkit rasterises it (``rasterize_polygon`` in the polygon's rounded bounds, here clipped to
    the image), cropped to its set pixels; an empty ``0 x 0`` mask at ``(0, 0)`` if none."""
    p = _f32_round(np.asarray(polygon, dtype=np.float64).reshape(1, -1))
    xs, ys = p[:, 0::2], p[:, 1::2]
    x0, y0 = max(int(xs.min()), 0), max(int(ys.min()), 0)
    x1, y1 = min(int(xs.max()), width - 1), min(int(ys.max()), height - 1)
    empty = MaskRegion(0, 0, np.zeros((0, 0), dtype=bool))
    if x1 < x0 or y1 < y0:
        return empty
    w, h = x1 - x0 + 1, y1 - y0 + 1
    rows = ScanRows.of(np.array([h], dtype=np.int64))
    spans = _polygon_spans(xs - x0, ys - y0, rows, np.array([w], dtype=np.int64), _RULES)
    line, slot = np.nonzero(spans.valid)
    edges = np.zeros((h, w + 1), dtype=np.int64)
    np.add.at(edges, (rows.y[line], spans.starts[line, slot]), 1)
    np.add.at(edges, (rows.y[line], spans.ends[line, slot] + 1), -1)
    full = MaskRegion(x0, y0, np.cumsum(edges, axis=1)[:, :w] > 0)
    if not full.mask.any():
        return empty
    left, top, right, bottom = full.local_bounds
    return MaskRegion(x0 + left, y0 + top, full.mask[top : bottom + 1, left : right + 1])
