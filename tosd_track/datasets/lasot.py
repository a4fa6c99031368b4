"""Reader for LaSOT: ``<class>/<class>-<n>/img/00000001.jpg`` with ``groundtruth.txt``,
``full_occlusion.txt``, ``out_of_view.txt`` and ``nlp.txt`` beside ``img/``.

As got10k's and pytracking's LaSOT readers: boxes ``x,y,w,h`` one per line, comma-separated;
the two flag files hold one 0/1 per frame on a single comma-separated line. A frame is
``absent`` when the target is fully occluded or out of view (pytracking's
``target_visible = !full_occlusion & !out_of_view``). As pytracking, the frames are
``img/00000001.jpg`` up to the number of ground-truth lines (images beyond them are left out,
with a warning). A flat root of ``<class>-<n>`` folders is
read too. ``testing_set.txt`` at the root (one sequence name per line, as LaSOT ships it)
restricts the dataset to those sequences, in its order; otherwise every sequence, by name.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import DatasetError
from ..files.textio import read_lines
from .annotations import frame_range, image_size, numbered_images, read_box_file, read_per_frame
from .layouts import not_a_dataset
from .sequence import FrameList, Sequence

__all__ = ["load_lasot", "load_lasot_sequence"]

_EXPECTED = "<class>/<class>-<n>/img/ with groundtruth.txt (or <class>-<n>/ folders at the root)"


def _is_sequence(p: Path) -> bool:
    return (p / "img").is_dir() and (p / "groundtruth.txt").is_file()


def load_lasot_sequence(seq_dir: str | Path) -> Sequence:
    """Load one LaSOT sequence folder ``<class>-<n>``."""
    seq_dir = Path(seq_dir)
    gt_path = seq_dir / "groundtruth.txt"
    if not _is_sequence(seq_dir):
        raise DatasetError(f"{seq_dir}: not a LaSOT sequence (expected img/ and groundtruth.txt)")
    boxes = read_box_file(gt_path)
    images = numbered_images(seq_dir / "img")
    frames = frame_range(images, 1, len(boxes), f"sequence {seq_dir.name}")
    if len(images) > len(boxes):
        # some downloads hold more images than ground-truth lines (paddle-1: 2703 and 2500 in
        # the toolkit's copy); the toolkit scores the annotated frames only, so do we
        warnings.warn(
            f"sequence {seq_dir.name}: {len(images)} images but {len(boxes)} ground-truth boxes "
            f"({gt_path.name}); frames 1-{len(boxes)} used",
            stacklevel=2,
        )
    tags: dict[str, NDArray[np.bool_]] = {}
    for flag in ("full_occlusion", "out_of_view"):
        path = seq_dir / f"{flag}.txt"
        if path.is_file():
            tags[flag] = read_per_frame(path, len(boxes)) > 0
    if tags:
        tags["absent"] = np.logical_or.reduce(list(tags.values()))
    meta = {"class": seq_dir.name.rpartition("-")[0] or seq_dir.name}
    nlp = seq_dir / "nlp.txt"
    if nlp.is_file():
        meta["nlp"] = " ".join(line.strip() for line in read_lines(nlp, DatasetError)).strip()
    return Sequence(
        name=seq_dir.name,
        frames=FrameList(seq_dir / "img", [p.name for p in frames]),
        boxes=boxes,
        size=image_size(frames[0]),
        tags=tags,
        meta=meta,
    )


def _sequence_dirs(root: Path) -> dict[str, Path]:
    found: dict[str, Path] = {}
    for p in sorted(root.iterdir()):
        if p.name.startswith(".") or not p.is_dir():
            continue
        if _is_sequence(p):
            found[p.name] = p
        else:
            for q in sorted(p.iterdir()):
                if _is_sequence(q):
                    found[q.name] = q
    return found


def load_lasot(root: str | Path) -> list[Sequence]:
    """Load the LaSOT sequences under ``root`` (class folders or a flat root), restricted to
    ``testing_set.txt`` where the root has one."""
    root = Path(root)
    if not root.is_dir():
        raise DatasetError(f"{root}: dataset folder not found")
    dirs = _sequence_dirs(root)
    if not dirs:
        raise not_a_dataset(root, "LaSOT", _EXPECTED)
    subset = root / "testing_set.txt"
    if subset.is_file():
        names = [n.strip() for n in read_lines(subset, DatasetError) if n.strip()]
        missing = [n for n in names if n not in dirs]
        if missing:
            raise DatasetError(
                f"{subset}: {len(missing)} of its {len(names)} sequences not found under "
                f"{root}: {', '.join(missing[:5])}{' ...' if len(missing) > 5 else ''}"
            )
        return [load_lasot_sequence(dirs[n]) for n in names]
    return [load_lasot_sequence(d) for d in dirs.values()]
