"""Supervised VOT results: ``<Tracker>/baseline/<seq>/<seq>_001.txt`` (the VOT toolkit layout).

The VOT toolkit's binary trajectories (``<seq>_001.bin``, its default since 0.6) are read too.

Each line is a region (``x,y,w,h`` or a polygon) or a code: ``1`` initialization, ``2`` failure,
``0`` skipped frame (``1.0``/``2.0`` are accepted). Times go to ``<seq>_001_time.value``, one value in
seconds per line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ResultFormatError
from ..files.atomic import atomic_write_text
from ..files.textio import parse_number_lines
from ..metrics.vot import REGION, Trajectory
from .otb import find_result_folder

__all__ = [
    "find_vot_results",
    "holds_vot_results",
    "read_vot_result",
    "vot_result_path",
    "write_vot_result",
]


def vot_result_path(tracker_dir: str | Path, seq_name: str, repetition: int = 1) -> Path:
    return Path(tracker_dir) / "baseline" / seq_name / f"{seq_name}_{repetition:03d}.txt"


def find_vot_results(tracker_dir: Path, seq_name: str) -> list[Path]:
    """All repetitions' result files of one sequence (case/separator-insensitive folder match).

    Two folders matching the sequence, or a repetition both as ``.txt`` and ``.bin``, are a
    :class:`ResultFormatError` naming both.
    """
    folder = find_result_folder(Path(tracker_dir) / "baseline", seq_name)
    if folder is None:
        return []
    found = sorted(
        p
        for p in folder.iterdir()
        if p.suffix in (".txt", ".bin")
        and not p.name.startswith(".")
        and p.stem.rsplit("_", 1)[-1].isdigit()
        and p.is_file()
    )
    # the toolkit names supervised runs <seq>_001 and multistart runs <seq>_<anchor:08d>
    files = [p for p in found if len(p.stem.rsplit("_", 1)[-1]) < 8]
    if found and not files:
        raise ResultFormatError(
            f"{found[0]}: a multistart (VOT2020+) run, not a supervised one: score it with "
            "--stack vot2020/shortterm"
        )
    by_run: dict[str, Path] = {}
    for p in files:
        other = by_run.setdefault(p.stem, p)
        if other is not p:
            raise ResultFormatError(
                f"{other} and {p} are both run {p.stem.rsplit('_', 1)[-1]} of sequence "
                f"{seq_name!r}: keep one"
            )
    return files


def _read_binary(path: Path) -> Trajectory:
    """The VOT toolkit's binary trajectory: ``<hI`` (version, length), then per frame a type
    byte: 0 special (``<I`` code), 1 rectangle (``<ffff``), 2 polygon (``<H`` n, 2n ``<f``),
    3 mask (not supported here)."""
    import struct

    data = path.read_bytes()
    try:
        _, length = struct.unpack_from("<hI", data, 0)
        off = struct.calcsize("<hI")
        rows: list[np.ndarray] = []
        for i in range(length):
            (kind,) = struct.unpack_from("<B", data, off)
            off += 1
            if kind == 0:
                (code,) = struct.unpack_from("<I", data, off)
                off += 4
                rows.append(np.array([float(code)]))
            elif kind == 1:
                rows.append(np.array(struct.unpack_from("<ffff", data, off), dtype=np.float64))
                off += 16
            elif kind == 2:
                (n,) = struct.unpack_from("<H", data, off)
                off += 2
                if n < 3:
                    raise ResultFormatError(
                        f"{path}: frame {i + 1}: a polygon needs 3 points or more, got {n}"
                    )
                rows.append(np.array(struct.unpack_from(f"<{2 * n}f", data, off), dtype=np.float64))
                off += 8 * n
            else:
                raise ResultFormatError(
                    f"{path}: frame {i + 1}: region type {kind} (mask) is not supported"
                )
    except struct.error:
        raise ResultFormatError(f"{path}: truncated or not a VOT binary trajectory") from None
    for i, r in enumerate(rows, 1):
        if len(r) == 1 and r[0] not in (0.0, 1.0, 2.0):
            raise ResultFormatError(f"{path}: frame {i}: code must be 0, 1 or 2, got {r[0]:g}")
        if np.isinf(r).any():  # as the text reader refuses an infinity (NaN is read alike)
            what = "rectangle" if len(r) == 4 else "polygon"
            raise ResultFormatError(f"{path}: frame {i}: infinite coordinate in a {what}")
    return Trajectory.from_rows(rows)


def read_vot_result(path: str | Path) -> Trajectory:
    """Read one supervised run (text, or the VOT toolkit's ``.bin``)."""
    path = Path(path)
    if path.suffix == ".bin":
        return _read_binary(path)
    rows = parse_number_lines(
        path,
        ResultFormatError,
        lambda n: n in (1, 4) or (n >= 6 and n % 2 == 0),
        "a code 0/1/2, 4 values x,y,w,h or a polygon",
    )
    if not rows:
        raise ResultFormatError(f"{path}: result file is empty")
    for i, r in enumerate(rows, 1):
        if len(r) == 1 and r[0] not in (0.0, 1.0, 2.0):
            raise ResultFormatError(f"{path}:{i}: code must be 0, 1 or 2, got {r[0]:g}")
    return Trajectory.from_rows(rows)


def write_vot_result(
    tracker_dir: str | Path,
    seq_name: str,
    trajectory: Trajectory,
    times: ArrayLike | None = None,
    repetition: int = 1,
) -> Path:
    """Write one run (and its times) atomically in the VOT toolkit layout."""
    path = vot_result_path(tracker_dir, seq_name, repetition)
    lines = []
    for code, region in zip(trajectory.codes, trajectory.regions, strict=True):
        if code == REGION:
            lines.append(",".join(f"{v:.4f}" for v in region if np.isfinite(v)) + "\n")
        else:
            lines.append(f"{int(code)}\n")
    if times is not None:
        atomic_write_text(
            path.with_name(f"{path.stem}_time.value"),
            "".join(f"{t:.6f}\n" for t in np.asarray(times, dtype=np.float64).ravel()),
        )
    atomic_write_text(path, "".join(lines))
    return path


def holds_vot_results(folder: Path) -> bool:
    """Whether ``folder`` holds a supervised result (``baseline/<seq>/*.txt`` or ``.bin``)."""
    try:
        base = folder / "baseline"
        return base.is_dir() and any(
            q.suffix in (".txt", ".bin") for p in base.iterdir() if p.is_dir() for q in p.iterdir()
        )
    except OSError:  # unreadable: it has no result we can score
        return False
