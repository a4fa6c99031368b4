"""``examples/my_tracker``, installed as a user would install a plugin, runs through ``bench`` by
its entry point's name and as ``py:`` names, with the same result files from 1 worker,
2 workers and a Ray instance (issue 25)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from .conftest import EXE, REPO, write_otb_sequence

#: the entry point, the installed module by its py: name, and a copy of it found only in the
#: folder bench starts in (as the workers and the Ray node find it: the task carries that folder)
TRACKERS = ("my:template", "py:my_tracker:make", "py:mine:make")


def _dataset(root: Path) -> Path:
    """Two sequences of a textured square moving over a noisy background (OTB layout)."""
    import cv2

    rng = np.random.default_rng(7)
    patch = rng.integers(0, 256, (14, 18, 3), dtype=np.uint8)
    for name, step in (("Left", (-2, 1)), ("Right", (3, 2))):
        boxes = np.array([[40 + step[0] * i, 30 + step[1] * i, 18, 14] for i in range(12)], float)
        seq = write_otb_sequence(root, name, boxes)
        for i, b in enumerate(boxes):
            img = rng.integers(0, 60, (96, 128, 3), dtype=np.uint8)
            x, y = int(b[0]), int(b[1])
            img[y : y + 14, x : x + 18] = patch
            cv2.imwrite(str(seq / "img" / f"{i + 1:04d}.jpg"), img)
    return root


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The example package pip-installed (offline, no dependencies) into a target folder."""
    tmp = tmp_path_factory.mktemp("plugin")
    src = tmp / "src"
    shutil.copytree(
        REPO / "examples/my_tracker", src, ignore=shutil.ignore_patterns("build", "*.egg-info")
    )
    target = tmp / "site"
    pip = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "-q",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "--target",
            str(target),
            str(src),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert pip.returncode == 0, pip.stderr
    assert (target / "my_tracker" / "__init__.py").is_file()
    return target


def _bench(site: Path, data: Path, out: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(site), "RAY_USAGE_STATS_ENABLED": "0"}
    args = ["bench", "otb", str(data), "--trackers", *TRACKERS, "--out", str(out), "--summary"]
    return subprocess.run(
        [*EXE, *args, *extra], capture_output=True, text=True, env=env, cwd=out.parent, timeout=600
    )


def _results(out: Path) -> dict[str, bytes]:
    found = {
        p.relative_to(out / "results").as_posix(): p.read_bytes()
        for p in sorted((out / "results").glob("*/*.txt"))
    }
    assert sorted(found) == [
        f"{t.replace(':', '-')}/{s}.txt" for t in sorted(TRACKERS) for s in ("Left", "Right")
    ], found
    return found


@pytest.mark.slow
def test_the_example_plugin_gives_the_same_results_on_every_executor(
    installed: Path, tmp_path: Path
) -> None:
    pytest.importorskip("ray")
    data = _dataset(tmp_path / "ds")
    shutil.copy(installed / "my_tracker/__init__.py", tmp_path / "mine.py")
    one = _bench(installed, data, tmp_path / "one", "--workers", "1")
    assert one.returncode == 0, one.stderr
    assert all(t in one.stdout for t in TRACKERS), one.stdout
    first = _results(tmp_path / "one")
    # the entry point and the py: name are the same code: the same boxes
    for s in ("Left", "Right"):
        assert first[f"my-template/{s}.txt"] == first[f"py-my_tracker-make/{s}.txt"]
        assert first[f"my-template/{s}.txt"] == first[f"py-mine-make/{s}.txt"]
    left = np.loadtxt(tmp_path / "one/results/my-template/Left.txt", delimiter=",")
    assert np.abs(left[:, 0] - (40 - 2 * np.arange(12))).max() <= 1  # it follows the square
    for name, extra in (("two", ("--workers", "2")), ("ray", ("--executor", "ray", "--ray-address", "local"))):  # fmt: skip
        run = _bench(installed, data, tmp_path / name, *extra)
        assert run.returncode == 0, (name, run.stderr)
        assert _results(tmp_path / name) == first, name


def test_help_names_the_installed_plugin(installed: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(installed), "COLUMNS": "500"}
    out = subprocess.run(
        [*EXE, "bench", "--help"], capture_output=True, text=True, env=env, timeout=120
    )
    assert out.returncode == 0 and "installed: my:template" in out.stdout, out.stderr
