"""Reader for the VOT layout.

``<root>/list.txt`` names the sequences; each ``<root>/<seq>/`` holds its frames (in ``color/``
as the VOT toolkit lays them out, or at the sequence root as in older releases), a
``groundtruth.txt`` with one region per line (4 values: rectangle ``x,y,w,h``; an even number
>= 6: polygon ``x1,y1,x2,y2,...``; ``nan``: unknown; ``m<x>,<y>,<w>,<h>,<rle...>``: a mask, as
VOT2020 and later annotate), optional per-frame ``*.tag``/``*.label`` files with one 0/1 per line
and ``*.value`` files with one number per line (``anchor.value``: VOT2020's initialisation
frames).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import DatasetError
from ..files.textio import parse_number_lines, read_lines
from ..regions.lists import POLYGON, RECTANGLE, RegionList, parse_region_lines
from ..regions.shapes import (
    init_box,
    polygons_to_boxes_minmax,
    regions_to_polygons,
)
from .annotations import image_size
from .sequence import IMAGE_SUFFIXES, Sequence

__all__ = ["load_vot", "load_vot_sequence"]


def _valid_region_count(n: int) -> bool:
    return n == 1 or n == 4 or (n >= 6 and n % 2 == 0)


def _frames(seq_dir: Path) -> list[Path]:
    for folder in (seq_dir / "color", seq_dir):
        if folder.is_dir():
            frames = sorted(
                p
                for p in folder.iterdir()
                if p.suffix.lower() in IMAGE_SUFFIXES and p.stem.isdigit()
            )
            if frames:
                return frames
    return []


def _tags(seq_dir: Path, n: int) -> dict[str, NDArray[np.bool_]]:
    tags: dict[str, NDArray[np.bool_]] = {}
    for p in sorted([*seq_dir.glob("*.tag"), *seq_dir.glob("*.label")]):
        lines = read_lines(p, DatasetError)
        if len(lines) != n:
            raise DatasetError(f"{p}: {len(lines)} lines but the sequence has {n} frames")
        try:
            values = np.array([float(v) for v in lines]) > 0
        except ValueError:
            bad = next(i for i, v in enumerate(lines, 1) if not _is_number(v))
            raise DatasetError(f"{p}:{bad}: expected 0 or 1, got {lines[bad - 1]!r}") from None
        tags[p.stem] = values
    return tags


def _values(seq_dir: Path, n: int) -> dict[str, NDArray[np.float64]]:
    """Per-frame numbers of the ``*.value`` files, one per line (the toolkit's ``values``)."""
    values: dict[str, NDArray[np.float64]] = {}
    for p in sorted(seq_dir.glob("*.value")):
        lines = read_lines(p, DatasetError)
        if len(lines) != n:
            raise DatasetError(f"{p}: {len(lines)} values but the sequence has {n} frames")
        try:
            values[p.stem] = np.array([float(v) for v in lines])
        except ValueError:
            bad = next(i for i, v in enumerate(lines, 1) if not _is_number(v))
            raise DatasetError(f"{p}:{bad}: expected a number, got {lines[bad - 1]!r}") from None
    return values


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


@dataclass(frozen=True, eq=False)
class _GroundTruth:
    """What a ``groundtruth.txt`` gives a :class:`Sequence`."""

    boxes: NDArray[np.float64]
    polygons: NDArray[np.float64] | None
    init: tuple[float, ...]
    regions: RegionList


def _shape_ground_truth(gt_path: Path) -> _GroundTruth:
    """Rectangles and polygons (no mask)."""
    rows = parse_number_lines(
        gt_path, DatasetError, _valid_region_count, "4 values (rectangle) or >= 6 (polygon)"
    )
    for i, r in enumerate(rows, 1):
        if len(r) == 1 and not np.isnan(r[0]):
            raise DatasetError(f"{gt_path}:{i}: a single value must be nan (unknown), got {r[0]}")
    if not rows:
        raise DatasetError(f"{gt_path}: ground-truth file is empty")
    # a sequence annotated only with rectangles keeps them as rectangles (the VOT toolkit's
    # Rectangle regions, rasterised differently from polygons); otherwise everything is a polygon
    rect_only = all(len(r) in (1, 4) for r in rows)
    polygons = None if rect_only else regions_to_polygons(rows)
    if polygons is None:
        boxes = np.stack([r if len(r) == 4 else np.full(4, np.nan) for r in rows])
    else:
        boxes = polygons_to_boxes_minmax(polygons)
    # from the first region as annotated: its padded row would turn a triangle into a 4-point
    # polygon and get pysot's rectangle formula
    init = init_box(rows[0]) if len(rows[0]) != 1 else tuple(float(v) for v in boxes[0])
    # as the toolkit reads them: a region with a NaN is unknown (code 0)
    items = [0 if np.isnan(r).any() else r for r in rows]
    return _GroundTruth(boxes, polygons, init, RegionList.build(items))


def _mask_ground_truth(gt_path: Path, size: tuple[int, int]) -> _GroundTruth:
    """Ground truth with masks (VOT2020 and later); boxes are the toolkit's rectangles of them
    (``Mask.convert``: ``w = right - left``; NaN for an empty mask), found from the masks'
    runs without drawing them."""
    regions = parse_region_lines(read_lines(gt_path, DatasetError), DatasetError, gt_path)
    w, h = size
    boxes = np.full((len(regions), 4), np.nan)
    rect = np.flatnonzero(regions.kinds == RECTANGLE)
    boxes[rect] = regions.params[rect, :4]
    for i in np.flatnonzero(regions.kinds == POLYGON):
        row = regions.params[i]
        boxes[i] = polygons_to_boxes_minmax(row[np.isfinite(row)])[0]
    frames, runs = regions.mask_frames, regions.mask_runs
    if len(frames):
        left, top, right, bottom = runs.bounds.T
        full = np.diff(runs.start) > 0  # a mask with set pixels
        outside = full & ((left < 0) | (top < 0) | (right >= w) | (bottom >= h))
        if outside.any():
            k = int(np.flatnonzero(outside)[0])
            raise DatasetError(
                f"{gt_path}:{frames[k] + 1}: mask pixels {left[k]}..{right[k]} x "
                f"{top[k]}..{bottom[k]} outside the {w} x {h} image"
            )
        got = np.stack([left, top, right - left, bottom - top], axis=1).astype(np.float64)
        boxes[frames] = np.where(full[:, None], got, np.nan)
    return _GroundTruth(boxes, None, tuple(float(v) for v in boxes[0]), regions)


def _holds_masks(gt_path: Path) -> bool:
    return any(line.lstrip().startswith("m") for line in read_lines(gt_path, DatasetError))


def _metadata(seq_dir: Path) -> dict[str, str]:
    """The toolkit's ``sequence`` file (``key=value`` lines: ``fps``, ``name``...), if any."""
    path = seq_dir / "sequence"
    if not path.is_file():
        return {}
    meta = {}
    for line in read_lines(path, DatasetError):
        key, sep, value = line.partition("=")
        if sep and key.strip():
            meta[key.strip()] = value.strip()
    return meta


def load_vot_sequence(seq_dir: str | Path) -> Sequence:
    """Load one VOT sequence folder."""
    seq_dir = Path(seq_dir)
    if not seq_dir.is_dir():
        raise DatasetError(f"{seq_dir}: sequence folder not found")
    gt_path = seq_dir / "groundtruth.txt"
    if not gt_path.is_file():
        raise DatasetError(f"{seq_dir}: no groundtruth.txt")
    frames = _frames(seq_dir)
    if not frames:
        raise DatasetError(f"sequence {seq_dir.name}: no frames in {seq_dir}")
    w, h = image_size(frames[0])  # from the header where it says for sure
    if _holds_masks(gt_path):
        gt = _mask_ground_truth(gt_path, (w, h))
    else:
        gt = _shape_ground_truth(gt_path)
    n = len(gt.boxes)
    if len(frames) != n:
        raise DatasetError(
            f"sequence {seq_dir.name}: {len(frames)} frames but {n} ground-truth lines"
        )
    return Sequence(
        name=seq_dir.name,
        frames=tuple(frames),
        boxes=gt.boxes,
        size=(w, h),
        polygons=gt.polygons,
        tags=_tags(seq_dir, n),
        values=_values(seq_dir, n),
        init_box=gt.init,  # type: ignore[arg-type]
        meta=_metadata(seq_dir),
        toolkit_regions=gt.regions,
    )


def load_vot(root: str | Path) -> list[Sequence]:
    """Load the sequences named by ``<root>/list.txt``, in its order."""
    root = Path(root)
    if not root.is_dir():
        raise DatasetError(f"{root}: dataset folder not found")
    list_path = root / "list.txt"
    if not list_path.is_file():
        raise DatasetError(
            f"{root}: no list.txt (expected the VOT layout: list.txt naming one sequence folder "
            "per line)"
        )
    names = [n.strip() for n in read_lines(list_path, DatasetError) if n.strip()]
    if not names:
        raise DatasetError(f"{list_path}: lists no sequences")
    return [load_vot_sequence(root / n) for n in names]
