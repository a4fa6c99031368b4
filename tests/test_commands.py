"""The real ``tosd-track`` command in a subprocess: success paths and one-line errors."""

from __future__ import annotations

import json
import os
import signal
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest

from tosd_track.commands.bench import BenchConfig, run_benchmark

from .conftest import EXE, run_cli, write_otb_sequence
from .deadlines import interrupt_mid_run, wait_for

cli = run_cli


def _moving_square_frames(
    n: int = 12, size: tuple[int, int] = (96, 72)
) -> tuple[list[np.ndarray], np.ndarray]:
    rng = np.random.default_rng(0)
    frames, boxes = [], []
    for i in range(n):
        img = rng.integers(0, 40, (size[1], size[0], 3), dtype=np.uint8)
        x, y = 10 + 3 * i, 20
        img[y : y + 16, x : x + 16] = (30, 30, 220)
        img[y + 6 : y + 10, x : x + 16] = (240, 240, 240)
        frames.append(img)
        boxes.append((x, y, 16, 16))
    return frames, np.array(boxes, float)


def _dataset(root: Path, names: tuple[str, ...] = ("A", "B")) -> Path:
    frames, boxes = _moving_square_frames()
    for name in names:
        seq = write_otb_sequence(root, name, boxes)
        for i, f in enumerate(frames):
            cv2.imwrite(str(seq / "img" / f"{i + 1:04d}.jpg"), f)
    return root


def _one_line_error(out: subprocess.CompletedProcess[str], needle: str) -> None:
    assert out.returncode != 0
    assert "Traceback" not in out.stderr, out.stderr
    lines = [line for line in out.stderr.strip().splitlines() if line]
    assert len(lines) == 1 and needle in lines[0], out.stderr


def test_track_frame_folder_video_and_sequence(tmp_path: Path) -> None:
    frames, boxes = _moving_square_frames()
    folder = tmp_path / "frames"
    folder.mkdir()
    for i, f in enumerate(frames):
        cv2.imwrite(str(folder / f"{i:03d}.png"), f)
    out = cli(
        "track", str(folder), "--box", "10,20,16,16", "--out", str(tmp_path / "o1"), "--quiet"
    )
    assert out.returncode == 0, out.stderr
    rows = (tmp_path / "o1/frames.csv").read_text().splitlines()
    assert rows[0] == "frame,x,y,w,h,score,lost,iou" and len(rows) == 13
    assert (tmp_path / "o1/frames.mp4").stat().st_size > 0
    assert len((tmp_path / "o1/frames.txt").read_text().splitlines()) == 12
    # a video file (written with OpenCV) and an OTB sequence folder with its own first box
    video = tmp_path / "clip.avi"
    w = cv2.VideoWriter(str(video), cv2.VideoWriter.fourcc(*"MJPG"), 10, (96, 72))
    for f in frames:
        w.write(f)
    w.release()
    out = cli(
        "track", str(video), "--box", "10 20 16 16", "--out", str(tmp_path / "o2"), "--no-video"
    )
    assert out.returncode == 0, out.stderr
    assert len((tmp_path / "o2/clip.csv").read_text().splitlines()) == 13
    _dataset(tmp_path / "ds", ("S",))
    out = cli("track", str(tmp_path / "ds/S"), "--out", str(tmp_path / "o3"), "--no-video")
    assert out.returncode == 0, out.stderr
    last = (tmp_path / "o3/S.csv").read_text().splitlines()[-1].split(",")
    assert abs(float(last[1]) - boxes[-1, 0]) < 6  # still on the square


def test_track_errors(tmp_path: Path) -> None:
    frames, _ = _moving_square_frames(3)
    folder = tmp_path / "f"
    folder.mkdir()
    for i, f in enumerate(frames):
        cv2.imwrite(str(folder / f"{i}.png"), f)
    _one_line_error(
        cli("track", str(folder), "--box", "1,2,x,4", "--out", str(tmp_path / "o")),
        "--box '1,2,x,4'",
    )
    _one_line_error(
        cli("track", str(folder), "--box", "1,2,3", "--out", str(tmp_path / "o")),
        "expected four numbers",
    )
    _one_line_error(
        cli("track", str(folder), "--box", "500,500,10,10", "--out", str(tmp_path / "o")),
        "outside the image (96x72)",
    )
    _one_line_error(cli("track", str(folder), "--out", str(tmp_path / "o")), "give the initial box")
    bad = tmp_path / "broken.mp4"
    bad.write_bytes(b"not a video at all")
    _one_line_error(
        cli("track", str(bad), "--box", "1,1,5,5", "--out", str(tmp_path / "o")),
        "cannot decode video",
    )
    _one_line_error(
        cli("track", str(tmp_path / "nope.mp4"), "--box", "1,1,5,5"), "video file not found"
    )


def test_demo(tmp_path: Path) -> None:
    out = cli("demo", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert (
        f"video: {tmp_path / 'demo.mp4'}" in out.stdout
        and (tmp_path / "demo.mp4").stat().st_size > 0
    )
    auc = float(out.stdout.split("success AUC ")[1].split(",")[0])
    assert auc > 0.5  # the demo scene is tracked, not lost


def test_bench_otb_resume_failure_and_report(tmp_path: Path) -> None:
    data = _dataset(tmp_path / "ds", ("A", "B", "C"))
    (data / "C/img/0005.jpg").write_bytes(b"corrupt")  # the tracker run fails on C
    out_dir = tmp_path / "bench"
    args = [
        "bench",
        "otb",
        str(data),
        "--trackers",
        "tosd:fusion",
        "cv:KCF",
        "--out",
        str(out_dir),
        "--workers",
        "2",
    ]
    out = cli(*args)
    assert out.returncode == 0, out.stderr
    report = json.loads((out_dir / "report.json").read_text())
    fusion = report["trackers"]["tosd:fusion"]["onepass"]
    assert fusion["sequences_scored"] == 2 and "C" in report["failed"]["tosd:fusion"]
    assert "0005.jpg: cannot decode image" in (out_dir / "logs/tosd-fusion/C.log").read_text()
    assert fusion["fps"] > 0 and len(fusion["success_curve"]) == 21
    assert (out_dir / "results/tosd-fusion/A.txt").is_file() and (
        out_dir / "results/cv-KCF/times/A_time.txt"
    ).is_file()
    assert (out_dir / "success.png").is_file() and "| tosd:fusion |" in (
        out_dir / "report.md"
    ).read_text()
    # a second run skips what is done (and retries the failed sequence)
    again = cli(*args)
    assert again.returncode == 0 and "resuming: 4 of 6 runs already done" in again.stderr


def test_bench_from_definition_file_and_vot(tmp_path: Path, vot_root: Path) -> None:
    definition = tmp_path / "vot.toml"
    definition.write_text(
        f'kind = "vot"\ndata = "{vot_root}"\ntrackers = ["tosd:fusion"]\n'
        f'out = "{tmp_path / "v"}"\nsequences = ["ball1"]\n'
    )
    out = cli("bench", "--config", str(definition), "--workers", "1", "--summary")
    assert out.returncode == 0, out.stderr
    report = json.loads((tmp_path / "v/report.json").read_text())
    t = report["trackers"]["tosd:fusion"]["baseline"]
    assert report["kind"] == "vot" and t["sequences_scored"] == 1 and t["convention"] == "vot"
    assert report["stack"] == "vot2018/shortterm"
    first = (
        (tmp_path / "v/results/tosd-fusion/baseline/ball1/ball1_001.txt")
        .read_text()
        .splitlines()[0]
    )
    assert first == "1" and (tmp_path / "v/eao.png").is_file()


def test_bench_compare_with_published(tmp_path: Path) -> None:
    data = _dataset(tmp_path / "ds", ("A", "B"))
    pub = tmp_path / "pub/Published"
    pub.mkdir(parents=True)
    _, boxes = _moving_square_frames()
    np.savetxt(pub / "A.txt", boxes, fmt="%d", delimiter=",")  # only A is published
    cfg = BenchConfig(
        kind="otb",
        data=data,
        trackers=("cv:KCF",),
        out=tmp_path / "b",
        workers=1,
        compare=tmp_path / "pub",
    )
    report = run_benchmark(cfg, log=lambda m: None)
    assert set(report["trackers"]) == {"cv:KCF", "Published"}
    assert all(t["onepass"]["sequences_scored"] == 1 for t in report["trackers"].values())
    assert report["trackers"]["Published"]["onepass"]["sr"] == pytest.approx(20 / 21)
    assert any("restricted to the 1 sequences" in w for w in report["warnings"])


def test_bench_errors(tmp_path: Path) -> None:
    _one_line_error(cli("bench", "otb", str(tmp_path / "missing")), "dataset folder not found")
    _one_line_error(
        cli("bench", "otb", str(tmp_path), "--trackers", "tosd:nope"),
        "known: tosd:color, tosd:fusion",
    )
    _one_line_error(
        cli("bench", "otb", str(tmp_path), "--trackers", "siamfc"), "unknown tracker 'siamfc'"
    )
    (tmp_path / "empty").mkdir()
    _one_line_error(
        cli("bench", "otb", str(tmp_path / "empty"), "--out", str(tmp_path / "o")),
        "no OTB sequences found",
    )
    _one_line_error(cli("bench", "--config", str(tmp_path / "none.toml")), "cannot read")


def test_bench_sigterm_keeps_finished_sequences(tmp_path: Path) -> None:
    data = _dataset(tmp_path / "ds", tuple("ABCDEFGH"))
    out_dir = tmp_path / "b"
    args = [
        *EXE,
        "bench",
        "otb",
        str(data),
        "--trackers",
        "cv:CSRT",
        "--out",
        str(out_dir),
        "--workers",
        "1",
    ]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    results = out_dir / "results/cv-CSRT"
    wait_for(lambda: len(list(results.glob("*.txt"))) >= 2, "two result files", proc=proc)
    interrupt_mid_run(
        proc,
        signal.SIGTERM,
        lambda: len(list(results.glob("*.txt"))) < 8,
        "fewer than 8 of 8 sequences done",
    )
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "Traceback" not in err, err
    done = sorted(results.glob("*.txt"))
    assert 2 <= len(done) < 8
    for p in done:  # every file written is whole
        assert len(p.read_text().splitlines()) == 12
    assert not list(results.glob(".*tmp"))
    again = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0 and f"resuming: {len(done)} of 8 runs already done" in again.stderr


@pytest.mark.skipif(os.name != "posix", reason="POSIX signals")
def test_ctrl_c_exit_code(tmp_path: Path) -> None:
    # interrupted while paused, once its first result is written: the run cannot end first,
    # however loaded the machine (it did, on a busy one, when the signal followed a poll)
    data = _dataset(tmp_path / "ds", tuple(f"S{s:02d}" for s in range(6)))
    results = tmp_path / "b/results/cv-CSRT"
    proc = subprocess.Popen(
        [
            *EXE,
            "bench",
            "otb",
            str(data),
            "--trackers",
            "cv:CSRT",
            "--out",
            str(tmp_path / "b"),
            "--workers",
            "1",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    wait_for(lambda: bool(list(results.glob("*.txt"))), "the first result file", proc=proc)
    interrupt_mid_run(
        proc,
        signal.SIGINT,
        lambda: len(list(results.glob("*.txt"))) < 6,
        "fewer than 6 of 6 sequences done",
    )
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "interrupted" in err and "Traceback" not in err, err


def test_ray_executor_on_a_local_instance(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    ray = pytest.importorskip("ray")
    from tosd_track.commands.bench import RayExecutor

    monkeypatch.setenv("RAY_USAGE_STATS_ENABLED", "0")
    data = _dataset(tmp_path / "ds", ("A", "B"))
    # a new local instance for this test, never one another run on this machine left running
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        cfg = BenchConfig(
            kind="otb", data=data, trackers=("cv:KCF", "tosd:color"), out=tmp_path / "r"
        )
        report = run_benchmark(cfg, RayExecutor(), log=lambda m: None)
    finally:
        ray.shutdown()
    assert {t["onepass"]["sequences_scored"] for t in report["trackers"].values()} == {2}
    local = run_benchmark(
        BenchConfig(
            kind="otb", data=data, trackers=("cv:KCF", "tosd:color"), out=tmp_path / "l", workers=1
        ),
        log=lambda m: None,
    )
    for name in ("cv:KCF", "tosd:color"):  # the same boxes whichever executor ran them
        assert report["trackers"][name]["onepass"]["sr"] == local["trackers"][name]["onepass"]["sr"]
