"""Scoring entry points behind ``tosd-track score``: dataset in, report out."""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any, Literal

from .datasets import Sequence, load_otb, load_pysot_json, load_vot
from .errors import DatasetError, ResultFormatError
from .metrics.vot import Convention
from .report import build_report, write_report
from .scoring import ScoredSet, score_otb_results, score_vot_results

__all__ = ["load_dataset", "score"]

Kind = Literal["otb", "vot"]


def load_dataset(
    kind: Kind, data: str | Path | None = None, gt: str | Path | None = None
) -> list[Sequence]:
    """Sequences from a pysot JSON (``gt``; frames under ``data`` if given) or a dataset folder."""
    if gt is not None:
        return load_pysot_json(gt, images=data)
    if data is None:
        raise DatasetError(
            "no dataset given: pass a dataset folder (--data) or a pysot JSON (--gt)"
        )
    return load_otb(data) if kind == "otb" else load_vot(data)


def score(
    kind: Kind,
    results: str | Path,
    data: str | Path | None = None,
    gt: str | Path | None = None,
    convention: Convention = "vot",
    out: str | Path | None = None,
    interval: tuple[int, int] = (100, 356),
) -> dict[str, Any]:
    """Score every tracker folder in ``results``; write the report to ``out`` if given.

    Returns the report dictionary (:mod:`tosd_track.report`); the warnings of reading the dataset
    and the results are in its ``warnings``. Results of which nothing at all can be scored are a
    :class:`ResultFormatError` giving the first reason, not an empty report.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")  # collected in the report instead
        sequences = load_dataset(kind, data, gt)
        if kind == "otb":
            scored = score_otb_results(results, sequences)
        else:
            scored = score_vot_results(results, sequences, convention=convention, interval=interval)
    if not scored.scores:
        raise ResultFormatError(f"{results}: nothing could be scored: {_first_reason(scored)}")
    loading = [str(w.message) for w in caught if str(w.message) not in scored.warnings]
    name = Path(gt).stem if gt is not None else Path(data).name if data is not None else kind
    report = build_report(scored, name)
    report["warnings"] = loading + report["warnings"]
    if out is not None:
        write_report(report, out)
    return report


def _first_reason(scored: ScoredSet) -> str:
    """Why a tracker has no score: its first unreadable result, or its missing results."""
    reasons = [
        f"{tracker} on {seq}: {why}"
        for tracker, per_seq in scored.skipped.items()
        for seq, why in per_seq.items()
    ]
    if reasons:
        more = f" (and {len(reasons) - 1} more)" if len(reasons) > 1 else ""
        return reasons[0] + more
    return f"no result file for any of the {scored.n_sequences} sequences"
