"""Scoring toolkit-made results of the VOT2020 to 2022 short-term stacks (``score vot --stack``).

vot-toolkit 0.7.4's stacks ``vot2020/shortterm``, ``vot2021/shortterm``, ``vot2022/shortterm``
and ``vot2022/shorttermbox`` hold two multistart experiments, ``baseline`` and ``realtime``
(the same analyses: ``multistart_eao_score`` low 115 high 755, ``multistart_eao_curve``,
``multistart_average_ar``), and ``unsupervised`` (one run, ``average_accuracy`` with
``burnin = 1``). :func:`score_stack` scores, for every tracker folder under the results, each of
those experiments it has results for (``<Tracker>/<experiment>/<seq>/<seq>_<anchor:08d>`` or
``<seq>_001``, ``.bin`` or ``.txt``) and returns a report named as the toolkit names the figures.
A tracker missing a run of an experiment is not scored on that experiment; the report says which
file is missing.

The long-term stacks ``vot2018/longterm`` to ``vot2022/longterm`` hold ``longterm`` (one run,
``<seq>_001`` with ``<seq>_001_confidence.value``; ``average_tpr``, ``pr_curve``, ``f_curve``:
:mod:`tosd_track.metrics.longterm`), scored as ``precision``, ``recall``, ``f`` and the curves;
their ``redetection`` experiment is not scored.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Mapping
from collections.abc import Sequence as SequenceABC
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import __version__
from .datasets import Sequence, select_sequences
from .datasets.redetection import Redetection, redetection_frames
from .datasets.vot import load_vot
from .errors import ConfigError, DatasetError, ResultFormatError
from .metrics.longterm import evaluate_longterm
from .metrics.mask_raster import toolkit_overlaps
from .metrics.multistart import (
    VOT2020_EAO_INTERVAL,
    MultistartScore,
    anchor_frames,
    evaluate_multistart,
)
from .metrics.redetection import average_redetection, sequence_redetection
from .metrics.unsupervised import average_accuracy, sequence_accuracy
from .outputs import output_folder
from .region_list import RegionList
from .report import replaced_together
from .results.longterm import read_longterm_runs
from .results.multistart import read_multistart_runs, read_repetitions
from .results.otb import atomic_write_text

if TYPE_CHECKING:
    from .plots import Figure

__all__ = [
    "LONGTERM_STACKS",
    "MULTISTART_STACKS",
    "STACK_REPORT_SCHEMA",
    "UNSUPERVISED",
    "score_stack",
    "stack_figures",
    "stack_table",
    "write_stack_plots",
]

#: stack name -> its multistart experiments (the toolkit's ``vot/stack/*.yaml``)
MULTISTART_STACKS: dict[str, tuple[str, ...]] = {
    "vot2020/shortterm": ("baseline", "realtime"),
    "vot2021/shortterm": ("baseline", "realtime"),
    "vot2022/shortterm": ("baseline", "realtime"),
    "vot2022/shorttermbox": ("baseline", "realtime"),
}

#: long-term stack name -> its experiments (``redetection``: our analysis, the toolkit has none)
LONGTERM_STACKS: dict[str, tuple[str, ...]] = {
    f"vot{year}/longterm": ("longterm", "redetection") for year in range(2018, 2023)
}

#: the redetection transformer of every long-term stack (``vot/stack/vot20xx/longterm.yaml``)
STACK_REDETECTION = Redetection(length=200, initialization=5, padding=2.0, scaling=3.0)

#: the unsupervised experiment of those stacks: one repetition, accuracy burn-in 1 frame
UNSUPERVISED = ("unsupervised", 1)

#: ``report.json``'s schema name for a stack report, and its version (2: ``experiments``,
#: ``failed``, ``tosd_track``; plots beside it)
STACK_REPORT_SCHEMA = "tosd-track-stack-report"
STACK_REPORT_VERSION = 2

_MULTISTART_ANALYSES = {
    "type": "multistart",
    "analyses": ["multistart_eao_score", "multistart_eao_curve", "multistart_average_ar"],
}
_LONGTERM_ANALYSES = {"type": "unsupervised", "analyses": ["average_tpr", "pr_curve", "f_curve"]}
#: each experiment's kind and the toolkit's analyses of it (``redetection`` has none)
EXPERIMENT_ANALYSES: dict[str, dict[str, Any]] = {
    "baseline": _MULTISTART_ANALYSES,
    "realtime": {**_MULTISTART_ANALYSES, "realtime": {"grace": 3}},
    "unsupervised": {"type": "unsupervised", "analyses": ["average_accuracy"]},
    "longterm": _LONGTERM_ANALYSES,
    "redetection": {
        "type": "unsupervised",
        "analyses": [],
        "transformer": {
            "type": "redetection",
            "length": 200,
            "initialization": 5,
            "padding": 2,
            "scaling": 3,
        },
    },
}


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


def _score_unsupervised(tracker_dir: Path, sequences: list[Sequence]) -> dict[str, Any] | str:
    """One tracker's ``average_accuracy`` on the unsupervised experiment, or why it has none."""
    experiment, burnin = UNSUPERVISED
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


def _experiments(stack: str) -> tuple[str, ...]:
    return LONGTERM_STACKS.get(stack) or (*MULTISTART_STACKS[stack], UNSUPERVISED[0])


def _other_stack(results: Path, stack: str) -> str | None:
    """The stack the results folder's experiments belong to, when not ``stack``'s."""
    mine = set(_experiments(stack))
    found = {e.name for t in results.iterdir() if t.is_dir() for e in t.iterdir() if e.is_dir()}
    if found & mine or not found:
        return None
    if "longterm" in found:
        return "a long-term stack (vot20xx/longterm)"
    if found & {"baseline", "realtime", "unsupervised"}:
        return "a short-term stack (vot2018/shortterm or vot202x/shortterm)"
    return None


def _score_redetection(tracker_dir: Path, sequences: list[Sequence]) -> dict[str, Any] | str:
    """One tracker's redetection figures (:mod:`tosd_track.metrics.redetection`) and its
    precision, recall and F on the redetection sequences, or why it has none."""
    t = STACK_REDETECTION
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


def score_stack(
    stack: str,
    results: str | Path,
    data: str | Path,
    out: str | Path | None = None,
    trackers: Mapping[str, str] | None = None,
    failed: Mapping[str, Mapping[str, str]] | None = None,
    sequences: SequenceABC[str] | None = None,
    allow_empty: bool = False,
    loaded: SequenceABC[Sequence] | None = None,
) -> dict[str, Any]:
    """Score the tracker folders under ``results`` (every one, or ``trackers``: folder -> name)
    on the experiments of ``stack`` against the VOT dataset ``data`` (or the named
    ``sequences`` of it; ``loaded``: those sequences as already read, ``data`` then only
    naming the dataset); write ``report.json`` and the plots to ``out`` if given.

    Report (schema ``tosd-track-stack-report``, version 2; the JSON Schema is
    ``tosd_track/schemas/stack-report-v2.schema.json``): ``{"stack", "dataset", "experiments":
    {EXPERIMENT: {"type", "analyses"}}, "trackers": {NAME: {EXPERIMENT: figures}},
    "not_scored": {NAME: {EXPERIMENT: why}}, "failed": {NAME: {RUN: why}}}``. Multistart
    figures: ``eao``, ``accuracy``, ``robustness``, ``eao_curve``, ``interval``, per-sequence
    ``sequences``; unsupervised: ``accuracy``; long-term: ``precision``, ``recall``, ``f``,
    ``thresholds``, ``pr_curve``, ``f_curve``. Nothing to score is a
    :class:`ResultFormatError` saying why, unless ``allow_empty`` (a bench whose runs failed).
    """
    if stack not in MULTISTART_STACKS and stack not in LONGTERM_STACKS:
        known = ", ".join(sorted({**MULTISTART_STACKS, **LONGTERM_STACKS}))
        raise ConfigError(f"unknown stack {stack!r} for scoring: expected one of {known}")
    results = Path(results)
    if not results.is_dir():
        raise ResultFormatError(f"{results}: results folder not found")
    if loaded is not None:
        seqs = list(loaded)
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            seqs = select_sequences(load_vot(data), sequences)
    report: dict[str, Any] = {
        "schema": STACK_REPORT_SCHEMA,
        "version": STACK_REPORT_VERSION,
        "tosd_track": __version__,
        "stack": stack,
        "dataset": {"name": Path(data).name, "sequences": len(seqs)},
        "experiments": {e: EXPERIMENT_ANALYSES[e] for e in _experiments(stack)},
        "trackers": {},
        "not_scored": {},
        "failed": {k: dict(v) for k, v in (failed or {}).items() if v},
    }
    folders = trackers or {
        p.name: p.name
        for p in sorted(results.iterdir())
        if p.is_dir() and not p.name.startswith(".")
    }
    for folder, name in folders.items():
        tdir = results / folder
        for experiment in _experiments(stack):
            if not (tdir / experiment).is_dir():
                continue
            if experiment == "longterm":
                got = _score_longterm(tdir, seqs)
            elif experiment == "redetection":
                got = _score_redetection(tdir, seqs)
            elif experiment == UNSUPERVISED[0]:
                got = _score_unsupervised(tdir, seqs)
            else:
                got = _score_experiment(tdir, experiment, seqs)
            key = "not_scored" if isinstance(got, str) else "trackers"
            report[key].setdefault(name, {})[experiment] = got
    if not report["trackers"] and not allow_empty:
        other = _other_stack(results, stack)
        if other is not None:
            raise ResultFormatError(
                f"{results}: results of {other}, not of {stack} "
                f"(expected experiment folders {', '.join(_experiments(stack))})"
            )
        reasons = [
            f"{name} {exp}: {why}"
            for name, per in report["not_scored"].items()
            for exp, why in per.items()
        ]
        why = (
            reasons[0] + (f" (and {len(reasons) - 1} more)" if len(reasons) > 1 else "")
            if reasons
            else f"no results of its experiments ({', '.join(_experiments(stack))})"
        )
        raise ResultFormatError(f"{results}: nothing could be scored on {stack}: {why}")
    if out is not None:
        with output_folder(out) as folder_out, replaced_together(folder_out) as staged:
            atomic_write_text(staged / "report.json", json.dumps(report, indent=1) + "\n")
            write_stack_plots(report, staged)
    return report


def stack_figures(report: Mapping[str, Any]) -> list[tuple[str, Figure]]:
    """The stack report's plots as (file stem, figure): per multistart experiment its EAO curve
    and A-R plot, per long-term experiment its precision-recall and F curves."""
    from .plots import ar_figure, eao_figure, f_figure, pr_figure

    figures: list[tuple[str, Figure]] = []
    for exp in report["experiments"]:
        per = {n: t[exp] for n, t in report["trackers"].items() if exp in t}
        if not per:
            continue
        first = next(iter(per.values()))
        if "eao_curve" in first:
            sub = {"trackers": per}
            figures.append((f"{exp}-eao", eao_figure(sub, title=f"EAO curve ({exp})")))
            figures.append((f"{exp}-ar", ar_figure(sub, title=f"A-R plot ({exp})")))
        elif "pr_curve" in first:
            sub = {"trackers": per}
            figures.append((f"{exp}-pr", pr_figure(sub, title=f"Precision-recall ({exp})")))
            figures.append((f"{exp}-f", f_figure(sub, title=f"F-score ({exp})")))
    return figures


def write_stack_plots(report: Mapping[str, Any], out: str | Path) -> list[Path]:
    """Write :func:`stack_figures` as ``<out>/<experiment>-<plot>.png``."""
    from .charts import figure_png

    return [figure_png(fig, Path(out) / f"{stem}.png") for stem, fig in stack_figures(report)]


def _opt(v: float | None, fmt: str = ".4f") -> str:
    return "-" if v is None else f"{v:{fmt}}"


def _longterm_table(report: dict[str, Any]) -> str:
    from .report import md_cell

    lines = [
        f"VOT stack {report['stack']} on {report['dataset']['name']}",
        "",
        "| tracker | experiment | precision | recall | F |",
        "|---|---|---|---|---|",
    ]
    redetection = []
    for name, per_exp in report["trackers"].items():
        for exp, f in per_exp.items():
            lines.append(
                f"| {md_cell(name)} | {md_cell(exp)} | {f['precision']:.4f} | {f['recall']:.4f} | {f['f']:.4f} |"
            )
            if exp == "redetection":
                redetection.append(
                    f"| {md_cell(name)} | {f['redetected']:.2f} | {_opt(f['frames_to_redetect'], '.1f')} "
                    f"| {_opt(f['confidence_before'], '.3f')} | {_opt(f['confidence_lost'], '.3f')} "
                    f"| {_opt(f['confidence_found'], '.3f')} |"
                )
    if redetection:
        lines += [
            "",
            "Redetection (ours; the toolkit does not analyse it): the fraction of sequences whose "
            "moved target is found, the frames that took, and the mean confidence before the "
            "move, while lost and once found",
            "",
            "| tracker | redetected | frames to redetect | conf. before | conf. lost | conf. found |",
            "|---|---|---|---|---|---|",
            *redetection,
        ]
    return "\n".join(lines)


def stack_table(report: dict[str, Any]) -> str:
    """The stack report's figures as a Markdown table: one row per tracker and experiment."""
    from .report import md_cell  # names escaped (not imported before: a cold start's cost)

    if report["stack"] in LONGTERM_STACKS:
        return _longterm_table(report)
    lines = [
        f"VOT stack {report['stack']} on {report['dataset']['name']}",
        "",
        "| tracker | experiment | EAO | accuracy | robustness |",
        "|---|---|---|---|---|",
    ]
    for name, per_exp in report["trackers"].items():
        for exp, f in per_exp.items():
            eao = f"{f['eao']:.4f}" if "eao" in f else "-"
            rob = f"{f['robustness']:.4f}" if "robustness" in f else "-"
            lines.append(
                f"| {md_cell(name)} | {md_cell(exp)} | {eao} | {f['accuracy']:.4f} | {rob} |"
            )
    return "\n".join(lines)
