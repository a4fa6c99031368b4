"""Multistart (and unsupervised) results in the VOT toolkit layout (vot-toolkit 0.7.4,
``MultiStartExperiment``, ``UnsupervisedExperiment``).

One trajectory per anchor: ``<Tracker>/<experiment>/<seq>/<seq>_<anchor>`` with the anchor's
0-based frame in 8 digits (``bag_00000050``), as ``.bin`` (the toolkit's default) or ``.txt``;
when both exist the toolkit reads the ``.txt``, and so do we. Each holds the run's frames in the
order the tracker saw them (backward runs from the anchor down to frame 0), the first entry the
initialisation code ``1``; regions may be rectangles, polygons or masks
(:mod:`tosd_track.regions.lists`). An unsupervised experiment's runs are ``<seq>_<rep:03d>``
(``bag_001``), one per repetition.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from ..errors import ResultFormatError
from ..files.atomic import atomic_write_bytes
from ..files.textio import read_lines
from ..regions.lists import (
    RegionList,
    parse_region_lines,
    read_region_binary,
    region_binary,
)
from .otb import find_result_folder

__all__ = [
    "multistart_run_name",
    "read_multistart_runs",
    "read_region_file",
    "read_repetitions",
    "write_multistart_run",
]


def multistart_run_name(seq_name: str, anchor: int) -> str:
    """``<seq>_<anchor:08d>``, the toolkit's name of the run from frame ``anchor`` (0-based)."""
    return f"{seq_name}_{anchor:08d}"


def read_region_file(path: Path) -> RegionList:
    """A trajectory file: the toolkit's binary form for ``.bin``, its text form otherwise."""
    if path.suffix == ".bin":
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise ResultFormatError(f"{path}: cannot read file ({exc.strerror or exc})") from None
        return read_region_binary(data, ResultFormatError, path)
    return parse_region_lines(read_lines(path, ResultFormatError), ResultFormatError, path)


def read_multistart_runs(
    tracker_dir: str | Path, seq_name: str, anchors: Iterable[int], experiment: str = "baseline"
) -> dict[int, RegionList]:
    """The runs of one sequence from the given anchor frames; a missing run is a
    :class:`ResultFormatError` naming the file looked for."""
    base = Path(tracker_dir) / experiment
    folder = find_result_folder(base, seq_name)
    runs: dict[int, RegionList] = {}
    for a in anchors:
        name = multistart_run_name(folder.name if folder else seq_name, a)
        where = folder if folder is not None else base / seq_name
        txt, binary = where / f"{name}.txt", where / f"{name}.bin"
        if txt.is_file():
            runs[a] = read_region_file(txt)
        elif binary.is_file():
            runs[a] = read_region_file(binary)
        else:
            raise ResultFormatError(
                f"{binary}: missing (the {experiment} run of {seq_name} from anchor frame {a})"
            )
    return runs


def _read_run(folder: Path, name: str) -> RegionList | None:
    """``<name>.txt`` if there is one (the toolkit reads it first), else ``<name>.bin``."""
    for suffix in (".txt", ".bin"):
        if (folder / f"{name}{suffix}").is_file():
            return read_region_file(folder / f"{name}{suffix}")
    return None


def read_repetitions(
    tracker_dir: str | Path, seq_name: str, experiment: str = "unsupervised", repetitions: int = 1
) -> list[RegionList]:
    """The runs ``<seq>_001 .. <seq>_<repetitions>`` of one sequence that exist (the toolkit's
    ``MultiRunExperiment.gather``); none is an empty list."""
    folder = find_result_folder(Path(tracker_dir) / experiment, seq_name)
    if folder is None:
        return []
    runs = [_read_run(folder, f"{folder.name}_{i:03d}") for i in range(1, repetitions + 1)]
    return [r for r in runs if r is not None]


def write_multistart_run(
    tracker_dir: str | Path,
    seq_name: str,
    anchor: int,
    regions: RegionList,
    experiment: str = "baseline",
) -> Path:
    """Write one run atomically as the toolkit's ``.bin``."""
    path = (
        Path(tracker_dir) / experiment / seq_name / f"{multistart_run_name(seq_name, anchor)}.bin"
    )
    atomic_write_bytes(path, region_binary(regions))
    return path
