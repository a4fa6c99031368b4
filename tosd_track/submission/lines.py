"""Result and time lines read with bounds (line length, line count) and checked as the
servers check them: one problem a kind, with its first line."""

from __future__ import annotations

import re
from collections.abc import Callable
from collections.abc import Sequence as Seq
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = ["LINE_BYTES", "MAX_FRAMES", "entry_cap"]


_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")

#: bytes one box or time line may take (4 numbers of 17 digits, separators and room to spare)
LINE_BYTES = 256

#: lines a result file may hold when no dataset gives its frame count (more than any GOT-10k or
#: TrackingNet test sequence has frames)
MAX_FRAMES = 100_000

_SPLIT_RESULT = re.compile(r"[,\s]+")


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
