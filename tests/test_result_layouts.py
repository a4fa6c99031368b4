"""The one-pass result layouts ``score`` and ``pack`` read besides ``<Tracker>/<Seq>.txt``: the
GOT-10k toolkit's ``<Tracker>/<seq>/<seq>_001.txt`` (+ ``<seq>_time.txt``, a column per
repetition) and pytracking's ``<tracker>/<param>_<run>/<seq>.txt`` with its dataset-prefixed
names (``tpl_Crossing``) and ``<seq>_time.txt`` beside the boxes. Small made-up result trees,
scored against the shared OTB ground truth."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tosd_track.commands import cli
from tosd_track.datasets import load_otb_sequence
from tosd_track.errors import ResultFormatError
from tosd_track.results.otb import find_one_pass_result, read_times

SEQS = ("Crossing", "David")


@pytest.fixture
def data(otb_root: Path, tmp_path: Path) -> Path:
    """A dataset folder of two shared OTB sequences (links)."""
    root = tmp_path / "data"
    root.mkdir()
    for s in SEQS:
        (root / s).symlink_to(otb_root / s)
    return root


def _boxes(data: Path, seq: str, shift: float) -> np.ndarray:
    gt = load_otb_sequence(data / seq)[0].boxes
    n = len(gt)
    return np.round(gt + np.c_[np.linspace(0, shift, n), np.zeros(n), np.ones(n), np.ones(n)])


def _times(n: int, seed: int) -> np.ndarray:
    return np.round(np.random.default_rng(seed).uniform(0.01, 0.05, n), 6)


def _write(path: Path, rows: np.ndarray, sep: str = ",", fmt: str = "%.3f") -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = rows.reshape(len(rows), -1)
    path.write_text("".join(sep.join(fmt % v for v in r) + "\n" for r in rows))


def _trees(data: Path, res: Path) -> None:
    """The same boxes and times of each sequence in the three layouts (four trackers)."""
    for i, s in enumerate(SEQS):
        b, t = _boxes(data, s, 15 + 10 * i), _times(len(_boxes(data, s, 0)), i)
        _write(res / "Plain" / f"{s}.txt", b)
        _write(res / "Plain" / "times" / f"{s}_time.txt", t, fmt="%.8f")
        # GOT-10k: repetition 2 differs, the times file holds a column per repetition
        _write(res / "G10k" / s / f"{s}_001.txt", b)
        _write(res / "G10k" / s / f"{s}_002.txt", b + 40)
        _write(res / "G10k" / s / f"{s}_time.txt", np.c_[t, 2 * t], fmt="%.8f")
        # pytracking: ints, tab-separated, times beside; run 001 on pytracking's TPL names
        for run, name in (("dimp50_000", s), ("dimp50_001", f"tpl_{s}")):
            _write(res / "dimp" / run / f"{name}.txt", b, sep="\t", fmt="%d")
            _write(res / "dimp" / run / f"{name}_time.txt", t, fmt="%f")


def _score(res: Path, data: Path, out: Path) -> dict[str, Any]:
    args = ["score", "otb", "--results", str(res), "--data", str(data), "--out", str(out)]
    assert cli.main(args) == 0
    trackers = json.loads((out / "report.json").read_text())["trackers"]
    return {name: t["onepass"] for name, t in trackers.items()}  # report v3: per experiment


def test_score_reads_got10k_and_pytracking_layouts(data: Path, tmp_path: Path) -> None:
    res = tmp_path / "res"
    _trees(data, res)
    got = _score(res, data, tmp_path / "out")
    assert sorted(got) == ["G10k", "Plain", "dimp/dimp50_000", "dimp/dimp50_001"]
    ref = got["Plain"]
    assert ref["sequences_scored"] == 2 and 0.3 < ref["sr"] < 0.95
    for name in ("G10k", "dimp/dimp50_000", "dimp/dimp50_001"):
        for key in ("sr", "pr", "norm_pr", "sr50", "success_curve", "sequences_scored"):
            assert got[name][key] == ref[key], (name, key)
        assert got[name]["fps"] == pytest.approx(ref["fps"], rel=1e-6), name


def test_got10k_times_are_the_first_repetition_column(data: Path, tmp_path: Path) -> None:
    res = tmp_path / "res"
    _trees(data, res)
    files = find_one_pass_result(res / "G10k", "crossing")
    assert files is not None and files.layout == "got10k"
    assert files.boxes == res / "G10k" / "Crossing" / "Crossing_001.txt"
    times_file = files.times()
    assert times_file is not None
    t = read_times(times_file, files.time_column)
    assert t is not None
    np.testing.assert_allclose(t, _times(len(t), 0))
    with pytest.raises(ResultFormatError, match=r"Crossing_time.txt:1: 2 comma-separated times"):
        read_times(times_file, 2)


def test_one_sequence_in_two_layouts_is_refused(data: Path, tmp_path: Path) -> None:
    res = tmp_path / "res"
    _trees(data, res)
    (res / "Plain" / "Crossing").mkdir()
    (res / "Plain" / "Crossing" / "Crossing_001.txt").write_text(
        (res / "Plain" / "Crossing.txt").read_text()
    )
    (res / "dimp" / "dimp50_001" / "David.txt").write_text("1,2,3,4\n")  # and tpl_David.txt
    with pytest.raises(ResultFormatError, match="both hold results for sequence 'Crossing'"):
        find_one_pass_result(res / "Plain", "Crossing")
    got = _score(res, data, tmp_path / "out")
    assert set(got["Plain"]["not_scored"]) == {"Crossing"}
    why = got["dimp/dimp50_001"]["not_scored"]["David"]
    assert "David.txt and " in why and "tpl_David.txt both hold results" in why


def test_pack_reads_every_layout_the_same(data: Path, tmp_path: Path) -> None:
    """``pack`` reads results with ``score``'s readers: the same archive from each layout."""
    res = tmp_path / "res"
    _trees(data, res)
    archives = {}
    for name, folder in (
        ("plain", res / "Plain"),
        ("got10k", res / "G10k"),
        ("pytracking", res / "dimp" / "dimp50_000"),
    ):
        out = tmp_path / f"{name}.zip"
        assert cli.main(["pack", "got10k", str(folder), str(out)]) == 0
        archives[name] = out.read_bytes()
    assert archives["got10k"] == archives["plain"] == archives["pytracking"]
    members = zipfile.ZipFile(tmp_path / "plain.zip").namelist()
    assert sorted(members) == sorted(f"{s}/{s}_{k}.txt" for s in SEQS for k in ("001", "time"))
