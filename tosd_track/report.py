"""Markdown tables of scores."""

from __future__ import annotations

from collections.abc import Mapping

from .metrics.ope import OPEScore
from .metrics.vot import VOTScore

__all__ = ["ope_table", "vot_table"]


def ope_table(scores: Mapping[str, OPEScore], per_sequence: bool = True) -> str:
    """Overall (and per-sequence) SR/AUC, SR@0.5, PR@20 and normalized precision."""
    lines = [
        "| tracker | SR (AUC) | SR@0.5 | PR@20 | norm. PR | frames |",
        "|---|---|---|---|---|---|",
    ]
    for name, s in scores.items():
        lines.append(
            f"| {name} | {s.sr:.4f} | {s.sr50:.4f} | {s.pr:.4f} | {s.norm_pr:.4f} | {s.n_frames} |"
        )
    if per_sequence and scores:
        seqs = list(next(iter(scores.values())).sequences)
        names = list(scores)
        lines += [
            "",
            "| sequence | " + " | ".join(f"{n} SR / PR" for n in names) + " |",
            "|---|" + "---|" * len(names),
        ]
        for q in seqs:
            cells = []
            for n in names:
                sq = scores[n].sequences.get(q)
                cells.append(f"{sq.sr:.3f} / {sq.pr:.3f}" if sq else "–")
            lines.append(f"| {q} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def vot_table(scores: Mapping[str, VOTScore]) -> str:
    """EAO, accuracy, robustness (100 x failures / frames) and failures."""
    lines = [
        "| tracker | EAO | accuracy | robustness | failures | frames | convention |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, s in scores.items():
        lines.append(
            f"| {name} | {s.eao:.4f} | {s.accuracy:.4f} | {s.robustness:.4f} | {s.failures:g} | "
            f"{s.n_frames} | {s.convention} |"
        )
        for q, why in s.skipped.items():
            lines.append(f"|  ↳ not scored: {q} ({why}) | | | | | | |")
    return "\n".join(lines)
