"""Mask regions as the VOT toolkit (0.7.4, ``vot.region``) stores them.

A mask region is a boolean array placed in the image at an integer pixel offset: pixel
``mask[i, j]`` is image pixel ``(x + j, y + i)`` (0-based, x to the right, y down). VOT2020 and
later annotate and report targets as masks, written in text as ``m<x>,<y>,<w>,<h>,<rle...>``: the
offset, the array's width and height, and a run-length code of the array read row by row,
alternating runs of 0s and 1s and starting with 0s (a mask whose first pixel is set starts with a
run of length 0).

Two quirks of the toolkit are kept, since its figures depend on them:

* reading a text mask crops it to its set pixels (``Mask(optimize=True)``), and takes a mask whose
  right-most set pixel is in column 0 of its array for empty (``bounds[2] == 0``), so a mask one
  pixel wide reads as an empty ``0 x 0`` mask at ``(0, 0)``;
* a mask is *empty* for the multistart analyses when its right-most or bottom-most set pixel is in
  column or row 0 of its own array (``Mask.is_empty``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import TosdError

__all__ = [
    "BINARY_MAXSTRIDE",
    "MaskRegion",
    "MaskRuns",
    "mask_text",
    "parse_mask",
    "rle_decode",
    "rle_encode",
]

BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]

#: longest run the toolkit writes in its binary trajectories (runs are ``uint16`` there)
BINARY_MAXSTRIDE = 255 * 255
#: longest run the toolkit writes in text (``mask_to_rle``'s default)
TEXT_MAXSTRIDE = 100_000_000


@dataclass(frozen=True, eq=False)
class MaskRegion:
    """A boolean ``(h, w)`` array whose top-left pixel is image pixel ``(x, y)``.

    The array is read-only (a copy of the one given), so that what is derived from it once
    (bounds, runs) stays true.
    """

    x: int
    y: int
    mask: BoolArray

    def __post_init__(self) -> None:
        m = np.asarray(self.mask)
        if m.ndim != 2:
            raise ValueError(f"a mask is a 2-D array, got shape {m.shape}")
        m = m.astype(bool)  # a copy
        m.setflags(write=False)
        object.__setattr__(self, "mask", m)
        object.__setattr__(self, "x", int(self.x))
        object.__setattr__(self, "y", int(self.y))

    @cached_property
    def runs(self) -> tuple[IntArray, IntArray, IntArray]:
        """Image row, first and last column (inclusive) of each run of set pixels, row by row."""
        padded = np.zeros((self.mask.shape[0], self.mask.shape[1] + 2), dtype=np.int8)
        padded[:, 1:-1] = self.mask
        d = np.diff(padded, axis=1)
        rs, cs = np.nonzero(d == 1)
        _, ce = np.nonzero(d == -1)
        return rs + self.y, cs + self.x, ce - 1 + self.x

    @cached_property
    def local_bounds(self) -> tuple[int, int, int, int]:
        """``(left, top, right, bottom)`` of the set pixels in the array (inclusive), ``(0, 0, 0,
        0)`` when none is set (the toolkit's ``mask_bounds``)."""
        rows = np.flatnonzero(self.mask.any(axis=1))
        if not len(rows):
            return (0, 0, 0, 0)
        cols = np.flatnonzero(self.mask.any(axis=0))
        return (int(cols[0]), int(rows[0]), int(cols[-1]), int(rows[-1]))

    @property
    def bounds(self) -> tuple[int, int, int, int]:
        """``(left, top, right, bottom)`` in image pixels, inclusive (an empty mask: its offset)."""
        left, top, right, bottom = self.local_bounds
        return (left + self.x, top + self.y, right + self.x, bottom + self.y)

    def is_empty(self) -> bool:
        """Empty as the toolkit's ``Mask.is_empty`` says (see the module docstring)."""
        _, _, right, bottom = self.local_bounds
        return right == 0 or bottom == 0

    def optimized(self) -> MaskRegion:
        """Cropped to its set pixels as the toolkit crops a mask it reads from text."""
        left, top, right, bottom = self.local_bounds
        if right == 0:  # the toolkit's test for an empty mask (see the module docstring)
            return MaskRegion(0, 0, np.zeros((0, 0), dtype=bool))
        return MaskRegion(
            self.x + left, self.y + top, self.mask[top : bottom + 1, left : right + 1].copy()
        )

    @classmethod
    def from_image(cls, full: ArrayLike) -> MaskRegion:
        """The mask of a whole-image array (non-zero is set), cropped to its set pixels."""
        return cls(0, 0, np.asarray(full) != 0).optimized()

    def to_image(self, width: int, height: int) -> BoolArray:
        """The mask drawn into a ``(height, width)`` image; pixels outside it are dropped."""
        out = np.zeros((height, width), dtype=bool)
        h, w = self.mask.shape
        x0, y0 = max(self.x, 0), max(self.y, 0)
        x1, y1 = min(self.x + w, width), min(self.y + h, height)
        if x1 > x0 and y1 > y0:
            out[y0:y1, x0:x1] = self.mask[y0 - self.y : y1 - self.y, x0 - self.x : x1 - self.x]
        return out


def rle_encode(mask: ArrayLike, maxstride: int = TEXT_MAXSTRIDE) -> list[int]:
    """Run lengths of a 2-D mask read row by row, as the toolkit's ``mask_to_rle``.

    Runs alternate 0s and 1s starting with 0s; a run longer than ``maxstride`` is split into
    ``maxstride, 0, maxstride, 0, ..., rest``. An empty array gives ``[0]``.
    """
    v = np.asarray(mask).reshape(-1) != 0
    if v.size == 0:
        return [0]
    change = np.flatnonzero(v[1:] != v[:-1]) + 1
    runs = np.diff(np.concatenate([[0], change, [v.size]]))
    q = (runs - 1) // maxstride  # how many (maxstride, 0) pairs precede each run's rest
    rest = runs - q * maxstride
    out = np.zeros(int((2 * q + 1).sum()), dtype=np.int64)
    ends = np.cumsum(2 * q + 1)
    out[ends - 1] = rest
    starts = ends - (2 * q + 1)
    pair = np.repeat(starts, 2 * q) + _ramp(2 * q)
    out[pair] = np.where(_ramp(2 * q) % 2 == 0, maxstride, 0)
    return ([0] if v[0] else []) + out.tolist()


def _ramp(counts: IntArray) -> IntArray:
    """``0, 1, ..., c - 1`` for each count ``c``, concatenated."""
    total = int(counts.sum())
    return np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)


def rle_decode(rle: ArrayLike, width: int, height: int) -> BoolArray:
    """The ``(height, width)`` mask of a run-length code (runs past the last are 0s).

    Raises ``ValueError`` for a negative run or runs longer than the mask.
    """
    runs = np.asarray(rle, dtype=np.int64).reshape(-1)
    if width < 0 or height < 0:
        raise ValueError(f"mask size {width} x {height} is negative")
    if (runs < 0).any():
        raise ValueError(f"negative run length {int(runs[runs < 0][0])}")
    if runs.sum() > width * height:
        raise ValueError(f"runs cover {int(runs.sum())} pixels, the mask has {width * height}")
    flat = np.repeat(np.arange(len(runs)) % 2 == 1, runs)
    out = np.zeros(width * height, dtype=bool)
    out[: len(flat)] = flat
    return out.reshape(height, width)


@dataclass(frozen=True, eq=False)
class MaskRuns:
    """The set pixels of M masks as runs, in image pixels, with what the scorer needs of each
    mask, made in one vectorised pass (no mask array drawn).

    Attributes:
        start: ``(M + 1,)`` the runs of mask ``k`` are entries ``start[k] .. start[k + 1] - 1``.
        row, x0, x1: ``(R,)`` image row, first and last column (inclusive) of each run, row by
            row; runs of one row may touch (a run the code splits), never overlap.
        bounds: ``(M, 4)`` :attr:`MaskRegion.bounds` of each mask.
        empty: ``(M,)`` :meth:`MaskRegion.is_empty` of each mask.
    """

    start: IntArray
    row: IntArray
    x0: IntArray
    x1: IntArray
    bounds: IntArray
    empty: NDArray[np.bool_]

    def __len__(self) -> int:
        return len(self.start) - 1

    def take(self, index: IntArray) -> MaskRuns:
        """The masks ``index`` (any order, repeats allowed), in that order."""
        idx = np.asarray(index, dtype=np.intp)
        counts = self.start[idx + 1] - self.start[idx]
        at = np.repeat(self.start[idx], counts) + _ramp(counts)
        start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        return MaskRuns(
            start, self.row[at], self.x0[at], self.x1[at], self.bounds[idx], self.empty[idx]
        )

    @classmethod
    def of_masks(cls, masks: list[MaskRegion]) -> MaskRuns:
        """From mask regions (their :attr:`MaskRegion.runs`)."""
        runs = [m.runs for m in masks]
        counts = np.array([len(r[0]) for r in runs], dtype=np.int64)
        start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)

        def cat(k: int) -> IntArray:
            return np.concatenate([np.zeros(0, np.int64), *(r[k] for r in runs)]).astype(np.int64)

        bounds = np.array([m.bounds for m in masks], dtype=np.int64).reshape(-1, 4)
        empty = np.array([m.is_empty() for m in masks], dtype=bool)
        return cls(start, cat(0), cat(1), cat(2), bounds, empty)

    @classmethod
    def of_rle(
        cls, values: IntArray, counts: IntArray, boxes: IntArray, optimize: bool
    ) -> MaskRuns:
        """From run-length codes: mask ``k``'s code is the next ``counts[k]`` entries of
        ``values``, its offset and array size ``boxes[k] = (x, y, w, h)``; ``optimize``: the
        masks as the toolkit reads text (:meth:`MaskRegion.optimized`: a mask whose right-most
        set pixel is in column 0 is the empty mask at ``(0, 0)``), else as stored (``.bin``).

        The codes must be valid (:func:`rle_check`).
        """
        m = len(counts)
        x, y, w = boxes[:, 0], boxes[:, 1], boxes[:, 2]
        first = np.cumsum(counts) - counts
        owner = np.repeat(np.arange(m), counts)
        cs = np.concatenate([[0], np.cumsum(values)])
        local = cs[:-1] - cs[first][owner]  # each run's first flat index in its mask
        ones = ((np.arange(len(values)) - first[owner]) % 2 == 1) & (values > 0)
        s, k = local[ones], owner[ones]
        e = s + values[ones] - 1
        wk = w[k]
        r0, r1 = s // wk, e // wk
        pieces = r1 - r0 + 1
        at = np.repeat(np.arange(len(s)), pieces)
        step = _ramp(pieces)
        row = r0[at] + step
        x0 = np.where(step == 0, (s % wk)[at], 0)
        x1 = np.where(row == r1[at], (e % wk)[at], wk[at] - 1)
        kk = k[at]
        n_runs = np.bincount(kk, minlength=m)
        has = n_runs > 0
        start = np.concatenate([[0], np.cumsum(n_runs)]).astype(np.int64)
        local_b = np.zeros((m, 4), dtype=np.int64)
        if len(kk):
            b0 = start[:-1][has]
            local_b[has, 0] = np.minimum.reduceat(x0, b0)
            local_b[has, 1] = row[b0]
            local_b[has, 2] = np.maximum.reduceat(x1, b0)
            local_b[has, 3] = row[start[1:][has] - 1]
        off = np.stack([x, y, x, y], axis=1)
        if not optimize:
            empty = (local_b[:, 2] == 0) | (local_b[:, 3] == 0)
            return cls(start, row + y[kk], x0 + x[kk], x1 + x[kk], local_b + off, empty)
        gone = local_b[:, 2] == 0  # read as the empty mask at (0, 0)
        bounds = np.where(gone[:, None], 0, local_b + off)
        empty = gone | (local_b[:, 2] == local_b[:, 0]) | (local_b[:, 3] == local_b[:, 1])
        keep = ~gone[kk]
        n_runs = np.where(gone, 0, n_runs)
        start = np.concatenate([[0], np.cumsum(n_runs)]).astype(np.int64)
        kk = kk[keep]
        return cls(start, row[keep] + y[kk], x0[keep] + x[kk], x1[keep] + x[kk], bounds, empty)


def rle_check(values: IntArray, counts: IntArray, boxes: IntArray) -> tuple[int, str] | None:
    """The first mask whose run-length code :func:`rle_decode` refuses, and why (its message);
    ``None`` if all are valid (see :meth:`MaskRuns.of_rle` for the arguments)."""
    w, h = boxes[:, 2], boxes[:, 3]
    first = np.cumsum(counts) - counts
    cs = np.concatenate([[0], np.cumsum(values)])
    owner = np.repeat(np.arange(len(counts)), counts)
    negative = np.zeros(len(counts), dtype=bool)
    negative[owner[values < 0]] = True
    bad = negative | (w < 0) | (h < 0) | (cs[first + counts] - cs[first] > w * h)
    if not bad.any():
        return None
    k = int(np.flatnonzero(bad)[0])
    try:
        rle_decode(values[first[k] : first[k] + counts[k]], int(w[k]), int(h[k]))
    except ValueError as exc:
        return k, str(exc)
    raise AssertionError("rle_check and rle_decode disagree")  # pragma: no cover


def parse_mask(text: str, error: type[TosdError] = TosdError, where: str = "") -> MaskRegion:
    """A mask from its text form ``m<x>,<y>,<w>,<h>,<rle...>`` (the leading ``m`` optional),
    cropped as the toolkit reads it (:meth:`MaskRegion.optimized`).

    A malformed form is an ``error`` whose message starts with ``where`` (a file and line).
    """
    body = text.strip()
    body = body[1:] if body.startswith("m") else body
    prefix = f"{where}: " if where else ""
    try:
        values = [int(v) for v in body.split(",")]
    except ValueError:
        raise error(
            f"{prefix}a mask is m<x>,<y>,<w>,<h>,<runs...> in integers, got {text!r}"
        ) from None
    if len(values) < 5:
        raise error(f"{prefix}a mask needs x, y, w, h and at least one run, got {text!r}")
    x, y, w, h = values[:4]
    try:
        mask = rle_decode(values[4:], w, h)
    except ValueError as exc:
        raise error(f"{prefix}malformed mask run-length code: {exc}") from None
    return MaskRegion(x, y, mask).optimized()


def mask_text(region: MaskRegion) -> str:
    """The toolkit's text form of a mask, ``m<x>,<y>,<w>,<h>,<rle...>`` (``str(Mask)``)."""
    h, w = region.mask.shape
    runs = ",".join(str(v) for v in rle_encode(region.mask))
    return f"m{region.x},{region.y},{w},{h},{runs}"
