"""Scoring the results of the VOT2020+ experiments (:mod:`tosd_track.evaluation.experiments`), as
vot-toolkit 0.7.4's analyses do.

A multistart experiment (``baseline``, ``realtime``: ``multistart_eao_score`` low 115 high
755, ``multistart_eao_curve``, ``multistart_average_ar``) reads
``<Tracker>/<experiment>/<seq>/<seq>_<anchor:08d>`` (``.bin`` or ``.txt``); ``unsupervised``
(one run, ``average_accuracy`` with ``burnin = 1``) ``<seq>_001``; ``longterm`` (``average_tpr``,
``pr_curve``, ``f_curve``: :mod:`tosd_track.metrics.longterm`) ``<seq>_001`` with
``<seq>_001_confidence.value``; ``redetection`` our analysis of it (the toolkit has none), on the
sequence its experiment's transformer makes. A tracker missing a run of an experiment is not
scored on that experiment; the report says which file is missing.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..datasets import Sequence
from ..datasets.redetection import Redetection, redetection_frames
from ..errors import DatasetError, ResultFormatError
from ..metrics.longterm import evaluate_longterm
from ..metrics.multistart import (
    VOT2020_EAO_INTERVAL,
    MultistartScore,
    anchor_frames,
    evaluate_multistart,
)
from ..metrics.redetection import average_redetection, sequence_redetection
from ..metrics.unsupervised import average_accuracy, sequence_accuracy
from ..regions.lists import RegionList
from ..regions.mask_raster import toolkit_overlaps
from ..results.longterm import read_longterm_runs
from ..results.multistart import read_multistart_runs, read_repetitions
from .protocols import ExperimentScores

if TYPE_CHECKING:
    from .experiments import _Toolkit

__all__ = ["score_toolkit_experiment"]


def _figures(score: MultistartScore) -> dict[str, Any]:
    return {
        "eao": score.eao,
        "accuracy": score.accuracy,
        "robustness": score.robustness,
        "eao_curve": [float(v) for v in score.eao_curve],
        "interval": list(score.interval),
        "sequences": {
            name: {"accuracy": s.accuracy, "robustness": s.robustness, "frames": s.n_frames}
            for name, s in score.sequences.items()
        },
    }


def _score_experiment(
    tracker_dir: Path, experiment: str, sequences: list[Sequence]
) -> dict[str, Any] | str:
    """One tracker's figures on one experiment, or why it has none."""
    runs, gts, anchors, sizes, names = [], [], [], [], []
    for seq in sequences:
        anchor = seq.values.get("anchor")
        if anchor is None or seq.toolkit_regions is None:
            raise DatasetError(f"sequence {seq.name}: no anchor.value (multistart needs anchors)")
        forward, backward = anchor_frames(anchor)
        try:
            runs.append(
                read_multistart_runs(tracker_dir, seq.name, [*forward, *backward], experiment)
            )
        except ResultFormatError as exc:
            return str(exc)
        gts.append(seq.toolkit_regions)
        anchors.append(anchor)
        sizes.append(seq.size)
        names.append(seq.name)
    try:
        score = evaluate_multistart(runs, gts, anchors, sizes, names, VOT2020_EAO_INTERVAL)
    except ResultFormatError as exc:
        return str(exc)
    return _figures(score)


def _score_unsupervised(
    tracker_dir: Path, experiment: str, sequences: list[Sequence], burnin: int
) -> dict[str, Any] | str:
    """One tracker's ``average_accuracy`` on an unsupervised experiment, or why it has none."""
    accs, lengths, per_seq = [], [], {}
    for seq in sequences:
        try:
            runs = read_repetitions(tracker_dir, seq.name, experiment)
        except ResultFormatError as exc:
            return str(exc)
        if not runs:
            return f"{tracker_dir / experiment / seq.name / (seq.name + '_001.bin')}: missing"
        assert seq.toolkit_regions is not None  # a VOT sequence
        try:
            acc = sequence_accuracy(runs, seq.toolkit_regions, seq.size, burnin)
        except ValueError as exc:
            return f"{tracker_dir / experiment / seq.name}: {exc}"
        accs.append(acc)
        lengths.append(len(seq))
        per_seq[seq.name] = {"accuracy": acc, "frames": len(seq)}
    return {"accuracy": average_accuracy(accs, lengths), "sequences": per_seq}


def _json_floats(values: Any) -> list[float | None]:
    """Plain JSON numbers: ``None`` for the thresholds' ``+inf`` / ``-inf`` ends and NaN F."""
    return [float(v) if math.isfinite(v) else None for v in values]


def _score_longterm(tracker_dir: Path, sequences: list[Sequence]) -> dict[str, Any] | str:
    """One tracker's ``average_tpr`` and curves on the ``longterm`` experiment, or why none."""
    runs = []
    for seq in sequences:
        try:
            got = read_longterm_runs(tracker_dir, seq.name)
        except ResultFormatError as exc:
            return str(exc)
        if not got:
            return f"{tracker_dir / 'longterm' / seq.name / (seq.name + '_001.txt')}: missing"
        runs.append(got)
    gts = []
    for seq in sequences:
        assert seq.toolkit_regions is not None  # a VOT sequence
        gts.append(seq.toolkit_regions)
    try:
        s = evaluate_longterm(runs, gts, [q.size for q in sequences], [q.name for q in sequences])
    except ValueError as exc:
        return f"{tracker_dir / 'longterm'}: {exc}"
    return {
        "precision": s.precision,
        "recall": s.recall,
        "f": s.f,
        "thresholds": _json_floats(s.thresholds),
        "pr_curve": [
            [float(r), float(p)] for r, p in zip(s.pr_recall, s.pr_precision, strict=True)
        ],
        "f_curve": _json_floats(s.f_curve),
        "sequences": {n: {"frames": len(q)} for n, q in zip(s.sequences, sequences, strict=True)},
    }


def _score_redetection(
    tracker_dir: Path, sequences: list[Sequence], t: Redetection
) -> dict[str, Any] | str:
    """One tracker's redetection figures (:mod:`tosd_track.metrics.redetection`) and its
    precision, recall and F on the sequences the transformer ``t`` makes, or why it has none."""
    per_seq, scores, runs, gts, sizes = {}, [], [], [], []
    for seq in sequences:
        try:
            got = read_longterm_runs(tracker_dir, seq.name, "redetection")
        except ResultFormatError as exc:
            return str(exc)
        where = tracker_dir / "redetection" / seq.name / f"{seq.name}_001.bin"
        if not got:
            return f"{where}: missing"
        traj, conf = got[0]
        if len(traj) == t.initialization:
            return (
                f"{where}: {len(traj)} frames, vot-toolkit 0.7.4's redetection sequence, in "
                "which the target never moves (nothing to redetect)"
            )
        if len(traj) != t.length:
            return f"{where}: {len(traj)} frames, expected {t.length} (the redetection sequence)"
        made = redetection_frames(seq, t)
        gt = RegionList.build(
            [made.region] * t.initialization
            + [made.intended_region] * (t.length - t.initialization)
        )
        overlaps = toolkit_overlaps(traj, gt, made.size)
        score = sequence_redetection(overlaps, conf, t.initialization)
        scores.append(score)
        runs.append(got)
        gts.append(gt)
        sizes.append(made.size)
        per_seq[seq.name] = {
            "frames_to_redetect": score.frames_to_redetect,
            "confidence_before": score.confidence_before,
            "confidence_lost": score.confidence_lost,
            "confidence_found": score.confidence_found,
        }
    lt = evaluate_longterm(runs, gts, sizes, [q.name for q in sequences])
    return {
        **average_redetection(scores),
        "precision": lt.precision,
        "recall": lt.recall,
        "f": lt.f,
        "sequences": per_seq,
    }


def score_toolkit_experiment(
    experiment: _Toolkit,
    results: Path,
    sequences: list[Sequence],
    trackers: Mapping[str, str] | None = None,
) -> ExperimentScores:
    """The figures on ``experiment`` of every tracker folder under ``results`` (or of
    ``trackers``: folder -> name) that has the experiment's folder, or why it has none."""
    folders = trackers or {
        p.name: p.name
        for p in sorted(results.iterdir())
        if p.is_dir() and not p.name.startswith(".")
    }
    names = {a.name for a in experiment.analyses}
    out = ExperimentScores()
    for folder, name in folders.items():
        tdir = results / folder
        if not (tdir / experiment.name).is_dir():
            continue
        got: dict[str, Any] | str
        transformer = getattr(experiment, "transformer", None)
        if experiment.type == "multistart":
            got = _score_experiment(tdir, experiment.name, sequences)
        elif transformer is not None:
            got = _score_redetection(tdir, sequences, transformer)
        elif "average_tpr" in names:
            got = _score_longterm(tdir, sequences)
        else:
            got = _score_unsupervised(
                tdir, experiment.name, sequences, getattr(experiment, "burnin", 1)
            )
        if isinstance(got, str):
            out.not_scored[name] = got
        else:
            out.trackers[name] = got
            out.folders[name] = tdir
    return out
