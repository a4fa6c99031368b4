"""Reader for the OTB layout: ``<Seq>/img/0001.jpg ...`` and ``<Seq>/groundtruth_rect.txt``.

Ground-truth boxes are taken as given (OTB annotated them in 1-based MATLAB pixels; pysot and
got10k do not shift them and neither do we: see :mod:`tosd_track.regions.shapes`).
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DatasetError
from ..files.textio import parse_number_lines
from .sequence import IMAGE_SUFFIXES, Sequence, read_image

__all__ = ["OTB_SPANS", "FrameSpan", "load_otb", "load_otb_sequence"]

_GT_MULTI = re.compile(r"groundtruth_rect\.(\d+)\.txt$", re.IGNORECASE)


@dataclass(frozen=True)
class FrameSpan:
    """The frames the official OTB configuration evaluates for one sequence.

    ``start``/``end`` are 1-based image numbers (``end=None``: as far as the ground truth goes);
    ``gt_from`` is the image number of the ground-truth file's first line.
    """

    start: int
    end: int | None
    gt_from: int


# The official OTB-2015 start/end frames (the benchmark's configSeqs; the same as pysot's
# OTB100.json and got10k's special cases). Keys are lower-case sequence names.
OTB_SPANS: dict[str, FrameSpan] = {
    "david": FrameSpan(start=300, end=770, gt_from=300),
    "blurcar1": FrameSpan(start=247, end=None, gt_from=247),
    "blurcar3": FrameSpan(start=3, end=None, gt_from=3),
    "blurcar4": FrameSpan(start=18, end=None, gt_from=18),
    "football1": FrameSpan(start=1, end=74, gt_from=1),
    "freeman3": FrameSpan(start=1, end=460, gt_from=1),
    "freeman4": FrameSpan(start=1, end=283, gt_from=1),
    "diving": FrameSpan(start=1, end=215, gt_from=1),
    "tiger1": FrameSpan(start=6, end=None, gt_from=1),
}


def _numbered_images(folder: Path) -> dict[int, Path]:
    images: dict[int, Path] = {}
    for p in folder.iterdir():
        if p.suffix.lower() in IMAGE_SUFFIXES and p.stem.isdigit():
            images[int(p.stem)] = p
    return images


def _read_boxes(path: Path) -> np.ndarray:
    rows = parse_number_lines(path, DatasetError, lambda n: n == 4, "4 values x,y,w,h")
    if not rows:
        raise DatasetError(f"{path}: ground-truth file is empty")
    return np.stack(rows)


def _warn_invalid_boxes(path: Path, boxes: np.ndarray, first_line: int) -> None:
    """One warning per file for boxes one-pass scoring counts as misses: NaN or negative size.

    (All-zero boxes, as OTB ships at the end of Board and Twinnings, are left silent: they are
    the toolkits' own convention for "no target".)
    """
    bad = ~np.isfinite(boxes).all(axis=1) | (boxes[:, 2] < 0) | (boxes[:, 3] < 0)
    if bad.any():
        warnings.warn(
            f"{path}: {int(bad.sum())} ground-truth boxes are NaN or of negative size, the first "
            f"at line {first_line + int(np.argmax(bad))} (one-pass scoring counts them as misses)",
            stacklevel=3,
        )


def _looks_like_sequence(folder: Path) -> bool:
    """Whether a folder without ``img/`` was meant as a sequence: it has a ground-truth file or
    images. Hidden folders and anything else (notes, archives, other layouts) stay silent."""
    if folder.name.startswith("."):
        return False
    try:
        return any(
            p.name.lower().startswith("groundtruth") or p.suffix.lower() in IMAGE_SUFFIXES
            for p in folder.iterdir()
        )
    except OSError:
        return False


def _ground_truth_files(seq_dir: Path) -> list[tuple[str, Path]]:
    """(name, gt file) pairs; multi-target folders give ``<Seq>-1``, ``<Seq>-2`` like pysot."""
    single = seq_dir / "groundtruth_rect.txt"
    multi = sorted(
        (int(m.group(1)), p)
        for p in seq_dir.iterdir()
        if (m := _GT_MULTI.match(p.name)) is not None
    )
    if multi:
        return [(f"{seq_dir.name}-{k}", p) for k, p in multi]
    if single.is_file():
        return [(seq_dir.name, single)]
    return []


def _read_attributes(seq_dir: Path) -> tuple[str, ...]:
    path = seq_dir / "attrs.txt"
    if not path.is_file():
        return ()
    text = path.read_text(encoding="utf-8", errors="replace")
    return tuple(a.strip() for a in re.split(r"[,\s]+", text) if a.strip())


def load_otb_sequence(seq_dir: str | Path) -> list[Sequence]:
    """Load one OTB sequence folder (several sequences if it has several targets)."""
    seq_dir = Path(seq_dir)
    img_dir = seq_dir / "img"
    if not img_dir.is_dir():
        raise DatasetError(
            f"{seq_dir}: no img/ folder (expected the OTB layout <Seq>/img/0001.jpg)"
        )
    gt_files = _ground_truth_files(seq_dir)
    if not gt_files:
        raise DatasetError(f"{seq_dir}: no groundtruth_rect.txt")
    images = _numbered_images(img_dir)
    if not images:
        raise DatasetError(f"{img_dir}: no numbered images (0001.jpg ...)")
    attributes = _read_attributes(seq_dir)
    sequences = []
    for name, gt_path in gt_files:
        boxes = _read_boxes(gt_path)
        span = OTB_SPANS.get(seq_dir.name.lower())
        if span is None:
            first = min(images)
            span = FrameSpan(start=first, end=None, gt_from=first)
        skip = span.start - span.gt_from
        boxes = boxes[skip:]
        if span.end is not None:
            boxes = boxes[: span.end - span.start + 1]
        _warn_invalid_boxes(gt_path, boxes, first_line=skip + 1)
        numbers = range(span.start, span.start + len(boxes))
        missing = [n for n in numbers if n not in images]
        if missing:
            n_img = sum(1 for n in images if n >= span.start)
            raise DatasetError(
                f"sequence {name}: {len(boxes)} ground-truth boxes ({gt_path.name}) but "
                f"{n_img} images from frame {span.start}; first missing image number {missing[0]}"
            )
        if span.end is None and OTB_SPANS.get(seq_dir.name.lower()) is None:
            n_img = sum(1 for n in images if n >= span.start)
            if n_img != len(boxes):
                raise DatasetError(
                    f"sequence {name}: {len(boxes)} ground-truth boxes ({gt_path.name}) but "
                    f"{n_img} images in {img_dir}"
                )
        frames = tuple(images[n] for n in numbers)
        h, w = read_image(frames[0]).shape[:2]
        sequences.append(
            Sequence(name=name, frames=frames, boxes=boxes, size=(w, h), attributes=attributes)
        )
    return sequences


def load_otb(root: str | Path) -> list[Sequence]:
    """Load every OTB sequence under ``root`` (one folder per sequence), sorted by name.

    A folder without ``img/`` that looks like a sequence (a ground-truth file or images in it) is
    left out with a warning naming it; hidden folders and other folders are left out silently.
    """
    root = Path(root)
    if not root.is_dir():
        raise DatasetError(f"{root}: dataset folder not found")
    seq_dirs = []
    for p in sorted(root.iterdir()):
        if (p / "img").is_dir():
            seq_dirs.append(p)
        elif p.is_dir() and _looks_like_sequence(p):
            warnings.warn(
                f"{p}: no img/ folder (the OTB layout is <Seq>/img/0001.jpg); sequence not loaded",
                stacklevel=2,
            )
    if not seq_dirs:
        raise DatasetError(
            f"{root}: no OTB sequences found (expected folders <Seq>/img/ with groundtruth_rect.txt)"
        )
    sequences: list[Sequence] = []
    for d in seq_dirs:
        sequences.extend(load_otb_sequence(d))
    return sequences
