"""Sequence names as result files and datasets are matched by."""

from __future__ import annotations

import functools
import re

__all__ = ["name_key"]


@functools.lru_cache(maxsize=1 << 16)  # result files are matched against every sequence
def name_key(name: str) -> str:
    """A sequence name as it is matched: lower case, letters and digits only (``Jogging-1``,
    ``jogging_1`` and ``JOGGING1`` match)."""
    return re.sub(r"[^0-9a-z]", "", name.lower())
