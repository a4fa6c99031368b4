"""Reader for the VOT layout.

``<root>/list.txt`` names the sequences; each ``<root>/<seq>/`` holds its frames (in ``color/``
as the VOT toolkit lays them out, or at the sequence root as in older releases), a
``groundtruth.txt`` with one region per line (4 values: rectangle ``x,y,w,h``; an even number
>= 6: polygon ``x1,y1,x2,y2,...``; ``nan``: unknown) and optional per-frame ``*.tag``/``*.label``
files with one 0/1 per line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import DatasetError
from ..regions import boxes_to_polygons, init_box, polygons_to_boxes_minmax
from .sequence import IMAGE_SUFFIXES, Sequence, read_image
from .textio import parse_number_lines, read_lines

__all__ = ["load_vot", "load_vot_sequence", "regions_to_polygons"]


def _valid_region_count(n: int) -> bool:
    return n == 1 or n == 4 or (n >= 6 and n % 2 == 0)


def regions_to_polygons(rows: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    """Stack VOT region rows into ``(N, 2K)`` polygons; rectangles become 4 corners, unknown NaN.

    Shorter polygons are padded to the common width (at least 8) by repeating their last point:
    the area and the min-max box are unchanged, the point count is not (see
    :func:`~tosd_track.regions.init_box`).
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


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def load_vot_sequence(seq_dir: str | Path) -> Sequence:
    """Load one VOT sequence folder."""
    seq_dir = Path(seq_dir)
    if not seq_dir.is_dir():
        raise DatasetError(f"{seq_dir}: sequence folder not found")
    gt_path = seq_dir / "groundtruth.txt"
    if not gt_path.is_file():
        raise DatasetError(f"{seq_dir}: no groundtruth.txt")
    rows = parse_number_lines(
        gt_path, DatasetError, _valid_region_count, "4 values (rectangle) or >= 6 (polygon)"
    )
    for i, r in enumerate(rows, 1):
        if len(r) == 1 and not np.isnan(r[0]):
            raise DatasetError(f"{gt_path}:{i}: a single value must be nan (unknown), got {r[0]}")
    if not rows:
        raise DatasetError(f"{gt_path}: ground-truth file is empty")
    frames = _frames(seq_dir)
    if len(frames) != len(rows):
        raise DatasetError(
            f"sequence {seq_dir.name}: {len(frames)} frames but {len(rows)} ground-truth lines"
        )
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
    h, w = read_image(frames[0]).shape[:2]
    return Sequence(
        name=seq_dir.name,
        frames=tuple(frames),
        boxes=boxes,
        size=(w, h),
        polygons=polygons,
        tags=_tags(seq_dir, len(rows)),
        init_box=init,  # type: ignore[arg-type]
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
