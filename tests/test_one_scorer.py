"""One one-pass scorer: on boxes with NaN and zero-size rows, every figure ``track``, ``demo``
and the SRE and ablation scripts print equals ``tosd-track score otb``'s on the same files.

The tracker of each is replaced by a replay of a made-up result (NaN rows, zero widths and
heights), so the figures depend on the scorer alone."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from tosd_track.commands import cli
from tosd_track.datasets import load_otb_sequence
from tosd_track.results import read_otb_result
from tosd_track.results.otb import otb_result_text
from tosd_track.tracker.tosd_tracker import TrackResult

from .conftest import REPO


class Replay:
    """A tracker that answers the boxes of :attr:`boxes` (row ``i`` on frame ``i``)."""

    boxes: np.ndarray = np.zeros((0, 4))

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.i = 0

    def init(self, frame: np.ndarray, box: Any) -> None:
        self.i = 0

    def update(self, frame: np.ndarray) -> TrackResult:
        self.i += 1
        b = tuple(float(v) for v in self.boxes[self.i])
        return TrackResult(b, 0.5, False, b)  # type: ignore[arg-type]


def _bad_rows(gt: np.ndarray) -> np.ndarray:
    """The ground truth shifted by a few pixels, with 30 NaN rows and zero-size rows."""
    n = len(gt)
    p = gt + np.c_[np.linspace(0, 12, n), np.linspace(0, -6, n), np.ones(n), -np.ones(n)]
    p = np.round(p, 2)
    p[n // 3 : n // 3 + 30] = np.nan
    p[n // 3 + 40 : n // 3 + 45, 2] = 0.0
    p[n // 3 + 50 : n // 3 + 52, 3] = 0.0
    return p


def _score_otb(results: Path, data: Path, out: Path) -> dict[str, Any]:
    """``tosd-track score otb`` on the folder; its report's figures per tracker."""
    assert (
        cli.main(
            ["score", "otb", "--results", str(results), "--data", str(data), "--out", str(out)]
        )
        == 0
    )
    trackers = json.loads((out / "report.json").read_text())["trackers"]
    return {name: t["onepass"] for name, t in trackers.items()}  # report v3: per experiment


@pytest.fixture
def crossing(otb_root: Path, tmp_path: Path) -> Iterator[tuple[Path, dict[str, Any]]]:
    """A result tree ``res/Mine/Crossing.txt`` with bad rows, Replay answering it, and
    ``score otb``'s figures for it (on a dataset folder holding Crossing alone)."""
    data = tmp_path / "data"
    data.mkdir()
    (data / "Crossing").symlink_to(otb_root / "Crossing")
    gt = load_otb_sequence(otb_root / "Crossing")[0].boxes
    p = _bad_rows(gt)
    (tmp_path / "res" / "Mine").mkdir(parents=True)
    (tmp_path / "res" / "Mine" / "Crossing.txt").write_text(otb_result_text(p))
    Replay.boxes = read_otb_result(tmp_path / "res" / "Mine" / "Crossing.txt")
    assert np.isnan(Replay.boxes).any() and (Replay.boxes[:, 2:] == 0).any()
    yield data, _score_otb(tmp_path / "res", data, tmp_path / "score")["Mine"]


def _figures(text: str) -> list[float]:
    return [float(v) for v in re.findall(r"\b\d\.\d{3}\b", text)]


def test_track_prints_what_score_gives(
    crossing: tuple[Path, dict[str, Any]],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    data, ref = crossing
    monkeypatch.setattr("tosd_track.commands.track.Tracker", Replay)
    out = tmp_path / "track"
    assert (
        cli.main(["track", str(data / "Crossing"), "--out", str(out), "--no-video", "--quiet"]) == 0
    )
    line = next(x for x in capsys.readouterr().out.splitlines() if "ground truth" in x)
    assert (
        line == f"against the ground truth: SR {ref['sr']:.3f} (success AUC), PR@20 {ref['pr']:.3f}"
    )
    # the OTB result track wrote scores the same
    (tmp_path / "again" / "Replayed").mkdir(parents=True)
    (tmp_path / "again" / "Replayed" / "Crossing.txt").write_bytes(
        (out / "Crossing.txt").read_bytes()
    )
    again = _score_otb(tmp_path / "again", data, tmp_path / "score2")["Replayed"]
    assert (again["sr"], again["pr"]) == (ref["sr"], ref["pr"])


def test_demo_prints_what_score_gives(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from tosd_track.commands.demo import demo_sequence

    frames, gt = demo_sequence()
    (tmp_path / "boxes.txt").write_text(otb_result_text(_bad_rows(gt)))
    Replay.boxes = read_otb_result(tmp_path / "boxes.txt")  # as score will read them
    monkeypatch.setattr("tosd_track.commands.demo.Tracker", Replay)
    assert cli.main(["demo", "--out", str(tmp_path / "demo")]) == 0
    printed = re.search(r"success AUC (\d\.\d{3})", capsys.readouterr().out)
    assert printed is not None
    # the demo scene as an OTB sequence folder, and the replayed boxes as its result
    seq = tmp_path / "data" / "Demo"
    (seq / "img").mkdir(parents=True)
    for i, f in enumerate(frames):
        cv2.imwrite(str(seq / "img" / f"{i + 1:04d}.png"), f)
    (seq / "groundtruth_rect.txt").write_text(otb_result_text(gt))
    (tmp_path / "res" / "Mine").mkdir(parents=True)
    (tmp_path / "res" / "Mine" / "Demo.txt").write_text(otb_result_text(Replay.boxes))
    ref = _score_otb(tmp_path / "res", tmp_path / "data", tmp_path / "score")["Mine"]
    assert printed.group(1) == f"{ref['sr']:.3f}"


#: runs a script in a fresh process with its tracker replaced by :class:`Replay`; in a fresh
#: process because the scripts fork worker pools, which a threaded pytest process must not
_RUN_SCRIPT = """
import importlib.util, sys
from tests.test_one_scorer import Replay
from tosd_track.results import read_otb_result
name, attr, boxes, *argv = sys.argv[1:]
Replay.boxes = read_otb_result(boxes)
path = f"scripts/{name}.py"
spec = importlib.util.spec_from_file_location(name, path)
mod = importlib.util.module_from_spec(spec)
sys.modules[name] = mod  # the pool pickles the script's functions by module name
spec.loader.exec_module(mod)
setattr(mod, attr, Replay)
sys.argv = [path, *argv]
mod.main()
"""


def _script(name: str, attr: str, boxes: Path, *args: str) -> str:
    """The script's output, its tracker (``attr``) replaced by a replay of ``boxes``."""
    proc = subprocess.run(
        [sys.executable, "-c", _RUN_SCRIPT, name, attr, str(boxes), *args],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=REPO,
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_sre_script_prints_what_score_gives(
    crossing: tuple[Path, dict[str, Any]], tmp_path: Path
) -> None:
    data, ref = crossing
    boxes = tmp_path / "res" / "Mine" / "Crossing.txt"
    args = ["--perturbations", "2", "--workers", "1", "--trackers", "tosd:fusion"]
    out = _script("bench_robustness", "make_tracker", boxes, str(data), *args)
    row = next(x for x in out.splitlines() if x.startswith("| tosd:fusion |"))
    # OPE SR, PR; SRE SR and PR (means); SRE SR min-max: every start replays the same boxes
    sr, pr = round(ref["sr"], 3), round(ref["pr"], 3)
    assert _figures(row) == [sr, pr, sr, pr, sr, sr]
    seq_row = next(x for x in out.splitlines() if x.startswith("| Crossing |"))
    assert _figures(seq_row) == [sr]


def test_ablation_script_prints_what_score_gives(
    crossing: tuple[Path, dict[str, Any]], tmp_path: Path
) -> None:
    data, ref = crossing
    boxes = tmp_path / "res" / "Mine" / "Crossing.txt"
    args = ["--workers", "1", "--variants", "default"]
    out = _script("bench_ablation", "Tracker", boxes, str(data), *args)
    row = next(x for x in out.splitlines() if x.startswith("| default |"))
    sr, pr = round(ref["sr"], 3), round(ref["pr"], 3)
    # Crossing is in one half: its cell and the "all" cell, then the CPU time per frame
    cells = [c.strip() for c in row.strip("|").split("|")][1:4]
    assert sorted(cells) == sorted(["-", f"{sr:.3f} / {pr:.3f}", f"{sr:.3f} / {pr:.3f}"])
