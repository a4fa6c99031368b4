"""Reading numeric annotation and result text files.

The files of the field separate values by commas, tabs or spaces (sometimes mixed), may use
Windows line endings and may lack a final newline. Errors name the file and the 1-based line.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import TosdError

__all__ = ["parse_number_lines", "parse_number_table", "read_lines"]

_SPLIT = re.compile(r"[,\s]+")
# byte -> whether it separates values (comma, blanks) / is a blank, for a whole text at once
_IS_SEPARATOR = np.zeros(256, dtype=bool)
_IS_SEPARATOR[list(b", \t\n\r\x0b\x0c")] = True
_IS_BLANK = _IS_SEPARATOR.copy()
_IS_BLANK[[ord(","), ord("\n")]] = False
_COMMA, _NEWLINE = ord(","), ord("\n")


def _edge_comma(raw: NDArray[np.uint8]) -> bool:
    """Whether a line starts or ends with a comma (an empty field, which the line reader
    refuses): a comma next to a line break once blanks are left out."""
    kept = raw[~_IS_BLANK[raw]]
    comma, newline = kept == _COMMA, kept == _NEWLINE
    return bool(
        comma[0]
        or comma[-1]
        or (comma[1:] & newline[:-1]).any()
        or (comma[:-1] & newline[1:]).any()
    )


def read_lines(path: Path, error: type[TosdError]) -> list[str]:
    """Lines of a text file without line endings; trailing blank lines are dropped."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise error(f"{path}: cannot read file ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise error(f"{path}: not a text file") from None
    lines = text.splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    return lines


def _uniform_table(lines: list[str]) -> NDArray[np.float64] | None:
    """The values of ``lines`` as an ``(N, width)`` table when every line holds the same number
    of values and all parse as numpy parses them (one C call over the whole text); None when
    not, and the line-by-line reader decides (and names the line at fault)."""
    if not lines:
        return None
    try:  # numpy's C reader, for the common comma-separated file
        table = np.loadtxt(lines, delimiter=",", comments=None, ndmin=2, dtype=np.float64)
    except ValueError:  # another separator, a bad value or line: see below
        pass
    else:
        ok = table.shape[0] == len(lines) and table.shape[1] > 0 and not np.isinf(table).any()
        return table if ok else None  # a blank line skipped, or an infinity
    text = "\n".join(lines)
    if not text.isascii():
        return None
    raw = np.frombuffer(text.encode("ascii"), dtype=np.uint8)
    if _edge_comma(raw):
        return None
    sep = _IS_SEPARATOR[raw]
    starts = ~sep
    starts[1:] &= sep[:-1]  # a value starts where a separator ends
    values_before = np.cumsum(starts)
    ends = np.r_[values_before[raw == _NEWLINE], values_before[-1]]
    counts = np.diff(ends, prepend=0)  # values per line
    width = int(counts[0])
    if width == 0 or (counts != width).any():
        return None
    try:
        table = np.fromstring(text.replace(",", " "), dtype=np.float64, sep=" ")
    except ValueError:  # a value numpy does not read: the line reader names it
        return None
    if table.size != width * len(lines) or np.isinf(table).any():
        return None
    return table.reshape(len(lines), width)


def parse_number_table(
    path: Path, error: type[TosdError], width: int, expected: str
) -> NDArray[np.float64]:
    """The lines of ``path`` as an ``(N, width)`` table, as :func:`parse_number_lines` reads
    them (same values, same errors), in one numpy call when the file is regular."""
    table = _uniform_table(read_lines(path, error))
    if table is not None and table.shape[1] == width:
        return table
    rows = parse_number_lines(path, error, lambda n: n == width, expected)
    return np.stack(rows) if rows else np.empty((0, width))


def parse_number_lines(
    path: Path,
    error: type[TosdError],
    valid_counts: Callable[[int], bool],
    expected: str,
) -> list[NDArray[np.float64]]:
    """Parse each line of ``path`` into a float vector.

    ``valid_counts(n)`` says whether a line of ``n`` values is acceptable; ``expected`` describes
    the acceptable counts for the error message. ``nan`` is accepted (VOT's unknown frames).
    """
    lines = read_lines(path, error)
    table = _uniform_table(lines)
    if table is not None and valid_counts(table.shape[1]):
        return list(table)
    fields_per_line = [_SPLIT.split(line.strip()) for line in lines]
    lengths = {len(f) for f in fields_per_line}
    if len(lengths) == 1 and valid_counts(next(iter(lengths))):
        # fast path: one width for the whole file, parsed by numpy in one call
        try:
            table = np.array([v for f in fields_per_line for v in f], dtype=np.float64)
        except ValueError:
            pass  # a bad value: the line-by-line reader below names it
        else:
            if not np.isinf(table).any():
                return list(table.reshape(len(lines), -1))
    rows: list[NDArray[np.float64]] = []
    for lineno, line in enumerate(lines, start=1):
        fields = [f for f in _SPLIT.split(line.strip()) if f]
        try:
            values = np.array([float(f) for f in fields], dtype=np.float64)
        except ValueError:
            raise error(f"{path}:{lineno}: expected {expected}, got {line.strip()!r}") from None
        if not valid_counts(len(values)):
            raise error(
                f"{path}:{lineno}: expected {expected}, got {len(values)} values ({line.strip()!r})"
            )
        if np.isinf(values).any():
            raise error(f"{path}:{lineno}: infinite value in {line.strip()!r}")
        rows.append(values)
    return rows
