from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tosd_track.results import find_result_file, read_otb_result, write_otb_result
from tosd_track.results.otb import read_times

from .conftest import run_cli, write_otb_sequence


def test_otb_result_round_trip_and_times(tmp_path: Path) -> None:
    boxes = np.array([[1.5, -2.25, 10, 20], [3, 4, 5, 6]])
    path = write_otb_result(tmp_path / "Trk", "Seq", boxes, times=[0.01, 0.02])
    np.testing.assert_allclose(read_otb_result(path), boxes)
    np.testing.assert_allclose(
        read_times(tmp_path / "Trk" / "times" / "Seq_time.txt"), [0.01, 0.02]
    )
    assert not list((tmp_path / "Trk").glob(".*tmp"))  # atomic writes leave no temp file


@pytest.mark.parametrize(
    ("file", "key"),
    [
        ("jogging_1.txt", "Jogging-1"),
        ("human4-2.txt", "Human4-2"),
        ("Skating2-1.txt", "Skating2-1"),
        ("david.txt", "David"),
    ],
)
def test_result_name_matching(tmp_path: Path, file: str, key: str) -> None:
    (tmp_path / file).write_text("1,2,3,4\n")
    assert find_result_file(tmp_path, key) == tmp_path / file


def test_result_separators_and_bad_line(tmp_path: Path) -> None:
    p = tmp_path / "a.txt"
    p.write_text("1\t2\t3\t4\r\n5 6 7 8\r\n9,10,11,12")
    assert read_otb_result(p).shape == (3, 4)
    p.write_text("1,2,3,4\n1,2,3\n")
    with pytest.raises(ValueError, match=r"a\.txt:2: expected 4 values"):
        read_otb_result(p)


_cli = run_cli


def test_cli_score_otb(tmp_path: Path) -> None:
    data = tmp_path / "data"
    gt = np.array([[10, 10, 20, 20]] * 6, float)
    write_otb_sequence(data, "Seq", gt)
    write_otb_result(tmp_path / "res" / "Perfect", "Seq", gt)
    out = _cli("score", "otb", "--results", str(tmp_path / "res"), "--data", str(data), "--summary")
    assert out.returncode == 0, out.stderr
    assert "| Perfect | 0.9524 | 1.0000 | 1.0000 | 1.0000 | – | 1 | 6 |" in out.stdout


def test_cli_errors_are_one_line(tmp_path: Path) -> None:
    out = _cli("score", "vot", "--results", str(tmp_path), "--data", str(tmp_path))
    assert out.returncode == 2
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert "no list.txt" in out.stderr
    (tmp_path / "res" / "T").mkdir(parents=True)
    write_otb_sequence(tmp_path / "data", "Seq", np.array([[1, 1, 5, 5]] * 3, float))
    (tmp_path / "res" / "T" / "Seq.txt").write_text("1,1,5,5\nbad\n1,1,5,5\n")
    out = _cli("score", "otb", "--results", str(tmp_path / "res"), "--data", str(tmp_path / "data"))
    assert out.returncode == 2 and "Seq.txt:2:" in out.stderr and "Traceback" not in out.stderr
