"""Reader for a GOT-10k split (``val`` or ``test``): ``list.txt`` names the sequences; each
``GOT-10k_Val_000001/`` holds its frames ``00000001.jpg ...`` at its root, ``groundtruth.txt``
(``x,y,w,h`` per line, comma-separated), ``absence.label``, ``cover.label`` and
``cut_by_image.label`` (one number per frame) and ``meta_info.ini``.

As got10k's ``GOT10k`` dataset: the order of ``list.txt``; the test split gives only the
first frame's box, so the other frames' boxes are unknown (NaN) here. Labels become per-frame
tags ``absent`` (``absence.label``) and ``cut_by_image``, and the value ``cover`` (the
target's visible-area level as GOT-10k labels it, 0: not visible to 8: fully visible);
``meta_info.ini``'s
``key: value`` lines become the sequence's ``meta``.

The folder given is a split folder (it has ``list.txt``), or a GOT-10k root holding one split
folder among ``val/`` and ``test/`` (with both, name the one to read).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import DatasetError
from ..files.textio import read_lines
from .annotations import frame_range, image_size, numbered_images, read_box_file, read_per_frame
from .layouts import looks_like_vot, not_a_dataset
from .sequence import FrameList, Sequence

__all__ = ["load_got10k", "load_got10k_sequence"]

_EXPECTED = "list.txt and GOT-10k_<Split>_<n>/ folders with groundtruth.txt"
_SPLITS = ("val", "test")


def _meta(path: Path) -> dict[str, str]:
    """``key: value`` lines of ``meta_info.ini`` (its ``[METAINFO]`` header skipped)."""
    meta: dict[str, str] = {}
    for line in read_lines(path, DatasetError):
        key, sep, value = line.partition(":")
        if sep and not line.lstrip().startswith(("[", "#", ";")):
            meta[key.strip()] = value.strip()
    return meta


def load_got10k_sequence(seq_dir: str | Path) -> Sequence:
    """Load one GOT-10k sequence folder (of the val split, or of the test split: first box only)."""
    seq_dir = Path(seq_dir)
    gt_path = seq_dir / "groundtruth.txt"
    if not gt_path.is_file():
        raise DatasetError(f"{seq_dir}: not a GOT-10k sequence (no groundtruth.txt)")
    boxes = read_box_file(gt_path)
    images = numbered_images(seq_dir)
    n = len(images)
    if len(boxes) == 1 and n > 1:  # the test split: the rest is hidden on the server
        boxes = np.vstack([boxes, np.full((n - 1, 4), np.nan)])
    elif len(boxes) != n:
        raise DatasetError(
            f"sequence {seq_dir.name}: {len(boxes)} ground-truth boxes ({gt_path.name}) but "
            f"{n} images in {seq_dir}"
        )
    frames = frame_range(images, 1, n, f"sequence {seq_dir.name}")
    tags: dict[str, NDArray[np.bool_]] = {}
    values: dict[str, NDArray[np.float64]] = {}
    for label, key in (("absence", "absent"), ("cut_by_image", "cut_by_image")):
        path = seq_dir / f"{label}.label"
        if path.is_file():
            tags[key] = read_per_frame(path, n) > 0
    cover = seq_dir / "cover.label"
    if cover.is_file():
        values["cover"] = read_per_frame(cover, n)
    ini = seq_dir / "meta_info.ini"
    return Sequence(
        name=seq_dir.name,
        frames=FrameList(seq_dir, [p.name for p in frames]),
        boxes=boxes,
        size=image_size(frames[0]),
        tags=tags,
        values=values,
        meta=_meta(ini) if ini.is_file() else {},
    )


def _split_folder(root: Path) -> Path:
    if (root / "list.txt").is_file():
        return root
    splits = [root / s for s in _SPLITS if (root / s / "list.txt").is_file()]
    if len(splits) > 1:
        raise DatasetError(
            f"{root}: a GOT-10k root with the splits {', '.join(p.name for p in splits)}: "
            f"pass the split folder to read (e.g. {splits[0]})"
        )
    if not splits:
        raise not_a_dataset(root, "GOT-10k", _EXPECTED)
    return splits[0]


def load_got10k(root: str | Path) -> list[Sequence]:
    """Load the sequences named by the split's ``list.txt``, in its order."""
    root = Path(root)
    if not root.is_dir():
        raise DatasetError(f"{root}: dataset folder not found")
    split = _split_folder(root)
    list_path = split / "list.txt"
    names = [n.strip() for n in read_lines(list_path, DatasetError) if n.strip()]
    if not names:
        raise DatasetError(f"{list_path}: lists no sequences")
    missing = [n for n in names if not (split / n).is_dir()]
    if missing:
        if len(missing) == len(names):
            raise not_a_dataset(split, "GOT-10k", _EXPECTED)
        raise DatasetError(
            f"{list_path}: {len(missing)} of its {len(names)} sequence folders not found: "
            f"{', '.join(missing[:5])}{' ...' if len(missing) > 5 else ''}"
        )
    if looks_like_vot(split / names[0]):  # VOT's list.txt and groundtruth.txt, polygons inside
        raise not_a_dataset(split, "GOT-10k", _EXPECTED)
    return [load_got10k_sequence(split / n) for n in names]
