"""Scoring entry points behind ``tosd-track score``: dataset in, report out."""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any, Literal

from .datasets import Sequence, load_otb, load_pysot_json, load_vot
from .errors import DatasetError
from .metrics.vot import Convention
from .report import build_report, write_report
from .scoring import score_otb_results, score_vot_results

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

    Returns the report dictionary (:mod:`tosd_track.report`).
    """
    sequences = load_dataset(kind, data, gt)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # collected in the report instead
        if kind == "otb":
            scored = score_otb_results(results, sequences)
        else:
            scored = score_vot_results(results, sequences, convention=convention, interval=interval)
    name = Path(gt).stem if gt is not None else Path(data).name if data is not None else kind
    report = build_report(scored, name)
    if out is not None:
        write_report(report, out)
    return report
