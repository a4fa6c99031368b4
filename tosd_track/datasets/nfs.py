"""Reader for NfS (Need for Speed) as it is downloaded: ``<seq>/30/<seq>/00001.jpg`` and
``<seq>/240/<seq>/00001.jpg``, with the annotation ``<seq>/<fps>/<seq>.txt``.

The annotation is a VATIC export, one line per 240 fps frame: ``track_id xmin ymin xmax ymax
frame lost occluded generated "label"`` (space-separated corners, not ``x,y,w,h``). As
got10k's ``NfS``: boxes are ``x = xmin, y = ymin, w = xmax - xmin, h = ymax - ymin``; at
30 fps an annotation about 8 times as long as the frames (the 240 fps one, which the 30 fps
folder ships, or ``240/<seq>.txt`` when the 30 fps folder has none) is subsampled to every 8th
line from the first; then a length that differs from the frame count by one is cut to the
shorter. The ``frame`` column is not used (it starts at 0 in some files and at 1 in others).
``lost`` (the target outside the frame) gives the ``absent`` tag; ``occluded`` and
``generated`` (interpolated by VATIC) are tags too.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import DatasetError
from ..files.textio import read_lines
from .annotations import frame_range, image_size, numbered_images
from .layouts import not_a_dataset
from .sequence import FrameList, Sequence

__all__ = ["NFS_RATES", "load_nfs", "load_nfs_sequence", "read_nfs_annotation"]

NFS_RATES = (30, 240)
_STEP = 8  # 240 fps / 30 fps


def read_nfs_annotation(path: Path) -> NDArray[np.float64]:
    """``(N, 8)`` rows ``x, y, w, h, frame, lost, occluded, generated`` of a VATIC file."""
    rows = []
    for lineno, line in enumerate(read_lines(path, DatasetError), start=1):
        fields = line.split()
        try:
            values = [float(v) for v in fields[1:9]]
        except ValueError:
            values = []
        if len(values) != 8 or not np.isfinite(values).all():
            raise DatasetError(
                f"{path}:{lineno}: expected 'id xmin ymin xmax ymax frame lost occluded "
                f"generated label', got {line.strip()!r}"
            )
        rows.append(values)
    if not rows:
        raise DatasetError(f"{path}: annotation file is empty")
    table = np.array(rows)
    table[:, 2:4] -= table[:, 0:2]  # corners -> width, height
    return table


def load_nfs_sequence(seq_dir: str | Path, fps: int = 30) -> Sequence:
    """Load one NfS sequence folder at ``fps`` (30 or 240)."""
    seq_dir = Path(seq_dir)
    name = seq_dir.name
    img_dir = seq_dir / str(fps) / name
    anno = seq_dir / str(fps) / f"{name}.txt"
    if not anno.is_file() and fps == 30:
        anno = seq_dir / "240" / f"{name}.txt"
    if not img_dir.is_dir() or not anno.is_file():
        raise DatasetError(
            f"{seq_dir}: not an NfS sequence at {fps} fps (expected {fps}/{name}/ and {fps}/{name}.txt)"
        )
    table = read_nfs_annotation(anno)
    images = numbered_images(img_dir)
    n = len(images)
    if fps == 30 and n and abs(len(table) / n - _STEP) < 1:
        table = table[::_STEP]
    if abs(len(table) - n) > 1 or n == 0:
        raise DatasetError(
            f"sequence {name}: {len(table)} annotation lines ({anno}) for {n} images in {img_dir}"
        )
    n = min(n, len(table))
    table = table[:n]
    frames = frame_range(images, min(images), n, f"sequence {name}")
    flags = table[:, 5:8] > 0
    return Sequence(
        name=name,
        frames=FrameList(img_dir, [p.name for p in frames]),
        boxes=np.ascontiguousarray(table[:, :4]),
        size=image_size(frames[0]),
        tags={"absent": flags[:, 0], "occluded": flags[:, 1], "generated": flags[:, 2]},
        meta={"fps": str(fps)},
    )


def load_nfs(root: str | Path, fps: int = 30) -> list[Sequence]:
    """Load every NfS sequence under ``root`` at ``fps``, sorted by name."""
    root = Path(root)
    if fps not in NFS_RATES:
        raise DatasetError(f"NfS frame rate must be 30 or 240, got {fps!r}")
    if not root.is_dir():
        raise DatasetError(f"{root}: dataset folder not found")
    dirs = sorted(p for p in root.iterdir() if (p / str(fps) / p.name).is_dir())
    if not dirs:
        raise not_a_dataset(
            root, f"NfS ({fps} fps)", f"<seq>/{fps}/<seq>/00001.jpg with <seq>/{fps}/<seq>.txt"
        )
    other = str(240 if fps == 30 else 30)
    lacking = sorted(p.name for p in root.iterdir() if p not in dirs and (p / other).is_dir())
    if lacking:  # a partial download: say so rather than score a smaller dataset silently
        warnings.warn(
            f"{root}: {len(lacking)} sequence folders have no {fps}/ folder, not loaded: "
            f"{', '.join(lacking[:5])}{' ...' if len(lacking) > 5 else ''}",
            stacklevel=2,
        )
    return [load_nfs_sequence(d, fps) for d in dirs]
