"""Submission archives for the evaluation servers of GOT-10k (test) and TrackingNet (test).

Both test sets give only the first frame's box; the servers score the rest. What each server
takes (``server`` below):

* ``got10k``: ``<seq>/<seq>_001.txt`` (boxes) and ``<seq>/<seq>_time.txt`` (seconds per
  frame) for every sequence, as got10k's ``ExperimentGOT10k`` writes them (boxes ``%.3f``,
  times ``%.8f``; pytracking's ``pack_got10k_results.py`` writes the same names). Repetitions
  ``_002.txt`` and ``_003.txt`` may sit beside ``_001.txt``; they are checked the same way.
* ``trackingnet``: ``<seq>.txt`` at the archive root (boxes ``%.2f``, as pytracking's
  ``pack_trackingnet_results.py`` writes them).

Boxes are ``x,y,w,h`` in pixels, 0-based, comma-separated, one line per frame, the first line
the given first-frame box. :func:`pack` writes an archive from a tracker's result folder in
any layout ``score`` reads (``bench``'s ``<seq>.txt`` and ``times/<seq>_time.txt``, pytracking's,
GOT-10k's ``<seq>/<seq>_001.txt``: :mod:`tosd_track.results.otb`); :func:`check_archive` validates
an archive against the dataset's sequence list, one line per problem. The sequence list, frame
counts and first boxes come from :func:`~.servers.read_test_sequences`, a minimal reader of the two
layouts kept here so that this module depends on no dataset reader.
"""

from __future__ import annotations

import io
import os
import zipfile
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import OutputError, SubmissionError
from ..files.atomic import atomic_write_bytes
from ..results.otb import find_one_pass_result
from .check import _UNREADABLE, CheckResult, check_archive
from .lines import _RESULT, _box_problems, _stream_lines, _Text, _time_problems
from .servers import (
    _DECIMALS,
    SERVERS,
    Server,
    SubmissionSequence,
    _box_member,
    _server,
    _time_member,
    read_test_sequences,
)

__all__ = [
    "SERVERS",
    "CheckResult",
    "PackResult",
    "Server",
    "SubmissionSequence",
    "check_archive",
    "pack",
    "read_test_sequences",
]

#: the zip comment of the archives :func:`pack` writes: an existing file without it is not ours
PACK_MARK = b"tosd-track pack"


@dataclass(frozen=True)
class PackResult:
    """The archive :func:`pack` wrote: its path, sequences and whether it was checked against a
    dataset (``checked``: the dataset's sequence count; None without a dataset)."""

    archive: Path
    server: Server
    sequences: int
    checked: int | None


def _box_text(boxes: NDArray[np.float64], decimals: int) -> str:
    return "".join(",".join(f"{v:.{decimals}f}" for v in b) + "\n" for b in boxes)


def _result_names(results: Path) -> list[str]:
    """Sequence names of a result folder without a dataset: its ``<seq>.txt`` files (not
    pytracking's ``<seq>_time.txt`` beside them) and GOT-10k's ``<seq>/<seq>_001.txt``."""
    entries = [p for p in results.iterdir() if not p.name.startswith(".")]
    stems = {p.stem for p in entries if p.suffix == ".txt" and p.is_file()}
    stems -= {s for s in stems if s.endswith("_time") and s[: -len("_time")] in stems}
    stems |= {p.name for p in entries if p.is_dir() and (p / f"{p.name}_001.txt").is_file()}
    return sorted(stems)


@dataclass(frozen=True)
class _Entry:
    """An archive entry made from a result file: its name, source, text and sequence."""

    member: str
    source: Path
    body: bytes
    seq: str
    is_times: bool


def _read_file(path: Path, frames: int | None) -> _Text:
    """The lines of a result or times file, read as :func:`_stream_lines` bounds them."""
    try:
        with path.open("rb") as f:
            return _stream_lines(f, str(path), frames, bom=True)
    except OSError as exc:
        return _Text([], f"{path}: cannot read file ({exc.strerror or exc})")


def _times_body(text: _Text, path: Path, column: int | None = None) -> tuple[bytes, list[str]]:
    """The times entry (``%.8f`` a line) of a times file, as got10k writes it, and its
    problems (the first line that is not a number; a blank line is a frame without a time).

    ``column``: the comma-separated column to read (the GOT-10k toolkit writes one per
    repetition); None: one time per line."""
    if text.problem is not None:
        return b"", [text.problem]
    values = []
    for lineno, line in enumerate(text.lines, start=1):
        t = line.strip()
        if t and column is not None:
            cells = t.split(",")
            if column >= len(cells):
                return b"", [
                    f"{path}:{lineno}: {len(cells)} comma-separated times, no column {column + 1}"
                ]
            t = cells[column].strip()
        try:
            values.append(float(t) if t else np.nan)
        except ValueError:
            return b"", [f"{path}:{lineno}: expected a time in seconds, got {t[:60]!r}"]
    return "".join(f"{t:.8f}\n" for t in values).encode(), []


def _read_sequence(
    server: Server, results: Path, name: str, seq: SubmissionSequence | None
) -> tuple[list[_Entry], list[str]]:
    """The entries of one sequence's result (and times) file, and their problems."""
    try:  # the readers of `score`: any of the one-pass layouts (results.otb)
        files = find_one_pass_result(results, name)
        times_path = files.times() if files is not None else None
    except ValueError as exc:  # two files match the sequence
        return [], [str(exc)]
    if files is None:
        return [], [f"{results}: no result {name}.txt or {name}/{name}_001.txt (sequence {name})"]
    path = files.boxes
    first = seq.first_box if seq is not None else None
    decimals = _DECIMALS[server]
    text = _read_file(path, seq.frames if seq is not None else None)
    if text.problem is None and not text.lines:
        return [], [f"{path}: result file is empty"]
    count = seq.frames if seq is not None else None
    if seq is None and text.problem is None:
        count = len(text.lines)  # without a dataset the boxes give the frame count
    boxes, problems = _box_problems(text, str(path), count, first, decimals, _RESULT)
    entries = []
    if not problems:
        body = _box_text(boxes, decimals).encode()
        entries.append(_Entry(_box_member(server, name), path, body, name, False))
    member = _time_member(server, name)
    if member is None:
        return entries, problems
    if times_path is None:
        return entries, [
            *problems,
            f"{results}: no times/{name}_time.txt (GOT-10k takes the speed)",
        ]
    times = _read_file(times_path, count)
    body, bad = _times_body(times, times_path, files.time_column)
    if not bad:
        bad = _time_problems(_Text(body.decode().splitlines()), str(times_path), count)
    if not bad:
        entries.append(_Entry(member, times_path, body, name, True))
    return entries, problems + bad


def _is_ours(path: Path) -> bool:
    """Whether ``path`` is an archive :func:`pack` wrote (its zip comment)."""
    try:
        with zipfile.ZipFile(path) as z:
            return z.comment.startswith(PACK_MARK)
    except _UNREADABLE:
        return False


def _inputs(
    server: Server, results: Path, data: str | Path | None, names: list[str]
) -> Iterator[Path]:
    """Every file ``pack`` reads or may read: the result folder's files and ``times/``, and the
    test set's annotations."""
    for folder in (results, results / "times"):
        try:
            yield from (Path(e.path) for e in os.scandir(folder) if e.is_file())
        except OSError:
            pass
    if data is None:
        return
    for root in (Path(data), Path(data) / "test"):
        yield root / "list.txt"
        for n in names:
            yield from (root / n / "groundtruth.txt", root / "anno" / f"{n}.txt")


def _check_out(out: Path, inputs: Iterable[Path], force: bool) -> None:
    """Refuse an output that is a folder, one of the inputs, or a file :func:`pack` did not
    write (unless ``force``): nothing the user owns is replaced."""
    if out.is_dir():
        raise OutputError(
            f"{out}: is a folder: name the archive to write (e.g. {out}/submission.zip)"
        )
    try:
        st = out.stat()
    except OSError:  # not there (or a dangling link, which the rename replaces)
        return
    for p in inputs:
        try:
            q = p.stat()
        except OSError:
            continue
        if (q.st_dev, q.st_ino) == (st.st_dev, st.st_ino):
            raise OutputError(f"{out}: is one of the files pack reads ({p}): not replaced")
    if not force and not _is_ours(out):
        raise OutputError(
            f"{out}: exists and is not an archive tosd-track pack wrote: not replaced"
            " (--force replaces it)"
        )


def _write_zip(entries: dict[str, bytes], out: Path) -> None:
    """Write the archive atomically: a temporary file in ``out``'s folder, renamed when whole.
    Entries are sorted with a fixed date, so that the same results make the same bytes; the
    zip comment :data:`PACK_MARK` tells a later run the file is ours."""
    if not out.parent.is_dir():
        raise OutputError(f"{out.parent}: folder of the archive not found")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            z.writestr(info, entries[name])
        z.comment = PACK_MARK
    atomic_write_bytes(out, buf.getvalue())


def pack(
    server: str,
    results: str | Path,
    out: str | Path,
    data: str | Path | None = None,
    force: bool = False,
) -> PackResult:
    """Write the submission archive ``out`` of a tracker's result folder (``<seq>.txt``, and
    ``times/<seq>_time.txt``, which GOT-10k needs), boxes rounded as the server's reference
    packer rounds them.

    With ``data`` (the test set, :func:`read_test_sequences`) the archive holds exactly its
    sequences and passes :func:`check_archive`'s rules before it is written; without, it holds
    every ``<seq>.txt`` and only the format is checked. Result files are read with bounds: no
    more lines than the sequence's frames (:data:`MAX_FRAMES` without a dataset) plus one, and
    :data:`LINE_BYTES` a line. Any problem is a :class:`SubmissionError` listing them all
    (``.problems``, each naming the result file), and nothing is written.

    ``out`` is never one of the files read, nor a folder; an existing file is replaced only
    when it is an archive ``pack`` wrote, or with ``force`` (:class:`OutputError`).
    """
    server = _server(server)
    results, out = Path(results), Path(out)
    if not results.is_dir():
        raise SubmissionError(f"{results}: result folder not found")
    if out.is_dir():
        _check_out(out, (), force)
    seqs = read_test_sequences(server, data) if data is not None else None
    names = [s.name for s in seqs] if seqs is not None else _result_names(results)
    if not names:
        raise SubmissionError(f"{results}: no result files (<seq>.txt)")
    known = {s.name: s for s in seqs or ()}
    entries: list[_Entry] = []
    problems: list[str] = []
    for name in names:
        got, bad = _read_sequence(server, results, name, known.get(name))
        entries += got
        problems += bad
    _check_out(out, _inputs(server, results, data, names), force)
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise SubmissionError(
            f"{results}: no archive written: {problems[0]}{more}", problems=problems
        )
    _write_zip({e.member: e.body for e in entries}, out)
    sequences = sum(1 for e in entries if not e.is_times)
    return PackResult(out, server, sequences, len(known) if seqs is not None else None)
