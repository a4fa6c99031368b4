"""What a newcomer meets first (issue 17, items 6 and 7): the version, the help, the messages of
a first wrong try, the default report of ``score``, one VOT init convention, the examples, the
OpenCV-style adapter and the README's Python snippet. The commands run in subprocesses."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import cv2
import jsonschema
import numpy as np
import pytest

from tosd_track import __version__
from tosd_track.commands.bench import BenchConfig
from tosd_track.datasets import Sequence
from tosd_track.errors import ConfigError
from tosd_track.evaluation.runner import SupervisedSchedule
from tosd_track.regions.shapes import polygons_to_boxes_area, polygons_to_boxes_minmax
from tosd_track.registry import known_trackers
from tosd_track.results import write_otb_result
from tosd_track.tracker.config import available_configs

from .conftest import REPO, write_otb_sequence

SCHEMA = json.loads((REPO / "tosd_track/report/schemas/report-v3.schema.json").read_text())
# wide help lines: argparse would otherwise break `tosd:fusion-learned` at its hyphen
ENV = {**os.environ, "COLUMNS": "500"}


def run(
    *args: str, cwd: Path | None = None, timeout: int = 300
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, timeout=timeout, cwd=cwd, env=ENV
    )


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return run("-m", "tosd_track", *args, cwd=cwd)


def one_line_error(out: subprocess.CompletedProcess[str], needle: str) -> None:
    assert out.returncode == 2, out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and needle in lines[0], out.stderr


# 1. --version and python -m tosd_track


def test_version_and_python_m_tosd_track() -> None:
    for exe in (["-m", "tosd_track"], ["-m", "tosd_track.commands.cli"]):
        out = run(*exe, "--version")
        assert out.returncode == 0 and out.stdout.strip() == f"tosd-track {__version__}", out
    out = cli("demo", "--help")
    assert out.returncode == 0 and out.stdout.startswith("usage: tosd-track demo")


# 2. bench without DATA says the real usage


def test_bench_without_data_gives_the_usage(tmp_path: Path) -> None:
    one_line_error(
        cli("bench", "otb"),
        "bench needs DATA: tosd-track bench otb|vot DATA [--trackers ...] "
        "(or tosd-track bench --config FILE)",
    )
    one_line_error(cli("bench"), "bench needs KIND and DATA: tosd-track bench otb|vot DATA")


# 3. and 4. plain top-level help with examples; choices listed; no heavy import for --help


def test_top_level_help_is_plain_text_with_examples() -> None:
    out = cli("--help")
    assert out.returncode == 0
    assert "``" not in out.stdout and ":mod:" not in out.stdout
    assert "examples:" in out.stdout
    examples = [line.strip() for line in out.stdout.split("examples:")[1].splitlines()]
    assert sum(line.startswith("tosd-track ") for line in examples) == 3


def test_help_lists_the_trackers_and_configurations() -> None:
    from tosd_track.commands.cli import _CV_LEARNED, _CV_PEERS
    from tosd_track.peers.learned import LEARNED_TRACKERS
    from tosd_track.peers.opencv import OPENCV_TRACKERS

    assert _CV_PEERS == OPENCV_TRACKERS  # the CLI's copy, kept to spare --help importing cv2
    assert _CV_LEARNED == LEARNED_TRACKERS
    bench = cli("bench", "--help").stdout
    for name in known_trackers():
        assert name in bench, name
    assert "configs/bench/otb.toml" in bench and "--init {vot,pysot}" in bench
    for command in ("demo", "trax", "vot-workspace"):
        text = cli(command, "--help").stdout
        assert all(c in text for c in available_configs()), (command, text)


def test_help_imports_no_tracker_opencv_or_torch() -> None:
    for args in (["--help"], ["bench", "--help"], ["--version"]):
        out = run("-X", "importtime", "-m", "tosd_track.commands.cli", *args)
        assert out.returncode == 0, out.stderr
        modules = {line.split("|")[-1].strip() for line in out.stderr.splitlines() if "|" in line}
        heavy = {
            "tosd_track.tracker.tosd_tracker",
            "cv2",
            "torch",
            "filterpy",
            "kornia",
            "scipy",
            "numpy",
        }
        assert not heavy & modules, (args, heavy & modules)


def test_import_tosd_track_is_light_and_tracker_classes_load_on_use() -> None:
    code = (
        "import sys, tosd_track\n"
        "assert 'tosd_track.tracker.tosd_tracker' not in sys.modules and 'cv2' not in sys.modules\n"
        "from tosd_track import Tracker, TrackerCV, TrackResult\n"
        "print(Tracker.__module__, TrackerCV.__module__, TrackResult.__name__)\n"
    )
    out = run("-c", code)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [
        "tosd_track.tracker.tosd_tracker",
        "tosd_track.integrations.opencv",
        "TrackResult",
    ]


# 5. --workers 0 names the option and the value


def test_bad_counts_name_the_option_and_the_value(tmp_path: Path) -> None:
    for flag in ("--workers", "--repetitions"):
        out = cli("bench", "otb", str(tmp_path), flag, "0")
        assert out.returncode == 2 and "Traceback" not in out.stderr
        assert f"argument {flag}: must be >= 1, got 0" in out.stderr.splitlines()[-1]
    out = cli("bench", "otb", str(tmp_path), "--workers", "two")
    assert "argument --workers: expected an integer >= 1, got 'two'" in out.stderr
    definition = tmp_path / "b.toml"
    definition.write_text(f'kind = "vot"\ndata = "{tmp_path}"\nskip = 0\n')
    one_line_error(cli("bench", "--config", str(definition)), "skip must be >= 1, got 0")
    with pytest.raises(ConfigError, match=r"^workers must be >= 1, got 0$"):
        BenchConfig(kind="otb", data=tmp_path, trackers=("cv:KCF",), out=tmp_path, workers=0)


# 6. score writes a report by default


def test_score_without_out_writes_the_report_to_out_score_kind(tmp_path: Path) -> None:
    data = tmp_path / "data"
    gt = np.array([[10, 10, 20, 20]] * 6, float)
    write_otb_sequence(data, "Seq", gt)
    write_otb_result(tmp_path / "res" / "Perfect", "Seq", gt)
    out = cli("score", "otb", "--results", "res", "--data", "data", "--summary", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "report written to out/score-otb/report.json" in out.stderr
    report = json.loads((tmp_path / "out/score-otb/report.json").read_text())
    jsonschema.validate(report, SCHEMA)
    assert report["trackers"]["Perfect"]["onepass"]["sr50"] == 1.0
    assert "init" not in report["experiments"]["onepass"]
    assert (tmp_path / "out/score-otb/report.md").is_file()


# 7. VOT scoring of results in the one-pass layout: one line naming the layout expected


def test_score_vot_on_otb_results_names_the_layout_it_expected(published: Path) -> None:
    out = cli(
        "score",
        "vot",
        "--results",
        str(published / "results/OTB100"),
        "--gt",
        str(published / "OTB100.json"),
    )
    one_line_error(
        out, "no tracker folder holds result files (<Tracker>/baseline/<seq>/<seq>_001.txt)"
    )
    assert out.stdout == ""


# 8. one init convention: the VOT toolkit's bounding rectangle unless told pysot


def _rotated_sequence(tmp_path: Path) -> Sequence:
    c, half, angle = np.array([30.0, 20.0]), np.array([12.0, 5.0]), np.deg2rad(30)
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half
    poly = (corners @ rot.T + c).reshape(1, 8).repeat(3, axis=0)
    frames = [tmp_path / f"{i}.jpg" for i in range(3)]
    return Sequence("rot", frames, polygons_to_boxes_minmax(poly), (64, 48), polygons=poly)


def test_supervised_init_is_the_toolkits_bounding_rectangle_unless_pysot(tmp_path: Path) -> None:
    seq = _rotated_sequence(tmp_path)
    assert seq.polygons is not None
    minmax, area = (
        polygons_to_boxes_minmax(seq.polygons[:1])[0],
        polygons_to_boxes_area(seq.polygons[:1])[0],
    )
    assert not np.allclose(minmax, area)  # a rotated rectangle: the two rules differ
    np.testing.assert_allclose(SupervisedSchedule(seq).init_box(0), minmax)
    np.testing.assert_allclose(SupervisedSchedule(seq, init="vot").init_box(0), minmax)
    np.testing.assert_allclose(SupervisedSchedule(seq, init="pysot").init_box(0), area)
    with pytest.raises(ConfigError, match="init must be 'vot' or 'pysot', got 'opencv'"):
        BenchConfig(kind="vot", data=tmp_path, trackers=("cv:KCF",), out=tmp_path, init="opencv")  # type: ignore[arg-type]


def test_bench_vot_init_flag_and_key_are_recorded(tmp_path: Path, vot_root: Path) -> None:
    base = ["bench", "vot", str(vot_root), "--trackers", "cv:KCF", "--sequences", "ball1"]
    out = cli(*base, "--workers", "1", "--out", str(tmp_path / "vot"), "--summary")
    assert out.returncode == 0, out.stderr
    definition = tmp_path / "pysot.toml"
    definition.write_text(
        f'kind = "vot"\ndata = "{vot_root}"\ntrackers = ["cv:KCF"]\nsequences = ["ball1"]\n'
        f'init = "pysot"\nworkers = 1\nout = "{tmp_path / "pysot"}"\n'
    )
    out = cli("bench", "--config", str(definition), "--summary")
    assert out.returncode == 0, out.stderr
    boxes = {}
    for rule in ("vot", "pysot"):
        report = json.loads((tmp_path / rule / "report.json").read_text())
        jsonschema.validate(report, SCHEMA)
        assert report["experiments"]["baseline"]["init"] == rule
        assert report["trackers"]["cv:KCF"]["baseline"]["sequences_scored"] == 1
        lines = (tmp_path / rule / "results/cv-KCF/baseline/ball1/ball1_001.txt").read_text()
        boxes[rule] = np.array([float(v) for v in lines.splitlines()[1].split(",")])
    # KCF keeps the size it started with: the bounding rectangle of ball1's first polygon
    # (492..539 x 417..463) and pysot's box one pixel larger on each side
    np.testing.assert_allclose(boxes["vot"][2:], [47, 46], atol=0.5)
    np.testing.assert_allclose(boxes["pysot"][2:], [48, 47], atol=0.5)
    bad = cli(*base, "--init", "area")
    assert bad.returncode == 2 and "argument --init: invalid choice: 'area'" in bad.stderr


# 9. the examples run as written


def test_example_track_video() -> None:
    out = run(str(REPO / "examples/track_video.py"), "--frames", "6")
    assert out.returncode == 0, out.stderr
    assert re.search(r"^frame 5: box [\d.]+,[\d.]+,[\d.]+,[\d.]+ score [\d.]+", out.stdout, re.M)
    assert out.stdout.splitlines()[-1].startswith("6 frames, lost in ")
    out = run(str(REPO / "examples/track_video.py"), "--demo", "--frames", "4")
    assert out.returncode == 0 and out.stdout.startswith("demo scene: frame 0 init at")
    out = run(str(REPO / "examples/track_video.py"), str(REPO / "nope.mp4"), "1,2,3,4")
    assert (
        out.returncode == 1 and out.stderr.startswith("error: ") and "Traceback" not in out.stderr
    )


def test_example_bench_two_trackers(tmp_path: Path) -> None:
    script = str(REPO / "examples/bench_two_trackers.py")
    out = run(script, "--demo", "--frames", "15", "--out", str(tmp_path / "b"))
    assert out.returncode == 0, out.stderr
    figures = dict(re.findall(r"^(\S+): success AUC ([\d.]+) over 1 sequence", out.stdout, re.M))
    assert set(figures) == {"tosd:color", "cv:KCF"}, out.stdout
    report = json.loads((tmp_path / "b/report.json").read_text())
    assert float(figures["tosd:color"]) == pytest.approx(
        report["trackers"]["tosd:color"]["onepass"]["sr"], abs=1e-3
    )
    assert 0.3 < float(figures["tosd:color"]) <= 1.0  # it follows the generated object


# 10. the OpenCV-style adapter and the README's snippet


def test_tracker_cv_speaks_opencv() -> None:
    from tosd_track import Tracker, TrackerCV
    from tosd_track.commands.demo import demo_sequence

    frames, boxes = demo_sequence(n_frames=4)
    cv_tracker, ours = TrackerCV.create("color"), Tracker("color")
    x, y, w, h = (int(v) for v in boxes[0])
    assert cv_tracker.init(frames[0], (x, y, w, h)) is None
    ours.init(frames[0], (x, y, w, h))
    for frame in frames[1:]:
        ok, box = cv_tracker.update(frame)
        res = ours.update(frame)
        assert isinstance(ok, bool) and ok == (not res.lost)
        assert isinstance(box, tuple) and all(type(v) is int for v in box)
        assert box == tuple(int(round(v)) for v in res.box)
    assert cv_tracker.last_result is not None and cv_tracker.last_result.box == res.box
    # the same calls as OpenCV's own tracker
    cv = cv2.TrackerKCF.create()
    cv.init(frames[0], (x, y, w, h))
    ok_cv, box_cv = cv.update(frames[1])
    assert isinstance(ok_cv, bool) and len(box_cv) == 4


def test_readme_python_snippet_runs_as_written(tmp_path: Path) -> None:
    text = (REPO / "README.md").read_text()
    section = text.split("## Track an object from Python", 1)[1]
    snippet = section.split("```python\n", 1)[1].split("```", 1)[0]
    (tmp_path / "snippet.py").write_text(snippet)
    out = run(str(tmp_path / "snippet.py"), cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert re.search(
        r"^box \(.+\), score [\d.]+, lost (True|False), mask \d+ px$", out.stdout, re.M
    )
    assert re.search(r"^ok (True|False), box \(\d+, \d+, \d+, \d+\)$", out.stdout, re.M)


# 11. the VOT toolkit's environment is not to be committed


def test_gitignore_keeps_out_the_vot_toolkit_environment() -> None:
    lines = (REPO / ".gitignore").read_text().splitlines()
    assert "/.vot/" in lines and "/out/" in lines
