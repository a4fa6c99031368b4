"""Bad input through the real ``tosd-track`` command: exit status 2 and one line naming the fault,
or a ``warning:`` line where the input is usable (issue 16)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tosd_track.commands.bench import BenchConfig
from tosd_track.commands.score import score
from tosd_track.datasets import Sequence
from tosd_track.errors import ConfigError, ResultFormatError
from tosd_track.evaluation.scoring import score_vot_results
from tosd_track.results import find_result_file
from tosd_track.results.vot import find_vot_results
from tosd_track.tracker.config import TrackerConfig, load_config

from .conftest import run_cli, write_otb_sequence

cli = run_cli


def one_line_error(out: subprocess.CompletedProcess[str], needle: str) -> None:
    """Exit status 2, no traceback, and exactly one stderr line containing ``needle``."""
    assert out.returncode == 2, (out.returncode, out.stderr)
    assert "Traceback" not in out.stderr, out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, out.stderr
    assert needle in lines[0], out.stderr


# -- 3. configuration values of the wrong type ---------------------------------------------------


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ('use_topology = "false"', "use_topology must be a bool, got 'false'"),
        ("template_px = true", "template_px must be an int, got True"),
        ("n_candidates = 2.5", "n_candidates must be an int, got 2.5"),
        ('color_bins = "a"', "color_bins must be a list of 3 ints, got 'a'"),
        ("color_bins = [16, 8]", "color_bins must be a list of 3 ints, got [16, 8]"),
        ("color_bins = [16, 8, 4.5]", "color_bins must be a list of 3 ints, got [16, 8, 4.5]"),
        ("w_color = nan", "w_color must be a finite number, got nan"),
        ("w_color = true", "w_color must be a finite number, got True"),
        ("name = 3", "name must be a string, got 3"),
    ],
)
def test_tracker_config_exact_types(tmp_path: Path, line: str, message: str) -> None:
    path = tmp_path / "x.toml"
    path.write_text(line + "\n")
    with pytest.raises(ConfigError, match="^" + str(path).replace("\\", "\\\\") + ": ") as exc:
        load_config(path)
    assert str(exc.value) == f"{path}: {message}"


def test_tracker_config_accepts_ints_for_floats(tmp_path: Path) -> None:
    path = tmp_path / "x.toml"
    path.write_text("w_color = 1\ncolor_bins = [4, 4, 4]\nuse_topology = false\n")
    cfg = load_config(path)
    assert cfg.w_color == 1.0 and isinstance(cfg.w_color, float)
    assert cfg.color_bins == (4, 4, 4) and cfg.use_topology is False
    assert TrackerConfig.from_mapping({}, "fusion", "x") == TrackerConfig()


def test_tracker_config_type_error_through_the_command(tmp_path: Path) -> None:
    path = tmp_path / "x.toml"
    path.write_text('use_topology = "false"\n')
    out = cli("demo", "--config", str(path), "--out", str(tmp_path / "demo"))
    one_line_error(out, f"{path}: use_topology must be a bool, got 'false'")


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ('force = "no"', "force must be a bool, got 'no'"),
        ('workers = "2"', "workers must be an int, got '2'"),
        ("interval = [300, 100]", "interval must be [low, high] with 0 <= low < high"),
        ("interval = [-5, 100]", "interval must be [low, high] with 0 <= low < high"),
        ("interval = [100]", "interval must be a list of 2 ints, got [100]"),
        ('trackers = ["tosd:fusion", 1]', "trackers must be a list of strings"),
        ('convention = "otb"', "convention must be 'vot' or 'pysot', got 'otb'"),
        ("repetitions = 1.0", "repetitions must be an int, got 1.0"),
    ],
)
def test_bench_definition_exact_types(tmp_path: Path, line: str, message: str) -> None:
    path = tmp_path / "bench.toml"
    path.write_text(f'kind = "vot"\ndata = "{tmp_path.as_posix()}"\n{line}\n')
    with pytest.raises(ConfigError) as exc:
        BenchConfig.from_toml(path)
    assert str(exc.value).startswith(f"{path}: {message}"), exc.value


def test_bench_definition_good_types(tmp_path: Path) -> None:
    path = tmp_path / "bench.toml"
    path.write_text(
        f'kind = "vot"\ndata = "{tmp_path.as_posix()}"\nforce = true\nworkers = 2\n'
        'interval = [10, 20]\nsequences = ["a"]\n'
    )
    cfg = BenchConfig.from_toml(path, workers=3)
    assert cfg.force is True and cfg.workers == 3 and cfg.interval == (10, 20)
    assert cfg.data == tmp_path and cfg.sequences == ("a",)


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ('force = "no"', "force must be a bool, got 'no'"),
        ('workers = "2"', "workers must be an int, got '2'"),
        ("interval = [300, 100]", "interval must be [low, high] with 0 <= low < high"),
    ],
)
def test_bench_definition_types_through_the_command(
    tmp_path: Path, line: str, message: str
) -> None:
    path = tmp_path / "bench.toml"
    path.write_text(f'kind = "vot"\ndata = "{tmp_path.as_posix()}"\n{line}\n')
    one_line_error(cli("bench", "--config", str(path)), f"{path}: {message}")


# -- 1 and 5. result folders: ambiguous, malformed, empty, looping -------------------------------

GOOD = "10,10,20,20\n" * 6


def _score_setup(tmp_path: Path, trackers: dict[str, dict[str, str]]) -> tuple[Path, Path]:
    """A 2-sequence OTB dataset and a results folder with ``{tracker: {file: text}}``."""
    data = tmp_path / "data"
    for name in ("Crossing", "Dog"):
        write_otb_sequence(data, name, np.array([[10, 10, 20, 20]] * 6, float))
    res = tmp_path / "res"
    for tracker, files in trackers.items():
        (res / tracker).mkdir(parents=True)
        for file, text in files.items():
            (res / tracker / file).write_text(text)
    return data, res


def _score(data: Path, res: Path) -> subprocess.CompletedProcess[str]:
    return cli("score", "otb", "--results", str(res), "--data", str(data), "--summary")


def test_two_result_files_for_one_sequence_are_not_scored(tmp_path: Path) -> None:
    data, res = _score_setup(
        tmp_path,
        {
            "A": {"CROSSING.txt": GOOD, "crossing.txt": GOOD, "Dog.txt": GOOD},
            "B": {"Crossing.txt": GOOD, "Dog.txt": GOOD},
        },
    )
    out = _score(data, res)
    assert out.returncode == 0, out.stderr
    a, b = res / "A" / "CROSSING.txt", res / "A" / "crossing.txt"
    assert (
        f"warning: {a} and {b} both match sequence 'Crossing' (names match case- and "
        "separator-insensitively): keep one; sequence not scored"
    ) in out.stderr.splitlines()
    assert "A: 1 of 2 sequences scored" in out.stderr and "B: 2 of 2" in out.stderr
    # nothing else to score: an error, not an empty table
    (res / "B" / "Crossing.txt").unlink()
    (res / "B" / "Dog.txt").unlink()
    (res / "A" / "Dog.txt").unlink()
    one_line_error(_score(data, res), f"{a} and {b} both match sequence 'Crossing'")


def test_find_result_file_and_vot_results_refuse_ambiguity(tmp_path: Path) -> None:
    (tmp_path / "CROSSING.txt").write_text(GOOD)
    (tmp_path / "crossing.txt").write_text(GOOD)
    (tmp_path / "._Dog.txt").write_text("macOS resource fork, not a result")
    (tmp_path / "Dog.txt").write_text(GOOD)
    with pytest.raises(ResultFormatError, match=r"CROSSING\.txt and .*crossing\.txt both match"):
        find_result_file(tmp_path, "Crossing")
    assert find_result_file(tmp_path, "dog") == tmp_path / "Dog.txt"
    base = tmp_path / "T" / "baseline"
    for folder in ("Bag", "bag"):
        (base / folder).mkdir(parents=True)
        (base / folder / f"{folder}_001.txt").write_text("1\n")
    with pytest.raises(ResultFormatError, match="both match sequence 'bag'"):
        find_vot_results(tmp_path / "T", "bag")
    (base / "ball1").mkdir()
    (base / "ball1" / "ball1_001.txt").write_text("1\n")
    (base / "ball1" / "ball1_001.bin").write_bytes(b"")
    with pytest.raises(ResultFormatError, match="are both run 001 of sequence 'Ball1'"):
        find_vot_results(tmp_path / "T", "Ball1")
    # a case-insensitive folder match (it never matched before: the suffix was cut wrongly)
    (base / "Car1").mkdir()
    (base / "Car1" / "Car1_001.txt").write_text("1\n")
    assert find_vot_results(tmp_path / "T", "car1") == [base / "Car1" / "Car1_001.txt"]


def test_malformed_result_file_leaves_only_that_sequence_out(tmp_path: Path) -> None:
    data, res = _score_setup(
        tmp_path,
        {
            "A": {"Crossing.txt": "10,10,20,20\nbad\n", "Dog.txt": GOOD},
            "B": {"Crossing.txt": GOOD, "Dog.txt": GOOD},
        },
    )
    (res / "B" / "times").mkdir()
    (res / "B" / "times" / "Dog_time.txt").write_text("0.01\nfast\n")
    out = _score(data, res)
    assert out.returncode == 0, out.stderr
    bad = res / "A" / "Crossing.txt"
    assert (
        f"warning: {bad}:2: expected 4 values x,y,w,h, got 'bad'; sequence not scored"
        in out.stderr.splitlines()
    )
    assert "; no speed for this sequence" in out.stderr  # a bad times file costs the speed only
    assert "A: 1 of 2 sequences scored" in out.stderr and "B: 2 of 2" in out.stderr
    report = score("otb", res, data=data)
    assert report["trackers"]["A"]["onepass"]["not_scored"] == {
        "Crossing": f"{bad}:2: expected 4 values x,y,w,h, got 'bad'"
    }


def test_empty_and_looping_tracker_folders_are_skipped(tmp_path: Path) -> None:
    data, res = _score_setup(tmp_path, {"A": {"Crossing.txt": GOOD, "Dog.txt": GOOD}, "Empty": {}})
    (res / "Loop").symlink_to("Loop")
    (res / "Self").symlink_to(".")  # a folder, but it holds tracker folders, not results
    out = _score(data, res)
    assert out.returncode == 0, out.stderr
    lines = out.stderr.splitlines()
    assert (
        f"warning: {res / 'Empty'}: no result files (<Tracker>/<Seq>.txt); not a tracker, skipped"
        in lines
    )
    assert f"warning: {res / 'Loop'}: broken symbolic link or symlink loop; skipped" in lines
    assert (
        f"warning: {res / 'Self'}: no result files (<Tracker>/<Seq>.txt); not a tracker, skipped"
        in lines
    )
    assert "| Empty |" not in out.stdout and "| A |" in out.stdout


def test_results_folder_without_trackers_is_an_error(tmp_path: Path) -> None:
    data, res = _score_setup(tmp_path, {"Empty": {}, "Other": {"notes.md": "x"}})
    one_line_error(_score(data, res), f"{res}: no tracker folder holds result files")
    res_vot = tmp_path / "vot_res"
    (res_vot / "T" / "baseline").mkdir(parents=True)
    with (
        pytest.raises(ResultFormatError, match="no tracker folder holds result files"),
        pytest.warns(UserWarning, match="not a tracker, skipped"),
    ):
        score_vot_results(res_vot, [])


def test_vot_malformed_run_leaves_only_that_sequence_out(tmp_path: Path) -> None:
    gt = np.array([[10, 10, 20, 20]] * 5, float)
    seqs = [Sequence(n, [tmp_path / f"{i}.jpg" for i in range(5)], gt, (100, 100)) for n in "ab"]
    for n in "ab":
        p = tmp_path / "res" / "T" / "baseline" / n / f"{n}_001.txt"
        p.parent.mkdir(parents=True)
        p.write_text("1\n" + "10,10,20,20\n" * 4 if n == "a" else "1\n7\n")
    with pytest.warns(UserWarning) as record:
        res = score_vot_results(tmp_path / "res", seqs)
    assert [str(w.message) for w in record] == [
        f"{tmp_path / 'res/T/baseline/b/b_001.txt'}:2: code must be 0, 1 or 2, got 7; "
        "sequence not scored"
    ]
    assert set(res.scores["T"].sequences) == {"a"} and "b" in res.skipped["T"]
    # every sequence of a tracker too short or too long: reported, not a crash of evaluate_vot
    (tmp_path / "res" / "T" / "baseline" / "a" / "a_001.txt").write_text("1\n")
    with pytest.warns(UserWarning) as record:
        res = score_vot_results(tmp_path / "res", seqs)
    assert "1 result lines for 5 ground-truth frames" in str(record[0].message)
    assert res.scores == {} and set(res.skipped["T"]) == {"a", "b"}


# -- 4. readers: sequence folders without img/, invalid ground truth ----------------------------


def test_dataset_warnings_through_the_command(tmp_path: Path) -> None:
    boxes = np.array([[10, 10, 20, 20]] * 6, float)
    boxes[2] = np.nan
    boxes[4, 2] = -20
    data, res = _score_setup(tmp_path, {"A": {"Crossing.txt": GOOD, "Dog.txt": GOOD}})
    write_otb_sequence(data, "Dog", boxes)
    flat = data / "Flat"
    flat.mkdir()
    (flat / "groundtruth_rect.txt").write_text("1,2,3,4\n")
    (data / ".git").mkdir()  # hidden: silent
    out = _score(data, res)
    assert out.returncode == 0, out.stderr
    lines = out.stderr.splitlines()
    assert (
        f"warning: {flat}: no img/ folder (the OTB layout is <Seq>/img/0001.jpg); "
        "sequence not loaded"
    ) in lines
    assert (
        f"warning: {data / 'Dog' / 'groundtruth_rect.txt'}: 2 ground-truth boxes are NaN or of "
        "negative size, the first at line 3 (one-pass scoring counts them as misses)"
    ) in lines
    assert len([line for line in lines if line.startswith("warning:")]) == 2, out.stderr


def test_pysot_json_field_error_through_the_command(tmp_path: Path) -> None:
    js = tmp_path / "x.json"
    js.write_text(
        json.dumps({"S": {"img_names": ["a"], "gt_rect": [[1, 2, 3, 4]], "width": "abc"}})
    )
    (tmp_path / "res" / "T").mkdir(parents=True)
    (tmp_path / "res" / "T" / "S.txt").write_text("1,2,3,4\n")
    out = cli("score", "vot", "--results", str(tmp_path / "res"), "--gt", str(js))
    one_line_error(out, f"{js}: sequence 'S': width must be an integer >= 0, got 'abc'")
