"""``pack --check``: an archive checked against a test set, every entry bounded before it is
decompressed."""

from __future__ import annotations

import lzma
import zipfile
import zlib
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from ..errors import TosdError
from .lines import _box_problems, _stream_lines, _Text, _time_problems, entry_cap
from .servers import (
    _DECIMALS,
    Server,
    SubmissionSequence,
    _box_member,
    _server,
    _time_member,
    read_test_sequences,
)

__all__ = ["CheckResult", "check_archive"]


#: extra entries named one by one in :func:`check_archive`'s problems (the rest counted)
_EXTRAS_SHOWN = 20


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
