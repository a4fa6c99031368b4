"""The same one-pass results under every convention, and how much of each difference each rule
explains (``tosd-track score otb --conventions all``).

For each tracker the results are read once and scored under every convention. Then, for each
convention other than the base (got10k), its rules are switched into the base one group at a
time (:data:`RULE_GROUPS`): the change of SR, PR and normalized PR that one switch causes is
what that rule explains; ``together`` is the part no single switch explains (rules that act on
the same frames). Every convention is scored on the same sequences: one that a convention
refuses (pytracking on a NaN box) is left out of every row, with the reason.
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Mapping
from collections.abc import Sequence as Seq
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..datasets import Sequence
from ..errors import ConfigError, ResultFormatError
from ..evaluation.protocols import OnePass, protocol_for
from ..evaluation.scoring import OTB_LAYOUT, tracker_dirs
from ..files.atomic import atomic_write_text
from ..files.outputs import output_folder
from ..metrics.conventions import ConventionScore, refusal, score_one_pass
from ..metrics.ope_rules import CONVENTIONS, OPERules, one_pass_rules
from ..report.tables import md_cell
from ..results.otb import find_one_pass_result, read_otb_result

__all__ = [
    "RULE_GROUPS",
    "ConventionComparison",
    "ConventionRow",
    "Figures",
    "RuleEffect",
    "compare_conventions",
]

#: a rule = the fields of :class:`~tosd_track.metrics.conventions.OPERules` switched together
RULE_GROUPS: Mapping[str, tuple[str, ...]] = {
    "first frame": ("first_frame",),
    "NaN / empty predictions": ("nan_prediction", "empty_prediction", "negative_size"),
    "rounding": ("round_boxes",),
    "image bounds": ("clip_to_image",),
    "absent frames": ("absent",),
    "unknown ground truth": ("unknown_gt",),
    "ground-truth validity": (
        "success_valid",
        "precision_valid",
        "invalid_success",
        "invalid_precision",
        "invalid_norm_precision",
    ),
    "IoU formula": ("plus_one", "iou_eps", "clip_iou"),
    "centres": ("centre_offset", "norm_eps", "normalize"),
    "thresholds": (
        "success_thresholds",
        "success_inclusive",
        "precision_thresholds",
        "norm_precision_thresholds",
        "pr_at",
        "norm_pr_at",
    ),
    "AUC": ("auc",),
    "pooling": ("pooling",),
}


@dataclass(frozen=True)
class Figures:
    """Headline figures in [0, 1]: success AUC, PR, normalized PR, SR0.5, average overlap."""

    sr: float
    pr: float
    norm_pr: float
    sr50: float
    ao: float

    @classmethod
    def of(cls, s: ConventionScore) -> Figures:
        return cls(s.sr, s.pr, s.norm_pr, s.sr50, s.ao)

    def minus(self, other: Figures) -> Figures:
        return Figures(*(a - b for a, b in zip(self.values(), other.values(), strict=True)))

    def values(self) -> tuple[float, ...]:
        return (self.sr, self.pr, self.norm_pr, self.sr50, self.ao)


@dataclass(frozen=True)
class RuleEffect:
    """What switching one rule group from the base to a convention changes (``delta``)."""

    rule: str
    delta: Figures


@dataclass(frozen=True)
class ConventionRow:
    """One tracker under one convention: its figures, and per rule the part of the difference
    from the base it explains (rules that change nothing omitted); ``together`` the rest."""

    convention: str
    figures: Figures
    effects: tuple[RuleEffect, ...] = ()
    together: Figures | None = None


@dataclass(frozen=True)
class ConventionComparison:
    """Every tracker under every convention (:func:`compare_conventions`)."""

    base: str
    rows: Mapping[str, tuple[ConventionRow, ...]]
    sequences: Mapping[str, int]
    warnings: tuple[str, ...] = ()

    def markdown(self) -> str:
        """The two tables: figures per convention; per rule, the change it causes."""
        head = "| tracker | convention | SR | PR | norm PR | SR0.5 | AO | sequences |\n"
        lines = [head + "|---|---|---|---|---|---|---|---|"]
        for t, rows in self.rows.items():
            for r in rows:
                f = r.figures
                lines.append(
                    f"| {md_cell(t)} | {r.convention} | {f.sr:.4f} | {f.pr:.4f} | {f.norm_pr:.4f} | "
                    f"{f.sr50:.4f} | {f.ao:.4f} | {self.sequences[t]} |"
                )
        lines += [
            "",
            f"Change from {self.base} caused by each rule alone (SR / PR / norm PR, points "
            "of 100); 'together': what no single rule explains.",
            "",
            "| tracker | convention | rule | ΔSR | ΔPR | Δnorm PR |",
            "|---|---|---|---|---|---|",
        ]
        for t, rows in self.rows.items():
            for r in rows:
                parts = [(e.rule, e.delta) for e in r.effects]
                parts += [("together", r.together)] if r.together is not None else []
                for rule, d in parts:
                    lines.append(
                        f"| {md_cell(t)} | {r.convention} | {rule} | {100 * d.sr:+.3f} | "
                        f"{100 * d.pr:+.3f} | {100 * d.norm_pr:+.3f} |"
                    )
        return "\n".join(lines) + "\n"

    def to_json(self) -> dict[str, object]:
        """A JSON-ready dictionary of the comparison."""

        def figs(f: Figures) -> dict[str, float]:
            return dict(zip(("sr", "pr", "norm_pr", "sr50", "ao"), f.values(), strict=True))

        return {
            "base": self.base,
            "trackers": {
                t: {
                    "sequences": self.sequences[t],
                    "conventions": {
                        r.convention: {
                            **figs(r.figures),
                            "rules": {e.rule: figs(e.delta) for e in r.effects},
                            "together": None if r.together is None else figs(r.together),
                        }
                        for r in rows
                    },
                }
                for t, rows in self.rows.items()
            },
            "warnings": list(self.warnings),
        }


@dataclass(frozen=True)
class _Inputs:
    names: list[str]
    preds: list[np.ndarray]
    gts: list[np.ndarray]
    absent: list[np.ndarray | None]
    sizes: list[tuple[int, int]]


def _read(tdir: Path, sequences: Seq[Sequence], notes: list[str]) -> _Inputs:
    """A tracker's results, cut to the ground truth when one line off (as ``score`` does)."""
    got = _Inputs([], [], [], [], [])
    for seq in sequences:
        try:
            files = find_one_pass_result(tdir, seq.name)
            if files is None:
                continue
            path = files.boxes
            boxes = read_otb_result(path)
        except ResultFormatError as exc:
            notes.append(f"{exc}; sequence not scored")
            continue
        n = min(len(boxes), len(seq.boxes))
        if abs(len(boxes) - len(seq.boxes)) > 1:
            notes.append(
                f"{path}: {len(boxes)} result lines for {len(seq.boxes)} ground-truth frames; "
                "sequence not scored"
            )
            continue
        flags = seq.tags.get("absent")
        got.names.append(seq.name)
        got.preds.append(boxes[:n])
        got.gts.append(seq.boxes[:n])
        got.absent.append(None if flags is None else np.asarray(flags[:n], dtype=bool))
        got.sizes.append(seq.size)
    return got


def _common(inputs: _Inputs, rules: Seq[OPERules], tracker: str, notes: list[str]) -> _Inputs:
    """The sequences every convention scores; the others named in ``notes``."""
    keep = []
    for i, q in enumerate(inputs.names):
        why = next((w for r in rules if (w := refusal(inputs.preds[i], inputs.gts[i], r, q))), None)
        if why is None:
            keep.append(i)
        else:
            notes.append(f"{tracker}: {why}; left out of every convention")
    return _Inputs(*([getattr(inputs, f)[i] for i in keep] for f in _Inputs.__dataclass_fields__))


def _score(x: _Inputs, rules: OPERules) -> Figures:
    return Figures.of(
        score_one_pass(x.preds, x.gts, rules, x.names, absent=x.absent, sizes=x.sizes)
    )


def _row(x: _Inputs, base: OPERules, rules: OPERules, base_figs: Figures) -> ConventionRow:
    figs = _score(x, rules)
    if rules == base:
        return ConventionRow(rules.name, figs)
    effects, explained = [], np.zeros(5)
    for rule, fields in RULE_GROUPS.items():
        change = {f: getattr(rules, f) for f in fields if getattr(rules, f) != getattr(base, f)}
        if not change:
            continue
        delta = _score(x, base.replace(**change)).minus(base_figs)
        explained += delta.values()
        if any(abs(v) > 1e-12 for v in delta.values()):
            effects.append(RuleEffect(rule, delta))
    rest = Figures(*(np.array(figs.minus(base_figs).values()) - explained))
    together = rest if any(abs(v) > 1e-12 for v in rest.values()) else None
    return ConventionRow(rules.name, figs, tuple(effects), together)


def compare_conventions(
    kind: str,
    results: str | Path,
    data: str | Path | None = None,
    gt: str | Path | None = None,
    conventions: Seq[str] | None = None,
    out: str | Path | None = None,
) -> ConventionComparison:
    """Score every tracker folder under ``results`` with each of ``conventions`` (default, or
    ``["all"]``: every one of :data:`~tosd_track.metrics.conventions.CONVENTIONS`); the first
    is the base the rules are switched from (got10k by default). ``kind`` is a one-pass
    protocol's (``otb``), whose benchmark picks ``official`` and per-dataset branches. Writes
    ``conventions.md`` and ``conventions.json`` to ``out`` if given.

    A convention that needs the image sizes (GOT-10k's clipping) is left out, with a warning,
    when the dataset does not give them.
    """
    protocol = protocol_for(kind)
    if not isinstance(protocol, OnePass):
        raise ConfigError(f"--conventions compares one-pass conventions; {kind!r} is not one-pass")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sequences = protocol.load(data, gt)
    notes = [str(w.message) for w in caught]
    names = list(CONVENTIONS) if not conventions or list(conventions) == ["all"] else conventions
    rules = [one_pass_rules(c, protocol.benchmark) for c in names]
    if any(r.clip_to_image for r in rules) and any(min(q.size) <= 0 for q in sequences):
        notes.append("image sizes unknown: conventions that clip boxes to the image left out")
        rules = [r for r in rules if not r.clip_to_image]
    base = rules[0]
    rows, counts = {}, {}
    for tdir, name in tracker_dirs(Path(results), None, OTB_LAYOUT, notes):
        x = _common(_read(tdir, sequences, notes), rules, name, notes)
        if not x.names:
            notes.append(f"{name}: no sequence scored under every convention")
            continue
        base_figs = _score(x, base)
        rows[name] = tuple(_row(x, base, r, base_figs) for r in rules)
        counts[name] = len(x.names)
    if not rows:
        raise ResultFormatError(f"{results}: nothing could be scored under every convention")
    comparison = ConventionComparison(base.name, rows, counts, tuple(notes))
    if out is not None:
        with output_folder(out) as folder:
            atomic_write_text(folder / "conventions.md", comparison.markdown())
            text = json.dumps(comparison.to_json(), indent=1)
            atomic_write_text(folder / "conventions.json", text + "\n")
    return comparison
