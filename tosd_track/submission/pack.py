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
import lzma
import os
import re
import zipfile
import zlib
from collections.abc import Callable, Iterable, Iterator
from collections.abc import Sequence as Seq
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from ..errors import DatasetError, OutputError, SubmissionError, TosdError
from ..files.atomic import atomic_write_bytes
from ..results.otb import find_one_pass_result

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
#: bytes one box or time line may take (4 numbers of 17 digits, separators and room to spare)
LINE_BYTES = 256
#: lines a result file may hold when no dataset gives its frame count (more than any GOT-10k or
#: TrackingNet test sequence has frames)
MAX_FRAMES = 100_000
#: the zip comment of the archives :func:`pack` writes: an existing file without it is not ours
PACK_MARK = b"tosd-track pack"
#: extra entries named one by one in :func:`check_archive`'s problems (the rest counted)
_EXTRAS_SHOWN = 20
_SPLIT_RESULT = re.compile(r"[,\s]+")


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
            line = f.readline(LINE_BYTES).strip()  # the first box only: a bounded read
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


def entry_cap(frames: int) -> int:
    """Bytes an entry (or result file) of ``frames`` lines may take: :data:`LINE_BYTES` a line,
    one line more (the one that tells a file is too long) and a little room."""
    return (frames + 1) * LINE_BYTES + 4096


@dataclass(frozen=True)
class _Text:
    """The lines of a box or time file read with bounds (trailing blank lines dropped), or why
    it could not be read whole (``problem``; the lines are then the ones read)."""

    lines: list[str]
    problem: str | None = None


class _Readable(Protocol):
    def readline(self, size: int = -1, /) -> bytes:
        """At most ``size`` bytes, up to and with the next line break."""
        ...


def _stream_lines(stream: _Readable, where: str, frames: int | None, bom: bool = False) -> _Text:
    """Read a text stream line by line, never holding more than ``frames`` lines and
    :data:`LINE_BYTES` a line: a longer line, a line past ``frames`` (blank lines at the end
    aside) or bytes that are not UTF-8 stop the read with the problem. ``frames`` None: no
    dataset gives the count, and :data:`MAX_FRAMES` bounds it."""
    limit = MAX_FRAMES if frames is None else frames
    lines: list[str] = []
    blanks = 0  # blank lines not yet kept: kept only if a line follows them
    lineno = 0
    while True:
        raw = stream.readline(LINE_BYTES + 1)
        if not raw:
            return _Text(lines)
        lineno += 1
        if len(raw) > LINE_BYTES:
            return _Text(lines, f"{where}:{lineno}: line longer than {LINE_BYTES} bytes")
        try:
            text = raw.decode("utf-8-sig" if bom and lineno == 1 else "utf-8")
        except UnicodeDecodeError:
            return _Text(lines, f"{where}: not a UTF-8 text file")
        for line in text.splitlines() or [""]:
            if not line.strip():
                blanks += 1
            else:
                lines += [""] * blanks + [line]
                blanks = 0
            if len(lines) > limit:
                what = (
                    f"for {frames} frames"
                    if frames is not None
                    else "(more than a test sequence has frames)"
                )
                why = f"more than {limit} lines {what}, read stopped at line {lineno}"
                return _Text(lines, f"{where}: {why}")
            if blanks > limit + MAX_FRAMES:
                return _Text(lines, f"{where}: more than {limit + MAX_FRAMES} blank lines")


def _first_of(kind: str, where: list[int], member: str) -> str:
    more = f" (and {len(where) - 1} more lines)" if len(where) > 1 else ""
    return f"{member}:{where[0]}: {kind}{more}"


@dataclass(frozen=True)
class _Format:
    """How box lines are split and what a malformed one is said to lack: an archive's entries
    (comma-separated plain decimals, as the servers read them) or a result folder's files (the
    separators and numbers :func:`~tosd_track.results.otb.read_otb_result` takes)."""

    split: Callable[[str], list[str]]
    number: Callable[[str], bool]
    expected: str


def _plain(field: str) -> bool:
    return _NUMBER.fullmatch(field) is not None


def _any_float(field: str) -> bool:
    try:
        float(field)
    except ValueError:
        return False
    return True


_ARCHIVE = _Format(
    lambda line: [f.strip() for f in line.split(",")],
    _plain,
    "expected 4 comma-separated numbers x,y,w,h",
)
_RESULT = _Format(
    lambda line: _SPLIT_RESULT.split(line.strip()), _any_float, "expected 4 values x,y,w,h"
)


def _parse_boxes(
    lines: list[str], member: str, fmt: _Format = _ARCHIVE
) -> tuple[NDArray[np.float64], list[str]]:
    """Boxes ``(N, 4)`` of the lines (NaN rows where a line is malformed) and the problems:
    each kind of fault (malformed, NaN, infinite, negative or zero size) with its first line
    and the number of others."""
    boxes = np.full((len(lines), 4), np.nan)
    bad: list[int] = []
    for i, line in enumerate(lines):
        fields = fmt.split(line)
        if len(fields) == 4 and all(fmt.number(f) for f in fields):
            boxes[i] = [float(f) for f in fields]
        elif len(fields) == 4 and all(_any_float(f) for f in fields):
            boxes[i] = [float(f) for f in fields]  # nan, inf, ...: one of the kinds below
            bad += [] if not np.isfinite(boxes[i]).all() else [i + 1]
        else:
            bad.append(i + 1)
    problems = []
    if bad:
        shown = lines[bad[0] - 1].strip()[:60]
        problems.append(_first_of(f"{fmt.expected}, got {shown!r}", bad, member))
    known = ~np.isin(np.arange(1, len(lines) + 1), bad)
    with np.errstate(invalid="ignore"):
        finite = np.isfinite(boxes).all(axis=1)
        sizes = boxes[:, 2:]
        kinds = [
            ("NaN value", known & np.isnan(boxes).any(axis=1)),
            ("infinite value", known & np.isinf(boxes).any(axis=1)),
            ("width or height < 0", known & finite & (sizes < 0).any(axis=1)),
            (
                "width or height 0",
                known & finite & (sizes >= 0).all(axis=1) & (sizes == 0).any(axis=1),
            ),
        ]
    for kind, where in kinds:
        if where.any():
            problems.append(_first_of(kind, [int(k) + 1 for k in np.flatnonzero(where)], member))
    return boxes, problems


def _box_problems(
    text: _Text,
    member: str,
    frames: int | None,
    first: Seq[float] | None,
    decimals: int,
    fmt: _Format = _ARCHIVE,
) -> tuple[NDArray[np.float64], list[str]]:
    """The boxes of a box file and its problems: reading, line count, number format, NaN,
    infinity, sizes, first box."""
    lines = text.lines
    if text.problem is not None:
        return np.empty((0, 4)), [text.problem]
    problems = []
    if frames is not None and len(lines) != frames:
        problems.append(f"{member}: {len(lines)} lines for {frames} frames")
    boxes, bad = _parse_boxes(lines, member, fmt)
    problems += bad
    if first is not None and len(boxes) and np.isfinite(boxes[0]).all():
        tolerance = 0.5 * 10.0**-decimals + 1e-9  # the reference packers round the given box
        if np.abs(boxes[0] - np.asarray(first, dtype=np.float64)).max() > tolerance:
            given = ",".join(f"{v:g}" for v in first)
            problems.append(f"{member}:1: first box {lines[0].strip()}, the given box is {given}")
    return boxes, problems


def _time_problems(text: _Text, member: str, frames: int | None) -> list[str]:
    """Problems of a times entry: one line per frame, seconds >= 0 (a column per repetition)."""
    lines = text.lines
    if text.problem is not None:
        return [text.problem]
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


#: what zipfile and its decompressors raise on a corrupt, encrypted or unsupported entry
_UNREADABLE = (
    zipfile.BadZipFile,
    zipfile.LargeZipFile,
    zlib.error,
    lzma.LZMAError,
    NotImplementedError,
    RuntimeError,
    OSError,
    EOFError,
    ValueError,
)


class _Archive:
    """The file entries of an open zip archive, each read with a bound: its declared size is
    checked before anything is decompressed, and what is decompressed is capped the same."""

    def __init__(self, z: zipfile.ZipFile) -> None:
        self.z = z
        # not ZipInfo.is_dir: a name that starts with a NUL byte reads as "" and breaks it
        self.infos = {i.filename: i for i in z.infolist() if not i.filename.endswith("/")}

    def read(self, member: str, frames: int) -> _Text:
        info = self.infos[member]
        cap = entry_cap(frames)
        if info.file_size > cap:
            return _Text(
                [],
                f"{member}: {info.file_size} bytes uncompressed, more than {frames} lines can"
                f" take ({cap} bytes): not decompressed",
            )
        try:
            with self.z.open(info) as stream:
                return _stream_lines(_Capped(stream, cap, member), member, frames)
        except _TooBig as exc:
            return _Text([], str(exc))
        except _UNREADABLE as exc:
            return _Text([], f"{member}: cannot be decompressed ({exc})")


class _TooBig(Exception):
    """An entry decompressed to more bytes than it declared (and than its bound)."""


class _Capped:
    """A stream that refuses to give more than ``cap`` bytes in all (:class:`_TooBig`)."""

    def __init__(self, stream: IO[bytes], cap: int, member: str) -> None:
        self.stream, self.left, self.member, self.cap = stream, cap, member, cap

    def readline(self, size: int = -1, /) -> bytes:
        line = self.stream.readline(size)
        self.left -= len(line)
        if self.left < 0:
            raise _TooBig(f"{self.member}: decompresses to more than {self.cap} bytes")
        return line


def _sequence_problems(
    server: Server, archive: _Archive, seq: SubmissionSequence, seen: set[str]
) -> list[str]:
    decimals = _DECIMALS[server]
    entries = archive.infos
    first = _box_member(server, seq.name)
    problems = [] if first in entries else [f"{first}: missing (sequence {seq.name})"]
    members = [first] if first in entries else []
    if server == "got10k":  # the repetitions the server averages, when there are more
        members += [m for r in (2, 3) if (m := _box_member(server, seq.name, r)) in entries]
    for m in members:
        seen.add(m)
        text = archive.read(m, seq.frames)
        problems += _box_problems(text, m, seq.frames, seq.first_box, decimals)[1]
    times = _time_member(server, seq.name)
    if times is not None:
        if times not in entries:
            problems.append(f"{times}: missing (sequence {seq.name}: seconds per frame)")
        else:
            seen.add(times)
            problems += _time_problems(archive.read(times, seq.frames), times, seq.frames)
    return problems


def _nested(entries: Iterable[str], expected: list[str]) -> str | None:
    """The folder all entries sit in when the expected names are found only beneath it."""
    names = set(entries)
    tops = {n.split("/", 1)[0] for n in names if "/" in n}
    if len(tops) != 1 or any(e in names for e in expected):
        return None
    top = next(iter(tops))
    inner = {n[len(top) + 1 :] for n in names}
    return top if any(e in inner for e in expected) else None


def _members_per_sequence(server: Server) -> int:
    return 4 if server == "got10k" else 1  # 3 repetitions and the times, or the boxes


def _archive_bound(server: Server, seqs: list[SubmissionSequence]) -> int:
    """Bytes a fit archive of ``seqs`` may take at most: every entry at its bound, stored
    uncompressed, with room for the zip's headers."""
    per = _members_per_sequence(server)
    return sum(per * (entry_cap(s.frames) + 1024) for s in seqs) + (1 << 20)


def _name(member: str) -> str:
    """An entry's name as a problem line shows it: quoted when empty or not printable (a line
    break in a name must not break the one-line rule)."""
    return member if member.isprintable() and member else repr(member)


def _extras(names: list[str]) -> list[str]:
    shown = [f"{_name(n)}: extra entry (no test sequence has it)" for n in names[:_EXTRAS_SHOWN]]
    if len(names) > _EXTRAS_SHOWN:
        shown.append(f"and {len(names) - _EXTRAS_SHOWN} more extra entries")
    return shown


def check_archive(server: str, archive: str | Path, data: str | Path) -> CheckResult:
    """Check a submission archive against the test sequences of ``data``
    (:func:`read_test_sequences`): every sequence present and no other entry, one line per
    frame, 4 comma-separated numbers, no NaN or infinity, width and height > 0, the first box
    the given one (to the server's packer's rounding), GOT-10k's times one non-negative number
    per frame. One line per problem, in sequence order, extra entries last.

    Every read is bounded: an archive larger than its sequences' entries can be, an entry that
    declares (or decompresses to) more than :data:`LINE_BYTES` per frame, or with more lines
    than frames, is one problem and is not read further."""
    server = _server(server)
    archive = Path(archive)
    seqs = read_test_sequences(server, data)

    def result(problems: Iterable[str]) -> CheckResult:
        return CheckResult(archive, server, len(seqs), tuple(f"{archive}: {p}" for p in problems))

    try:
        size = archive.stat().st_size
    except FileNotFoundError:
        return CheckResult(archive, server, len(seqs), (f"{archive}: archive not found",))
    except OSError as exc:
        return result([f"cannot read ({exc.strerror or exc})"])
    bound = _archive_bound(server, seqs)
    if size > bound:
        return result(
            [f"{size} bytes, more than an archive of {len(seqs)} sequences can take ({bound})"]
        )
    try:
        with zipfile.ZipFile(archive) as z:
            entries = _Archive(z)
            nested = _nested(entries.infos, [_box_member(server, s.name) for s in seqs])
            if nested is not None:
                folder = _name(nested + "/")
                return result(
                    [
                        f"every entry sits in the folder {folder}: the server expects them at the root"
                    ]
                )
            seen: set[str] = set()
            problems = [p for s in seqs for p in _sequence_problems(server, entries, s, seen)]
    except _UNREADABLE as exc:
        if isinstance(exc, TosdError):
            raise
        return CheckResult(
            archive, server, len(seqs), (f"{archive}: not a readable zip archive ({exc})",)
        )
    problems += _extras([n for n in entries.infos if n not in seen])
    return result(problems)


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
