"""Score result folders made by any toolkit against a dataset (readers -> results -> scorers).

``results_dir`` holds one folder per tracker: ``<Tracker>/<Seq>.txt`` for one-pass results
(pysot, got10k; got10k's ``times/<Seq>_time.txt`` give the speed; also the GOT-10k toolkit's
``<Tracker>/<Seq>/<Seq>_001.txt`` and pytracking's ``<tracker>/<param>_<run>/<Seq>.txt``, see
:mod:`tosd_track.results.otb`) or
``<Tracker>/baseline/<seq>/<seq>_001.txt`` for supervised VOT results (``_time.value`` beside).

Nothing is dropped silently: a tracker folder missing sequences is scored on what it has, and
the missing ones are named; a one-pass result one line shorter or longer than the ground truth
is scored on the common frames (as pysot truncates), a larger difference leaves the sequence out;
both are reported. A result file that cannot be read (malformed, unreadable, or ambiguous:
two files matching one sequence) leaves that sequence of that tracker out, with the reason, and
the rest is scored. A folder holding no result files is not a tracker: it is skipped with a
warning.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable, Mapping
from collections.abc import Sequence as Seq
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from ..datasets import Sequence
from ..errors import ResultFormatError
from ..metrics.conventions import refusal, score_one_pass
from ..metrics.ope import OPEScore
from ..metrics.ope_rules import GOT10K, OPERules
from ..metrics.speed import frames_per_second
from ..metrics.vot import Convention, VOTScore, evaluate_vot, scoring_convention
from ..results.otb import (
    find_one_pass_result,
    holds_otb_results,
    read_otb_result,
    read_times,
)
from ..results.vot import find_vot_results, holds_vot_results, read_vot_result

__all__ = [
    "OTB_LAYOUT",
    "VOT_LAYOUT",
    "ResultLayout",
    "ScoredSet",
    "fps_from_times",
    "fps_got10k",
    "score_otb_results",
    "score_vot_results",
    "tracker_dirs",
]


@dataclass(frozen=True)
class ScoredSet:
    """Scores of several trackers on one dataset.

    Attributes:
        kind: ``"otb"`` (one-pass) or ``"vot"`` (supervised).
        scores: tracker name -> its scores.
        missing: tracker name -> sequences it has no result for.
        skipped: tracker name -> sequence -> why it was not scored.
        fps: tracker name -> sequence -> frames per second (:func:`fps_from_times`: frames /
            total tracking seconds), where times were recorded.
        warnings: one line per thing the user should know.
        convention: ``"got10k"`` for one-pass, ``"vot"`` or ``"pysot"`` for VOT.
        n_sequences: sequences in the dataset.
    """

    kind: Literal["otb", "vot"]
    scores: dict[str, OPEScore | VOTScore]
    missing: dict[str, list[str]] = field(default_factory=dict)
    skipped: dict[str, dict[str, str]] = field(default_factory=dict)
    fps: dict[str, dict[str, float]] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    convention: str = "got10k"
    n_sequences: int = 0


@dataclass(frozen=True)
class ResultLayout:
    """Where a protocol's result files lie in a tracker folder: a pattern for messages, a test
    that a folder holds any, and whether a folder of run folders is a tracker's (``nested``:
    pytracking's ``<tracker>/<param>_<run>/<Seq>.txt``, each run scored as ``tracker/run``)."""

    pattern: str
    holds: Callable[[Path], bool]
    nested: bool = False


OTB_LAYOUT = ResultLayout("<Tracker>/<Seq>.txt", holds_otb_results, nested=True)
VOT_LAYOUT = ResultLayout("<Tracker>/baseline/<seq>/<seq>_001.txt", holds_vot_results)


def fps_from_times(times: np.ndarray | None) -> float | None:
    """A run's speed from its per-frame times (seconds): the frames with a recorded time
    (finite, >= 0) over the sum of those times (:func:`frames_per_second`).

    Robust to the zero or tiny times of frames a tracker did not work on (VOT's frames skipped
    after a failure): they add their frame and no time, where got10k's mean of ``1 / time``
    (:func:`fps_got10k`) lets one 1e-06 entry dominate the mean. None without any time.
    """
    if times is None:
        return None
    t = np.asarray(times, dtype=np.float64).ravel()
    t = t[np.isfinite(t) & (t >= 0)]
    fps = frames_per_second(len(t), float(t.sum()))
    return fps if math.isfinite(fps) else None


def fps_got10k(times: np.ndarray | None) -> float | None:
    """got10k's speed, the mean over frames of ``1 / time`` (frames with a time > 0): only to
    reproduce got10k's own figures; tosd-track reports :func:`fps_from_times`."""
    if times is None:
        return None
    t = np.asarray(times, dtype=np.float64).ravel()
    t = t[np.isfinite(t) & (t > 0)]
    return float(np.mean(1.0 / t)) if len(t) else None


def tracker_dirs(
    results_dir: Path,
    trackers: Mapping[str, str] | None = None,
    layout: ResultLayout | None = None,
    notes: list[str] | None = None,
) -> list[tuple[Path, str]]:
    """(folder, display name) of each tracker folder; with ``trackers`` (folder -> name) only those.

    Without ``trackers``, and given the ``layout`` of the results, a sub-folder with no result
    file in that layout (an empty folder, a symlink loop) is skipped with a warning (added to
    ``notes``); a results folder with no tracker left is a :class:`ResultFormatError`.
    """
    if not results_dir.is_dir():
        if trackers is not None:
            return []
        raise ResultFormatError(f"{results_dir}: results folder not found")
    entries = sorted(p for p in results_dir.iterdir() if not p.name.startswith("."))
    dirs = [p for p in entries if p.is_dir()]
    if trackers is not None:
        return [(p, trackers[p.name]) for p in dirs if p.name in trackers]
    if layout is not None:
        unreadable = {p for p in dirs if _unreadable(p) is not None}
        found = [(p, p.name) for p in dirs if p not in unreadable and layout.holds(p)]
        # a run folder that is one of those trackers (a link to the results folder) is no run
        seen = {p.resolve() for p, _ in found}
        for p in entries:
            if p.is_symlink() and not p.exists():
                _note(notes, f"{p}: broken symbolic link or symlink loop; skipped", stacklevel=4)
            elif p in dirs and (why := _unreadable(p)) is not None:
                _note(notes, f"{p}: cannot read the folder ({why}); skipped", stacklevel=4)
            elif p in dirs and (p, p.name) not in found:
                runs = _run_folders(p, layout) if layout.nested else []
                runs = [q for q in runs if q.resolve() not in seen]
                found += [(q, f"{p.name}/{q.name}") for q in runs]
                if not runs:
                    _note(
                        notes,
                        f"{p}: no result files ({layout.pattern}); not a tracker, skipped",
                        stacklevel=4,
                    )
        found.sort(key=lambda t: t[1])
        if not found:
            raise ResultFormatError(
                f"{results_dir}: no tracker folder holds result files ({layout.pattern})"
            )
        return found
    if not dirs:
        raise ResultFormatError(f"{results_dir}: no tracker folders (expected <Tracker>/<Seq>.txt)")
    return [(p, p.name) for p in dirs]


def _run_folders(folder: Path, layout: ResultLayout) -> list[Path]:
    """The sub-folders of ``folder`` that hold results (pytracking's ``<param>_<run>``)."""
    try:
        subs = sorted(q for q in folder.iterdir() if not q.name.startswith(".") and q.is_dir())
    except OSError:  # unreadable: no runs we can score
        return []
    return [q for q in subs if layout.holds(q)]


def _unreadable(folder: Path) -> str | None:
    """Why ``folder`` cannot be listed (``Permission denied``...), or None if it can."""
    try:
        with os.scandir(folder) as entries:
            next(entries, None)
    except OSError as exc:
        return exc.strerror or str(exc)
    return None


def _note_missing(res: ScoredSet, name: str, n_sequences: int) -> None:
    gone = res.missing.get(name)
    if gone:
        _note(
            res.warnings,
            f"{name}: no results for {len(gone)} of {n_sequences} sequences: {', '.join(gone)}",
        )


def _note(out: list[str] | None, text: str, stacklevel: int = 3) -> None:
    if out is not None:
        out.append(text)
    warnings.warn(text, stacklevel=stacklevel)


def _not_scored(res: ScoredSet, tracker: str, seq_name: str, why: str) -> None:
    res.skipped.setdefault(tracker, {})[seq_name] = why
    _note(res.warnings, f"{why}; sequence not scored", stacklevel=4)


def _fps(
    res: ScoredSet, tracker: str, seq_name: str, times: Path | None, column: int | None = None
) -> None:
    """Record the speed from a times file (``column``: see :func:`read_times`); a bad one costs
    the speed, not the scores."""
    if times is None:
        return
    try:
        fps = fps_from_times(read_times(times, column))
    except ResultFormatError as exc:
        _note(res.warnings, f"{exc}; no speed for this sequence", stacklevel=4)
        return
    if fps is not None:
        res.fps.setdefault(tracker, {})[seq_name] = fps


def score_otb_results(
    results_dir: str | Path,
    sequences: Seq[Sequence],
    trackers: Mapping[str, str] | None = None,
    rules: OPERules = GOT10K,
) -> ScoredSet:
    """One-pass scores of every tracker folder, on the sequences each has results for, under
    ``rules`` (:mod:`tosd_track.metrics.conventions`; got10k's by default). Absent frames come
    from ``Sequence.tags["absent"]``; a sequence the rules refuse to score (pytracking on a NaN
    box) is left out with the reason."""
    notes: list[str] = []
    res = ScoredSet("otb", {}, warnings=notes, convention=rules.name, n_sequences=len(sequences))
    attrs = {s.name: s.attributes for s in sequences}
    by_name = {s.name: s for s in sequences}
    for tdir, name in tracker_dirs(Path(results_dir), trackers, OTB_LAYOUT, notes):
        preds: list[np.ndarray] = []
        gts: list[np.ndarray] = []
        names: list[str] = []
        for seq in sequences:
            try:
                files = find_one_pass_result(tdir, seq.name)
                if files is None:
                    res.missing.setdefault(name, []).append(seq.name)
                    continue
                path = files.boxes
                boxes = read_otb_result(path)
            except ResultFormatError as exc:
                _not_scored(res, name, seq.name, str(exc))
                continue
            gt = seq.boxes
            if len(boxes) != len(gt):
                if abs(len(boxes) - len(gt)) > 1:
                    why = f"{len(boxes)} result lines for {len(gt)} ground-truth frames"
                    res.skipped.setdefault(name, {})[seq.name] = why
                    _note(notes, f"{path}: {why}; sequence not scored")
                    continue
                _note(
                    notes,
                    f"{path}: {len(boxes)} result lines for {len(gt)} ground-truth frames; "
                    "scored on the common frames",
                )
                common = min(len(boxes), len(gt))
                boxes, gt = boxes[:common], gt[:common]
            refused = refusal(boxes, gt, rules, seq.name)
            if refused is not None:
                _not_scored(res, name, seq.name, f"{path}: {refused}")
                continue
            preds.append(boxes)
            gts.append(gt)
            names.append(seq.name)
            try:
                times = files.times()
            except ResultFormatError as exc:
                _note(notes, f"{exc}; no speed for this sequence")
                times = None
            _fps(res, name, seq.name, times, files.time_column)
        _note_missing(res, name, len(sequences))
        if names:
            seqs = [by_name[q] for q in names]
            res.scores[name] = score_one_pass(
                preds,
                gts,
                rules,
                names,
                attrs,
                absent=[_absent(q, len(g)) for q, g in zip(seqs, gts, strict=True)],
                sizes=[q.size for q in seqs] if rules.clip_to_image else None,
            )
    return res


def _absent(seq: Sequence, n: int) -> np.ndarray | None:
    """The sequence's absent flags for its first ``n`` frames (a result one line short)."""
    flags = seq.tags.get("absent")
    return None if flags is None else np.asarray(flags[:n], dtype=bool)


def score_vot_results(
    results_dir: str | Path,
    sequences: Seq[Sequence],
    convention: Convention = "vot",
    interval: tuple[int, int] = (100, 356),
    trackers: Mapping[str, str] | None = None,
) -> ScoredSet:
    """Supervised VOT scores of every tracker folder (or of ``trackers``: folder -> name)."""
    notes: list[str] = []
    res = ScoredSet("vot", {}, warnings=notes, convention=convention, n_sequences=len(sequences))
    rules = scoring_convention(convention)
    by_name = {s.name: s for s in sequences}
    for tdir, name in tracker_dirs(Path(results_dir), trackers, VOT_LAYOUT, notes):
        runs, gts, sizes, names, paths = [], [], [], [], []
        for seq in sequences:
            try:
                files = find_vot_results(tdir, seq.name)
                seq_runs = [read_vot_result(p) for p in files]
            except ResultFormatError as exc:
                _not_scored(res, name, seq.name, str(exc))
                continue
            if not files:
                res.missing.setdefault(name, []).append(seq.name)
                continue
            if seq.size[0] <= 0 or seq.size[1] <= 0:  # the dataset's fault: every tracker's
                raise ResultFormatError(
                    f"sequence {seq.name}: image size unknown (VOT overlaps are bounded by it)"
                )
            n_gt = len(seq.regions)
            # checked here rather than left to evaluate_vot, so that a tracker with no
            # sequence left is reported with the reasons instead of stopping all scoring
            why = rules.mismatch(seq_runs, n_gt)
            if why is not None:
                res.skipped.setdefault(name, {})[seq.name] = why
                bad = next(p for p, t in zip(files, seq_runs, strict=True) if len(t) != n_gt)
                _note(notes, f"{bad}: {why}; sequence not scored ({convention} convention)")
                continue
            runs.append(seq_runs)
            gts.append(seq.regions)
            sizes.append(seq.size)
            names.append(seq.name)
            paths.append(files[0])
            tfile = files[0].with_name(f"{files[0].stem}_time.value")
            _fps(res, name, seq.name, tfile if tfile.is_file() else None)
        _note_missing(res, name, len(sequences))
        if not names:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            score = evaluate_vot(
                runs,
                gts,
                sizes,
                names,
                convention=convention,
                interval=interval,
                tags=[by_name[q].tags for q in names],
            )
        for seq_name, why in score.skipped.items():
            res.skipped.setdefault(name, {})[seq_name] = why
            _note(
                notes,
                f"{paths[names.index(seq_name)]}: {why}; sequence not scored ({convention} convention)",
            )
        for seq_name, runs_i in zip(names, runs, strict=True):
            lengths = {len(t) for t in runs_i}
            n_gt = len(gts[names.index(seq_name)])
            if lengths != {n_gt}:  # kept by a convention that truncates
                _note(
                    notes,
                    f"{paths[names.index(seq_name)]}: {max(lengths)} result lines for {n_gt} "
                    "ground-truth frames; truncated as pysot does",
                )
        res.scores[name] = score
    return res
