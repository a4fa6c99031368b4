"""Scoring entry points behind ``tosd-track score`` and ``bench``: a stack's experiments scored
over a results folder into one report (:mod:`tosd_track.report.tables`, version 3)."""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from collections.abc import Sequence as Seq
from pathlib import Path
from typing import Any

from ..datasets import Sequence, select_sequences
from ..errors import ConfigError, ResultFormatError
from ..evaluation.experiments import (
    DEFAULT_STACK,
    ONE_PASS_STACK,
    STACKS,
    Stack,
    one_pass_stack,
    stack_for,
)
from ..evaluation.protocols import ExperimentScores, Kind
from ..files.outputs import output_folder
from ..report.tables import build_report, read_report, write_report

__all__ = ["check_out_folder", "default_out", "load_dataset", "score", "score_stack", "stack_of"]


def stack_of(kind: str, stack: str | None = None, **options: Any) -> Stack:
    """The stack ``score KIND`` / ``bench KIND`` runs: ``stack`` (default: ``onepass`` for a
    one-pass kind, ``vot2018/shortterm`` for ``vot``) with the options given (None: not
    given); an option none of its experiments takes is a :class:`ConfigError`."""
    if kind == "vot":
        base = stack_for(stack or DEFAULT_STACK)
    elif stack not in (None, ONE_PASS_STACK):
        raise ConfigError(
            f"--stack {stack} is a VOT stack: it runs on VOT data (bench vot DATA --stack NAME, "
            "score vot --stack NAME)"
        )
    else:
        base = one_pass_stack(kind)
    return base.with_options(**options)


def load_dataset(
    kind: Kind, data: str | Path | None = None, gt: str | Path | None = None
) -> list[Sequence]:
    """Sequences from a pysot JSON (``gt``; frames under ``data`` if given) or a dataset folder."""
    return stack_of(kind).load(data, gt)


def _dataset_name(kind: str, data: str | Path | None, gt: str | Path | None) -> str:
    return Path(gt).stem if gt is not None else Path(data).name if data is not None else kind


def _other_stack(results: Path, stack: Stack) -> str | None:
    """The stack whose experiment folders the results folder holds, when not ``stack``'s."""
    if stack.dataset != "vot" or not results.is_dir():
        return None
    mine = set(stack.experiment_names)
    found = {
        e.name
        for t in results.iterdir()
        if t.is_dir() and not t.name.startswith(".")
        for e in t.iterdir()
        if e.is_dir()
    }
    known = {n for s in STACKS.values() if s.dataset == "vot" for n in s.experiment_names}
    if found & mine or not found & known:
        return None
    if "longterm" in found:
        return "a long-term stack (vot20xx/longterm)"
    if found & {"realtime", "unsupervised"}:
        return "a short-term stack (vot202x/shortterm)"
    return "the stack vot2018/shortterm (or a short-term stack)"


def default_out(command: str, kind: str, stack: str | None) -> Path:
    """``out/<command>-<kind>`` (``bench``, ``score``), or ``out/<command>-<stack>`` for a
    stack named other than the default, so that two stacks' reports never share a folder."""
    if stack in (None, DEFAULT_STACK, ONE_PASS_STACK):
        return Path("out") / f"{command}-{kind}"
    return Path("out") / f"{command}-{stack.replace('/', '-')}"


def check_out_folder(out: Path, stack: Stack, dataset: str | None) -> None:
    """Refuse, before anything is written, an output folder holding another stack's report or
    results, or (``dataset`` given: a bench) another dataset's."""
    where = out / "report.json"
    if where.is_file():
        try:
            old = read_report(where)
        except ResultFormatError:
            old = None
        if old is not None and old["stack"] != stack.name:
            raise ConfigError(
                f"{out}: holds a report of the stack {old['stack']}, not of {stack.name}; "
                "choose another --out"
            )
        if old is not None and dataset is not None and old["dataset"]["name"] != dataset:
            raise ConfigError(
                f"{out}: holds results on the dataset {old['dataset']['name']}, not on "
                f"{dataset}; choose another --out"
            )
    other = _other_stack(out / "results", stack)
    if dataset is not None and other is not None:
        raise ConfigError(
            f"{out}: holds results of {other}, not of {stack.name}; choose another --out"
        )


def score_stack(
    stack: Stack | str,
    results: str | Path,
    data: str | Path | None = None,
    out: str | Path | None = None,
    trackers: Mapping[str, str] | None = None,
    failed: Mapping[str, Mapping[str, str]] | None = None,
    sequences: Seq[str] | None = None,
    allow_empty: bool = False,
    loaded: Seq[Sequence] | None = None,
    gt: str | Path | None = None,
    compare: Path | None = None,
    locked_out: Path | None = None,
) -> dict[str, Any]:
    """Score the tracker folders under ``results`` (every one, or ``trackers``: folder -> name)
    on every experiment of ``stack`` (a :class:`~tosd_track.evaluation.experiments.Stack`, or a VOT stack's
    name) against its dataset ``data`` (or ``gt``; the named ``sequences`` of it; ``loaded``:
    those sequences as already read, ``data`` then only naming the dataset); write the report
    (json, md, plots, page) to ``out`` if given (or into ``locked_out``, a folder the caller
    holds), and return it.

    The warnings of reading the dataset and the results are in the report's ``warnings``.
    Results of which nothing at all can be scored are a :class:`ResultFormatError` giving the
    first reason, unless ``allow_empty`` (a bench whose runs failed).
    """
    stack = stack_for(stack) if isinstance(stack, str) else stack
    results = Path(results)
    if not results.is_dir() and not allow_empty:  # a bench whose every run failed has none
        raise ResultFormatError(f"{results}: results folder not found")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")  # collected in the report instead
        seqs = list(loaded) if loaded is not None else stack.load(data, gt)
        seqs = select_sequences(seqs, sequences) if sequences is not None else seqs
        scores: dict[str, ExperimentScores] = {}
        for exp in stack.experiments:
            scores[exp.name] = exp.score(
                results, seqs, trackers, failed, compare if exp is stack.experiments[0] else None
            )
    notes = [str(w.message) for w in caught]
    name = _dataset_name(stack.dataset, data, gt)
    report = build_report(stack, name, len(seqs), scores, failed, notes)
    if not report["trackers"] and not allow_empty:
        other = _other_stack(results, stack)
        if other is not None:
            raise ResultFormatError(
                f"{results}: results of {other}, not of {stack.name} "
                f"(expected experiment folders {', '.join(stack.experiment_names)})"
            )
        raise ResultFormatError(
            f"{results}: nothing could be scored on {stack.name}: {_why(scores, stack)}"
        )
    dirs = {n: d for s in scores.values() for n, d in s.folders.items()}
    if locked_out is not None:
        write_report(report, locked_out, stack, sequences=seqs, results=dirs)
    elif out is not None:
        check_out_folder(Path(out), stack, None)  # before anything is written
        with output_folder(out) as folder:
            write_report(report, folder, stack, sequences=seqs, results=dirs)
    return report


def _why(scores: Mapping[str, ExperimentScores], stack: Stack) -> str:
    reasons = [
        f"{name} {exp}: {why}" for exp, s in scores.items() for name, why in s.not_scored.items()
    ]
    if reasons:
        return reasons[0] + (f" (and {len(reasons) - 1} more)" if len(reasons) > 1 else "")
    empties = [s.why_empty for s in scores.values() if s.why_empty]
    if empties:
        return empties[0]
    return f"no results of its experiments ({', '.join(stack.experiment_names)})"


def score(
    kind: Kind,
    results: str | Path,
    data: str | Path | None = None,
    gt: str | Path | None = None,
    convention: str | None = None,
    out: str | Path | None = None,
    interval: tuple[int, int] | None = None,
    stack: str | None = None,
) -> dict[str, Any]:
    """Score every tracker folder in ``results`` on the stack of ``kind`` (``stack``: a VOT
    stack's name); write the report to ``out`` if given.

    ``convention``: VOT2018's ``vot`` (default) or ``pysot``; for one-pass kinds the name of its
    rules (:mod:`tosd_track.metrics.conventions`: ``got10k``, the default, ``pysot``,
    ``pytracking``, ``official``...), recorded in the experiment's description. An option the
    stack does not take is a :class:`ConfigError`.
    """
    chosen = stack_of(kind, stack, convention=convention, interval=interval)
    return score_stack(chosen, results, data, out, gt=gt)
