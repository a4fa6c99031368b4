"""Reader for Temple-Color-128 (TC128): ``<seq>/img/0001.jpg``, ``<seq>/<name>_gt.txt`` (one
box ``x,y,w,h`` per frame) and ``<seq>/<name>_frames.txt`` (the first and last image numbers,
``start,end``).

As got10k's ``TColor128``: the files are found by their suffix, since ``<name>`` is not always
the folder's name (``Yo_yos_ce1/Yo-yos_ce1_gt.txt``); the images are ``start .. end`` (several
sequences start later than image 1: ``David`` at 300, ``Hurdle_ce2`` at 27), and the
ground truth has one line for each of them.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import DatasetError
from ..files.textio import parse_number_lines
from .annotations import frame_range, image_size, numbered_images, read_box_file
from .layouts import not_a_dataset
from .sequence import FrameList, Sequence

__all__ = ["load_tc128", "load_tc128_sequence"]


def _one(seq_dir: Path, suffix: str) -> Path:
    found = sorted(seq_dir.glob(f"*{suffix}"))
    if len(found) != 1:
        what = "no" if not found else f"{len(found)} files"
        raise DatasetError(f"{seq_dir}: {what} *{suffix} (TC128 has one per sequence)")
    return found[0]


def _frame_numbers(path: Path) -> tuple[int, int]:
    rows = parse_number_lines(path, DatasetError, lambda n: n == 2, "2 values start,end")
    if len(rows) != 1:
        raise DatasetError(f"{path}: expected one line start,end, got {len(rows)} lines")
    start, end = (float(v) for v in rows[0])
    if start != int(start) or end != int(end) or not 0 <= start <= end:
        raise DatasetError(f"{path}:1: expected image numbers start <= end, got {start:g},{end:g}")
    return int(start), int(end)


def load_tc128_sequence(seq_dir: str | Path) -> Sequence:
    """Load one TC128 sequence folder."""
    seq_dir = Path(seq_dir)
    if not (seq_dir / "img").is_dir():
        raise DatasetError(f"{seq_dir}: not a TC128 sequence (no img/ folder)")
    gt_path = _one(seq_dir, "_gt.txt")
    start, end = _frame_numbers(_one(seq_dir, "_frames.txt"))
    boxes = read_box_file(gt_path)
    if len(boxes) != end - start + 1:
        raise DatasetError(
            f"{gt_path}: {len(boxes)} boxes but the frames file gives images {start}-{end} "
            f"({end - start + 1} frames)"
        )
    frames = frame_range(
        numbered_images(seq_dir / "img"), start, len(boxes), f"sequence {seq_dir.name}"
    )
    return Sequence(
        name=seq_dir.name,
        frames=FrameList(seq_dir / "img", [p.name for p in frames]),
        boxes=boxes,
        size=image_size(frames[0]),
    )


def load_tc128(root: str | Path) -> list[Sequence]:
    """Load every TC128 sequence under ``root``, sorted by name."""
    root = Path(root)
    if not root.is_dir():
        raise DatasetError(f"{root}: dataset folder not found")
    dirs = sorted(
        p
        for p in root.iterdir()
        if (p / "img").is_dir() and next(p.glob("*_gt.txt"), None) is not None
    )
    if not dirs:
        raise not_a_dataset(
            root, "TC128", "<seq>/img/0001.jpg with <seq>/<seq>_gt.txt and <seq>_frames.txt"
        )
    return [load_tc128_sequence(d) for d in dirs]
