"""Video in and out of ``tosd-track track``: streams, cameras, Ctrl-C, H.264 output, progress
bars, ground-truth figures, negative boxes; and the speed the reports give (fps)."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from tosd_track.commands.annotate import VideoWriter
from tosd_track.evaluation.scoring import fps_from_times, fps_got10k
from tosd_track.metrics.ope import score_sequence

from .conftest import http_server, write_otb_sequence
from .deadlines import interrupt_mid_run, wait_for
from .test_commands import EXE, _moving_square_frames, _one_line_error, cli

av = pytest.importorskip("av")


def _square_frames(n: int, size: tuple[int, int] = (97, 73)) -> list[np.ndarray]:
    """A square moving right and back (so that a long input stays inside the image)."""
    rng = np.random.default_rng(0)
    frames = []
    for i in range(n):
        img = rng.integers(0, 40, (size[1], size[0], 3), dtype=np.uint8)
        x, y = 10 + (i % 40 if (i // 40) % 2 == 0 else 39 - i % 40), 20
        img[y : y + 16, x : x + 16] = (30, 30, 220)
        img[y + 6 : y + 10, x : x + 16] = (240, 240, 240)
        frames.append(img)
    return frames


def _write_mp4(path: Path, frames: list[np.ndarray], fps: float = 25.0) -> Path:
    w = VideoWriter(path, fps)
    for f in frames:
        w.write(f)
    w.close()
    return path


def _decode(path: Path) -> tuple[str, int, tuple[int, int], str]:
    """Codec name, frames decoded, (width, height) and pixel format of a video file."""
    with av.open(str(path)) as c:
        s = c.streams.video[0]
        n = sum(1 for _ in c.decode(s))
        return s.codec_context.name, n, (s.width, s.height), s.codec_context.pix_fmt


def _rows(csv: Path) -> list[list[str]]:
    return [line.split(",") for line in csv.read_text().splitlines()[1:]]


def test_track_http_stream_with_max_frames(tmp_path: Path) -> None:
    served = tmp_path / "www"
    served.mkdir()
    _write_mp4(served / "clip.mp4", _square_frames(40))
    out = tmp_path / "o"
    with http_server(served) as base:
        url = f"{base}/clip.mp4"
        res = cli("track", url, "--box", "10,20,16,16", "--max-frames", "15", "--out", str(out))
        assert res.returncode == 0, res.stderr
        assert res.stdout.startswith("15 frames at ")
        rows = _rows(out / "clip.csv")
        assert [int(r[0]) for r in rows] == list(range(15))
        assert len((out / "clip.txt").read_text().splitlines()) == 15
        assert _decode(out / "clip.mp4")[:2] == ("h264", 15)
        # a live source needs --box; messages keep the URL as given (its '//' included)
        _one_line_error(cli("track", url, "--out", str(tmp_path / "o2")), f"{url}: a live source")
        gone = f"{base}/no//such.mp4"
        _one_line_error(
            cli("track", gone, "--box", "1,1,5,5", "--out", str(tmp_path / "o3")),
            f"{gone}: cannot open the stream",
        )
    assert not (tmp_path / "o2").exists() and not (tmp_path / "o3").exists()


def test_track_file_url_and_camera_index(tmp_path: Path) -> None:
    clip = _write_mp4(tmp_path / "clip.mp4", _square_frames(12))
    # a file:// URL is no live source: its length is known and --max-frames is optional
    res = cli("track", clip.as_uri(), "--box", "10,20,16,16", "--out", str(tmp_path / "o"))
    assert res.returncode == 0, res.stderr
    assert len(_rows(tmp_path / "o/clip.csv")) == 12
    _one_line_error(
        cli("track", str(clip), "--box", "10,20,16,16", "--max-frames", "0"),
        "--max-frames 0: must be at least 1",
    )
    # an all-digit input that is no path is a camera (none here)
    _one_line_error(cli("track", "7", "--out", str(tmp_path / "c")), "camera 7: a live source")
    _one_line_error(
        cli("track", "7", "--box", "1,1,5,5", "--out", str(tmp_path / "c")),
        "camera 7: cannot open the camera",
    )
    # ... but an existing folder named with digits is a folder
    folder = tmp_path / "0"
    folder.mkdir()
    for i, f in enumerate(_square_frames(5)):
        cv2.imwrite(str(folder / f"{i:03d}.png"), f)
    res = cli("track", "0", "--box", "10,20,16,16", "--out", "o", "--no-video", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert len(_rows(tmp_path / "o/0.csv")) == 5


def test_video_is_h264_yuv420p_with_even_size(tmp_path: Path) -> None:
    folder = tmp_path / "odd"
    folder.mkdir()
    for i, f in enumerate(_square_frames(21, size=(97, 73))):
        cv2.imwrite(str(folder / f"{i:03d}.png"), f)
    res = cli("track", str(folder), "--box", "10,20,16,16", "--out", str(tmp_path / "o"))
    assert res.returncode == 0, res.stderr
    assert "warning" not in res.stderr
    assert _decode(tmp_path / "o/odd.mp4") == ("h264", 21, (98, 74), "yuv420p")
    cap = cv2.VideoCapture(str(tmp_path / "o/odd.mp4"))  # and OpenCV reads it too
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 21
    cap.release()


def test_video_falls_back_to_mp4v_without_pyav(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "av", None)  # import av raises ImportError
    w = VideoWriter(tmp_path / "v.mp4", 10)
    with pytest.warns(UserWarning, match=r"PyAV is not installed; writing MPEG-4 Part 2 \(mp4v\)"):
        for f in _square_frames(9, size=(97, 73)):
            w.write(f)
    w.close()
    assert w.codec == "mp4v" and w.frames == 9
    cap = cv2.VideoCapture(str(tmp_path / "v.mp4"))
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    assert n == 9


def _staged_rows(partial: Path) -> int:
    """Rows of the staged CSV the run writes in ``partial`` (0 while there is none)."""
    staged = list(partial.glob(".*.partial-*.csv"))
    return len(staged[0].read_text().splitlines()) if staged else 0


def _interrupt_when_tracking(
    args: list[str], partial: Path, rows: int = 6, frames: int = 1500
) -> subprocess.Popen:
    """Start ``args``; send SIGINT once the staged CSV in ``partial`` has ``rows`` rows (and,
    the run paused as it is sent, fewer than ``frames``: it lands mid-run)."""
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for(lambda: _staged_rows(partial) > rows, f"{rows} tracked rows", proc=proc)
    interrupt_mid_run(
        proc,
        signal.SIGINT,
        lambda: _staged_rows(partial) <= frames,
        f"fewer than {frames} frames tracked",
    )
    return proc


def _consistent_outputs(out: Path, name: str) -> int:
    rows = _rows(out / f"{name}.csv")
    n = len(rows)
    assert [int(r[0]) for r in rows] == list(range(n))
    otb = (out / f"{name}.txt").read_text().splitlines()
    assert len(otb) == n
    assert all(
        np.allclose([float(v) for v in r[1:5]], [float(v) for v in o.split(",")], atol=0.01)
        for r, o in zip(rows, otb, strict=True)
    )
    assert _decode(out / f"{name}.mp4")[:2] == ("h264", n)
    assert not list(out.glob(".*partial*"))
    return n


@pytest.mark.skipif(os.name != "posix", reason="POSIX signals")
def test_ctrl_c_keeps_the_frames_tracked_from_a_file(tmp_path: Path) -> None:
    folder = tmp_path / "long"
    folder.mkdir()
    for i, f in enumerate(_square_frames(1500, size=(64, 48))):
        cv2.imwrite(str(folder / f"{i:04d}.png"), f)
    out = tmp_path / "o"
    args = [*EXE, "track", str(folder), "--box", "10,20,16,16", "--out", str(out)]
    proc = _interrupt_when_tracking(args, out)
    stdout, err = proc.communicate(timeout=120)
    # a file's run cut short: exit 130, and the outputs hold what was tracked
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
    n = _consistent_outputs(out, "long")
    assert 6 <= n < 1500 and stdout.startswith(f"{n} frames at ")
    assert f"the {n} frames tracked" in err


@pytest.mark.skipif(os.name != "posix", reason="POSIX signals")
def test_ctrl_c_ends_a_live_stream_with_complete_outputs(tmp_path: Path) -> None:
    served = tmp_path / "www"
    served.mkdir()
    _write_mp4(served / "live.mp4", _square_frames(1500, size=(64, 48)))
    out = tmp_path / "o"
    with http_server(served) as base:
        args = [*EXE, "track", f"{base}/live.mp4", "--box", "10,20,16,16", "--out", str(out)]
        proc = _interrupt_when_tracking(args, out)
        stdout, err = proc.communicate(timeout=120)
    # Ctrl-C is how a live source ends: exit 0
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    n = _consistent_outputs(out, "live")
    assert 6 <= n < 1500 and stdout.startswith(f"{n} frames at ")


def test_sequence_with_ground_truth_gives_iou_sr_and_pr(tmp_path: Path) -> None:
    frames, boxes = _moving_square_frames()
    boxes[5] = np.nan  # a frame without ground truth
    seq = write_otb_sequence(tmp_path / "ds", "S", boxes)
    for i, f in enumerate(frames):
        cv2.imwrite(str(seq / "img" / f"{i + 1:04d}.jpg"), f)
    res = cli("track", str(seq), "--out", str(tmp_path / "o"), "--no-video")
    assert res.returncode == 0, res.stderr
    header = (tmp_path / "o/S.csv").read_text().splitlines()[0]
    assert header == "frame,x,y,w,h,score,lost,iou"
    rows = _rows(tmp_path / "o/S.csv")
    assert rows[5][7] == "" and all(r[7] for i, r in enumerate(rows) if i != 5)
    assert float(rows[0][7]) == pytest.approx(1.0, abs=1e-4)
    assert all(0 <= float(r[7]) <= 1 for r in rows if r[7])
    m = re.search(r"SR (\d\.\d{3}) \(success AUC\), PR@20 (\d\.\d{3})", res.stdout)
    assert m, res.stdout
    pred = np.loadtxt(tmp_path / "o/S.txt", delimiter=",")
    score = score_sequence(pred, boxes)
    assert float(m.group(1)) == pytest.approx(score.sr, abs=5e-4)
    assert float(m.group(2)) == pytest.approx(score.pr, abs=5e-4)
    assert score.sr > 0.5
    # no ground truth, no figures, an empty iou column
    plain = tmp_path / "plain"
    plain.mkdir()
    for i, f in enumerate(frames):
        cv2.imwrite(str(plain / f"{i:03d}.png"), f)
    res = cli("track", str(plain), "--box", "10,20,16,16", "--out", str(tmp_path / "p"))
    assert res.returncode == 0 and "SR " not in res.stdout
    assert all(r[7] == "" for r in _rows(tmp_path / "p/plain.csv"))


def test_box_with_a_negative_first_number(tmp_path: Path) -> None:
    folder = tmp_path / "f"
    folder.mkdir()
    for i, f in enumerate(_square_frames(4)):
        cv2.imwrite(str(folder / f"{i:03d}.png"), f)
    res = cli("track", str(folder), "--box", "-5,10,20,20", "--out", str(tmp_path / "o"))
    assert res.returncode == 0, res.stderr
    assert _rows(tmp_path / "o/f.csv")[0][1:5] == ["-5.00", "10.00", "20.00", "20.00"]
    _one_line_error(
        cli("track", str(folder), "--box", "-5,10,x,20", "--out", str(tmp_path / "o")),
        "--box '-5,10,x,20'",
    )


def _on_a_terminal(args: list[str], cwd: Path | None = None) -> tuple[int, str, str]:
    """Run ``args`` with stderr on a pseudo-terminal: exit status, stdout, stderr."""
    pty = pytest.importorskip("pty")
    master, slave = pty.openpty()
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=slave, cwd=cwd)
    os.close(slave)
    err = b""
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:  # EIO: the child closed the terminal
            break
        if not chunk:
            break
        err += chunk
    os.close(master)
    stdout = proc.stdout.read().decode() if proc.stdout else ""
    proc.wait(timeout=120)
    return proc.returncode, stdout, err.decode(errors="replace")


@pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals")
def test_progress_bar_on_a_terminal_shows_the_summary_fps(tmp_path: Path) -> None:
    folder = tmp_path / "clip"
    folder.mkdir()
    for i, f in enumerate(_square_frames(30)):
        cv2.imwrite(str(folder / f"{i:03d}.png"), f)
    args = [*EXE, "track", str(folder), "--box", "10,20,16,16", "--out", str(tmp_path / "o")]
    rc, stdout, err = _on_a_terminal(args)
    assert rc == 0, err
    fps = re.match(r"30 frames at (\d+) fps", stdout)
    assert fps, stdout
    last = [s for s in err.replace("\r\n", "\n").split("\r") if s.strip()][-1]  # as left
    assert "tracking clip: 100%" in last and "30/30 frames" in last, err
    assert f", {fps.group(1)} fps]" in last, (last, stdout)
    # --quiet, or stderr not a terminal: no bar
    rc, _, err = _on_a_terminal([*args, "--quiet"])
    assert rc == 0 and "tracking clip" not in err
    res = cli("track", str(folder), "--box", "10,20,16,16", "--out", str(tmp_path / "o"))
    assert res.returncode == 0 and res.stderr == ""


@pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals")
def test_bench_progress_bar_over_runs(tmp_path: Path) -> None:
    frames, boxes = _moving_square_frames()
    for name in ("A", "B"):
        seq = write_otb_sequence(tmp_path / "ds", name, boxes)
        for i, f in enumerate(frames):
            cv2.imwrite(str(seq / "img" / f"{i + 1:04d}.jpg"), f)
    args = [*EXE, "bench", "otb", str(tmp_path / "ds"), "--trackers", "cv:CSRT"]
    rc, _, err = _on_a_terminal([*args, "--out", str(tmp_path / "b"), "--workers", "1"])
    assert rc == 0, err
    lines = err.replace("\r\n", "\n")
    assert "[1/2] cv:CSRT" in lines and "[2/2] cv:CSRT" in lines
    assert "bench otb [2/2 runs]: 100%" in lines and "24/24 frames" in lines, err


@pytest.mark.skipif(os.name != "posix", reason="pseudo-terminals")
def test_bench_progress_moves_while_long_sequences_run(tmp_path: Path) -> None:
    # two 300-frame sequences in two worker processes: the bar counts their frames as they are
    # tracked, before either run has finished
    frames, boxes = _moving_square_frames(20)
    for name in ("A", "B"):  # the square moving back and forth, 300 frames
        order = [i % 20 if (i // 20) % 2 == 0 else 19 - i % 20 for i in range(300)]
        seq = write_otb_sequence(tmp_path / "ds", name, boxes[order])
        for i, k in enumerate(order):
            cv2.imwrite(str(seq / "img" / f"{i + 1:04d}.jpg"), frames[k])
    args = [*EXE, "bench", "otb", str(tmp_path / "ds"), "--trackers", "tosd:color"]
    rc, _, err = _on_a_terminal([*args, "--out", str(tmp_path / "b"), "--workers", "2"])
    assert rc == 0, err
    before_first = err.replace("\r\n", "\n").split("[1/2] tosd:color")[0]
    counts = [int(m) for m in re.findall(r"\| *(\d+)/600 frames", before_first)]
    assert any(0 < c < 600 for c in counts), err
    assert "600/600 frames" in err


def _vot_sequence(root: Path, n: int = 20) -> Path:
    seq = root / "seq"
    (seq / "color").mkdir(parents=True)
    img = np.zeros((48, 64, 3), np.uint8)
    for i in range(n):
        cv2.imwrite(str(seq / "color" / f"{i + 1:08d}.jpg"), img)
    (seq / "groundtruth.txt").write_text("".join("10,10,20,20\n" for _ in range(n)))
    (root / "list.txt").write_text("seq\n")
    return seq


def test_fps_is_frames_over_tracking_time_with_zero_and_tiny_times(tmp_path: Path) -> None:
    # a VOT run: a failure at frame 8, frames skipped after it (0 s), a 1e-06 entry
    times = [0.014] * 20
    times[8:13] = [0.0] * 5
    times[13] = 1e-06
    assert fps_got10k(np.array(times)) > 60000  # got10k's mean of 1/time explodes
    assert fps_from_times(np.array(times)) == pytest.approx(20 / (0.014 * 14 + 1e-06))
    assert fps_from_times(np.array([0.0, 0.0])) is None and fps_from_times(None) is None
    data = tmp_path / "vot"
    _vot_sequence(data)
    run = tmp_path / "results/T/baseline/seq"
    run.mkdir(parents=True)
    lines = ["1"] + ["10,10,20,20"] * 7 + ["2"] + ["0"] * 4 + ["1"] + ["10,10,20,20"] * 6
    (run / "seq_001.txt").write_text("\n".join(lines) + "\n")
    (run / "seq_001_time.value").write_text("".join(f"{t:.6f}\n" for t in times))
    res = cli("score", "vot", "--results", str(tmp_path / "results"), "--data", str(data),
              "--out", str(tmp_path / "s"))  # fmt: skip
    assert res.returncode == 0, res.stderr
    report = json.loads((tmp_path / "s/report.json").read_text())
    t = report["trackers"]["T"]["baseline"]
    assert t["sequences"]["seq"]["fps"] == pytest.approx(20 / 0.196001, rel=1e-4)
    assert t["fps"] == pytest.approx(t["sequences"]["seq"]["fps"])
    assert 50 < t["fps"] < 150
