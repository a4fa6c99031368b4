"""Score result folders made by any toolkit against a dataset (readers -> results -> scorers).

``results_dir`` holds one folder per tracker: ``<Tracker>/<Seq>.txt`` for one-pass (pysot,
got10k) or ``<Tracker>/baseline/<seq>/<seq>_001.txt`` for supervised VOT results.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence as Seq
from dataclasses import dataclass
from pathlib import Path

from .datasets import Sequence
from .errors import ResultFormatError
from .metrics.ope import OPEScore, evaluate_ope
from .metrics.vot import Convention, VOTScore, evaluate_vot
from .results.otb import find_result_file, read_otb_result
from .results.vot import find_vot_results, read_vot_result

__all__ = ["ScoredSet", "score_otb_results", "score_vot_results", "tracker_dirs"]


@dataclass(frozen=True)
class ScoredSet:
    """Scores of several trackers; ``missing[tracker]`` lists sequences without a result."""

    scores: dict[str, OPEScore | VOTScore]
    missing: dict[str, list[str]]


def tracker_dirs(results_dir: Path) -> list[Path]:
    if not results_dir.is_dir():
        raise ResultFormatError(f"{results_dir}: results folder not found")
    dirs = sorted(p for p in results_dir.iterdir() if p.is_dir() and not p.name.startswith("."))
    if not dirs:
        raise ResultFormatError(f"{results_dir}: no tracker folders (expected <Tracker>/<Seq>.txt)")
    return dirs


def score_otb_results(results_dir: str | Path, sequences: Seq[Sequence]) -> ScoredSet:
    """One-pass scores of every tracker folder, on the sequences each has results for."""
    scores: dict[str, OPEScore | VOTScore] = {}
    missing: dict[str, list[str]] = {}
    for tdir in tracker_dirs(Path(results_dir)):
        preds, gts, names = [], [], []
        for seq in sequences:
            path = find_result_file(tdir, seq.name)
            if path is None:
                missing.setdefault(tdir.name, []).append(seq.name)
                continue
            boxes = read_otb_result(path)
            if len(boxes) != len(seq):
                raise ResultFormatError(
                    f"{path}: {len(boxes)} boxes but sequence {seq.name} has {len(seq)} frames"
                )
            preds.append(boxes)
            gts.append(seq.boxes)
            names.append(seq.name)
        if names:
            attrs = {s.name: s.attributes for s in sequences}
            scores[tdir.name] = evaluate_ope(preds, gts, names, attrs)
    return ScoredSet(scores, missing)


def score_vot_results(
    results_dir: str | Path,
    sequences: Seq[Sequence],
    convention: Convention = "vot",
    interval: tuple[int, int] = (100, 356),
) -> ScoredSet:
    """Supervised VOT scores of every tracker folder."""
    scores: dict[str, OPEScore | VOTScore] = {}
    missing: dict[str, list[str]] = {}
    for tdir in tracker_dirs(Path(results_dir)):
        runs, gts, sizes, names = [], [], [], []
        for seq in sequences:
            files = find_vot_results(tdir, seq.name)
            if not files:
                missing.setdefault(tdir.name, []).append(seq.name)
                continue
            runs.append([read_vot_result(p) for p in files])
            gts.append(seq.regions)
            sizes.append(seq.size)
            names.append(seq.name)
        if names:
            with warnings.catch_warnings():
                warnings.simplefilter("always")
                scores[tdir.name] = evaluate_vot(
                    runs, gts, sizes, names, convention=convention, interval=interval
                )
    return ScoredSet(scores, missing)
