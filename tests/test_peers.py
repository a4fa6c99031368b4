"""Every tracker by name (issue 25): OpenCV's learned peers and their model files, a user's
``py:`` tracker and ``tosd_track.trackers`` entry points, in the library, ``track`` and ``bench``."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from tosd_track.commands.bench import BenchConfig, run_benchmark
from tosd_track.errors import BoxError, ConfigError
from tosd_track.registry import known_trackers, make_tracker, validate_tracker_name

from .conftest import EXE, SHARED, write_otb_sequence
from .deadlines import STOP_BOUND_S, interrupt_mid_run, wait_for

NANO = SHARED / "models" / "nanotrack-v2"

#: a user's module: factories whose trackers answer in each accepted way, and broken ones
PLUGIN = '''
import math, os, time
from types import SimpleNamespace

class Moving:
    """Moves the box one pixel right per frame; ``kind`` says how update answers."""

    def __init__(self, kind):
        self.kind = kind

    def init(self, frame, box):
        self.box, self.n = list(box), 0

    def update(self, frame):
        self.n += 1
        self.box[0] += 1
        box = tuple(self.box)
        if self.kind == "box":
            return box
        if self.kind == "opencv":
            return (self.n != 2, box)  # lost on the second update
        if self.kind == "result":
            return SimpleNamespace(box=box, score=0.25, lost=self.n == 3, mask=None)
        if self.kind == "nan":
            return (math.nan, 1.0, 5.0, 5.0)
        if self.kind == "negative":
            return (1.0, 1.0, -5.0, 5.0)
        if self.kind == "three":
            return (1.0, 1.0, 5.0)
        if self.kind == "hang":
            open(os.path.join(os.environ["HANG_MARK"], str(os.getpid())), "w").close()
            while True:
                time.sleep(0.05)

def box(): return Moving("box")
def opencv(): return Moving("opencv")
def result(): return Moving("result")
def nan(): return Moving("nan")
def negative(): return Moving("negative")
def three(): return Moving("three")
def hang(): return Moving("hang")
def no_init(): return SimpleNamespace(update=lambda frame: (0, 0, 1, 1))
'''


@pytest.fixture(scope="module")
def plugins(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder holding the module ``tplug`` (above), ``tbroken`` (raises on import) and a
    package's metadata declaring entry points (``acme:fast``, a clashing ``cv:Fast``, and
    ``acme:broken``, whose module raises on load)."""
    d = tmp_path_factory.mktemp("plugins")
    (d / "tplug.py").write_text(PLUGIN)
    (d / "tbroken.py").write_text("raise RuntimeError('the plugin is broken')\n")
    meta = d / "acme-0.1.dist-info"
    meta.mkdir()
    (meta / "METADATA").write_text("Metadata-Version: 2.1\nName: acme\nVersion: 0.1\n")
    (meta / "entry_points.txt").write_text(
        "[tosd_track.trackers]\nacme:fast = tplug:box\ncv:Fast = tplug:box\n"
        "acme:broken = tbroken:make\n"
    )
    return d


def _frames(n: int = 5) -> list[np.ndarray]:
    return [np.full((48, 64, 3), 10 * i, np.uint8) for i in range(n)]


def _run(name: str, folder: Path, n: int = 4) -> list:
    t = make_tracker(name, paths=[str(folder)])
    frames = _frames(n + 1)
    t.init(frames[0], (10.0, 10.0, 8.0, 6.0))
    return [t.update(f) for f in frames[1:]]


def test_update_may_answer_a_box_ok_and_box_or_a_result(plugins: Path) -> None:
    boxes = _run("py:tplug:box", plugins)
    assert [r.box for r in boxes] == [(11.0 + i, 10.0, 8.0, 6.0) for i in range(4)]
    assert all(r.score == 1.0 and not r.lost for r in boxes)
    # OpenCV's (ok, box): not ok is lost, score 0, and the last good box is kept
    cv = _run("py:tplug:opencv", plugins)
    assert [r.lost for r in cv] == [False, True, False, False]
    assert cv[1].box == cv[0].box == (11.0, 10.0, 8.0, 6.0) and cv[1].score == 0.0
    res = _run("py:tplug:result", plugins)
    assert [r.score for r in res] == [0.25] * 4 and [r.lost for r in res] == [0, 0, 1, 0]


@pytest.mark.parametrize(
    ("factory", "problem"),
    [("nan", "not finite"), ("negative", "width or height <= 0"), ("three", "expected a box")],
)
def test_a_malformed_box_is_one_line_naming_the_tracker_and_frame(
    plugins: Path, factory: str, problem: str
) -> None:
    with pytest.raises(BoxError) as err:
        _run(f"py:tplug:{factory}", plugins)
    msg = str(err.value)
    assert f"'py:tplug:{factory}', frame 1" in msg and problem in msg and "\n" not in msg


@pytest.mark.parametrize(
    ("name", "problem"),
    [
        ("py:tbroken:make", "RuntimeError: the plugin is broken"),
        ("py:not_a_module_here:make", "ModuleNotFoundError"),
        ("py:tplug:missing", "AttributeError"),
        ("py:tplug:no_init", "has no init() method"),
        ("py:tplug", "expected py:package.module:factory"),
        ("acme:broken", "entry point tbroken:make failed to load (RuntimeError"),
    ],
)
def test_a_plugin_that_cannot_be_made_is_one_line(
    plugins: Path, monkeypatch: pytest.MonkeyPatch, name: str, problem: str
) -> None:
    monkeypatch.syspath_prepend(str(plugins))
    with pytest.raises(ConfigError) as err:
        make_tracker(name, paths=[str(plugins)])
    msg = str(err.value)
    assert repr(name) in msg and problem in msg and "\n" not in msg, msg


def test_entry_points_are_known_by_name_and_a_clash_is_refused(
    plugins: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.syspath_prepend(str(plugins))
    names = known_trackers()
    assert "acme:fast" in names and "acme:broken" in names and "cv:Fast" not in names
    assert {"cv:Nano", "cv:Vit", "cv:DaSiamRPN", "cv:CSRT", "tosd:fusion"} <= set(names)
    assert validate_tracker_name("acme:fast") == "acme:fast"
    assert _run("acme:fast", plugins)[0].box == (11.0, 10.0, 8.0, 6.0)
    with pytest.raises(ConfigError, match=r"'cv:Fast' .*\(package acme\) clashes .*'cv:'"):
        validate_tracker_name("cv:Fast")


def test_help_lists_entry_points_without_importing_them(plugins: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(plugins), "COLUMNS": "500"}
    out = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "tosd_track.commands.cli", "bench", "--help"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert "installed: acme:broken, acme:fast" in out.stdout and "cv:Nano" in out.stdout
    imported = {line.split("|")[-1].strip() for line in out.stderr.splitlines() if "|" in line}
    heavy = {"tplug", "tbroken", "cv2", "numpy", "tosd_track.peers", "importlib.metadata"}
    assert not heavy & imported, heavy & imported


def test_bench_records_bad_plugins_as_failed_and_the_others_go_on(
    plugins: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    boxes = np.array([[10 + i, 8, 8, 6] for i in range(6)], float)
    write_otb_sequence(tmp_path / "ds", "Mini", boxes)
    monkeypatch.chdir(plugins)  # a py: module is found in the current folder
    good, bad = "py:tplug:box", ("py:tplug:nan", "py:tbroken:make", "py:tplug:no_init")
    out = tmp_path / "b"
    cfg = BenchConfig("otb", tmp_path / "ds", (good, *bad), out, workers=1)
    report = run_benchmark(cfg, log=lambda line: None)
    assert (out / "results/py-tplug-box/Mini.txt").is_file()
    for name in bad:
        folder = name.replace(":", "-")
        assert not (out / "results" / folder / "Mini.txt").exists(), name
        assert (out / "logs" / folder / "Mini.log").is_file(), name
    text = json.dumps(report)
    assert "not finite" in text and "the plugin is broken" in text and "no init()" in text


def _main_error(args: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """``tosd-track ARGS`` in this process: exit 2 and the one line it printed."""
    from tosd_track.commands.cli import main

    capsys.readouterr()
    assert main(args) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


def test_track_takes_any_registry_name(
    plugins: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from tosd_track.commands.cli import main

    boxes = np.array([[10 + i, 8, 8, 6] for i in range(4)], float)
    seq = write_otb_sequence(tmp_path / "ds", "Mini", boxes)
    monkeypatch.chdir(plugins)  # a py: module is found in the current folder
    o = tmp_path / "o"
    assert main(["track", str(seq), "--tracker", "py:tplug:box", "--out", str(o), "--no-video", "--quiet"]) == 0  # fmt: skip
    assert (o / "Mini.txt").read_text().splitlines()[1] == "11.0000,8.0000,8.0000,6.0000"
    bad = ["track", str(seq), "--tracker", "py:tbroken:make", "--out", str(tmp_path / "x")]
    assert "the plugin is broken" in _main_error(bad, capsys) and not (tmp_path / "x").exists()
    both = ["track", str(seq), "--tracker", "cv:KCF", "--config", "color"]
    assert "not both" in _main_error(both, capsys)


# -- OpenCV's learned peers ------------------------------------------------------------------


def _no_user_models(monkeypatch: pytest.MonkeyPatch, home: Path) -> None:
    monkeypatch.delenv("TOSD_TRACK_MODELS", raising=False)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(home))


@pytest.mark.parametrize(
    ("name", "files"),
    [
        ("cv:Nano", "nanotrack_backbone_sim.onnx and nanotrack_head_sim.onnx"),
        ("cv:Vit", "vitTracker.onnx or object_tracking_vittrack_2023sep.onnx"),
        ("cv:DaSiamRPN", "dasiamrpn_model.onnx and dasiamrpn_kernel_r1.onnx and "),
    ],
)
def test_missing_model_files_are_one_line_saying_what_where_and_how_to_get_them(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, name: str, files: str
) -> None:
    _no_user_models(monkeypatch, tmp_path / "cfg")
    with pytest.raises(ConfigError) as err:
        validate_tracker_name(name)
    msg = str(err.value)
    assert msg.startswith(f"{name} needs {files}") and "no --models, no $TOSD_TRACK_MODELS" in msg
    assert str(tmp_path / "cfg/tosd-track/config.toml") in msg
    assert "https://" in msg or "samples/dnn" in msg
    with pytest.raises(ConfigError, match=rf"is not in {tmp_path} \(from --models\); download"):
        validate_tracker_name(name, tmp_path)


def test_the_model_folder_comes_from_models_then_the_variable_then_the_config_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from tosd_track.peers.learned import find_models, models_folder

    _no_user_models(monkeypatch, tmp_path / "cfg")
    for d in ("flag", "env", "cfg/tosd-track/from-config"):
        (tmp_path / d).mkdir(parents=True, exist_ok=True)
        (tmp_path / d / "vitTracker.onnx").write_bytes(b"")
    cfg = tmp_path / "cfg/tosd-track/config.toml"
    cfg.write_text('models = "from-config"\n')  # relative to the file's folder
    assert find_models("Vit")["net"] == tmp_path / "cfg/tosd-track/from-config/vitTracker.onnx"
    assert models_folder()[1] == str(cfg)
    monkeypatch.setenv("TOSD_TRACK_MODELS", str(tmp_path / "env"))
    assert find_models("Vit")["net"] == tmp_path / "env/vitTracker.onnx"
    assert find_models("Vit", tmp_path / "flag")["net"] == tmp_path / "flag/vitTracker.onnx"
    monkeypatch.delenv("TOSD_TRACK_MODELS")
    cfg.write_text("models = [1\n")
    with pytest.raises(ConfigError, match=rf"^{cfg}: "):
        find_models("Vit")
    cfg.write_text('modles = "x"\n')
    with pytest.raises(ConfigError, match="unknown keys: modles"):
        find_models("Vit")


@pytest.mark.parametrize("name", ["Nano", "Vit", "DaSiamRPN"])
def test_a_model_file_that_is_not_onnx_is_one_line(tmp_path: Path, name: str) -> None:
    from tosd_track.peers.learned import _SPECS

    for _, names in _SPECS[name].files:
        (tmp_path / names[0]).write_text("not an ONNX model\n")
    with pytest.raises(ConfigError) as err:
        validate_tracker_name(f"cv:{name}", tmp_path)
    msg = str(err.value)
    assert f"do not load as cv2.{_SPECS[name].cls}'s" in msg and "ONNX" in msg and "\n" not in msg


@pytest.fixture
def nano() -> Path:
    if not NANO.is_dir():
        pytest.skip(f"the NanoTrackV2 model files are absent: {NANO}")
    return NANO


def test_a_model_of_another_tracker_is_refused(nano: Path, tmp_path: Path) -> None:
    (tmp_path / "vitTracker.onnx").write_bytes((nano / "nanotrack_head_sim.onnx").read_bytes())
    with pytest.raises(ConfigError, match=r"do not load as cv2\.TrackerVit's"):
        validate_tracker_name("cv:Vit", tmp_path)
    # the two NanoTrack files swapped: each is a model for the other part
    (tmp_path / "nanotrack_backbone_sim.onnx").symlink_to(nano / "nanotrack_head_sim.onnx")
    (tmp_path / "nanotrack_head_sim.onnx").symlink_to(nano / "nanotrack_backbone_sim.onnx")
    with pytest.raises(ConfigError, match=r"do not load as cv2\.TrackerNano's"):
        validate_tracker_name("cv:Nano", tmp_path)


def test_nano_runs_as_opencv_does_and_its_score_is_the_trackers_own(nano: Path) -> None:
    seq = SHARED / "otb" / "Crossing"
    if not seq.is_dir():
        pytest.skip(f"{seq} is absent")
    frames = [cv2.imread(str(p)) for p in sorted((seq / "img").glob("*.jpg"))[:15]]
    first = (205, 151, 17, 50)  # Crossing's first ground-truth box
    ours = make_tracker(validate_tracker_name("cv:Nano", nano), nano)
    ours.init(frames[0], first)
    p = cv2.TrackerNano_Params()
    p.backbone, p.neckhead = (
        str(nano / "nanotrack_backbone_sim.onnx"),
        str(nano / "nanotrack_head_sim.onnx"),
    )
    raw = cv2.TrackerNano.create(p)
    raw.init(frames[0], first)
    for f in frames[1:]:
        res = ours.update(f)
        ok, box = raw.update(f)
        assert res.box == tuple(float(v) for v in box) and res.lost is not ok
        assert res.score == pytest.approx(raw.getTrackingScore(), abs=0) and 0 < res.score <= 1


def test_bench_refuses_missing_models_before_any_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    boxes = np.array([[10 + i, 8, 8, 6] for i in range(4)], float)
    write_otb_sequence(tmp_path / "ds", "Mini", boxes)
    _no_user_models(monkeypatch, tmp_path / "cfg")
    args = ["bench", "otb", str(tmp_path / "ds"), "--trackers", "cv:KCF", "cv:Nano", "--models",
            str(tmp_path / "none"), "--out", str(tmp_path / "b")]  # fmt: skip
    assert _main_error(args, capsys).startswith(
        "tosd-track: error: cv:Nano needs nanotrack_backbone"
    )
    assert not (tmp_path / "b").exists()


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_ctrl_c_stops_a_bench_whose_plugin_hangs_in_update(plugins: Path, tmp_path: Path) -> None:
    for name in ("A", "B"):
        write_otb_sequence(tmp_path / "ds", name, np.array([[4, 4, 8, 6]] * 5, float))
    mark = tmp_path / "hanging"  # a file per worker hanging in update
    mark.mkdir()
    proc = subprocess.Popen(
        [
            *EXE,
            "bench",
            "otb",
            str(tmp_path / "ds"),
            "--trackers",
            "py:tplug:hang",
            "--out",
            str(tmp_path / "b"),
            "--workers",
            "2",
        ],
        cwd=plugins,
        env={**os.environ, "HANG_MARK": str(mark)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    wait_for(lambda: len(list(mark.iterdir())) == 2, "both workers to hang in update", proc=proc)
    t0 = interrupt_mid_run(proc, signal.SIGINT, lambda: True, "hanging", True, True)
    _, err = proc.communicate(timeout=60)
    assert time.monotonic() - t0 < STOP_BOUND_S and proc.returncode == 130, err
    assert "Traceback" not in err and not list((tmp_path / "b/results").rglob("*.txt"))


def test_trax_serves_a_registry_name(
    plugins: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("trax")
    from trax.client import Client
    from trax.image import FileImage
    from trax.region import Rectangle

    for i in range(2):
        cv2.imwrite(str(tmp_path / f"{i}.png"), _frames(2)[i])
    proc = subprocess.Popen(
        [*EXE, "trax", "--tracker", "py:tplug:box", "--timeout", "60"],
        cwd=plugins,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdin is not None and proc.stdout is not None and proc.stderr is not None
    try:
        client = Client(
            stream=(proc.stdin.fileno(), proc.stdout.fileno()),
            timeout=60,
            log=str(tmp_path / "client.log"),
        )
        first = FileImage.create(str(tmp_path / "0.png"))
        client.initialize({"color": first}, [(Rectangle.create(10, 10, 8, 6), {})], {})
        state, _ = client.frame({"color": FileImage.create(str(tmp_path / "1.png"))}, {}, [])
        assert state[0][0].bounds() == (11, 10, 8, 6)
        client.quit()
        assert proc.wait(timeout=60) == 0
    finally:
        proc.kill()
        proc.wait()
    bad = ["trax", "--tracker", "cv:Nano", "--models", str(tmp_path)]
    assert "cv:Nano needs nanotrack_backbone_sim.onnx" in _main_error(bad, capsys)


def test_the_python_adapters_take_registry_names(
    plugins: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from tosd_track import TrackerCV

    monkeypatch.chdir(plugins)  # a py: module is found in the current folder
    frames = _frames(3)
    cv = TrackerCV.create(tracker="py:tplug:opencv")
    cv.init(frames[0], (10, 10, 8, 6))
    assert cv.update(frames[1]) == (True, (11, 10, 8, 6)) and cv.update(frames[2])[0] is False
    pytest.importorskip("got10k")
    from tosd_track.integrations.got10k import TOSDGot10k

    g = TOSDGot10k(tracker="py:tplug:box")
    g.init(frames[0][:, :, ::-1], [10, 10, 8, 6])  # got10k hands RGB arrays or PIL images
    assert g.name == "py-tplug-box" and list(g.update(frames[1])) == [11, 10, 8, 6]
