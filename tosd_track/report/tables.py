"""Reports of scored results: ``report.json`` (versioned schema), Markdown tables and plots.

``report.json`` (schema ``tosd-track-report``, version 3; the JSON Schema is
``tosd_track/report/schemas/report-v3.schema.json``) is the same for every stack::

    {"schema": "tosd-track-report", "version": 3, "tosd_track": VERSION,
     "stack": "onepass" | "vot2018/shortterm" | "vot2020/shortterm" | ..., "kind": DATASET KIND,
     "dataset": {"name", "sequences"},
     "experiments": {EXP: {"type", "analyses": [{"name", "measures": [{"name", "label",
                           "direction", "range", "digits", "per_sequence", "curve"}]}], ...}},
     "trackers": {NAME: {EXP: {<figures>, "sequences": {SEQ: {<figures>}}, ...}}},
     "not_scored": {NAME: {EXP: why}}, "failed": {NAME: {RUN: why}}, "warnings": [str]}

Each experiment describes its figures (:mod:`tosd_track.metrics.measures`), so the tables and
the page are drawn from the description alone. One-pass figures: ``sr`` (success AUC), ``pr``
(precision at 20 px), ``norm_pr`` (normalized precision at 0.2), ``sr50``, ``fps`` (or null),
``success_curve`` (21 values), ``precision_curve`` (51), ``norm_precision_curve`` (51),
``n_frames``, per ``sequences`` and ``attributes``, ``sequences_scored``, ``missing``,
``not_scored``. Supervised: ``eao``, ``accuracy``, ``robustness`` (100 x failures / frames),
``failures``, ``failures_per_sequence``, ``eao_curve``, ``fps``, ``convention``, ``interval``,
``n_frames``. Multistart: ``eao``, ``accuracy``, ``robustness``, ``eao_curve``, ``interval``;
unsupervised: ``accuracy``; long-term: ``precision``, ``recall``, ``f``, ``thresholds``,
``pr_curve``, ``f_curve``; redetection: ``redetected``, ``frames_to_redetect``, the three
confidences, ``precision``, ``recall``, ``f``.

``fps`` is a sequence's frames over its total tracking time
(:func:`~tosd_track.evaluation.scoring.fps_from_times`: frames / the sum of the recorded per-frame times,
so that the zero or tiny times of VOT's skipped frames cannot inflate it), and a tracker's
overall ``fps`` the mean of that over the sequences with times; null without any times.

:func:`read_report` reads version 3 and the older ones (version 1 ``tosd-track-report`` of
one-pass and VOT2018 runs, version 2 ``tosd-track-stack-report``) as version 3.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
import tempfile
from collections.abc import Iterator, Mapping
from collections.abc import Sequence as Seq
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..datasets import Sequence
from ..errors import ResultFormatError
from ..files.atomic import atomic_write_text
from ..metrics.measures import ANALYSES, Measure
from ..version import __version__

if TYPE_CHECKING:
    from ..evaluation.experiments import Stack
    from ..evaluation.protocols import ExperimentScores

__all__ = [
    "OLD_STACK_SCHEMA",
    "REPORT_SCHEMA",
    "REPORT_VERSION",
    "build_report",
    "experiment_view",
    "md_cell",
    "measures",
    "print_outcome",
    "read_report",
    "replaced_together",
    "report_table",
    "upgrade_report",
    "write_report",
]

REPORT_SCHEMA = "tosd-track-report"
REPORT_VERSION = 3
#: version 2's schema name (the VOT2020+ stacks' reports before version 3)
OLD_STACK_SCHEMA = "tosd-track-stack-report"


def build_report(
    stack: Stack,
    dataset_name: str,
    n_sequences: int,
    scores: Mapping[str, ExperimentScores],
    failed: Mapping[str, Mapping[str, str]] | None = None,
    warnings: Seq[str] = (),
) -> dict[str, Any]:
    """The version 3 report of ``stack``'s experiments' ``scores`` (experiment -> its scores;
    see the module doc); ``failed`` (tracker -> run -> why) names the runs that failed in
    ``bench``."""
    trackers: dict[str, dict[str, Any]] = {}
    not_scored: dict[str, dict[str, str]] = {}
    notes = list(warnings)
    for exp in stack.experiments:
        got = scores.get(exp.name)
        if got is None:
            continue
        for name, figures in got.trackers.items():
            trackers.setdefault(name, {})[exp.name] = figures
        for name, why in got.not_scored.items():
            not_scored.setdefault(name, {})[exp.name] = why
        notes += [w for w in got.warnings if w not in notes]
    return {
        "schema": REPORT_SCHEMA,
        "version": REPORT_VERSION,
        "tosd_track": __version__,
        "stack": stack.name,
        "kind": stack.dataset,
        "dataset": {"name": dataset_name, "sequences": n_sequences},
        "experiments": {e.name: e.describe() for e in stack.experiments},
        "trackers": trackers,
        "not_scored": not_scored,
        "failed": {k: dict(v) for k, v in (failed or {}).items() if v},
        "warnings": notes,
    }


def experiment_view(report: Mapping[str, Any], experiment: str) -> dict[str, Any]:
    """One experiment of a report as the plots and the page read it: the report's keys with
    ``trackers`` as ``{NAME: figures}`` of that experiment (the trackers scored on it) and the
    experiment's parameters (``convention``...) at the top."""
    desc = report["experiments"][experiment]
    per = {n: t[experiment] for n, t in report["trackers"].items() if experiment in t}
    params = {k: v for k, v in desc.items() if k not in ("type", "analyses")}
    return {**params, **report, "experiment": experiment, "trackers": per}


def measures(description: Mapping[str, Any]) -> list[Measure]:
    """The measures an experiment's description lists, each name once, in order."""
    out: dict[str, Measure] = {}
    for analysis in description["analyses"]:
        for m in analysis["measures"]:
            out.setdefault(m["name"], Measure.from_json(m))
    return list(out.values())


def _described(names: Seq[str]) -> list[dict[str, Any]]:
    return [ANALYSES[n].describe() for n in names if n in ANALYSES]


_V1_ANALYSES = {
    "otb": ("success", "precision", "normalized_precision", "speed"),
    "vot": ("supervised_eao", "supervised_ar", "speed"),
}


def upgrade_report(data: Mapping[str, Any], source: str = "report") -> dict[str, Any]:
    """A report of any version (1, 2 or 3) as version 3; anything else is a
    :class:`ResultFormatError` naming ``source``."""
    schema, version = data.get("schema"), data.get("version")
    if schema == REPORT_SCHEMA and version == REPORT_VERSION:
        return dict(data)
    if schema == REPORT_SCHEMA and version == 1:
        kind = data["kind"]
        vot = kind == "vot"
        exp = "baseline" if vot else "onepass"
        params: dict[str, Any] = {"convention": data["convention"]}
        if vot:
            first: Mapping[str, Any] = next(iter(data["trackers"].values()), {})
            params["interval"] = first.get("interval", [100, 356])
            if "init" in data:
                params["init"] = data["init"]
        analyses = _described(_V1_ANALYSES["vot" if vot else "otb"])
        trackers = {
            n: {exp: {k: v for k, v in t.items() if k != "failed"}}
            for n, t in data["trackers"].items()
        }
        failed = {n: t["failed"] for n, t in data["trackers"].items() if t.get("failed")}
        return {
            "schema": REPORT_SCHEMA,
            "version": REPORT_VERSION,
            "tosd_track": data.get("tosd_track", "unknown"),
            "stack": "vot2018/shortterm" if vot else "onepass",
            "kind": kind,
            "dataset": dict(data["dataset"]),
            "experiments": {
                exp: {"type": "supervised" if vot else "onepass", "analyses": analyses, **params}
            },
            "trackers": trackers,
            "not_scored": {},
            "failed": failed,
            "warnings": list(data.get("warnings", [])),
        }
    if schema == OLD_STACK_SCHEMA and version == 2:
        experiments = {}
        for name, d in data["experiments"].items():
            names = list(d["analyses"]) or (
                ["redetection", "average_tpr"] if name == "redetection" else []
            )
            experiments[name] = {**d, "analyses": _described(names)}
        return {
            "schema": REPORT_SCHEMA,
            "version": REPORT_VERSION,
            "tosd_track": data["tosd_track"],
            "stack": data["stack"],
            "kind": "vot",
            "dataset": dict(data["dataset"]),
            "experiments": experiments,
            "trackers": dict(data["trackers"]),
            "not_scored": dict(data["not_scored"]),
            "failed": dict(data["failed"]),
            "warnings": [],
        }
    raise ResultFormatError(
        f"{source}: not a tosd-track report (schema {schema!r}, version {version!r}; this "
        f"version reads {REPORT_SCHEMA} 1 and {REPORT_VERSION}, {OLD_STACK_SCHEMA} 2)"
    )


def read_report(path: str | Path) -> dict[str, Any]:
    """``report.json`` of any version, as version 3 (:func:`upgrade_report`); unreadable JSON
    is a :class:`ResultFormatError` naming the file."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ResultFormatError(f"{p}: cannot read ({exc.strerror or exc})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ResultFormatError(f"{p}: not a JSON report ({exc})") from None
    if not isinstance(data, dict):
        raise ResultFormatError(f"{p}: not a tosd-track report (a JSON {type(data).__name__})")
    try:
        return upgrade_report(data, str(p))
    except (KeyError, TypeError, AttributeError) as exc:
        raise ResultFormatError(f"{p}: a damaged report ({type(exc).__name__}: {exc})") from None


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


def _fmt(v: Any, digits: int | None) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if isinstance(v, str):
        return v
    return f"{v:g}" if digits is None else f"{v:.{digits}f}"


def _cell(figures: Mapping[str, Any], m: Measure, digits: int | None) -> str:
    return _fmt(figures.get(m.name), digits)


def _count(figures: Mapping[str, Any]) -> int | None:
    if "sequences_scored" in figures:
        return int(figures["sequences_scored"])
    seqs = figures.get("sequences")
    return len(seqs) if isinstance(seqs, Mapping) else None


def _experiment_table(report: Mapping[str, Any], exp: str, per_sequence: bool) -> list[str]:
    desc = report["experiments"][exp]
    tr = {n: t[exp] for n, t in report["trackers"].items() if exp in t}
    scalars = [m for m in measures(desc) if not m.curve]
    params = ", ".join(
        f"{k} " + (", ".join(f"{a} {b}" for a, b in v.items()) if isinstance(v, dict) else f"{v}")
        for k, v in desc.items()
        if k not in ("type", "analyses")
    )
    lines = [f"## {exp} ({desc['type']}{'; ' + params if params else ''})", ""]
    if not tr:
        return [*lines, "No tracker could be scored on it.", ""]
    frames = any("n_frames" in f for f in tr.values())
    head = ["tracker", *(m.label for m in scalars), "sequences", *(["frames"] if frames else [])]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, f in tr.items():
        cells = [md_cell(name), *(_cell(f, m, m.digits) for m in scalars), _fmt(_count(f), None)]
        cells += [_fmt(f.get("n_frames"), None)] if frames else []
        lines.append("| " + " | ".join(cells) + " |")
    shown = [m for m in scalars if m.per_sequence]
    if per_sequence and shown:
        for key, title in (("sequences", "sequence"), ("attributes", "attribute")):
            rows = sorted({q for f in tr.values() for q in f.get(key, {})})
            if not rows:
                continue
            labels = " / ".join(m.label for m in shown)
            lines += [
                "",
                f"| {title} | " + " | ".join(f"{md_cell(n)} {labels}" for n in tr) + " |",
                "|---|" + "---|" * len(tr),
            ]
            for q in rows:
                cells = []
                for f in tr.values():
                    s = f.get(key, {}).get(q)
                    digits = [3 if m.digits is not None else None for m in shown]
                    cells.append(
                        " / ".join(_cell(s, m, d) for m, d in zip(shown, digits, strict=True))
                        if s
                        else "–"
                    )
                lines.append(f"| {md_cell(q)} | " + " | ".join(cells) + " |")
    return [*lines, ""]


def report_table(report: Mapping[str, Any], per_sequence: bool = True) -> str:
    """The report's figures as Markdown, drawn from its experiments' descriptions: per
    experiment one row per tracker (its scalar measures), then per sequence and per attribute
    the measures marked ``per_sequence``."""
    lines = [f"# {md_cell(report['dataset']['name'])} ({report['stack']})", ""]
    for exp in report["experiments"]:
        lines += _experiment_table(report, exp, per_sequence)
    return "\n".join(lines).rstrip() + "\n"


def print_outcome(report: dict[str, Any], out: str, per_sequence: bool, bench: bool = False) -> int:
    """Print a report's tables (stdout) and its warnings, the trackers not scored and the
    runs that failed (stderr), as ``score`` and ``bench`` do; returns the exit status: 1 when
    a bench's every run failed."""
    print(report_table(report, per_sequence=per_sequence), end="")
    for w in report["warnings"]:
        print(f"warning: {w}", file=sys.stderr)
    for name, per_exp in report["not_scored"].items():
        for exp, why in per_exp.items():
            print(f"warning: {name} not scored on {exp}: {why}", file=sys.stderr)
    for name, runs in report["failed"].items():
        for run, why in runs.items():
            print(f"warning: {name} failed on {run}: {why}", file=sys.stderr)
    if not bench:
        for name, per_exp in report["trackers"].items():
            for exp, t in per_exp.items():
                if "sequences_scored" in t:
                    print(
                        f"{name}: {t['sequences_scored']} of {report['dataset']['sequences']} "
                        "sequences scored"
                        + (f" on {exp}" if len(report["experiments"]) > 1 else ""),
                        file=sys.stderr,
                    )
    print(f"report written to {os.path.join(out, 'report.json')}", file=sys.stderr)
    if bench and not report["trackers"]:
        print(f"tosd-track: error: every run failed (logs in {out}/logs)", file=sys.stderr)
        return 1
    return 0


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
    stack: Stack,
    plots: bool = True,
    sequences: Seq[Sequence] | None = None,
    results: Mapping[str, str | Path] | None = None,
) -> list[Path]:
    """Write ``report.json``, ``report.md``, the experiments' plots and the page
    ``report.html`` into ``out_dir``, all or none (:func:`replaced_together`); returns the
    paths.

    The page (:mod:`tosd_track.report.html`) shows thumbnails of the trackers' worst frames
    when given the ``sequences`` and ``results`` (tracker name -> its result folder)."""
    from .charts import figure_png
    from .html import write_html_report
    from .plots import experiment_figures

    out = Path(out_dir)
    with replaced_together(out) as tmp:  # the report's files, all or none
        paths = [tmp / "report.json", tmp / "report.md"]
        atomic_write_text(paths[0], json.dumps(report, indent=2, allow_nan=False) + "\n")
        warn = "".join(f"- {md_cell(w)}\n" for w in report["warnings"])
        atomic_write_text(
            paths[1], report_table(report) + (f"\n## Warnings\n\n{warn}" if warn else "")
        )
        if plots:
            for exp in stack.experiments:
                view = experiment_view(report, exp.name)
                if not view["trackers"]:
                    continue
                for stem, _, fig in experiment_figures(exp, view):
                    if exp.plot_files is None or stem in exp.plot_files:
                        name = f"{exp.task_label}-{stem}" if exp.task_label else stem
                        paths.append(figure_png(fig, tmp / f"{name}.png"))
        paths.append(write_html_report(report, tmp, stack, sequences, results))
    return [out / p.relative_to(tmp) for p in paths]
