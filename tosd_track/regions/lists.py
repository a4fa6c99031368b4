"""Per-frame regions of any VOT toolkit type, and the toolkit's text and binary files of them.

A :class:`RegionList` holds, for each frame, one region as vot-toolkit 0.7.4 (``vot.region``)
types it: ``SPECIAL`` (a code: 0 unknown, 1 initialisation, 2 failure), ``RECTANGLE``
(``x, y, w, h``), ``POLYGON`` (``x1, y1, x2, y2, ...``, 3 points or more) or ``MASK``
(:class:`~tosd_track.regions.masks.MaskRegion`). Coordinates are 0-based pixels as the files give them.

Text files (``groundtruth.txt``, ``<seq>_<n>.txt``) hold one region per line: one number (a
code), 4 (rectangle; any NaN makes the frame unknown), an even number >= 6 (polygon; NaN: unknown)
or ``m<x>,<y>,<w>,<h>,<rle...>`` (mask). Both forms read a rectangle or polygon holding a NaN as
unknown (code 0, the toolkit's ``parse_region``; its binary reader keeps the NaN, which its
rasteriser then turns into undefined integers), and one holding an infinity as an error naming
the line or frame. Binary trajectories (``.bin``) are ``<hI`` (version 1,
length) and per frame a type byte, then ``<I`` (code), ``<ffff`` (rectangle), ``<H`` n and 2n
``<f`` (polygon) or ``<hhHHH`` x, y, w, h, n and n ``<H`` runs (mask). The writers give the
toolkit's bytes.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import TosdError
from .masks import (
    BINARY_MAXSTRIDE,
    MaskRegion,
    MaskRuns,
    mask_text,
    parse_mask,
    rle_check,
    rle_decode,
    rle_encode,
)

__all__ = [
    "MASK",
    "POLYGON",
    "RECTANGLE",
    "SPECIAL",
    "RegionList",
    "parse_region_lines",
    "read_region_binary",
    "region_binary",
    "region_lines",
]

SPECIAL, RECTANGLE, POLYGON, MASK = 0, 1, 2, 3

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class _CodedMasks(Mapping[int, MaskRegion]):
    """Frame -> mask, each drawn from its run-length code only when asked for (then kept).

    ``frames`` ``(M,)`` frame of each mask, ``values`` the codes one after another, ``counts``
    each code's length, ``boxes`` each mask's ``(x, y, w, h)``; ``optimize`` crops them as the
    toolkit reads text (:func:`~tosd_track.regions.masks.parse_mask`).
    """

    def __init__(
        self,
        frames: IntArray,
        values: IntArray,
        counts: IntArray,
        boxes: IntArray,
        optimize: bool,
    ) -> None:
        self._at = {int(f): k for k, f in enumerate(frames)}
        self._first = np.cumsum(counts) - counts
        self._values, self._counts, self._boxes = values, counts, boxes
        self._optimize = optimize
        self._made: dict[int, MaskRegion] = {}

    def __getitem__(self, frame: int) -> MaskRegion:
        got = self._made.get(frame)
        if got is None:
            k = self._at[frame]
            x, y, w, h = (int(v) for v in self._boxes[k])
            runs = self._values[self._first[k] : self._first[k] + self._counts[k]]
            got = MaskRegion(x, y, rle_decode(runs, w, h))
            got = got.optimized() if self._optimize else got
            self._made[frame] = got
        return got

    def __iter__(self) -> Iterator[int]:
        return iter(self._at)

    def __len__(self) -> int:
        return len(self._at)


class _Remapped(Mapping[int, MaskRegion]):
    """The masks of another mapping under new frame numbers (``new -> old``), not copied."""

    def __init__(self, parent: Mapping[int, MaskRegion], keys: dict[int, int]) -> None:
        self._parent, self._keys = parent, keys

    def __getitem__(self, frame: int) -> MaskRegion:
        return self._parent[self._keys[frame]]

    def __iter__(self) -> Iterator[int]:
        return iter(self._keys)

    def __len__(self) -> int:
        return len(self._keys)


@dataclass(frozen=True, eq=False)
class RegionList:
    """Regions of N frames.

    Attributes:
        kinds: ``(N,)`` int8, ``SPECIAL``, ``RECTANGLE``, ``POLYGON`` or ``MASK``.
        codes: ``(N,)`` int64, the code of a special frame (0 elsewhere).
        params: ``(N, D)`` float64, a rectangle's 4 values or a polygon's 2K in the first columns,
            NaN in the others and on special and mask frames.
        masks: frame index -> mask, for the mask frames.
        coded: the masks' runs in frame order (:class:`~tosd_track.regions.masks.MaskRuns`) where a
            reader made them from the codes; else made from ``masks`` when first needed.
    """

    kinds: NDArray[np.int8]
    codes: NDArray[np.int64]
    params: FloatArray
    masks: Mapping[int, MaskRegion] = field(default_factory=dict)
    coded: MaskRuns | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        n = len(self.kinds)
        if len(self.codes) != n or len(self.params) != n:
            raise ValueError(f"{n} kinds, {len(self.codes)} codes and {len(self.params)} params")
        have = set(np.flatnonzero(self.kinds == MASK).tolist())
        if have != set(self.masks):
            raise ValueError("masks must be given exactly for the mask frames")
        if self.coded is not None and len(self.coded) != len(have):
            raise ValueError(f"runs of {len(self.coded)} masks for {len(have)} mask frames")

    def __len__(self) -> int:
        return len(self.kinds)

    @property
    def n_values(self) -> NDArray[np.int64]:
        """Per frame, how many numbers its rectangle or polygon has (0 elsewhere)."""
        return np.isfinite(self.params).sum(axis=1).astype(np.int64)

    @cached_property
    def mask_frames(self) -> NDArray[np.intp]:
        """The mask frames, in order."""
        return np.flatnonzero(self.kinds == MASK)

    @cached_property
    def mask_runs(self) -> MaskRuns:
        """The runs, bounds and emptiness of the masks, in frame order."""
        if self.coded is not None:
            return self.coded
        return MaskRuns.of_masks([self.masks[int(i)] for i in self.mask_frames])

    def subset(self, index: Sequence[int] | NDArray[np.intp]) -> RegionList:
        """The frames ``index`` (any order, repeats allowed) as a new list."""
        idx = np.asarray(index, dtype=np.intp).reshape(-1)
        new = np.flatnonzero(self.kinds[idx] == MASK)
        if not len(new):
            return RegionList(self.kinds[idx], self.codes[idx], self.params[idx])
        masks = _Remapped(self.masks, dict(zip(new.tolist(), idx[new].tolist(), strict=True)))
        coded = None
        if self.coded is not None or "mask_runs" in self.__dict__:
            coded = self.mask_runs.take(np.searchsorted(self.mask_frames, idx[new]))
        return RegionList(self.kinds[idx], self.codes[idx], self.params[idx], masks, coded)

    @classmethod
    def build(cls, items: Sequence[int | FloatArray | MaskRegion]) -> RegionList:
        """From per-frame items: an ``int`` code, an array of 4 (rectangle) or >= 6 values
        (polygon), or a mask."""
        n = len(items)
        width = max([4] + [len(r) for r in items if isinstance(r, np.ndarray)])
        kinds = np.zeros(n, dtype=np.int8)
        codes = np.zeros(n, dtype=np.int64)
        params = np.full((n, width), np.nan)
        masks: dict[int, MaskRegion] = {}
        for i, r in enumerate(items):
            if isinstance(r, MaskRegion):
                kinds[i] = MASK
                masks[i] = r
            elif isinstance(r, np.ndarray):
                kinds[i] = RECTANGLE if len(r) == 4 else POLYGON
                params[i, : len(r)] = r
            else:
                codes[i] = int(r)
        return cls(kinds, codes, params, masks)

    def item(self, i: int) -> int | FloatArray | MaskRegion:
        """Frame ``i`` as :meth:`build` takes it."""
        kind = self.kinds[i]
        if kind == MASK:
            return self.masks[i]
        if kind == SPECIAL:
            return int(self.codes[i])
        row = self.params[i]
        return row[np.isfinite(row)]


def _parse_line(line: str, error: type[TosdError], where: str) -> int | FloatArray | MaskRegion:
    text = line.strip()
    if text.startswith("m"):
        return parse_mask(text, error, where)
    try:
        values = [float(t) for t in text.split(",")]
    except ValueError:
        raise error(
            f"{where}: expected a code, a rectangle, a polygon or a mask, got {text!r}"
        ) from None
    if len(values) == 1:
        if not math.isfinite(values[0]):
            return 0
        if not 0 <= values[0] < 2**32:  # what the binary form (<I) holds
            raise error(f"{where}: code {text[:30]!r} out of range (0 to {2**32 - 1})")
        return int(values[0])
    if len(values) == 4 or (len(values) >= 6 and len(values) % 2 == 0):
        if any(math.isnan(v) for v in values):
            return 0  # the toolkit reads a region with a NaN as unknown
        if any(math.isinf(v) for v in values):
            raise error(f"{where}: infinite value in {text[:60]!r}")
        return np.array(values, dtype=np.float64)
    raise error(f"{where}: expected 1, 4 or an even number >= 6 of values, got {len(values)}")


def parse_region_lines(
    lines: Sequence[str], error: type[TosdError] = TosdError, source: str | Path = ""
) -> RegionList:
    """Regions of a text file's lines, as the toolkit's ``parse_region`` reads them."""
    fast = _parse_coded(lines, error, source)
    if fast is not None:
        return fast
    return RegionList.build(
        [_parse_line(ln, error, f"{source}:{i}") for i, ln in enumerate(lines, 1)]
    )


_LIMIT = 1 << 40  # larger numbers in a mask line: left to the line-by-line reader


def _parse_coded(
    lines: Sequence[str], error: type[TosdError], source: str | Path
) -> RegionList | None:
    """The lines' regions with the mask lines parsed all at once (runs found from the codes, the
    masks drawn only when asked for); ``None`` when anything is amiss, for the line-by-line
    reader to say what."""
    texts = [ln.strip() for ln in lines]
    at = [i for i, t in enumerate(texts) if t.startswith("m")]
    if not at:
        return None
    try:
        items: list[int | FloatArray | MaskRegion] = [
            0 if t.startswith("m") else _parse_line(t, error, "") for t in texts
        ]
        bodies = [texts[i][1:] for i in at]
        sizes = np.array([b.count(",") + 1 for b in bodies], dtype=np.int64)
        values = np.fromstring(",".join(bodies), dtype=np.int64, sep=",")
    except (TosdError, ValueError):
        return None
    if len(values) != sizes.sum() or (sizes < 5).any() or (np.abs(values) >= _LIMIT).any():
        return None
    first = np.cumsum(sizes) - sizes
    head = (first[:, None] + np.arange(4)).ravel()
    boxes = values[head].reshape(-1, 4)
    keep = np.ones(len(values), dtype=bool)
    keep[head] = False
    runs, counts = values[keep], sizes - 4
    if rle_check(runs, counts, boxes) is not None:
        return None
    frames = np.array(at, dtype=np.int64)
    out = RegionList.build(items)
    kinds = out.kinds.copy()
    kinds[frames] = MASK
    masks = _CodedMasks(frames, runs, counts, boxes, optimize=True)
    coded = MaskRuns.of_rle(runs, counts, boxes, optimize=True)
    return RegionList(kinds, out.codes, out.params, masks, coded)


def _float_text(v: float) -> str:
    return repr(float(np.float32(v)))


def region_lines(regions: RegionList) -> list[str]:
    """The toolkit's text lines of regions (``str(region)``), without line ends.

    Coordinates are stored as float32 by the toolkit and printed as Python floats (``10.5``,
    ``0.10000000149011612``).
    """
    out: list[str] = []
    for i in range(len(regions)):
        r = regions.item(i)
        if isinstance(r, MaskRegion):
            out.append(mask_text(r))
        elif isinstance(r, int):
            out.append(str(r))
        else:
            out.append(",".join(_float_text(v) for v in r))
    return out


def region_binary(regions: RegionList) -> bytes:
    """The toolkit's binary trajectory of regions (``write_trajectory_binary``)."""
    parts = [struct.pack("<hI", 1, len(regions))]
    for i in range(len(regions)):
        r = regions.item(i)
        if isinstance(r, MaskRegion):
            rle = rle_encode(r.mask, BINARY_MAXSTRIDE)
            h, w = r.mask.shape
            parts.append(struct.pack(f"<BhhHHH{len(rle)}H", 3, r.x, r.y, w, h, len(rle), *rle))
        elif isinstance(r, int):
            parts.append(struct.pack("<BI", 0, r))
        elif len(r) == 4:
            parts.append(struct.pack("<Bffff", 1, *r))
        else:
            parts.append(struct.pack(f"<BH{len(r)}f", 2, len(r) // 2, *r))
    return b"".join(parts)


def _coded(
    parts: list[NDArray[np.uint16]], boxes: list[tuple[int, int, int, int]]
) -> tuple[IntArray, IntArray, IntArray]:
    """The masks' codes one after another, their lengths and ``(x, y, w, h)`` as arrays."""
    values = np.concatenate([np.zeros(0, np.uint16), *parts]).astype(np.int64)
    counts = np.array([len(p) for p in parts], dtype=np.int64)
    return values, counts, np.array(boxes, dtype=np.int64).reshape(-1, 4)


def _check_masks(
    parts: list[NDArray[np.uint16]],
    boxes: list[tuple[int, int, int, int]],
    frames: list[int],
    error: type[TosdError],
    source: str | Path,
) -> None:
    """The error of the first mask whose code :func:`~tosd_track.regions.masks.rle_decode` refuses."""
    if not parts:
        return
    bad = rle_check(*_coded(parts, boxes))
    if bad is not None:
        raise error(f"{source}: frame {frames[bad[0]] + 1}: malformed mask: {bad[1]}")


_HEAD = struct.Struct("<hI")
_CODE = struct.Struct("<I")
_RECT = struct.Struct("<ffff")
_COUNT = struct.Struct("<H")
_MASK = struct.Struct("<hhHHH")


def read_region_binary(
    data: bytes, error: type[TosdError] = TosdError, source: str | Path = ""
) -> RegionList:
    """Regions of a binary trajectory (masks kept as stored, not cropped: the toolkit's
    ``read_trajectory_binary``)."""
    try:
        _, length = _HEAD.unpack_from(data, 0)
    except struct.error:
        raise error(f"{source}: truncated or not a VOT binary trajectory") from None
    if length > (len(data) - 6) // 5:  # every frame takes 5 bytes or more
        raise error(f"{source}: truncated or not a VOT binary trajectory")
    kinds = np.zeros(length, dtype=np.int8)
    codes = np.zeros(length, dtype=np.int64)
    shapes: list[tuple[int, tuple[float, ...]]] = []
    frames: list[int] = []
    boxes: list[tuple[int, int, int, int]] = []
    parts: list[NDArray[np.uint16]] = []
    off = 6
    try:
        for i in range(length):
            kind = data[off]
            off += 1
            if kind == SPECIAL:
                codes[i] = _CODE.unpack_from(data, off)[0]
                off += 4
            elif kind == RECTANGLE:
                shapes.append((i, _RECT.unpack_from(data, off)))
                off += 16
            elif kind == POLYGON:
                (n,) = _COUNT.unpack_from(data, off)
                if n < 3:
                    raise error(
                        f"{source}: frame {i + 1}: a polygon needs 3 points or more, got {n}"
                    )
                shapes.append((i, struct.unpack_from(f"<{2 * n}f", data, off + 2)))
                off += 2 + 8 * n
            elif kind == MASK:
                x, y, w, h, n = _MASK.unpack_from(data, off)
                if off + 10 + 2 * n > len(data):
                    raise struct.error("truncated")
                parts.append(np.frombuffer(data, dtype="<u2", count=n, offset=off + 10))
                off += 10 + 2 * n
                frames.append(i)
                boxes.append((x, y, w, h))
            else:
                raise error(f"{source}: frame {i + 1}: unknown region type {kind}")
    except (struct.error, IndexError, TosdError) as exc:
        _check_masks(parts, boxes, frames, error, source)  # an earlier frame's error first
        if isinstance(exc, TosdError):
            raise
        raise error(f"{source}: truncated or not a VOT binary trajectory") from None
    _check_masks(parts, boxes, frames, error, source)
    width = max([4] + [len(v) for _, v in shapes])
    params = np.full((length, width), np.nan)
    for i, v in shapes:
        if any(math.isnan(c) for c in v):
            continue  # unknown (code 0), as the text reader (the toolkit's parse_region) reads it
        if any(math.isinf(c) for c in v):
            what = "rectangle" if len(v) == 4 else "polygon"
            raise error(f"{source}: frame {i + 1}: infinite coordinate in a {what}")
        kinds[i] = RECTANGLE if len(v) == 4 else POLYGON
        params[i, : len(v)] = v
    if not frames:
        return RegionList(kinds, codes, params)
    at = np.array(frames, dtype=np.int64)
    kinds[at] = MASK
    values, counts, box = _coded(parts, boxes)
    masks = _CodedMasks(at, values, counts, box, optimize=False)
    return RegionList(kinds, codes, params, masks, MaskRuns.of_rle(values, counts, box, False))
