"""VOT's long-term analyses (``average_tpr``, ``pr_curve``, ``f_curve``) as the toolkit.

The pinned figures (``tests/data/longterm_toolkit.json``) were produced by vot-toolkit 0.7.4 (its
own venv, not needed here): a workspace holding what :func:`longterm_cases.write_cases` writes
(seed 18, with blank frames), the ``vot2020/longterm`` stack without its ``redetection``
experiment, ``vot analysis --format json steady jumpy blind masks`` (``masks`` reports
ellipse masks against the rectangle ground truth, partly outside the image now and then).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from tosd_track.commands.score import score_stack
from tosd_track.errors import ConfigError, ResultFormatError
from tosd_track.files.textio import read_lines
from tosd_track.metrics.longterm import (
    determine_thresholds,
    evaluate_longterm,
    precision_recall,
    tpr_curves,
)
from tosd_track.regions.lists import RegionList, parse_region_lines
from tosd_track.report.tables import report_table
from tosd_track.results.longterm import read_confidence, read_longterm_runs

from . import longterm_cases as cases
from .conftest import run_cli

TOOLKIT = json.loads((Path(__file__).parent / "data" / "longterm_toolkit.json").read_text())[
    "trackers"
]


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("lt")
    cases.write_cases(root / "data", root / "results", frames=True)
    return root


def _ground_truths(data: Path) -> list[RegionList]:
    return [
        parse_region_lines(read_lines(data / n / "groundtruth.txt", ResultFormatError))
        for n in cases.SEQUENCES
    ]


@pytest.mark.parametrize("tracker", cases.TRACKERS)
def test_figures_and_curves_are_the_toolkits(written: Path, tracker: str) -> None:
    runs = [read_longterm_runs(written / "results" / tracker, n) for n in cases.SEQUENCES]
    n_seq = len(cases.SEQUENCES)
    got = evaluate_longterm(
        runs, _ground_truths(written / "data"), [cases.SIZE] * n_seq, list(cases.SEQUENCES)
    )
    want = TOOLKIT[tracker]
    assert got.precision == pytest.approx(want["precision"], abs=1e-9)
    assert got.recall == pytest.approx(want["recall"], abs=1e-9)
    assert got.f == pytest.approx(want["f"], abs=1e-9)
    np.testing.assert_array_equal(got.thresholds, want["thresholds"])
    curve = np.array(want["pr_curve"])  # the toolkit's points are (recall, precision)
    np.testing.assert_allclose(got.pr_recall, curve[:, 0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.pr_precision, curve[:, 1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.f_curve, want["f_curve"], rtol=0, atol=1e-9)


def test_stack_report_names_the_toolkits_figures(written: Path, tmp_path: Path) -> None:
    report = score_stack("vot2020/longterm", written / "results", written / "data", tmp_path)
    assert set(report["trackers"]) == set(cases.TRACKERS)
    for tracker, per_exp in report["trackers"].items():
        f = per_exp["longterm"]
        for key in ("precision", "recall", "f"):
            assert f[key] == pytest.approx(TOOLKIT[tracker][key], abs=1e-9)
    assert json.loads((tmp_path / "report.json").read_text())["stack"] == "vot2020/longterm"
    table = report_table(report)
    assert "## longterm (unsupervised)" in table and "| steady | " in table
    again = score_stack("vot2018/longterm", written / "results", written / "data")
    assert (
        again["trackers"]["jumpy"]["longterm"]["f"] == report["trackers"]["jumpy"]["longterm"]["f"]
    )
    with pytest.raises(ConfigError, match="vot2022/longterm"):
        score_stack("vot2017/longterm", written / "results", written / "data")


def test_thresholds_pick_evenly_from_the_sorted_scores() -> None:
    # few scores: all of them, high to low, NaN dropped
    t = determine_thresholds([0.2, float("nan"), 0.9, 0.5], resolution=10)
    assert t.tolist() == [math.inf, 0.9, 0.5, 0.2, -math.inf]
    # many: floor(len / (resolution - 2)) apart, rounded as numpy rounds linspace
    s = np.arange(100.0)
    t = determine_thresholds(s, resolution=12)
    delta = 100 // 10
    idx = np.round(np.linspace(delta, 100 - delta, 10)).astype(int)
    assert t[1:-1].tolist() == s[::-1][idx].tolist() and len(t) == 12


def test_tpr_curves_at_the_edges() -> None:
    ov = np.array([1.0, 0.5, 0.0, 0.25])
    conf = np.array([0.9, 0.9, float("nan"), 0.1])
    p, r = tpr_curves(ov, conf, 3, [math.inf, 0.9, 0.1, -math.inf])
    assert p.tolist() == [1.0, 0.75, 1.75 / 3, 1.75 / 3]  # none reported: precision 1
    assert r.tolist() == [0.0, 0.5, 1.75 / 3, 1.75 / 3]  # NaN confidence never counts
    # the first threshold of the highest F; NaN F (P = R = 0) is passed over as Python's max does
    assert precision_recall([1.0, 0.0, 0.5, 0.5], [0.0, 0.0, 0.5, 0.5]) == (0.5, 0.5, 0.5)


def test_confidence_file_blank_lines_are_zero_and_a_missing_file_is_all_zero(
    tmp_path: Path,
) -> None:
    path = tmp_path / "s_001_confidence.value"
    path.write_text("\n0.5\nnan\n\n")
    got = read_confidence(path, 4)
    assert got[:2].tolist() == [0.0, 0.5] and math.isnan(got[2]) and got[3] == 0.0
    assert read_confidence(tmp_path / "none.value", 3).tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("0.1\n0.2\n", r"s_001_confidence\.value: 2 confidence lines, expected 3"),
        ("0.1\n0.2\n0.3\n0.4\n", r"s_001_confidence\.value: 4 confidence lines, expected 3"),
        (
            "0.1\nhigh\n0.3\n",
            r"s_001_confidence\.value:2: expected a confidence number, got 'high'",
        ),
    ],
)
def test_bad_confidence_files_are_named(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "s_001_confidence.value"
    path.write_text(text)
    with pytest.raises(ResultFormatError, match=match):
        read_confidence(path, 3)


def test_a_bad_confidence_file_leaves_the_tracker_not_scored(written: Path, tmp_path: Path) -> None:
    import shutil

    results = tmp_path / "results"
    shutil.copytree(written / "results", results)
    bad = results / "jumpy" / "longterm" / "lt_b" / "lt_b_001_confidence.value"
    bad.write_text("0.5\n")
    shutil.rmtree(results / "blind" / "longterm" / "lt_c")
    report = score_stack("vot2020/longterm", results, written / "data")
    assert "expected 95" in report["not_scored"]["jumpy"]["longterm"]
    assert "lt_c_001.txt: missing" in report["not_scored"]["blind"]["longterm"]
    assert set(report["trackers"]) == {"steady", "masks"}


def test_score_vot_longterm_stack_command(written: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    args = ["score", "vot", "--stack", "vot2022/longterm", "--results", str(written / "results")]
    done = run_cli(*args, "--data", str(written / "data"), "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert "## longterm (unsupervised)" in done.stdout
    assert "| masks | 0.5598 | 0.8191 | 0.6651 |" in done.stdout
    f = json.loads((out / "report.json").read_text())["trackers"]["masks"]["longterm"]
    assert f["f"] == pytest.approx(TOOLKIT["masks"]["f"], abs=1e-9)
    assert f["thresholds"][0] is None and f["thresholds"][-1] is None
    assert f["thresholds"][1:-1] == TOOLKIT["masks"]["thresholds"][1:-1]
    assert "Infinity" not in (out / "report.json").read_text()
