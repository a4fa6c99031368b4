"""Datasets described by the pysot toolkit's JSON files (``OTB100.json``, ``VOT2018.json``, ...).

Layout: ``{seq: {"video_dir", "init_rect", "img_names", "gt_rect", "attr" | per-frame tag
lists, "width"/"height" (VOT)}}``. The ground truth is taken from the JSON; frames are found
through ``img_names``, relative to ``images`` (default: the JSON's folder), and need not exist
for scoring: VOT image bounds come from ``width``/``height``. The real files' quirks are kept as
they are: sequences that start late (Tiger1 from image 6, David 300-770, BlurCar1/3/4), 5-digit
names (Board), all-zero last boxes (Board, Twinnings), split sequences sharing one image folder
(Jogging-1/2, Skating2-1/2, Human4-2), rectangles among polygons (VOT2018 conduction1) and
empty tag lists (``[]``, ignored as pysot ignores them).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DatasetError
from ..regions import polygons_to_boxes_area, polygons_to_boxes_minmax
from .sequence import FrameList, Sequence
from .vot import regions_to_polygons

__all__ = ["VOT_TAGS", "load_pysot_json"]

VOT_TAGS = ("camera_motion", "illum_change", "motion_change", "size_change", "occlusion")
_REQUIRED = ("img_names", "gt_rect")


def _rows(path: Path, name: str, gt: Any) -> list[np.ndarray]:
    if not isinstance(gt, list) or not gt:
        raise DatasetError(f"{path}: sequence {name!r}: gt_rect must be a non-empty list")
    try:  # fast path: every row has the same valid length
        arr = np.asarray(gt, dtype=np.float64)
        if arr.ndim == 2 and (arr.shape[1] == 4 or (arr.shape[1] >= 6 and arr.shape[1] % 2 == 0)):
            return list(arr)
    except (TypeError, ValueError):
        pass
    rows = []
    for i, r in enumerate(gt):
        try:
            a = np.asarray(r, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise DatasetError(
                f"{path}: sequence {name!r}: gt_rect[{i}] is not a list of numbers"
            ) from None
        if not (len(a) == 4 or (len(a) >= 6 and len(a) % 2 == 0)):
            raise DatasetError(
                f"{path}: sequence {name!r}: gt_rect[{i}] has {len(a)} values (expected 4 or an even number >= 6)"
            )
        rows.append(a)
    return rows


def load_pysot_json(path: str | Path, images: str | Path | None = None) -> list[Sequence]:
    """Sequences of a pysot dataset JSON, in the file's order."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise DatasetError(f"{path}: cannot read file ({exc.strerror or exc})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise DatasetError(f"{path}: not a JSON file ({exc})") from None
    if not isinstance(data, dict) or not data:
        raise DatasetError(f"{path}: not a pysot dataset (expected an object of sequences)")
    root = Path(images) if images is not None else path.parent
    sequences = []
    for name, meta in data.items():
        if not isinstance(meta, dict):
            raise DatasetError(f"{path}: not a pysot dataset: entry {name!r} is not an object")
        for key in _REQUIRED:
            if key not in meta:
                raise DatasetError(
                    f"{path}: not a pysot dataset: sequence {name!r} lacks the key {key!r}"
                )
        rows = _rows(path, name, meta["gt_rect"])
        img_names = meta["img_names"]
        if not isinstance(img_names, list) or len(img_names) != len(rows):
            n_img = len(img_names) if isinstance(img_names, list) else 0
            raise DatasetError(
                f"{path}: sequence {name!r}: {n_img} img_names but {len(rows)} gt_rect entries"
            )
        if all(len(r) == 4 for r in rows):
            polygons = None
            boxes = np.stack(rows)
        else:
            polygons = regions_to_polygons(rows)
            boxes = polygons_to_boxes_minmax(polygons)
        init = np.asarray(meta.get("init_rect", rows[0]), dtype=np.float64).reshape(-1)
        if len(init) >= 6:
            init = polygons_to_boxes_area(regions_to_polygons([init])[:, : max(len(init), 8)])[0]
        size = (int(meta.get("width", 0)), int(meta.get("height", 0)))
        tags = {}
        for key, value in meta.items():
            if key in VOT_TAGS or (
                key not in ("gt_rect", "img_names", "attr")
                and isinstance(value, list)
                and len(value) == len(rows)
                and all(v in (0, 1) for v in value[:50])
            ):
                if isinstance(value, list) and len(value) == len(rows):
                    tags[key] = np.asarray(value, dtype=bool)
                elif value not in ([], None):
                    raise DatasetError(
                        f"{path}: sequence {name!r}: tag {key!r} has {len(value)} values for {len(rows)} frames"
                    )
        attributes = tuple(str(a) for a in meta.get("attr", []) or [])
        sequences.append(
            Sequence(
                name=str(name),
                frames=FrameList(root, [str(p) for p in img_names]),
                boxes=boxes,
                size=size,
                polygons=polygons,
                tags=tags,
                attributes=attributes,
                init_box=tuple(float(v) for v in init[:4]),  # type: ignore[arg-type]
            )
        )
    return sequences
