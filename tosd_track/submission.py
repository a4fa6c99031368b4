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
counts and first boxes come from :func:`read_test_sequences`, a minimal reader of the two
layouts kept here so that this module depends on no dataset reader.
"""

from __future__ import annotations

import io
import re
import zipfile
from collections.abc import Sequence as Seq
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from .errors import DatasetError, OutputError, SubmissionError
from .results.otb import atomic_write_bytes, find_one_pass_result, read_otb_result, read_times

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

Server = Literal["got10k", "trackingnet"]
SERVERS: tuple[Server, ...] = ("got10k", "trackingnet")

#: decimals of the boxes each server's reference packer writes (got10k's ``%.3f``,
#: pytracking's TrackingNet ``%.2f``); a first box is "equal" to the given one to half a unit
_DECIMALS: dict[Server, int] = {"got10k": 3, "trackingnet": 2}
_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")
#: what counts as a frame in a sequence folder
_IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png")


@dataclass(frozen=True)
class SubmissionSequence:
    """One test sequence as a server knows it: name, frame count, first box ``x,y,w,h``."""

    name: str
    frames: int
    first_box: tuple[float, float, float, float]


@dataclass(frozen=True)
class CheckResult:
    """What :func:`check_archive` found: one line per problem (empty when the archive is fit)."""

    archive: Path
    server: Server
    sequences: int
    problems: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.problems


@dataclass(frozen=True)
class PackResult:
    """The archive :func:`pack` wrote: its path, sequences and whether it was checked against a
    dataset (``checked``: the dataset's sequence count; None without a dataset)."""

    archive: Path
    server: Server
    sequences: int
    checked: int | None


def _server(server: str) -> Server:
    if server not in SERVERS:
        raise SubmissionError(f"unknown server {server!r}: expected one of {', '.join(SERVERS)}")
    return server


# ---------------------------------------------------------------------------------- datasets


def _count_images(folder: Path) -> int:
    try:
        return sum(1 for p in folder.iterdir() if p.suffix.lower() in _IMAGE_SUFFIXES)
    except OSError:
        return 0


def _first_box(path: Path) -> tuple[float, float, float, float]:
    try:
        with path.open(encoding="utf-8-sig") as f:
            line = f.readline().strip()
    except OSError as exc:
        raise DatasetError(f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        x, y, w, h = (float(v) for v in re.split(r"[,\s]+", line))
    except ValueError:
        raise DatasetError(f"{path}:1: expected a first box x,y,w,h, got {line!r}") from None
    return (x, y, w, h)


def _got10k_sequences(root: Path) -> list[SubmissionSequence]:
    listed = root / "list.txt"
    if listed.is_file():
        names = [n.strip() for n in listed.read_text(encoding="utf-8-sig").splitlines()]
        names = [n for n in names if n]
    else:
        names = sorted(p.name for p in root.iterdir() if (p / "groundtruth.txt").is_file())
    out = []
    for name in names:
        gt = root / name / "groundtruth.txt"
        if not gt.is_file():
            raise DatasetError(f"{root}: sequence {name} has no {name}/groundtruth.txt")
        frames = _count_images(root / name)
        if frames == 0:
            raise DatasetError(f"{root / name}: no frames (*.jpg)")
        out.append(SubmissionSequence(name, frames, _first_box(gt)))
    return out


def _trackingnet_sequences(root: Path) -> list[SubmissionSequence]:
    out = []
    for anno in sorted((root / "anno").glob("*.txt")):
        frames = _count_images(root / "frames" / anno.stem)
        if frames == 0:
            raise DatasetError(f"{root}: sequence {anno.stem} has no frames/{anno.stem}/*.jpg")
        out.append(SubmissionSequence(anno.stem, frames, _first_box(anno)))
    return out


def _found(root: Path) -> str:
    try:
        names = sorted(p.name + ("/" if p.is_dir() else "") for p in root.iterdir())
    except OSError:
        return "nothing readable"
    shown = ", ".join(names[:5]) + (f" and {len(names) - 5} more" if len(names) > 5 else "")
    return shown or "an empty folder"


def read_test_sequences(server: str, data: str | Path) -> list[SubmissionSequence]:
    """The test sequences of a dataset folder, in the server's order.

    GOT-10k: the folder of ``list.txt`` (or, without it, the sub-folders holding a
    ``groundtruth.txt``), each ``<seq>/`` with its ``*.jpg`` frames and the first box on the
    first line of ``groundtruth.txt``; a GOT-10k root holding ``test/`` is taken as its ``test/``.
    TrackingNet: the folder of ``anno/<seq>.txt`` (first box on the first line) and
    ``frames/<seq>/*.jpg``. A folder of another layout is a :class:`DatasetError` naming the
    layout expected and what was found.
    """
    server = _server(server)
    root = Path(data)
    if not root.is_dir():
        raise DatasetError(f"{root}: dataset folder not found")
    if server == "got10k":
        if not (root / "list.txt").is_file() and (root / "test").is_dir():
            root = root / "test"  # the dataset's root, as got10k's GOT10k(root, "test") takes
        seqs = _got10k_sequences(root)
        expected = "GOT-10k test layout (list.txt, <seq>/groundtruth.txt, <seq>/*.jpg)"
    else:
        seqs = _trackingnet_sequences(root) if (root / "anno").is_dir() else []
        expected = "TrackingNet layout (anno/<seq>.txt, frames/<seq>/*.jpg)"
    if not seqs:
        raise DatasetError(f"{root}: expected the {expected}, found {_found(root)}")
    return seqs


# ---------------------------------------------------------------------------------- members


def _box_member(server: Server, seq: str, repetition: int = 1) -> str:
    return f"{seq}/{seq}_{repetition:03d}.txt" if server == "got10k" else f"{seq}.txt"


def _time_member(server: Server, seq: str) -> str | None:
    return f"{seq}/{seq}_time.txt" if server == "got10k" else None


def _lines(data: bytes, member: str) -> tuple[list[str], str | None]:
    """Lines of an archive entry (trailing blank lines dropped), or why it is not text."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        return [], f"{member}: not a UTF-8 text file"
    lines = text.splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    return lines, None


def _first_of(kind: str, where: list[int], member: str) -> str:
    more = f" (and {len(where) - 1} more lines)" if len(where) > 1 else ""
    return f"{member}:{where[0]}: {kind}{more}"


def _parse_boxes(lines: list[str], member: str) -> tuple[NDArray[np.float64], list[str]]:
    """Boxes ``(N, 4)`` of the lines (NaN rows where a line is malformed) and the problems:
    the first line of each kind of fault, with the number of others."""
    boxes = np.full((len(lines), 4), np.nan)
    bad: list[int] = []
    nonfinite: list[int] = []
    for i, line in enumerate(lines):
        fields = [f.strip() for f in line.split(",")]
        if len(fields) == 4 and all(_NUMBER.fullmatch(f) for f in fields):
            boxes[i] = [float(f) for f in fields]
            continue
        try:
            values = [float(f) for f in fields]
        except ValueError:
            values = []
        (nonfinite if len(values) == 4 else bad).append(i + 1)
    problems = []
    if bad:
        shown = lines[bad[0] - 1].strip()[:60]
        kind = f"expected 4 comma-separated numbers x,y,w,h, got {shown!r}"
        problems.append(_first_of(kind, bad, member))
    if nonfinite:
        problems.append(_first_of("NaN or infinite value", nonfinite, member))
    ok = np.isfinite(boxes).all(axis=1)
    small = np.flatnonzero(ok & ((boxes[:, 2] <= 0) | (boxes[:, 3] <= 0))) + 1
    if len(small):
        problems.append(_first_of("width or height <= 0", [int(k) for k in small], member))
    return boxes, problems


def _box_problems(
    data: bytes, member: str, frames: int | None, first: Seq[float] | None, decimals: int
) -> list[str]:
    """Problems of a box entry: text, line count, number format, NaN, sizes, first box."""
    lines, why = _lines(data, member)
    if why is not None:
        return [why]
    problems = []
    if frames is not None and len(lines) != frames:
        problems.append(f"{member}: {len(lines)} lines for {frames} frames")
    boxes, bad = _parse_boxes(lines, member)
    problems += bad
    if first is not None and len(boxes) and np.isfinite(boxes[0]).all():
        tolerance = 0.5 * 10.0**-decimals + 1e-9  # the reference packers round the given box
        if np.abs(boxes[0] - np.asarray(first, dtype=np.float64)).max() > tolerance:
            given = ",".join(f"{v:g}" for v in first)
            problems.append(f"{member}:1: first box {lines[0].strip()}, the given box is {given}")
    return problems


def _time_problems(data: bytes, member: str, frames: int | None) -> list[str]:
    """Problems of a times entry: one line per frame, seconds >= 0 (a column per repetition)."""
    lines, why = _lines(data, member)
    if why is not None:
        return [why]
    problems = []
    if frames is not None and len(lines) != frames:
        problems.append(f"{member}: {len(lines)} lines for {frames} frames")
    bad = []
    for i, line in enumerate(lines):
        fields = [f.strip() for f in line.split(",")]
        if not all(_NUMBER.fullmatch(f) and float(f) >= 0 for f in fields):
            bad.append(i + 1)
    if bad:
        shown = lines[bad[0] - 1].strip()[:60]
        problems.append(_first_of(f"expected a time in seconds >= 0, got {shown!r}", bad, member))
    return problems


# ---------------------------------------------------------------------------------- check


def _entries(archive: Path) -> tuple[dict[str, bytes], str | None]:
    """The files of a zip archive by name (folders left out), or why it cannot be read."""
    try:
        with zipfile.ZipFile(archive) as z:
            return {i.filename: z.read(i) for i in z.infolist() if not i.is_dir()}, None
    except FileNotFoundError:
        return {}, f"{archive}: archive not found"
    except (zipfile.BadZipFile, OSError) as exc:
        return {}, f"{archive}: not a readable zip archive ({exc})"


def _sequence_problems(
    server: Server, entries: dict[str, bytes], seq: SubmissionSequence, seen: set[str]
) -> list[str]:
    decimals = _DECIMALS[server]
    first = _box_member(server, seq.name)
    problems = [] if first in entries else [f"{first}: missing (sequence {seq.name})"]
    members = [first] if first in entries else []
    if server == "got10k":  # the repetitions the server averages, when there are more
        members += [m for r in (2, 3) if (m := _box_member(server, seq.name, r)) in entries]
    for m in members:
        seen.add(m)
        problems += _box_problems(entries[m], m, seq.frames, seq.first_box, decimals)
    times = _time_member(server, seq.name)
    if times is not None:
        if times not in entries:
            problems.append(f"{times}: missing (sequence {seq.name}: seconds per frame)")
        else:
            seen.add(times)
            problems += _time_problems(entries[times], times, seq.frames)
    return problems


def _nested(entries: dict[str, bytes], expected: list[str]) -> str | None:
    """The folder all entries sit in when the expected names are found only beneath it."""
    tops = {n.split("/", 1)[0] for n in entries if "/" in n}
    if len(tops) != 1 or any(e in entries for e in expected):
        return None
    top = next(iter(tops))
    inner = {n[len(top) + 1 :] for n in entries}
    return top if any(e in inner for e in expected) else None


def check_archive(server: str, archive: str | Path, data: str | Path) -> CheckResult:
    """Check a submission archive against the test sequences of ``data``
    (:func:`read_test_sequences`): every sequence present and no other entry, one line per
    frame, 4 comma-separated numbers, no NaN or infinity, width and height > 0, the first box
    the given one (to the server's packer's rounding), GOT-10k's times one non-negative number
    per frame. One line per problem, in sequence order, extra entries last."""
    server = _server(server)
    archive = Path(archive)
    seqs = read_test_sequences(server, data)
    entries, why = _entries(archive)
    if why is not None:
        return CheckResult(archive, server, len(seqs), (why,))
    nested = _nested(entries, [_box_member(server, s.name) for s in seqs])
    if nested is not None:
        why = f"{archive}: every entry sits in the folder {nested}/: the server expects them at the root"
        return CheckResult(archive, server, len(seqs), (why,))
    seen: set[str] = set()
    problems = [p for s in seqs for p in _sequence_problems(server, entries, s, seen)]
    problems += [f"{n}: extra entry (no test sequence has it)" for n in entries if n not in seen]
    return CheckResult(archive, server, len(seqs), tuple(f"{archive}: {p}" for p in problems))


# ---------------------------------------------------------------------------------- pack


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


def _read_results(
    server: Server, results: Path, names: list[str]
) -> tuple[list[_Entry], list[str]]:
    """The archive's entries from a result folder, and the problems met reading it."""
    entries: list[_Entry] = []
    problems: list[str] = []
    for name in names:
        try:  # the readers of `score`: any of the one-pass layouts (results.otb)
            files = find_one_pass_result(results, name)
            if files is None:
                problems.append(
                    f"{results}: no result {name}.txt or {name}/{name}_001.txt (sequence {name})"
                )
                continue
            path = files.boxes
            boxes = read_otb_result(path)
            times_path = files.times()
            times = None if times_path is None else read_times(times_path, files.time_column)
        except (ValueError, OSError) as exc:  # a malformed or unreadable result file
            problems.append(str(exc))
            continue
        text = _box_text(boxes, _DECIMALS[server]).encode()
        entries.append(_Entry(_box_member(server, name), path, text, name, False))
        member = _time_member(server, name)
        if member is None:
            continue
        if times_path is None or times is None:
            problems.append(f"{results}: no times/{name}_time.txt (GOT-10k takes the speed)")
            continue
        text = "".join(f"{t:.8f}\n" for t in times).encode()
        entries.append(_Entry(member, times_path, text, name, True))
    return entries, problems


def _write_zip(entries: dict[str, bytes], out: Path) -> None:
    """Write the archive atomically: a temporary file in ``out``'s folder, renamed when whole.
    Entries are sorted with a fixed date, so that the same results make the same bytes."""
    if not out.parent.is_dir():
        raise OutputError(f"{out.parent}: folder of the archive not found")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            z.writestr(info, entries[name])
    atomic_write_bytes(out, buf.getvalue())


def pack(
    server: str, results: str | Path, out: str | Path, data: str | Path | None = None
) -> PackResult:
    """Write the submission archive ``out`` of a tracker's result folder (``<seq>.txt``, and
    ``times/<seq>_time.txt``, which GOT-10k needs), boxes rounded as the server's reference
    packer rounds them.

    With ``data`` (the test set, :func:`read_test_sequences`) the archive holds exactly its
    sequences and passes :func:`check_archive`'s rules before it is written; without, it holds
    every ``<seq>.txt`` and only the format is checked. Any problem is a
    :class:`SubmissionError` listing them all (``.problems``, each naming the result file),
    and nothing is written.
    """
    server = _server(server)
    results, out = Path(results), Path(out)
    if not results.is_dir():
        raise SubmissionError(f"{results}: result folder not found")
    seqs = read_test_sequences(server, data) if data is not None else None
    names = [s.name for s in seqs] if seqs is not None else _result_names(results)
    if not names:
        raise SubmissionError(f"{results}: no result files (<seq>.txt)")
    entries, problems = _read_results(server, results, names)
    known = {s.name: s for s in seqs or ()}
    lines = {e.seq: e.body.count(b"\n") for e in entries if not e.is_times}
    for e in entries:
        seq = known.get(e.seq)
        frames = seq.frames if seq is not None else lines[e.seq]
        if e.is_times:
            problems += _time_problems(e.body, str(e.source), frames)
        else:
            first = seq.first_box if seq is not None else None
            problems += _box_problems(e.body, str(e.source), frames, first, _DECIMALS[server])
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise SubmissionError(
            f"{results}: no archive written: {problems[0]}{more}", problems=problems
        )
    _write_zip({e.member: e.body for e in entries}, out)
    return PackResult(out, server, len(lines), len(known) if seqs is not None else None)
