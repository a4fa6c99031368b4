"""Leave-sequences-out cross-validation of tracker settings.

A tuning search scores every candidate setting on every sequence once; this module turns that
table into the figure that cannot fit the data it is scored on. The sequences are split into
fixed folds (a TOML file, written once: ``configs/bench/folds.toml``); for each fold the
candidate with the best mean score on the *other* folds is chosen, and the fold's sequences are
scored with it. The cross-validated score is the mean over all sequences of those held-out
scores: each sequence scored by a setting chosen without it. The setting chosen on all
sequences, and its (optimistic) all-sequence score, are reported beside it; their gap says how
much the choice is fit to the data.

Scores are per-sequence figures where higher is better (the one-pass success AUC); an overall
figure is their mean over sequences, as OTB's. Ties go to the earlier candidate, so the
default, listed first, wins a tie and the result is deterministic.
"""

from __future__ import annotations

import math
import statistics
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "CrossValidation",
    "FoldError",
    "Folds",
    "SequenceFacts",
    "balanced_folds",
    "cross_validate",
    "folds_toml",
    "load_folds",
    "mean_score",
]


class FoldError(ConfigError):
    """A fold file that cannot be used: unreadable, malformed, or naming a missing sequence."""


@dataclass(frozen=True)
class Folds:
    """Disjoint groups of sequence names; every sequence in exactly one."""

    groups: tuple[tuple[str, ...], ...]
    source: str = "folds"

    def __post_init__(self) -> None:
        if len(self.groups) < 2:
            raise FoldError(f"{self.source}: at least 2 folds are needed, got {len(self.groups)}")
        seen: dict[str, int] = {}
        for i, group in enumerate(self.groups):
            if not group:
                raise FoldError(f"{self.source}: fold {i + 1} is empty")
            for name in group:
                if name in seen:
                    raise FoldError(
                        f"{self.source}: sequence {name!r} is in fold {seen[name] + 1} and "
                        f"fold {i + 1}"
                    )
                seen[name] = i

    @property
    def sequences(self) -> tuple[str, ...]:
        """Every sequence, fold by fold."""
        return tuple(n for g in self.groups for n in g)

    def training(self, fold: int) -> tuple[str, ...]:
        """The sequences of every fold but ``fold`` (0-based)."""
        return tuple(n for i, g in enumerate(self.groups) if i != fold for n in g)


def load_folds(path: str | Path, available: Iterable[str] | None = None) -> Folds:
    """Folds from a TOML file with ``folds = [["SeqA", ...], ...]``.

    With ``available`` (the names of the dataset's sequences), a fold naming a sequence that is
    not there is refused with its name, before anything runs.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise FoldError(f"{path}: cannot read ({exc.strerror or exc})") from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise FoldError(f"{path}: not a TOML file ({exc})") from None
    groups = data.get("folds")
    if not isinstance(groups, list) or not all(
        isinstance(g, list) and all(isinstance(n, str) and n for n in g) for g in groups
    ):
        raise FoldError(f'{path}: expected folds = [["Seq", ...], ...], lists of sequence names')
    folds = Folds(tuple(tuple(g) for g in groups), str(path))
    if available is not None:
        have = set(available)
        missing = [n for n in folds.sequences if n not in have]
        if missing:
            raise FoldError(
                f"{path}: sequence{'s' if len(missing) > 1 else ''} not in the dataset: "
                f"{', '.join(missing)}"
            )
    return folds


@dataclass(frozen=True)
class SequenceFacts:
    """What fold balancing looks at: frames, a greyscale video, the first box's size (px,
    geometric mean of w and h)."""

    name: str
    frames: int
    grey: bool
    target_px: float


def balanced_folds(facts: Sequence[SequenceFacts], k: int, source: str = "folds") -> Folds:
    """``k`` folds balanced in greyscale/colour, target size and length, from facts alone.

    Grey and colour sequences are dealt separately, each in order of target size, in rounds of
    ``k``: every fold gets one of each size band. Within a round a sequence goes to the fold
    with the fewest frames so far (ties: the lower fold), which balances the lengths. No score
    is looked at.
    """
    if not 2 <= k <= len(facts):
        raise FoldError(f"{source}: {k} folds need 2 to {len(facts)} sequences")
    groups: list[list[str]] = [[] for _ in range(k)]
    frames = [0] * k
    for grey in (True, False):
        part = sorted((f for f in facts if f.grey == grey), key=lambda f: (f.target_px, f.name))
        for r in range(0, len(part), k):
            taken: set[int] = set()
            # the longest of the round first, so it lands where the frames are fewest
            for f in sorted(part[r : r + k], key=lambda f: (-f.frames, f.name)):
                order = sorted(
                    (i for i in range(k) if i not in taken),
                    key=lambda i: (len(groups[i]), frames[i], i),
                )
                i = order[0]
                taken.add(i)
                groups[i].append(f.name)
                frames[i] += f.frames
    return Folds(tuple(tuple(g) for g in groups), source)


def folds_toml(folds: Folds, facts: Mapping[str, SequenceFacts], header: str) -> str:
    """The fold file: ``header`` as comments, each fold's facts as a comment, then ``folds``."""
    lines = [f"# {h}".rstrip() for h in header.splitlines()]
    for i, g in enumerate(folds.groups):
        fs = [facts[n] for n in g]
        lines.append(
            f"# fold {i + 1}: {len(g)} sequences, {sum(f.grey for f in fs)} grey, "
            f"{sum(f.frames for f in fs)} frames, median target "
            f"{statistics.median(f.target_px for f in fs):.0f} px"
        )
    lines.append("folds = [")
    lines += ["    [" + ", ".join(f'"{n}"' for n in g) + "]," for g in folds.groups]
    lines.append("]")
    return "\n".join(lines) + "\n"


def mean_score(scores: Mapping[str, float], names: Iterable[str]) -> float:
    """The mean of ``scores`` over ``names`` (NaN when one is missing or NaN)."""
    values = [scores.get(n, math.nan) for n in names]
    return math.fsum(values) / len(values) if values else math.nan


@dataclass(frozen=True)
class CrossValidation:
    """What :func:`cross_validate` found.

    Attributes:
        chosen: per fold, the candidate chosen on the other folds.
        held_out: per sequence, its score under the candidate chosen without it.
        score: the cross-validated figure: the mean of ``held_out`` over sequences.
        best: the candidate with the best mean over all sequences (the one to ship).
        best_score: its mean over all sequences (optimistic: chosen and scored on the same data).
    """

    chosen: tuple[str, ...]
    held_out: Mapping[str, float]
    score: float
    best: str
    best_score: float

    @property
    def gap(self) -> float:
        """``best_score - score``: over 0.03 means the choice is fit to the data."""
        return self.best_score - self.score


def _argmax(table: Mapping[str, Mapping[str, float]], names: Sequence[str]) -> tuple[str, float]:
    best, best_value = "", -math.inf
    for cand, scores in table.items():  # insertion order: the first wins a tie
        value = mean_score(scores, names)
        if value > best_value:
            best, best_value = cand, value
    return best, best_value


def cross_validate(table: Mapping[str, Mapping[str, float]], folds: Folds) -> CrossValidation:
    """Leave-one-fold-out selection over ``table`` (candidate -> sequence -> score).

    Every candidate must have a finite score on every sequence of ``folds``: a gap in the
    table is a :class:`FoldError` naming it (a search that has not finished has no
    cross-validated figure).
    """
    if not table:
        raise FoldError(f"{folds.source}: no candidates to choose from")
    for cand, scores in table.items():
        gaps = [n for n in folds.sequences if not math.isfinite(scores.get(n, math.nan))]
        if gaps:
            raise FoldError(
                f"candidate {cand!r} has no score on {', '.join(gaps)}: "
                "no cross-validated figure without every run"
            )
    chosen: list[str] = []
    held_out: dict[str, float] = {}
    for i, group in enumerate(folds.groups):
        cand, _ = _argmax(table, folds.training(i))
        chosen.append(cand)
        held_out.update({n: table[cand][n] for n in group})
    best, best_score = _argmax(table, folds.sequences)
    score = mean_score(held_out, folds.sequences)
    return CrossValidation(tuple(chosen), held_out, score, best, best_score)
