"""Reports of scored results: ``report.json`` (versioned schema), Markdown tables and plots.

``report.json`` (schema ``tosd-track-report``, version 1; the JSON Schema is
``tosd_track/schemas/report-v1.schema.json``)::

    {"schema": "tosd-track-report", "version": 1, "kind": "otb" | "vot",
     "convention": "got10k" | "pysot" | "pytracking" | "official:lasot" | "vot", "dataset": {...},
     "trackers": {NAME: {<figures>, "sequences": {SEQ: {<figures>}}, "attributes": {...},
                         "sequences_scored", "missing": [SEQ], "not_scored": {SEQ: why}}},
     "warnings": [str], "init": "vot" | "pysot" (bench vot only)}

One-pass figures: ``sr`` (success AUC), ``pr`` (precision at 20 px), ``norm_pr`` (normalized
precision at 0.2), ``sr50``, ``fps`` (or null), ``success_curve`` (21 values),
``precision_curve`` (51), ``norm_precision_curve`` (51), ``n_frames``. VOT figures: ``eao``,
``accuracy``, ``robustness`` (100 x failures / frames), ``failures``, ``failures_per_sequence``,
``eao_curve`` (overall only), ``fps``, ``convention``, ``interval``, ``n_frames``.

``fps`` (both kinds) is a sequence's frames over its total tracking time
(:func:`~tosd_track.scoring.fps_from_times`: frames / the sum of the recorded per-frame times,
so that the zero or tiny times of VOT's skipped frames cannot inflate it), and a tracker's
overall ``fps`` the mean of that over the sequences with times; null without any times.
got10k's mean of ``1 / time`` (:func:`~tosd_track.scoring.fps_got10k`) is not reported.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import statistics
import tempfile
from collections.abc import Iterator, Mapping
from collections.abc import Sequence as Seq
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Protocol

from . import __version__
from .datasets import Sequence
from .metrics.ope import OPEScore
from .metrics.vot import SequenceVOTScore, VOTScore
from .results.otb import atomic_write_text
from .scoring import ScoredSet

__all__ = [
    "REPORT_SCHEMA",
    "REPORT_VERSION",
    "build_report",
    "md_cell",
    "ope_table",
    "replaced_together",
    "vot_table",
    "write_report",
]

REPORT_SCHEMA = "tosd-track-report"
REPORT_VERSION = 1


def _num(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _ope_figures(s: OPEScore, fps: float | None) -> dict[str, Any]:
    return {
        "sr": s.sr,
        "pr": s.pr,
        "norm_pr": s.norm_pr,
        "sr50": s.sr50,
        "fps": _num(fps),
        "success_curve": [float(v) for v in s.success_curve],
        "precision_curve": [float(v) for v in s.precision_curve],
        "norm_precision_curve": [float(v) for v in s.norm_precision_curve],
        "n_frames": s.n_frames,
    }


def _vot_seq_figures(s: SequenceVOTScore, fps: float | None, convention: str) -> dict[str, Any]:
    return {
        "eao": _num(s.eao),
        "accuracy": s.accuracy,
        "robustness": _num(s.robustness),
        "failures": s.failures,
        "fps": _num(fps),
        "convention": convention,
        "n_frames": s.n_frames,
    }


def _overall_fps(per_seq: Mapping[str, float]) -> float | None:
    # the mean of the per-sequence speeds (frames / tracking seconds) over those that have one
    return float(statistics.fmean(per_seq.values())) if per_seq else None


def build_report(
    scored: ScoredSet,
    dataset_name: str,
    failed: Mapping[str, Mapping[str, str]] | None = None,
    init: str | None = None,
) -> dict[str, Any]:
    """The report dictionary of a :class:`~tosd_track.scoring.ScoredSet` (see the module doc);
    ``failed`` (tracker -> sequence -> why) names the runs that failed in ``bench``; ``init``
    (``bench vot``) how the runs turned polygons into initial boxes."""
    failed = failed or {}
    trackers: dict[str, Any] = {}
    for name, score in scored.scores.items():
        fps = scored.fps.get(name, {})
        if isinstance(score, OPEScore):
            entry = _ope_figures(score, _overall_fps(fps))
            entry["sequences"] = {
                q: _ope_figures(s, fps.get(q)) for q, s in score.sequences.items()
            }
            entry["attributes"] = {a: _ope_figures(s, None) for a, s in score.attributes.items()}
        else:
            assert isinstance(score, VOTScore)
            entry = {
                "eao": _num(score.eao),
                "accuracy": score.accuracy,
                "robustness": _num(score.robustness),
                "failures": score.failures,
                "failures_per_sequence": score.failures_per_sequence,
                "eao_curve": [_num(float(v)) for v in score.eao_curve],
                "fps": _num(_overall_fps(fps)),
                "convention": score.convention,
                "interval": list(score.interval),
                "n_frames": score.n_frames,
            }
            entry["sequences"] = {
                q: _vot_seq_figures(s, fps.get(q), score.convention)
                for q, s in score.sequences.items()
            }
            if score.tags:
                entry["tags"] = {
                    g: {
                        "accuracy": _num(s.accuracy),
                        "robustness": _num(s.robustness),
                        "failures": s.failures,
                        "n_frames": s.n_frames,
                    }
                    for g, s in score.tags.items()
                }
        entry["sequences_scored"] = len(entry["sequences"])
        gone = failed.get(name, {})
        entry["missing"] = [q for q in scored.missing.get(name, []) if q not in gone]
        entry["not_scored"] = scored.skipped.get(name, {})
        if gone:
            entry["failed"] = dict(gone)
        trackers[name] = entry
    notes = list(scored.warnings)
    for t, seqs in failed.items():
        if t not in trackers:
            notes.append(f"{t}: failed on every sequence")
        notes += [f"{t} failed on {q}: {why}" for q, why in seqs.items()]
    report: dict[str, Any] = {
        "schema": REPORT_SCHEMA,
        "version": REPORT_VERSION,
        "tosd_track": __version__,
        "kind": scored.kind,
        "convention": scored.convention,
        "dataset": {"name": dataset_name, "sequences": scored.n_sequences},
        "trackers": trackers,
        "warnings": notes,
    }
    if init is not None:
        report["init"] = init
    return report


_MD_ESCAPES = {"|": "\\|", "\\": "\\\\", "\n": "\\n", "\r": "\\r", "\t": "\\t"}


def md_cell(text: object) -> str:
    """``text`` fit for one Markdown table cell on one line: ``|`` and ``\\`` escaped with a
    backslash, a newline written ``\\n`` and any other control character ``\\xNN``."""
    out = []
    for c in str(text):
        if c in _MD_ESCAPES:
            out.append(_MD_ESCAPES[c])
        elif ord(c) < 32 or 127 <= ord(c) < 160:
            out.append(f"\\x{ord(c):02x}")
        else:
            out.append(c)
    return "".join(out)


def _fmt(v: float | None, digits: int = 4) -> str:
    return "–" if v is None else f"{v:.{digits}f}"


def ope_table(report: Mapping[str, Any], per_sequence: bool = True) -> str:
    """Markdown: overall SR/AUC, SR@0.5, PR@20, normalized precision, FPS; then per sequence."""
    tr = report["trackers"]
    lines = [
        "| tracker | SR (AUC) | SR@0.5 | PR@20 | norm. PR | FPS | sequences | frames |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, t in tr.items():
        lines.append(
            f"| {md_cell(name)} | {t['sr']:.4f} | {t['sr50']:.4f} | {t['pr']:.4f} | {t['norm_pr']:.4f} | "
            f"{_fmt(t['fps'], 1)} | {t['sequences_scored']} | {t['n_frames']} |"
        )
    if per_sequence and tr:
        names = list(tr)
        seqs = sorted({q for t in tr.values() for q in t["sequences"]})
        lines += [
            "",
            "| sequence | " + " | ".join(f"{md_cell(n)} SR / PR / FPS" for n in names) + " |",
            "|---|" + "---|" * len(names),
        ]
        for q in seqs:
            cells = []
            for n in names:
                s = tr[n]["sequences"].get(q)
                cells.append(f"{s['sr']:.3f} / {s['pr']:.3f} / {_fmt(s['fps'], 0)}" if s else "–")
            lines.append(f"| {md_cell(q)} | " + " | ".join(cells) + " |")
        attrs = sorted({a for t in tr.values() for a in t.get("attributes", {})})
        if attrs:
            lines += [
                "",
                "| attribute | " + " | ".join(f"{md_cell(n)} SR / PR" for n in names) + " |",
                "|---|" + "---|" * len(names),
            ]
            for a in attrs:
                cells = [
                    f"{tr[n]['attributes'][a]['sr']:.3f} / {tr[n]['attributes'][a]['pr']:.3f}"
                    if a in tr[n].get("attributes", {})
                    else "–"
                    for n in names
                ]
                lines.append(f"| {md_cell(a)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def vot_table(report: Mapping[str, Any], per_sequence: bool = True) -> str:
    """Markdown: EAO, accuracy, robustness (100 x failures / frames), failures, FPS."""
    tr = report["trackers"]
    lines = [
        "| tracker | EAO | accuracy | robustness | failures | FPS | sequences | frames | convention |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, t in tr.items():
        lines.append(
            f"| {md_cell(name)} | {_fmt(t['eao'])} | {t['accuracy']:.4f} | {_fmt(t['robustness'])} | "
            f"{t['failures']:g} | {_fmt(t['fps'], 1)} | {t['sequences_scored']} | {t['n_frames']} | "
            f"{t['convention']} |"
        )
    if per_sequence and tr:
        names = list(tr)
        seqs = sorted({q for t in tr.values() for q in t["sequences"]})
        lines += [
            "",
            "| sequence | " + " | ".join(f"{md_cell(n)} A / failures" for n in names) + " |",
            "|---|" + "---|" * len(names),
        ]
        for q in seqs:
            cells = []
            for n in names:
                s = tr[n]["sequences"].get(q)
                cells.append(f"{s['accuracy']:.3f} / {s['failures']:g}" if s else "–")
            lines.append(f"| {md_cell(q)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


class ReportFormat(Protocol):
    """How a protocol tables and plots its report (:class:`tosd_track.protocols.EvalProtocol`)."""

    def table(self, report: Mapping[str, Any], per_sequence: bool = True) -> str: ...

    def plot(self, report: Mapping[str, Any], out: Path) -> list[Path]: ...


@contextmanager
def replaced_together(out: Path) -> Iterator[Path]:
    """A temporary folder inside ``out`` to write a set of files into: when the block ends
    without an error, each is renamed over its namesake in ``out`` (``report.json`` last, so
    that its presence means the set is whole); on an error the folder is removed and nothing in
    ``out`` is touched. Files of ``out`` the set does not hold are left as they are."""
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=out, prefix=".report.", suffix=".tmp"))
    try:
        yield tmp
        made = sorted(
            (p for p in tmp.rglob("*") if p.is_file()), key=lambda p: (p.name == "report.json", p)
        )
        for p in made:
            dest = out / p.relative_to(tmp)
            dest.parent.mkdir(parents=True, exist_ok=True)
            os.replace(p, dest)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def write_report(
    report: Mapping[str, Any],
    out_dir: str | Path,
    protocol: ReportFormat,
    plots: bool = True,
    sequences: Seq[Sequence] | None = None,
    results: Mapping[str, str | Path] | None = None,
) -> list[Path]:
    """Write ``report.json``, ``report.md``, ``protocol``'s plots and the page ``report.html``
    into ``out_dir``, all or none (:func:`replaced_together`); returns the paths.

    The page (:mod:`tosd_track.html_report`) shows thumbnails of the trackers' worst frames
    when given the ``sequences`` and ``results`` (tracker name -> its result folder)."""
    from .html_report import write_html_report

    out = Path(out_dir)
    with replaced_together(out) as tmp:
        paths = [tmp / "report.json", tmp / "report.md"]
        atomic_write_text(paths[0], json.dumps(report, indent=2, allow_nan=False) + "\n")
        table = protocol.table(report)
        warn = "".join(f"- {w}\n" for w in report["warnings"])
        atomic_write_text(
            paths[1],
            f"# {report['dataset']['name']} ({report['kind']}, {report['convention']})\n\n"
            f"{table}\n" + (f"\n## Warnings\n\n{warn}" if warn else ""),
        )
        if plots and report["trackers"]:
            paths += protocol.plot(report, tmp)
        paths.append(write_html_report(report, tmp, protocol, sequences, results))
    return [out / p.relative_to(tmp) for p in paths]
