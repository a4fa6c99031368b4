"""One experiment system: every stack is data (experiments with their analyses, analyses with
their described figures), options that do not apply are refused, an output folder of another
stack or dataset is refused before anything is written, and old reports are still read."""

from __future__ import annotations

import json
import re
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from tests.conftest import REPO, run_cli, write_otb_sequence
from tosd_track.errors import ConfigError, ResultFormatError
from tosd_track.evaluation.experiments import STACKS, one_pass_stack, stack_for
from tosd_track.report.html import render_html_report
from tosd_track.report.tables import read_report, report_table, upgrade_report
from tosd_track.results.otb import write_otb_result

OLD = REPO / "tests/data/old_reports"  # written by tosd-track 0.1.0 before version 3
SCHEMAS = REPO / "tosd_track/report/schemas"
V3 = json.loads((SCHEMAS / "report-v3.schema.json").read_text())


def _one_line_refusal(done: object, *needles: str) -> None:
    assert done.returncode == 2, (done.stdout, done.stderr)  # type: ignore[attr-defined]
    err = done.stderr.strip()  # type: ignore[attr-defined]
    assert "Traceback" not in err and err.count("\n") == 0, err
    for n in needles:
        assert n in err, err


def test_every_stack_lists_its_experiments_and_their_described_figures() -> None:
    assert {"onepass", "vot2018/shortterm", "vot2020/shortterm", "vot2022/longterm"} <= set(STACKS)
    for name, stack in STACKS.items():
        assert stack.experiments, name
        for exp in stack.experiments:
            desc = exp.describe()
            assert desc["type"] in ("onepass", "supervised", "multistart", "unsupervised")
            assert desc["analyses"], (name, exp.name)
            for analysis in desc["analyses"]:
                for m in analysis["measures"]:
                    assert m["direction"] in ("higher", "lower")
                    low, high = m["range"]
                    assert low is None or high is None or low < high
    lt = stack_for("vot2020/longterm")
    assert lt.experiment("redetection").describe()["transformer"] == {
        "type": "redetection",
        "length": 200,
        "initialization": 5,
        "padding": 2.0,
        "scaling": 3.0,
    }
    assert stack_for("vot2018/shortterm").experiment("baseline").describe()["interval"] == [
        100,
        356,
    ]


def test_the_redetection_parameters_are_written_once() -> None:
    """The long-term stacks' transformer is set in one place (the stack), and its scoring reads
    it from the experiment."""
    sources = {
        p: p.read_text() for p in (REPO / "tosd_track").rglob("*.py") if p.name != "redetection.py"
    }
    made = [p for p, s in sources.items() if re.search(r"Redetection\(\s*length=", s)]
    assert made == [REPO / "tosd_track/evaluation/experiments.py"]
    assert "initialization=5" not in sources[REPO / "tosd_track/evaluation/stack_scoring.py"]


def test_options_a_stack_does_not_take_are_refused() -> None:
    st = stack_for("vot2020/shortterm")
    for option in ("convention", "init", "repetitions", "skip", "interval"):
        with pytest.raises(ConfigError, match="does not apply to the stack vot2020/shortterm"):
            st.with_options(**{option: "pysot" if option in ("convention", "init") else 3})
    with pytest.raises(ConfigError, match="--init does not apply to the stack onepass"):
        one_pass_stack("otb").with_options(init="pysot")
    with pytest.raises(ConfigError, match="--convention vot is VOT's"):
        one_pass_stack("otb").with_options(convention="vot")
    got = stack_for("vot2018/shortterm").with_options(convention="pysot", repetitions=2)
    assert got.experiments[0].describe()["convention"] == "pysot"
    assert got.experiments[0].repetitions == 2
    lasot = one_pass_stack("lasot").with_options(convention="pysot")
    assert lasot.dataset == "lasot" and lasot.experiments[0].describe()["convention"] == "pysot"


@pytest.fixture
def otb_pair(tmp_path: Path) -> tuple[Path, Path]:
    data = tmp_path / "data"
    gt = np.array([[10, 10, 20, 20]] * 6, float)
    write_otb_sequence(data, "Seq", gt)
    write_otb_result(tmp_path / "res" / "Perfect", "Seq", gt)
    return data, tmp_path / "res"


def test_cli_refuses_options_that_do_not_apply(
    otb_pair: tuple[Path, Path], vot_root: Path, tmp_path: Path
) -> None:
    data, res = otb_pair
    out = tmp_path / "out"
    score = ["score", "otb", "--results", str(res), "--data", str(data), "--out", str(out)]
    _one_line_refusal(run_cli(*score, "--convention", "vot"), "--convention vot is VOT's")
    _one_line_refusal(
        run_cli(*score, "--conventions", "all", "--stack", "vot2020/shortterm"),
        "--stack does not apply to --conventions",
    )
    _one_line_refusal(
        run_cli(*score, "--conventions", "all", "--convention", "pysot"),
        "--convention does not apply to --conventions",
    )
    _one_line_refusal(run_cli(*score, "--conventions", "all", "--summary"), "--summary")
    bench = ["bench", "otb", str(data), "--trackers", "cv:KCF", "--out", str(out)]
    _one_line_refusal(run_cli(*bench, "--convention", "vot"), "--convention vot is VOT's")
    _one_line_refusal(run_cli(*bench, "--init", "pysot"), "--init does not apply", "onepass")
    _one_line_refusal(run_cli(*bench, "--repetitions", "3"), "--repetitions does not apply")
    _one_line_refusal(run_cli(*bench, "--ray-address", "auto"), "--ray-address applies to")
    _one_line_refusal(
        run_cli(*bench, "--executor", "ray", "--workers", "2"), "--workers does not apply"
    )
    stack = ["bench", "vot", str(vot_root), "--trackers", "cv:KCF", "--out", str(out)]
    stack += ["--stack", "vot2020/shortterm"]
    for flag, value in (("--convention", "pysot"), ("--init", "pysot"), ("--repetitions", "3")):
        _one_line_refusal(
            run_cli(*stack, flag, value), f"{flag} does not apply to the stack vot2020/shortterm"
        )
    _one_line_refusal(
        run_cli(
            "score",
            "vot",
            "--stack",
            "vot2020/longterm",
            "--convention",
            "pysot",
            "--results",
            str(res),
            "--data",
            str(vot_root),
            "--out",
            str(out),
        ),
        "--convention does not apply to the stack vot2020/longterm",
    )
    assert not out.exists()  # nothing written by any of them


def _old_report(folder: Path, name: str) -> dict[str, object]:
    """An old report of ``name`` copied into ``folder`` (made as an earlier run's output)."""
    folder.mkdir(parents=True, exist_ok=True)
    text = (OLD / name).read_text()
    (folder / "report.json").write_text(text)
    (folder / "results" / "cv-KCF").mkdir(parents=True, exist_ok=True)
    return json.loads(text)


def _listing(folder: Path) -> dict[str, tuple[int, int]]:
    return {
        str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
        for p in sorted(folder.rglob("*"))
    }


def test_bench_refuses_an_output_of_another_stack_or_dataset(
    vot_root: Path, tmp_path: Path
) -> None:
    base = ["bench", "vot", str(vot_root), "--trackers", "cv:KCF", "--sequences", "ball1"]
    # a folder holding vot2020/longterm results (of the dataset "vot"), asked for vot2018
    out = tmp_path / "lt"
    _old_report(out, "v2-longterm.json")
    before = _listing(out)
    done = run_cli(*base, "--out", str(out))
    _one_line_refusal(done, "holds a report of the stack vot2020/longterm, not of vot2018")
    assert _listing(out) == before  # refused before anything was written
    # the same stack on another dataset
    other = tmp_path / "copy-of-vot"
    other.mkdir()
    (other / "list.txt").write_text("ball1\n")
    (other / "ball1").symlink_to(vot_root / "ball1")
    done = run_cli(
        "bench", "vot", str(other), "--stack", "vot2020/longterm", "--trackers", "cv:KCF",
        "--sequences", "ball1", "--out", str(out),
    )  # fmt: skip
    _one_line_refusal(done, "holds results on the dataset vot, not on copy-of-vot")
    assert _listing(out) == before
    # results of a short-term stack (experiment folders) without a report
    st = tmp_path / "st"
    (st / "results/cv-KCF/realtime/ball1").mkdir(parents=True)
    before = _listing(st)
    done = run_cli(*base, "--stack", "vot2020/longterm", "--out", str(st))
    _one_line_refusal(done, "holds results of a short-term stack", "not of vot2020/longterm")
    assert _listing(st) == before


def test_score_refuses_an_output_holding_another_stacks_report(
    otb_pair: tuple[Path, Path], tmp_path: Path
) -> None:
    data, res = otb_pair
    out = tmp_path / "out"
    _old_report(out, "v1-vot.json")
    before = _listing(out)
    done = run_cli("score", "otb", "--results", str(res), "--data", str(data), "--out", str(out))
    _one_line_refusal(done, "holds a report of the stack vot2018/shortterm, not of onepass")
    assert _listing(out) == before
    # its own earlier report is replaced
    again = tmp_path / "again"
    _old_report(again, "v1-otb.json")
    done = run_cli("score", "otb", "--results", str(res), "--data", str(data), "--out", str(again))
    assert done.returncode == 0, done.stderr
    assert json.loads((again / "report.json").read_text())["version"] == 3


@pytest.mark.parametrize(
    ("name", "schema", "stack", "experiment"),
    [
        ("v1-otb.json", "report-v1", "onepass", "onepass"),
        ("v1-vot.json", "report-v1", "vot2018/shortterm", "baseline"),
        ("v2-longterm.json", "stack-report-v2", "vot2020/longterm", "longterm"),
    ],
)
def test_old_reports_are_read_as_version_3(
    name: str, schema: str, stack: str, experiment: str
) -> None:
    old = json.loads((OLD / name).read_text())
    jsonschema.validate(old, json.loads((SCHEMAS / f"{schema}.schema.json").read_text()))
    report = read_report(OLD / name)
    jsonschema.validate(report, V3)
    assert report["stack"] == stack and report["version"] == 3
    for tracker, figures in report["trackers"].items():
        was = old["trackers"][tracker]
        got = figures[experiment]
        for key, value in (was[experiment] if old["version"] == 2 else was).items():
            if key != "failed":
                assert got[key] == value, (tracker, key)
    table = report_table(report)
    assert f"## {experiment} (" in table and all(f"| {t} |" in table for t in report["trackers"])
    html = render_html_report(report)
    assert "summary-table" in html and report["dataset"]["name"] in html


def test_unreadable_reports_are_one_line_naming_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "report.json"
    bad.write_text("{")
    with pytest.raises(ResultFormatError, match=r"report\.json: not a JSON report"):
        read_report(bad)
    bad.write_text(json.dumps({"schema": "tosd-track-report", "version": 9}))
    with pytest.raises(ResultFormatError, match="schema 'tosd-track-report', version 9"):
        read_report(bad)
    bad.write_text(json.dumps({"schema": "tosd-track-report", "version": 1}))
    with pytest.raises(ResultFormatError, match="a damaged report"):
        read_report(bad)


def test_tables_are_drawn_from_the_described_figures() -> None:
    """A report of an experiment this version has never seen renders from its description."""
    report = upgrade_report(json.loads((OLD / "v1-vot.json").read_text()))
    report["experiments"]["novel"] = {
        "type": "unsupervised",
        "analyses": [
            {
                "name": "mine",
                "measures": [
                    {"name": "zeta", "label": "Zeta", "direction": "lower", "range": [0, None],
                     "digits": 2, "per_sequence": True, "curve": False},
                    {"name": "zeta_curve", "label": "curve", "direction": "higher",
                     "range": [0, 1], "digits": None, "per_sequence": False, "curve": True},
                ],
            }
        ],
    }  # fmt: skip
    report["trackers"]["cv-KCF"]["novel"] = {
        "zeta": 1.234,
        "zeta_curve": [0.1, 0.2],
        "sequences": {"ball1": {"zeta": 0.5}},
    }
    jsonschema.validate(report, V3)
    table = report_table(report)
    assert "## novel (unsupervised)" in table
    assert "| tracker | Zeta | sequences |" in table and "| cv-KCF | 1.23 | 1 |" in table
    assert "| ball1 | 0.500 |" in table and "curve" not in table.split("## novel")[1]
