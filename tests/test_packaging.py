"""The wheel installs beside PyPI's unrelated ``trackers`` (Roboflow's) without touching it.

The repository keeps the peer adapters in the top-level folder ``trackers/``; pyproject.toml's
``package-dir`` installs them as ``tosd_track.peers``, so the wheel has no top-level ``trackers``.
The test builds the wheel from a copy of the tree (no network, no build isolation), installs it
with ``--no-deps`` into a fresh virtual environment beside a distribution that owns ``trackers/``,
and asks that environment's interpreter which files each name imports from. Two such
distributions: a stand-in wheel made here (always; its ``trackers`` has a marker), and PyPI's
``trackers`` itself (when the package index answers; skipped otherwise). Roboflow's ``trackers``
is installed without its dependencies (supervision, opencv-python: the latter would replace our
contrib OpenCV), so importing it stops at the first missing one; where its files are is checked
without importing.

The fresh environment has neither our package nor ``trackers``; it reaches the other
dependencies (numpy, cv2, torch) through a ``.pth`` file naming this interpreter's
site-packages, whose own ``.pth`` files (among them our editable install's) are not run.
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
import shutil
import site
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import cv2
import numpy as np
import pytest

from .conftest import write_otb_sequence

REPO = Path(__file__).resolve().parents[1]
ROBOFLOW = "trackers==2.6.1"
MARKER = "stand-in for PyPI's trackers"
# folder in the repository -> package in the wheel
LAYOUT = {"tosd_track": "tosd_track", "trackers": "tosd_track/peers"}

ENV = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
ENV["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"

PROBE = r"""
import importlib.metadata as md, importlib.util, json, sysconfig
out = {"purelib": sysconfig.get_paths()["purelib"]}
out["trackers_origin"] = importlib.util.find_spec("trackers").origin
try:
    import trackers
    out["trackers_marker"] = getattr(trackers, "MARKER", None)
    out["trackers_has_sort"] = hasattr(trackers, "SORTTracker")
except ModuleNotFoundError as exc:  # a dependency of Roboflow's package (installed --no-deps)
    out["trackers_missing"] = exc.name
import tosd_track, tosd_track.peers
from tosd_track.registry import known_trackers, make_tracker
out["tosd_track_file"] = tosd_track.__file__
out["peers_file"] = tosd_track.peers.__file__
out["cv_names"] = [n for n in known_trackers() if n.startswith("cv:")]
out["csrt_module"] = type(make_tracker("cv:CSRT")).__module__
# every module of the installed package imports (what each needs is declared:
# tests/test_dependencies.py checks the imports against pyproject.toml)
import importlib, pkgutil
out["modules"] = sorted(
    m.name
    for m in pkgutil.walk_packages(tosd_track.__path__, "tosd_track.")
    if importlib.import_module(m.name)
)
for dist in ("tosd-track", "trackers"):
    d = md.distribution(dist)
    out[dist] = {"at": str(d.locate_file("")), "files": [str(f) for f in d.files or ()]}
print(json.dumps(out))
"""


def _run(*cmd: str | Path, timeout: int = 120, **kw: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(c) for c in cmd], capture_output=True, text=True, timeout=timeout, env=ENV, **kw
    )


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Our wheel, built from a copy of the tree (the build writes build/ and *.egg-info)."""
    src = tmp_path_factory.mktemp("src")
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(REPO / name, src / name)
    for folder in LAYOUT:
        shutil.copytree(REPO / folder, src / folder, ignore=shutil.ignore_patterns("__pycache__"))
    out = tmp_path_factory.mktemp("wheel")
    build = _run(
        sys.executable,
        "-m",
        "pip",
        "wheel",
        "-q",
        "--no-deps",
        "--no-build-isolation",
        "--no-index",
        "-w",
        out,
        src,
        cwd=src,
    )
    assert build.returncode == 0, build.stdout + build.stderr
    (whl,) = out.glob("tosd_track-*.whl")
    return whl


def _stand_in_wheel(folder: Path) -> Path:
    """A minimal wheel named ``trackers`` that owns ``trackers/__init__.py``, with a marker."""
    info = "trackers-0.0.1.dist-info"
    files = {
        "trackers/__init__.py": f"MARKER = {MARKER!r}\n",
        f"{info}/METADATA": "Metadata-Version: 2.1\nName: trackers\nVersion: 0.0.1\n",
        f"{info}/WHEEL": (
            "Wheel-Version: 1.0\nGenerator: tests\nRoot-Is-Purelib: true\nTag: py3-none-any\n"
        ),
    }
    record = ""
    for path, text in files.items():
        digest = base64.urlsafe_b64encode(hashlib.sha256(text.encode()).digest()).rstrip(b"=")
        record += f"{path},sha256={digest.decode()},{len(text.encode())}\n"
    files[f"{info}/RECORD"] = record + f"{info}/RECORD,,\n"
    whl = folder / "trackers-0.0.1-py3-none-any.whl"
    with zipfile.ZipFile(whl, "w") as z:
        for path, text in files.items():
            z.writestr(path, text)
    return whl


def _roboflow_wheel(folder: Path) -> Path:
    got = _run(sys.executable, "-m", "pip", "download", "-q", "--no-deps", "-d", folder, ROBOFLOW)
    if got.returncode != 0:
        pytest.skip(f"cannot download {ROBOFLOW}: {got.stderr.strip().splitlines()[-1:]}")
    (whl,) = folder.glob("trackers-*.whl")
    meta = zipfile.ZipFile(whl).read("trackers-2.6.1.dist-info/METADATA").decode()
    assert "Roboflow" in meta  # the package the issue is about
    return whl


def test_wheel_has_no_top_level_trackers(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    assert not [n for n in names if n.split("/")[0] == "trackers"]
    assert {n.split("/")[0] for n in names if ".dist-info/" not in n} == {"tosd_track"}
    (top_level,) = [n for n in names if n.endswith(".dist-info/top_level.txt")]
    assert zipfile.ZipFile(wheel).read(top_level).decode().split() == ["tosd_track"]
    # pyproject.toml lists the packages by hand: every module of the tree must be in the wheel
    modules = {
        f"{LAYOUT[folder]}/{p.relative_to(REPO / folder).as_posix()}"
        for folder in LAYOUT
        for p in (REPO / folder).rglob("*.py")
        if "__pycache__" not in p.parts
    }
    missing = sorted(modules - set(names))
    assert not missing, f"add their packages to [tool.setuptools] packages: {missing}"
    assert "tosd_track/peers/opencv.py" in names
    # the page of `serve` is served from the package (package-data)
    static = REPO / "tosd_track/commands/serve/static"
    pages = {f"tosd_track/commands/serve/static/{p.name}" for p in static.iterdir()}
    assert pages and pages <= set(names), sorted(pages - set(names))


@pytest.mark.slow
@pytest.mark.parametrize("other", ["stand-in", "pypi"])
def test_installs_beside_pypi_trackers(wheel: Path, other: str, tmp_path: Path) -> None:
    theirs = (_stand_in_wheel if other == "stand-in" else _roboflow_wheel)(tmp_path)
    env = tmp_path / "env"
    made = _run(sys.executable, "-m", "venv", "--without-pip", env)
    assert made.returncode == 0, made.stderr
    py = env / "bin/python"
    purelib = Path(
        _run(py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])").stdout.strip()
    )
    pip = [sys.executable, "-m", "pip", "--python", py]
    # theirs first, then ours: the order in which a top-level trackers/ of ours would overwrite it
    for whl in (theirs, wheel):
        inst = _run(*pip, "install", "-q", "--no-deps", "--no-index", whl)
        assert inst.returncode == 0, inst.stdout + inst.stderr
    ours = {sysconfig.get_paths()["purelib"], *site.getsitepackages()}
    (purelib / "_dev_dependencies.pth").write_text("\n".join(sorted(ours)) + "\n")

    probe = _run(py, "-c", PROBE, cwd=tmp_path)
    assert probe.returncode == 0, probe.stderr
    got = json.loads(probe.stdout)
    assert Path(got["purelib"]) == purelib
    # `trackers` is theirs: its file belongs to their distribution, none of ours is named so
    assert Path(got["trackers_origin"]) == purelib / "trackers/__init__.py"
    assert "trackers/__init__.py" in got["trackers"]["files"]
    assert not [f for f in got["tosd-track"]["files"] if f.split("/")[0] == "trackers"]
    assert not set(got["tosd-track"]["files"]) & set(got["trackers"]["files"])
    if other == "stand-in":
        assert got["trackers_marker"] == MARKER
    else:  # Roboflow's code ran until a dependency of its own that --no-deps left out
        assert got.get("trackers_has_sort") or got["trackers_missing"] not in (None, "trackers")
    # ours comes from the wheel in this environment, not from the checkout
    assert Path(got["tosd-track"]["at"]) == purelib
    assert Path(got["tosd_track_file"]) == purelib / "tosd_track/__init__.py"
    assert Path(got["peers_file"]) == purelib / "tosd_track/peers/__init__.py"
    assert "cv:CSRT" in got["cv_names"] and got["csrt_module"] == "tosd_track.peers.opencv"
    files = {
        ".".join((LAYOUT[folder], *p.relative_to(REPO / folder).with_suffix("").parts))
        .replace("/", ".")
        .removesuffix(".__init__")
        for folder in LAYOUT
        for p in (REPO / folder).rglob("*.py")
        if "__pycache__" not in p.parts
    }
    assert set(got["modules"]) == files - {"tosd_track"}

    # the installed command still resolves `cv:` names to our adapters
    frames, boxes = _frames()
    seq = write_otb_sequence(tmp_path / "otb", "Square", boxes)
    for i, f in enumerate(frames):
        cv2.imwrite(str(seq / "img" / f"{i + 1:04d}.jpg"), f)
    out = tmp_path / "bench"
    bench = _run(
        env / "bin/tosd-track",
        "bench",
        "otb",
        tmp_path / "otb",
        "--trackers",
        "cv:CSRT",
        "--out",
        out,
        "--workers",
        "1",
        cwd=tmp_path,
    )
    assert bench.returncode == 0, bench.stderr
    report = json.loads((out / "report.json").read_text())
    assert report["trackers"]["cv:CSRT"]["onepass"]["sequences_scored"] == 1

    # removing ours leaves theirs whole
    gone = _run(*pip, "uninstall", "-q", "-y", "tosd-track")
    assert gone.returncode == 0, gone.stdout + gone.stderr
    assert (purelib / "trackers/__init__.py").is_file() and not (purelib / "tosd_track").exists()


def _frames(n: int = 8) -> tuple[list[np.ndarray], np.ndarray]:
    rng = np.random.default_rng(0)
    frames, boxes = [], []
    for i in range(n):
        img = rng.integers(0, 40, (72, 96, 3), dtype=np.uint8)
        x = 10 + 3 * i
        img[20:36, x : x + 16] = (30, 30, 220)
        frames.append(img)
        boxes.append((x, 20, 16, 16))
    return frames, np.array(boxes, float)
