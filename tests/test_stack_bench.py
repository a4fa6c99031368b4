"""``bench vot --stack``: every experiment of a VOT2020+ stack run by our runner, the real-time
rule, the stack report (schema v3, plots) and the refusals."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tests.conftest import REPO, run_cli
from tosd_track.commands.bench import BenchConfig, run_benchmark
from tosd_track.commands.score import score_stack
from tosd_track.datasets.vot import load_vot_sequence
from tosd_track.datasets.vot2020_like import make_vot2020_like
from tosd_track.errors import ConfigError, DatasetError, ResultFormatError
from tosd_track.evaluation.multistart_run import run_from
from tosd_track.evaluation.realtime import Realtime, RealtimeTracker, frame_interval

SCHEMA = json.loads((REPO / "tosd_track/report/schemas/report-v3.schema.json").read_text())


class _Scripted:
    """A tracker whose calls take scripted seconds on a fake clock; it answers the frame's
    index as its box's x, so a held answer shows which frame it came from."""

    def __init__(self, seconds: list[float]) -> None:
        self.seconds, self.now, self.calls = list(seconds), 0.0, 0
        self.seen: list[int] = []

    def timer(self) -> float:
        return self.now

    def _take(self) -> None:
        self.now += self.seconds[self.calls]
        self.calls += 1

    def init(self, frame: Any, box: Any) -> None:
        self._take()
        self.seen.append(int(frame[0, 0, 0]))

    def update(self, frame: Any) -> Any:
        self._take()
        i = int(frame[0, 0, 0])
        self.seen.append(i)
        return type("R", (), {"box": (float(i), 0.0, 1.0, 1.0), "score": 0.5})()


def _replay(times: list[float], interval: float, grace: int) -> tuple[list[int], list[float]]:
    t = _Scripted(times)
    rt = RealtimeTracker(t, interval, grace, t.timer)
    rt.init(np.zeros((1, 1, 1), np.int64), (0.0, 0.0, 1.0, 1.0))
    answers, seconds, i = [], [], 1
    while t.calls < len(times):
        answers.append(int(rt.update(np.full((1, 1, 1), i, np.int64)).box[0]))
        seconds.append(rt.seconds)
        i += 1
    return answers, seconds


def test_realtime_rule_holds_the_answer_while_the_tracker_is_busy() -> None:
    # interval 0.05 s, grace 1: the slow initialisation (0.2 s) is forgiven; frame 2's 0.12 s
    # is not: it owes 0.07 s, so frame 3 gets frame 2's answer (owed 0.02 after it), and
    # frame 4 is tracked again
    answers, seconds = _replay([0.2, 0.01, 0.12, 0.01, 0.01], 0.05, 1)
    assert answers == [1, 2, 2, 4, 5]
    assert seconds == pytest.approx([0.01, 0.12, 0.0, 0.01, 0.01])
    # with no grace, a 0.19 s initialisation holds the initial box for the frames it covers:
    # owed 0.14 -> 0.09 -> 0.04 (not above the interval: frame 3 is tracked)
    answers, _ = _replay([0.19, 0.01, 0.01], 0.05, 0)
    assert answers == [0, 0, 3, 4]
    # a fast tracker is never held
    assert _replay([0.01] * 6, 0.05, 3)[0] == [1, 2, 3, 4, 5]


def test_realtime_interval_from_sequence_fps() -> None:
    assert frame_interval(Realtime(), {"fps": "30"}) == pytest.approx(1 / 30)
    assert frame_interval(Realtime(), {}) == pytest.approx(1 / 20)  # the toolkit's default
    with pytest.raises(ConfigError, match="fps must be a number, got 'x'"):
        frame_interval(Realtime(), {"fps": "x"})
    with pytest.raises(ConfigError, match="grace must be an integer >= 0"):
        Realtime(grace=-1)


@pytest.fixture
def ball1_2020(vot_root: Path, tmp_path: Path) -> Path:
    make_vot2020_like(vot_root, tmp_path / "data", sequences=["ball1"])
    return tmp_path / "data"


def test_realtime_run_from_anchor_uses_sequence_fps(ball1_2020: Path) -> None:
    seq = load_vot_sequence(ball1_2020 / "ball1")
    assert seq.meta["fps"] == "30"
    t = _Scripted([0.09] * len(seq))  # every frame 0.09 s: 3 frames of grace, then every other
    frames = [np.full((2, 2, 3), i % 256, np.uint8) for i in range(len(seq))]
    seq_frames = type(seq)(seq.name, seq.frames, seq.boxes, seq.size, meta=seq.meta)
    object.__setattr__(seq_frames, "frame", lambda i: frames[i])
    run = run_from(t, seq_frames, 0, realtime=Realtime(grace=3), timer=t.timer)
    # 0.09 s per frame at 30 fps owes 0.0567 s: one frame held after each tracked one, once
    # the grace (the initialisation and 2 updates) is spent
    assert t.seen[:8] == [0, 1, 2, 3, 5, 7, 9, 11]
    assert run.seconds[4] == 0.0 and run.seconds[3] == pytest.approx(0.09)
    assert run.regions.params[4, 0] == 3.0  # frame 3's answer, held


def test_bench_vot2020_stack_runs_every_experiment(ball1_2020: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    cfg = BenchConfig.from_toml(
        None,
        kind="vot",
        data=ball1_2020,
        trackers=("cv:KCF",),
        out=out,
        workers=1,
        stack="vot2020/shortterm",
    )
    report = run_benchmark(cfg, log=lambda _: None)
    import jsonschema

    jsonschema.validate(report, SCHEMA)
    assert json.loads((out / "report.json").read_text()) == report
    assert report["version"] == 3 and report["failed"] == {}
    assert report["experiments"]["realtime"]["realtime"] == {"grace": 3}
    f = report["trackers"]["cv:KCF"]
    assert set(f) == {"baseline", "realtime", "unsupervised"}
    for exp in ("baseline", "realtime"):
        assert 0 < f[exp]["eao"] < 1 and 0 < f[exp]["accuracy"] <= 1
        assert (out / f"{exp}-eao.png").is_file() and (out / f"{exp}-ar.png").is_file()
    res = out / "results" / "cv-KCF"
    for anchor in (0, 50, 100):  # forward 0 and 50, backward 100
        run = res / "baseline" / "ball1" / f"ball1_{anchor:08d}"
        assert run.with_suffix(".bin").is_file()
        conf = (res / "baseline/ball1" / f"ball1_{anchor:08d}_confidence.value").read_text()
        assert conf.startswith("\n")  # no confidence on the initialisation frame
    assert (res / "unsupervised/ball1/ball1_001.bin").is_file()
    # the toolkit-layout results score the same through `score vot --stack`
    again = score_stack("vot2020/shortterm", out / "results", ball1_2020)
    assert again["trackers"]["cv-KCF"] == f
    # a second bench resumes: nothing to run, the same figures
    lines: list[str] = []
    assert run_benchmark(cfg, log=lines.append)["trackers"] == report["trackers"]
    assert lines == ["resuming: 3 of 3 runs already done (use --force to redo)"]


def test_bench_stack_refusals(vot_root: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    base = ["bench", "vot", str(vot_root), "--trackers", "cv:KCF", "--out", str(out)]
    done = run_cli(*base, "--stack", "vot2020/shortterm")  # VOT2018 data: no anchor.value
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.strip().count("\n") == 0
    assert "no anchor frames (anchor.value)" in done.stderr and "sequence bag" in done.stderr
    assert not out.exists()  # refused before anything was written
    done = run_cli(*base, "--stack", "vot2019/shortterm")
    assert done.returncode == 2 and "unknown stack 'vot2019/shortterm'" in done.stderr
    done = run_cli("bench", "otb", str(vot_root), "--stack", "vot2020/shortterm", "--out", str(out))
    assert done.returncode == 2 and "is a VOT stack: it runs on VOT data" in done.stderr
    with pytest.raises(DatasetError, match="no anchor frames"):
        run_benchmark(
            BenchConfig.from_toml(
                None, kind="vot", data=vot_root, out=out, stack="vot2022/shorttermbox"
            )
        )


def test_score_refuses_results_of_another_stack(ball1_2020: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    cfg = BenchConfig.from_toml(
        None,
        kind="vot",
        data=ball1_2020,
        trackers=("cv:KCF",),
        out=out,
        workers=1,
        stack="vot2022/shorttermbox",
        sequences=("ball1",),
    )
    report = run_benchmark(cfg, log=lambda _: None)
    # the bounding-box stack answers rectangles only, though the ground truth is masks
    assert report["trackers"]["cv:KCF"]["baseline"]["accuracy"] > 0
    with pytest.raises(
        ResultFormatError, match=r"results of a short-term stack \(.*\), not of vot2020/longterm"
    ):
        score_stack("vot2020/longterm", out / "results", ball1_2020)
    done = run_cli(
        "score",
        "vot",
        "--stack",
        "vot2020/longterm",
        "--results",
        str(out / "results"),
        "--data",
        str(ball1_2020),
        "--out",
        str(tmp_path / "s"),
    )
    assert done.returncode == 2 and "expected experiment folders longterm" in done.stderr


_TOOLKIT_REALTIME = """
import json, sys
from vot.tracker import RealtimeTrackerRuntime
times, interval, grace = json.loads(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
class Fake:
    tracker, multiobject, i = None, False, 0
    def initialize(self, frame, new=None, properties=None):
        self.i += 1
        return 0, times[self.i - 1]
    def update(self, frame, _=None, properties=None):
        self.i += 1
        return frame, times[self.i - 1]
fake = Fake()
rt = RealtimeTrackerRuntime(fake, grace, interval)
rt.initialize(0, None)
answers, seconds = [], []
frame = 1
while fake.i < len(times):
    status, t = rt.update(frame)
    answers.append(status)
    seconds.append(t)
    frame += 1
print(json.dumps([answers, seconds]))
"""


@pytest.mark.slow
def test_realtime_rule_equals_the_toolkits(vot_toolkit: Path) -> None:
    """vot-toolkit 0.7.4's ``RealtimeTrackerRuntime`` over a runtime with scripted times holds
    the same answers on the same frames as our :class:`RealtimeTracker` (400 random times
    around the interval, grace 0 to 3)."""
    import subprocess

    rng = np.random.default_rng(7)
    python = str(vot_toolkit.parent / "python")
    for grace in (0, 1, 3):
        times = rng.uniform(0.0, 0.15, 400).round(6).tolist()
        done = subprocess.run(
            [python, "-c", _TOOLKIT_REALTIME, json.dumps(times), "0.05", str(grace)],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert done.returncode == 0, done.stderr
        theirs = json.loads(done.stdout)
        ours = _replay(times, 0.05, grace)
        assert ours[0] == theirs[0], grace
        np.testing.assert_allclose(ours[1], theirs[1], atol=1e-12)


def test_bad_stack_input_is_one_line_naming_the_file(ball1_2020: Path, tmp_path: Path) -> None:
    res = tmp_path / "results" / "t" / "unsupervised" / "ball1"
    res.mkdir(parents=True)
    (res / "ball1_001.txt").write_text("1\n" + "m10,10,4,4,3,x\n" * 104)
    args = ["score", "vot", "--stack", "vot2020/shortterm", "--results", str(tmp_path / "results")]
    done = run_cli(*args, "--data", str(ball1_2020), "--out", str(tmp_path / "o"))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.strip().count("\n") == 0, done.stderr
    assert "ball1_001.txt:2" in done.stderr and "nothing could be scored" in done.stderr
    assert not (tmp_path / "o" / "report.json").exists()
    # a .value file of the wrong length in the dataset
    (ball1_2020 / "ball1" / "anchor.value").write_text("1\n0\n")
    done = run_cli(*args, "--data", str(ball1_2020), "--out", str(tmp_path / "o"))
    assert done.returncode == 2 and done.stderr.strip().count("\n") == 0, done.stderr
    assert "ball1/anchor.value: 2 values but the sequence has 105 frames" in done.stderr


def test_redetection_figures_by_hand() -> None:
    from tosd_track.metrics.redetection import average_redetection, sequence_redetection

    nan = float("nan")
    ov = [0, 0.8, 0.7, 0.0, 0.0, 0.0, 0.5, 0.6]
    conf = [nan, 0.9, 0.7, 0.2, 0.1, 0.0, 0.8, 0.6]
    s = sequence_redetection(ov, conf, 3)  # moved on frame 3, found on frame 6
    assert s.frames_to_redetect == 3
    assert s.confidence_before == pytest.approx(0.8)
    assert s.confidence_lost == pytest.approx(0.1)
    assert s.confidence_found == pytest.approx(0.7)
    never = sequence_redetection([0, 1, 0, 0], [nan, 1, 0.5, 0.25], 2)
    assert never.frames_to_redetect is None and never.confidence_found is None
    assert never.confidence_lost == pytest.approx(0.375)
    avg = average_redetection([s, never])
    assert avg["redetected"] == 0.5 and avg["frames_to_redetect"] == 3
    assert avg["confidence_found"] == pytest.approx(0.7)
    with pytest.raises(ValueError, match="moves on frame 4, outside the run's 4 frames"):
        sequence_redetection([0, 1, 0, 0], [0, 0, 0, 0], 4)


def test_bench_longterm_stack_with_redetection(vot_root: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    cfg = BenchConfig.from_toml(
        None,
        kind="vot",
        data=vot_root,
        trackers=("cv:KCF",),
        out=out,
        workers=1,
        stack="vot2022/longterm",
        sequences=("ball1",),
    )
    report = run_benchmark(cfg, log=lambda _: None)
    import jsonschema

    jsonschema.validate(report, SCHEMA)
    f = report["trackers"]["cv:KCF"]
    assert 0 < f["longterm"]["f"] <= 1 and len(f["longterm"]["pr_curve"]) > 2
    assert (out / "longterm-pr.png").is_file() and (out / "longterm-f.png").is_file()
    red = f["redetection"]
    assert set(red["sequences"]) == {"ball1"} and 0 <= red["redetected"] <= 1
    # the sequence as the transformer means it: 5 frames in place, 195 moved, 3x the frame
    run = out / "results/cv-KCF/redetection/ball1/ball1_001.bin"
    from tosd_track.results.multistart import read_region_file

    assert len(read_region_file(run)) == 200
    assert (out / "cache/redetection/ball1/redetect.png").is_file()
    # vot-toolkit 0.7.4's 5-frame redetection run is not scored, and says why
    from tosd_track.regions.lists import region_binary

    run.write_bytes(region_binary(read_region_file(run).subset(np.arange(5))))
    run.with_name("ball1_001_confidence.value").unlink()
    again = score_stack("vot2022/longterm", out / "results", vot_root, sequences=["ball1"])
    assert "the target never moves" in again["not_scored"]["cv-KCF"]["redetection"]
    assert again["trackers"]["cv-KCF"]["longterm"] == f["longterm"]
