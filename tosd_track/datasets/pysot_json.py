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
import warnings
from itertools import chain
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DatasetError
from ..regions.shapes import init_box, polygons_to_boxes_minmax, regions_to_polygons
from .sequence import FrameList, Sequence

__all__ = ["VOT_TAGS", "load_pysot_json"]

VOT_TAGS = ("camera_motion", "illum_change", "motion_change", "size_change", "occlusion")
_REQUIRED = ("img_names", "gt_rect")
# keys whose value is not a per-frame tag list
_FIELDS = ("video_dir", "init_rect", "img_names", "gt_rect", "attr", "width", "height")


def _is_number(v: Any) -> bool:
    # exact types: json gives bool for true/false, and True must not pass as the coordinate 1
    return type(v) in (int, float)


def _check_region(where: str, value: Any) -> None:
    """One region is 4 values, or an even number >= 6, all numbers (NaN: an unknown frame)."""
    if not isinstance(value, list) or not all(_is_number(v) for v in value):
        raise DatasetError(f"{where} is not a list of numbers")
    n = len(value)
    if not (n == 4 or (n >= 6 and n % 2 == 0)):
        raise DatasetError(f"{where} has {n} values (expected 4 or an even number >= 6)")


def _as_floats(where: str, value: list[Any]) -> np.ndarray:
    try:
        a = np.array(value, dtype=np.float64)
    except OverflowError:  # an integer beyond the float range
        raise DatasetError(f"{where} has a value out of range") from None
    if np.isinf(a).any():
        if a.ndim == 2:  # a whole gt_rect: name the entry
            where = f"{where}[{int(np.argmax(np.isinf(a).any(axis=1)))}]"
        raise DatasetError(f"{where} has an infinite value")
    return a


def _region(where: str, value: Any) -> np.ndarray:
    _check_region(where, value)
    return _as_floats(where, value)


def _all_regions(gt: list[Any]) -> bool:
    """Whether every entry is a list of 4 or an even number >= 6 of numbers: the check of
    :func:`_check_region` over the whole list at C speed (type sets, not a loop per value)."""
    if set(map(type, gt)) != {list}:
        return False
    widths = set(map(len, gt))
    if not all(n == 4 or (n >= 6 and n % 2 == 0) for n in widths):
        return False
    return set(map(type, chain.from_iterable(gt))) <= {int, float}


def _rows(where: str, gt: Any) -> list[np.ndarray]:
    if not isinstance(gt, list) or not gt:
        raise DatasetError(f"{where}: gt_rect must be a non-empty list")
    if not _all_regions(gt):  # find and name the first bad entry
        for i, r in enumerate(gt):
            _check_region(f"{where}: gt_rect[{i}]", r)
    if len({len(r) for r in gt}) == 1:  # one width: one numpy call for the whole sequence
        return list(_as_floats(f"{where}: gt_rect", gt))
    return [_as_floats(f"{where}: gt_rect[{i}]", r) for i, r in enumerate(gt)]


def _size(where: str, meta: dict[str, Any], key: str) -> int:
    value = meta.get(key, 0)
    if type(value) is not int or value < 0:
        raise DatasetError(f"{where}: {key} must be an integer >= 0, got {_short(value)}")
    return value


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _tags(where: str, meta: dict[str, Any], n: int) -> dict[str, np.ndarray]:
    tags = {}
    for key, value in meta.items():
        if key in _FIELDS:
            continue
        is_flags = isinstance(value, list) and all(_is_flag(v) for v in value)
        if key in VOT_TAGS:
            if value in ([], None):
                continue  # pysot ignores empty tag lists
            if not isinstance(value, list):
                raise DatasetError(
                    f"{where}: tag {key!r} must be a list of 0/1, got {_short(value)}"
                )
            if len(value) != n:
                raise DatasetError(f"{where}: tag {key!r} has {len(value)} values for {n} frames")
            if not is_flags:
                i = next(i for i, v in enumerate(value) if not _is_flag(v))
                raise DatasetError(
                    f"{where}: tag {key!r}[{i}] must be 0 or 1, got {_short(value[i])}"
                )
        elif not (is_flags and len(value) == n):
            continue  # another key (pysot's own, or a tool's): not a tag list
        tags[key] = np.array([bool(v) for v in value], dtype=bool)
    if "absent" in tags:
        # pysot's LaSOT.json "absent" is 1 where the target is *visible* (its OPEBenchmark keeps
        # the frames with absent == 1); our tag means what its name says
        tags["absent"] = ~tags["absent"]
    return tags


def _is_flag(v: Any) -> bool:
    return type(v) in (int, float, bool) and v in (0, 1)


def _warn_invalid_boxes(where: str, boxes: np.ndarray) -> None:
    """One warning for boxes that one-pass scoring counts as misses: NaN or negative size."""
    bad = ~np.isfinite(boxes).all(axis=1) | (boxes[:, 2] < 0) | (boxes[:, 3] < 0)
    if bad.any():
        first = int(np.argmax(bad))
        warnings.warn(
            f"{where}: {int(bad.sum())} gt_rect entries are NaN or of negative size, the first "
            f"gt_rect[{first}] (one-pass scoring counts them as misses)",
            stacklevel=3,
        )


def load_pysot_json(path: str | Path, images: str | Path | None = None) -> list[Sequence]:
    """Sequences of a pysot dataset JSON, in the file's order.

    Every field is checked for its type; a wrong one is a :class:`DatasetError` naming the
    file, the sequence and the field.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise DatasetError(f"{path}: cannot read file ({exc.strerror or exc})") from None
    except (ValueError, UnicodeDecodeError) as exc:  # JSONDecodeError, or an int of 5000 digits
        raise DatasetError(f"{path}: not a JSON file ({str(exc).splitlines()[0]})") from None
    except RecursionError:
        raise DatasetError(f"{path}: not a pysot dataset (nested too deeply)") from None
    if not isinstance(data, dict) or not data:
        raise DatasetError(f"{path}: not a pysot dataset (expected an object of sequences)")
    root = Path(images) if images is not None else path.parent
    sequences = []
    for name, meta in data.items():
        where = f"{path}: sequence {name!r}"
        if not isinstance(meta, dict):
            raise DatasetError(f"{path}: not a pysot dataset: entry {name!r} is not an object")
        for key in _REQUIRED:
            if key not in meta:
                raise DatasetError(
                    f"{path}: not a pysot dataset: sequence {name!r} lacks the key {key!r}"
                )
        rows = _rows(where, meta["gt_rect"])
        img_names = meta["img_names"]
        if not isinstance(img_names, list) or not all(isinstance(n, str) for n in img_names):
            raise DatasetError(f"{where}: img_names must be a list of strings")
        if len(img_names) != len(rows):
            raise DatasetError(
                f"{where}: {len(img_names)} img_names but {len(rows)} gt_rect entries"
            )
        if all(len(r) == 4 for r in rows):
            polygons = None
            boxes = np.stack(rows)
            _warn_invalid_boxes(where, boxes)
        else:
            polygons = regions_to_polygons(rows)
            boxes = polygons_to_boxes_minmax(polygons)
        # from the region as given, never from a row padded to the common polygon width
        init = _region(f"{where}: init_rect", meta["init_rect"]) if "init_rect" in meta else rows[0]
        size = (_size(where, meta, "width"), _size(where, meta, "height"))
        attr = meta.get("attr")
        if attr is None:
            attr = []
        if not isinstance(attr, list) or not all(isinstance(a, str) for a in attr):
            raise DatasetError(f"{where}: attr must be a list of strings, got {_short(attr)}")
        video_dir = meta.get("video_dir", "")
        if not isinstance(video_dir, str):
            raise DatasetError(f"{where}: video_dir must be a string, got {_short(video_dir)}")
        sequences.append(
            Sequence(
                name=str(name),
                frames=FrameList(root, img_names),
                boxes=boxes,
                size=size,
                polygons=polygons,
                tags=_tags(where, meta, len(rows)),
                attributes=tuple(attr),
                init_box=init_box(init),
            )
        )
    return sequences
