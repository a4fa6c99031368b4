"""One-pass results: one ``x,y,w,h`` per line, in the field's three layouts.

* ``<Tracker>/<Seq>.txt`` (pysot, got10k's ``ExperimentOTB``, ours), per-frame times in
  ``<Tracker>/times/<Seq>_time.txt`` (got10k), where we write them too;
* pytracking's ``<tracker>/<param>_<run>/<Seq>.txt`` (``evaluation/running.py``): the sequence
  names of some datasets carry a prefix (``uav_bike1``, ``nfs_Gymnastics``, ``tpl_Skating2``:
  :data:`PYTRACKING_PREFIXES`), the times lie beside the boxes in ``<Seq>_time.txt``;
* the GOT-10k toolkit's ``<Tracker>/<Seq>/<Seq>_001.txt`` (``ExperimentGOT10k``, repetitions
  ``_002``...), times ``<Seq>/<Seq>_time.txt`` with one comma-separated column per repetition.

:func:`find_one_pass_result` finds a sequence's files in any of them.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ResultFormatError
from ..files.atomic import atomic_write_text
from ..files.names import name_key
from ..files.textio import parse_number_table, read_lines

__all__ = [
    "PYTRACKING_PREFIXES",
    "OnePassFiles",
    "find_one_pass_result",
    "find_result_file",
    "find_result_folder",
    "holds_otb_results",
    "otb_result_text",
    "read_otb_result",
    "read_times",
    "write_otb_result",
]


#: seconds a folder must have been left unchanged before its index is kept (as git treats
#: "racy" files): a change within the file system's timestamp resolution is never missed
_SETTLED_S = 2.0
_INDEXES: dict[tuple[str, str], tuple[tuple[int, int, int], dict[str, list[str]]]] = {}


def _index(folder: Path, suffix: str) -> dict[str, list[str]]:
    """Entry names of ``folder`` ending in ``suffix`` by the name key of what precedes it,
    sorted; hidden names left out. Kept while the folder's modification time stays the same
    (any entry added, removed or renamed changes it) and is older than ``_SETTLED_S``, so that
    scoring N sequences lists a folder once instead of N times."""
    try:
        st = os.stat(folder)
    except OSError:  # not there, or unreadable: nothing matches
        return {}
    stamp = (st.st_mtime_ns, st.st_ino, st.st_dev)
    cached = _INDEXES.get((str(folder), suffix))
    if cached is not None and cached[0] == stamp:
        return cached[1]
    try:
        names = sorted(os.listdir(folder))
    except OSError:
        return {}
    index: dict[str, list[str]] = {}
    for n in names:
        if not n.startswith(".") and n.endswith(suffix):
            index.setdefault(name_key(n[: len(n) - len(suffix)]), []).append(n)
    if time.time_ns() - st.st_mtime_ns > _SETTLED_S * 1e9:
        _INDEXES[(str(folder), suffix)] = (stamp, index)
    return index


def _matching(folder: Path, seq_name: str, suffix: str, want_dir: bool) -> list[Path]:
    """Entries of ``folder`` named ``<seq_name><suffix>`` case- and separator-insensitively (the
    ones named exactly so, but for case, where there are any).

    Hidden names are never results (macOS ``._Seq.txt``, our own ``.Seq.txt.<x>.tmp``).
    """
    found = [folder / n for n in _index(folder, suffix).get(name_key(seq_name), [])]
    found = [p for p in found if (p.is_dir() if want_dir else p.is_file())]
    # the name itself (but for case) wins over other spellings of its key: UAV123's car1_1.txt
    # and car11.txt are two sequences' results
    same = [p for p in found if p.name[: len(p.name) - len(suffix)].lower() == seq_name.lower()]
    return same or found


def _one(matches: list[Path], seq_name: str) -> Path | None:
    if len(matches) > 1:
        names = ", ".join(str(p) for p in matches[:-1]) + f" and {matches[-1]}"
        raise ResultFormatError(
            f"{names} {'both' if len(matches) == 2 else 'all'} match sequence {seq_name!r} "
            "(names match case- and separator-insensitively): keep one"
        )
    return matches[0] if matches else None


def find_result_file(folder: Path, seq_name: str, suffix: str = ".txt") -> Path | None:
    """The result file for ``seq_name`` in ``folder``, matched case- and separator-insensitively
    (``jogging_1.txt`` or ``human4-2.txt`` for ``Jogging-1``/``Human4-2``); None if there is none.

    Two files that both match (``CROSSING.txt`` and ``crossing.txt``) are a
    :class:`ResultFormatError` naming both: taking either would score one of them silently.
    """
    return _one(_matching(Path(folder), seq_name, suffix, want_dir=False), seq_name)


def find_result_folder(folder: Path, seq_name: str) -> Path | None:
    """The sub-folder of ``folder`` for ``seq_name``, matched as :func:`find_result_file` does."""
    return _one(_matching(Path(folder), seq_name, "", want_dir=True), seq_name)


#: the dataset prefixes pytracking's sequence names carry (``uavdataset.py``: ``uav_bike1``,
#: ``nfsdataset.py``: ``nfs_Gymnastics``, ``tpldataset.py``: ``tpl_Skating2``)
PYTRACKING_PREFIXES = ("uav_", "nfs_", "tpl_")


@dataclass(frozen=True)
class OnePassFiles:
    """Where one sequence's one-pass result lies.

    Attributes:
        boxes: the boxes file (``x,y,w,h`` per line, pixels).
        layout: ``otb`` (``<Tracker>/<Seq>.txt``), ``pytracking`` (a prefixed name,
            ``<Tracker>/uav_<Seq>.txt``) or ``got10k`` (``<Tracker>/<Seq>/<Seq>_001.txt``).
        time_column: the column of the times file that belongs to ``boxes`` (GOT-10k: one
            per repetition), or None where each line holds one time.
    """

    boxes: Path
    layout: Literal["otb", "pytracking", "got10k"]
    time_column: int | None = None

    def times(self) -> Path | None:
        """The per-frame times file (seconds) of the boxes, or None; two that both match are a
        :class:`ResultFormatError` (a caller may keep the boxes and drop the speed)."""
        folder = self.boxes.parent
        if self.layout == "got10k":
            stem = self.boxes.name[: -len("_001.txt")]
            return find_result_file(folder, stem, suffix="_time.txt")
        stem = self.boxes.stem
        found = find_result_file(folder / "times", stem, suffix="_time.txt")
        return found if found is not None else find_result_file(folder, stem, suffix="_time.txt")


def find_one_pass_result(tracker_dir: str | Path, seq_name: str) -> OnePassFiles | None:
    """The result of ``seq_name`` in ``tracker_dir`` in any of the three layouts (names matched
    as :func:`find_result_file` matches them); None if there is none.

    Results of one sequence in two layouts (``Crossing.txt`` and ``Crossing/Crossing_001.txt``,
    or ``bike1.txt`` and ``uav_bike1.txt``) are a :class:`ResultFormatError` naming both. Of
    GOT-10k's repetitions the first is the result, as the toolkit's ``show`` takes it.
    """
    folder = Path(tracker_dir)
    found: list[OnePassFiles] = []
    plain = find_result_file(folder, seq_name)
    if plain is not None:
        found.append(OnePassFiles(plain, "otb"))
    for prefix in PYTRACKING_PREFIXES:
        path = find_result_file(folder, prefix + seq_name)
        if path is not None:
            found.append(OnePassFiles(path, "pytracking"))
    sub = find_result_folder(folder, seq_name)
    if sub is not None:
        record = find_result_file(sub, seq_name, suffix="_001.txt")
        if record is not None:
            found.append(OnePassFiles(record, "got10k", 0))
    if len(found) > 1:
        names = " and ".join(str(f.boxes) for f in found)
        raise ResultFormatError(f"{names} both hold results for sequence {seq_name!r}: keep one")
    return found[0] if found else None


def read_otb_result(path: str | Path) -> NDArray[np.float64]:
    """Boxes ``(N, 4)`` of a one-pass result file (comma, tab or space separated)."""
    path = Path(path)
    boxes = parse_number_table(path, ResultFormatError, 4, "4 values x,y,w,h")
    if not len(boxes):
        raise ResultFormatError(f"{path}: result file is empty")
    return boxes


def read_times(path: str | Path, column: int | None = None) -> NDArray[np.float64] | None:
    """Per-frame times in seconds (got10k ``_time.txt``, VOT ``_time.value``), or None if there is
    no such file. Blank lines (the VOT toolkit's frames without a time) read as NaN.

    ``column``: the comma-separated column to read (the GOT-10k toolkit writes one per
    repetition); None: one time per line."""
    path = Path(path)
    if not path.is_file():
        return None
    values = []
    for lineno, line in enumerate(read_lines(path, ResultFormatError), start=1):
        text = line.strip()
        if text and column is not None:
            cells = text.split(",")
            if column >= len(cells):
                raise ResultFormatError(
                    f"{path}:{lineno}: {len(cells)} comma-separated times, no column {column + 1}"
                )
            text = cells[column].strip()
        try:
            values.append(float(text) if text else np.nan)
        except ValueError:
            raise ResultFormatError(
                f"{path}:{lineno}: expected a time in seconds, got {text!r}"
            ) from None
    return np.array(values, dtype=np.float64)


def write_otb_result(
    tracker_dir: str | Path, seq_name: str, boxes: ArrayLike, times: ArrayLike | None = None
) -> Path:
    """Write ``<tracker_dir>/<seq_name>.txt`` (and ``times/<seq_name>_time.txt``) atomically."""
    tracker_dir = Path(tracker_dir)
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    path = tracker_dir / f"{seq_name}.txt"
    if times is not None:
        atomic_write_text(
            tracker_dir / "times" / f"{seq_name}_time.txt",
            "".join(f"{t:.6f}\n" for t in np.asarray(times, dtype=np.float64).ravel()),
        )
    atomic_write_text(path, otb_result_text(b))
    return path


def otb_result_text(boxes: ArrayLike) -> str:
    """Boxes ``(N, 4)`` as a one-pass result file's text: ``x,y,w,h`` per line, 4 decimals."""
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    return "".join(f"{x:.4f},{y:.4f},{w:.4f},{h:.4f}\n" for x, y, w, h in b)


def holds_otb_results(folder: Path) -> bool:
    """Whether ``folder`` holds a one-pass result file, not hidden: ``<Seq>.txt`` or the GOT-10k
    toolkit's ``<Seq>/<Seq>_001.txt``."""
    try:
        entries = [p for p in folder.iterdir() if not p.name.startswith(".")]
        if any(p.suffix == ".txt" and p.is_file() for p in entries):
            return True
        return any(p.is_dir() and (p / f"{p.name}_001.txt").is_file() for p in entries)
    except OSError:  # unreadable: it has no result we can score
        return False
