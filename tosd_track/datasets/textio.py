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

__all__ = ["parse_number_lines", "read_lines"]

_SPLIT = re.compile(r"[,\s]+")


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
