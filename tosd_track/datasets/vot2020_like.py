"""VOT2020-like copies of VOT sequences: mask ground truth and anchors, frames linked, not copied.

The VOT2020 short-term dataset differs from VOT2018's in what the multistart experiments need:
the target is annotated as a mask, and ``anchor.value`` marks the frames a tracker is started
from (``> 0``: run forward to the end, ``< 0``: run backward to the first frame, ``0``: no anchor;
vot-toolkit 0.7.4, ``vot.experiment.multistart.find_anchors``). VOT2020 places the anchors about
50 frames apart (Kristan et al., "The Eighth Visual Object Tracking VOT2020 Challenge Results",
ECCVW 2020, Sec. 3.2; the spacing of the released ``anchor.value`` files was not checked here)
and runs each toward the longer part of the sequence.

:func:`make_vot2020_like` writes, for each source sequence, ``<dst>/<seq>/`` with
``color/00000001.jpg ...`` as symbolic links to the source frames, ``groundtruth.txt`` with each
polygon as the toolkit's mask of it (:func:`~tosd_track.regions.mask_raster.polygon_mask`,
clipped to the image), ``anchor.value``, the source's ``*.tag``/``*.label`` files, and the
toolkit's ``sequence`` metadata; plus ``<dst>/list.txt``. The copy is made beside ``dst`` and
moved into place when complete, so a half-made copy is never taken for a finished one.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Sequence as SequenceABC
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import OutputError
from ..regions.lists import MASK, POLYGON, RECTANGLE
from ..regions.mask_raster import polygon_mask
from ..regions.masks import MaskRegion, mask_text
from .sequence import Sequence, select_sequences
from .vot import load_vot

__all__ = ["VOT2020_ANCHOR_SPACING", "anchor_values", "make_vot2020_like"]

#: frames between anchors in VOT2020 (see the module docstring)
VOT2020_ANCHOR_SPACING = 50


def anchor_values(n_frames: int, spacing: int = VOT2020_ANCHOR_SPACING) -> NDArray[np.float64]:
    """``anchor.value`` of an ``n_frames`` sequence: anchors at frames ``0, spacing, 2 * spacing,
    ...`` (0-based), ``1`` where more frames lie ahead than behind (run forward), else ``-1``."""
    if spacing < 1:
        raise ValueError(f"anchor spacing must be >= 1 frame, got {spacing}")
    out = np.zeros(n_frames)
    at = np.arange(0, n_frames, spacing)
    out[at] = np.where(n_frames - at >= at + 1, 1.0, -1.0)
    return out


def _rectangle_mask(r: NDArray[np.float64], width: int, height: int) -> MaskRegion:
    """The toolkit's mask of a rectangle (``Rectangle.convert``: rounded ``w x h`` ones at the
    rounded corner), clipped to the image."""
    x, y, w, h = (int(round(float(np.float32(v)))) for v in r)
    full = MaskRegion(x, y, np.ones((max(h, 0), max(w, 0)), dtype=bool)).to_image(width, height)
    return MaskRegion.from_image(full) if full.any() else MaskRegion(0, 0, np.zeros((0, 0), bool))


def _ground_truth_lines(seq: Sequence) -> list[str]:
    regions = seq.toolkit_regions
    assert regions is not None  # every VOT sequence has them
    w, h = seq.size
    lines = []
    for i in range(len(regions)):
        row = regions.params[i][np.isfinite(regions.params[i])]
        if regions.kinds[i] == POLYGON:
            lines.append(mask_text(polygon_mask(row, w, h)))
        elif regions.kinds[i] == RECTANGLE:
            lines.append(mask_text(_rectangle_mask(row, w, h)))
        elif regions.kinds[i] == MASK:
            lines.append(mask_text(regions.masks[i]))
        else:
            lines.append(str(int(regions.codes[i])))
    return lines


def _write_sequence(seq: Sequence, src_dir: Path, out: Path, spacing: int) -> None:
    color = out / "color"
    color.mkdir(parents=True)
    suffixes = {Path(f).suffix for f in seq.frames}
    suffix = suffixes.pop() if len(suffixes) == 1 else ".jpg"
    for i, frame in enumerate(seq.frames, 1):
        os.symlink(Path(frame).resolve(), color / f"{i:08d}{Path(frame).suffix}")
    (out / "groundtruth.txt").write_text("".join(f"{ln}\n" for ln in _ground_truth_lines(seq)))
    (out / "anchor.value").write_text(
        "".join(f"{int(v)}\n" for v in anchor_values(len(seq), spacing))
    )
    for tag in sorted([*src_dir.glob("*.tag"), *src_dir.glob("*.label")]):
        shutil.copyfile(tag, out / tag.name)
    (out / "sequence").write_text(
        f"channels.color=color/%08d{suffix}\nformat=default\nfps=30\nname={seq.name}\n"
    )


def _check_destination(src: Path, dst: Path) -> None:
    real_src, real_dst = src.resolve(), dst.resolve()
    if real_dst == real_src or real_src in real_dst.parents:
        raise OutputError(f"{dst}: the copy must not be made inside the source dataset {src}")
    if dst.exists() and (not dst.is_dir() or any(dst.iterdir())):
        raise OutputError(f"{dst}: exists and is not an empty folder")


def make_vot2020_like(
    src: str | Path,
    dst: str | Path,
    spacing: int = VOT2020_ANCHOR_SPACING,
    sequences: SequenceABC[str] | None = None,
) -> list[str]:
    """Write VOT2020-like copies of the VOT dataset ``src`` (``list.txt`` layout) to ``dst``
    (see the module docstring); returns the sequence names written. ``dst`` must be new or
    empty and outside ``src``; ``src`` is only read."""
    src, dst = Path(src), Path(dst)
    _check_destination(src, dst)
    seqs = select_sequences(load_vot(src), sequences)
    names = [s.name for s in seqs]
    partial = dst.with_name(f".{dst.name}.partial")
    shutil.rmtree(partial, ignore_errors=True)  # a copy left by an interrupted run
    try:
        partial.mkdir(parents=True)
        for seq in seqs:
            _write_sequence(seq, src / seq.name, partial / seq.name, spacing)
        (partial / "list.txt").write_text("".join(f"{n}\n" for n in names))
        if dst.exists():
            dst.rmdir()
        partial.rename(dst)
    except OSError as exc:
        shutil.rmtree(partial, ignore_errors=True)
        raise OutputError(f"{dst}: cannot write the copy ({exc.strerror or exc})") from None
    return names
