"""Long-term results in the VOT toolkit layout (vot-toolkit 0.7.4, ``UnsupervisedExperiment``).

A run is ``<Tracker>/longterm/<seq>/<seq>_<rep:03d>.txt`` (or ``.bin``; the ``.txt`` is read
first, as the toolkit does) with its per-frame confidence in ``<seq>_<rep:03d>_confidence.value``,
one line per frame (the toolkit's ``Trajectory.read`` property files). A blank line is a frame
without a confidence, which the toolkit scores as 0; so is every frame of a run with no
confidence file. ``nan`` is kept (it is never above a threshold).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import ResultFormatError
from ..regions.lists import RegionList
from .multistart import read_region_file
from .otb import find_result_folder

__all__ = ["confidence_path", "read_confidence", "read_longterm_runs"]


def confidence_path(run: Path) -> Path:
    """``<seq>_001_confidence.value`` beside the run ``<seq>_001.txt`` (or ``.bin``)."""
    return run.with_name(f"{run.stem}_confidence.value")


def read_confidence(path: str | Path, n_frames: int) -> NDArray[np.float64]:
    """Per-frame confidences of a run of ``n_frames`` frames: blank lines 0; a missing file all 0;
    a file of another length (blank lines after the last frame aside) or a value that is not a
    number is a :class:`ResultFormatError` naming the file."""
    path = Path(path)
    if not path.is_file():
        return np.zeros(n_frames)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ResultFormatError(f"{path}: cannot read confidence file ({exc})") from None
    lines = [ln.strip() for ln in io.StringIO(text, newline=None).readlines()]
    if len(lines) < n_frames or any(lines[n_frames:]):
        raise ResultFormatError(
            f"{path}: {len(lines)} confidence lines, expected {n_frames} (one per frame)"
        )
    out = np.zeros(n_frames)
    for i, ln in enumerate(lines[:n_frames]):
        if ln:
            try:
                out[i] = float(ln)
            except ValueError:
                raise ResultFormatError(
                    f"{path}:{i + 1}: expected a confidence number, got {ln!r}"
                ) from None
    return out


def read_longterm_runs(
    tracker_dir: str | Path, seq_name: str, experiment: str = "longterm", repetitions: int = 1
) -> list[tuple[RegionList, NDArray[np.float64]]]:
    """The runs ``<seq>_001 .. <seq>_<repetitions>`` of one sequence that exist, each with its
    confidences; none is an empty list."""
    folder = find_result_folder(Path(tracker_dir) / experiment, seq_name)
    if folder is None:
        return []
    runs = []
    for i in range(1, repetitions + 1):
        for suffix in (".txt", ".bin"):
            path = folder / f"{folder.name}_{i:03d}{suffix}"
            if path.is_file():
                traj = read_region_file(path)
                runs.append((traj, read_confidence(confidence_path(path), len(traj))))
                break
    return runs
