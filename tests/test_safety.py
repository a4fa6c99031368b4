"""Faults a hostile user tried (issue 16), each through the real command in a subprocess: interrupts
stop every worker, a killed parent leaves none behind, a dead worker is one failed sequence,
outputs are never lost or interleaved, and every size is bounded."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from tosd_track.execution.progress import FRAMES, FrameCounter, attach_frame_counter

from .conftest import write_otb_sequence
from .deadlines import STOP_BOUND_S, interrupt_mid_run, wait_for
from .test_commands import EXE, _moving_square_frames, _one_line_error, cli

posix = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")


def _slow_dataset(root: Path, n_seq: int, n_frames: int = 80) -> Path:
    """Sequences long enough that a run is under way when the test interrupts it."""
    rng = np.random.default_rng(1)
    for s in range(n_seq):
        boxes = np.array([(10 + i % 40, 20, 16, 16) for i in range(n_frames)], float)
        seq = write_otb_sequence(root, f"S{s:02d}", boxes)
        for i, (x, y, w, h) in enumerate(boxes.astype(int)):
            img = rng.integers(0, 40, (96, 128, 3), dtype=np.uint8)
            img[y : y + h, x : x + w] = (30, 30, 220)
            cv2.imwrite(str(seq / "img" / f"{i + 1:04d}.jpg"), img)
    return root


def _children(pid: int) -> list[int]:
    """The worker processes of ``pid``."""
    kids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        try:
            cmd = (stat.parent / "cmdline").read_bytes()
        except OSError:
            continue
        # the pool's workers, not multiprocessing's resource tracker
        if int(fields[1]) == pid and b"spawn_main" in cmd and b"resource_tracker" not in cmd:
            kids.append(int(stat.parent.name))
    return kids


def _alive(pid: int) -> bool:
    """Running (not gone, not a zombie waiting for its new parent to reap it)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _start_bench(
    data: Path, out: Path, workers: int = 2, tracker: str = "tosd:fusion"
) -> subprocess.Popen[str]:
    args = [*EXE, "bench", "otb", str(data), "--trackers", tracker, "--out", str(out)]
    return subprocess.Popen(
        [*args, "--workers", str(workers)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group: Ctrl-C goes to it and its workers
    )


def _n_results(folder: Path) -> int:
    return len(list(folder.glob("*.txt")))


@posix
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=lambda s: s.name)
def test_interrupt_stops_every_worker(tmp_path: Path, sig: signal.Signals) -> None:
    """Within :data:`STOP_BOUND_S` here; the 2 s target is measured by
    scripts/bench_stop_time.py (idle and with both cores busy)."""
    data = _slow_dataset(tmp_path / "ds", 12)
    results = tmp_path / "b/results/tosd-fusion"
    proc = _start_bench(data, tmp_path / "b")
    wait_for(
        lambda: _n_results(results) >= 1 and len(_children(proc.pid)) >= 2,
        "the first result file and two workers",
        proc=proc,
    )
    workers = _children(proc.pid)
    # Ctrl-C goes to the whole group (as a terminal's); SIGTERM to the parent alone (as `kill`)
    t0 = interrupt_mid_run(
        proc,
        sig,
        lambda: _n_results(results) < 12,
        "fewer than 12 of 12 sequences done",
        group=True,
        signal_group=sig == signal.SIGINT,
    )
    _, err = proc.communicate(timeout=60)
    wait_for(lambda: not any(_alive(p) for p in workers), "every worker to exit", STOP_BOUND_S)
    stopped = time.monotonic() - t0
    assert stopped < STOP_BOUND_S, f"stopped after {stopped:.2f} s"
    assert proc.returncode == 130 and "Traceback" not in err, err
    written = sorted(p.name for p in results.glob("*"))
    time.sleep(1.5)
    assert sorted(p.name for p in results.glob("*")) == written  # nothing written after
    assert len([n for n in written if n.endswith(".txt")]) < 12


@posix
def test_killed_parent_leaves_no_worker(tmp_path: Path) -> None:
    data = _slow_dataset(tmp_path / "ds", 8)
    results = tmp_path / "b/results/tosd-fusion"
    proc = _start_bench(data, tmp_path / "b")
    # a result written: the workers are inside sequences (the one that wrote it, its next)
    wait_for(
        lambda: _n_results(results) >= 1 and len(_children(proc.pid)) >= 2,
        "the first result file and two workers",
        proc=proc,
    )
    workers = _children(proc.pid)
    proc.kill()
    proc.communicate(timeout=60)
    wait_for(lambda: not any(_alive(p) for p in workers), "the orphaned workers to exit", 30)


@posix
def test_a_dead_worker_is_a_failed_sequence_and_the_run_goes_on(tmp_path: Path) -> None:
    data = _slow_dataset(tmp_path / "ds", 4)
    out = tmp_path / "b"
    results = out / "results/tosd-fusion"
    proc = _start_bench(data, out)
    # one of four done: both workers hold a sequence (the next two are handed out as the
    # first two end), so the one killed dies holding one
    wait_for(
        lambda: _n_results(results) >= 1 and len(_children(proc.pid)) >= 2,
        "the first result file and two workers",
        proc=proc,
    )
    os.killpg(proc.pid, signal.SIGSTOP)  # no sequence ends while the victim is chosen
    try:
        assert _n_results(results) <= 2, "the run went too far before the worker was killed"
        os.kill(_children(proc.pid)[0], signal.SIGKILL)
    finally:
        os.killpg(proc.pid, signal.SIGCONT)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0 and "Traceback" not in err, err
    full = json.loads((out / "report.json").read_text())
    failed = full["failed"]["tosd:fusion"]
    assert list(failed.values()) == [
        f"worker process died (SIGKILL) (log: {out}/logs/tosd-fusion/{next(iter(failed))}.log)"
    ]
    # the three others scored; the victim's own result too when it died between writing it
    # (atomically: whole) and reporting it, a window the kill can land in
    (victim,) = failed
    written = {p.stem for p in results.glob("*.txt")}
    assert written >= {f"S{s:02d}" for s in range(4)} - {victim}, written
    assert full["trackers"]["tosd:fusion"]["onepass"]["sequences_scored"] == len(written)


def _tick_forever(shared: object) -> None:
    """A worker that does nothing but count frames into the shared count."""
    attach_frame_counter(shared)
    while True:
        FRAMES.tick()


def test_a_worker_killed_mid_count_never_blocks_the_count() -> None:
    """The shared frame count takes no lock: a worker SIGKILLed while counting (here: killed
    at any instant of a loop that does nothing else, 20 times) leaves the parent's count
    readable and countable. With a locked count, a worker killed inside the lock hung bench for
    good; the reads run in a thread so that a hang is a failure, not a hung test."""
    import threading
    from multiprocessing import get_context

    context = get_context("spawn")
    counter = FrameCounter()
    shared = counter.share(context)
    for _ in range(20):
        proc = context.Process(target=_tick_forever, args=(shared,), daemon=True)
        proc.start()
        start = counter.value
        wait_for(lambda s=start: counter.value > s + 1000, "the worker to count", 120)
        proc.kill()
        proc.join(30)
        done: list[bool] = []

        def count_on(done: list[bool] = done) -> None:
            before = counter.value
            counter.tick()
            done.append(counter.value == before + 1)

        reader = threading.Thread(target=count_on, daemon=True)
        reader.start()
        reader.join(STOP_BOUND_S)
        assert done == [True], "the count blocked after a worker was killed while counting"


def test_truncated_result_is_redone(tmp_path: Path) -> None:
    data = _slow_dataset(tmp_path / "ds", 2, n_frames=12)
    args = ["bench", "otb", str(data), "--trackers", "cv:KCF", "--out", str(tmp_path / "b")]
    assert cli(*args, "--workers", "1").returncode == 0
    result = tmp_path / "b/results/cv-KCF/S00.txt"
    lines = result.read_text().splitlines()
    result.write_text("\n".join(lines[:5]) + "\n")  # cut short by something else
    again = cli(*args, "--workers", "1")
    assert again.returncode == 0 and "resuming: 1 of 2 runs already done" in again.stderr
    assert result.read_text().splitlines() == lines


def test_bench_fails_when_every_run_fails(tmp_path: Path) -> None:
    data = _slow_dataset(tmp_path / "ds", 2, n_frames=12)
    for s in ("S00", "S01"):
        (data / s / "img/0003.jpg").write_bytes(b"")
    out = cli("bench", "otb", str(data), "--trackers", "cv:KCF", "--out", str(tmp_path / "b"))
    assert out.returncode == 1 and "every run failed" in out.stderr.splitlines()[-1]
    assert "Traceback" not in out.stderr


def test_unwritable_out_fails_before_any_run(tmp_path: Path) -> None:
    data = _slow_dataset(tmp_path / "ds", 2, n_frames=12)
    (tmp_path / "file").write_text("not a folder")
    for out, needle in [
        (tmp_path / "file", "output folder is a file"),
        (tmp_path / "file/sub", "cannot make the output folder"),
        (Path("/proc/tosd-track-test"), "cannot make the output folder"),
    ]:
        t0 = time.monotonic()
        _one_line_error(
            cli("bench", "otb", str(data), "--trackers", "tosd:fusion", "--out", str(out)), needle
        )
        # refused before tracking anything (a generous bound: a cold start on a busy machine)
        assert time.monotonic() - t0 < 60
    assert (tmp_path / "file").read_text() == "not a folder"


def test_full_disk_is_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import tosd_track.commands.track
    from tosd_track.commands.cli import main

    def full(*a: object, **k: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "o/x.csv"))

    monkeypatch.setattr(tosd_track.commands.track, "track", full)
    assert main(["track", str(tmp_path), "--box", "1,1,5,5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"tosd-track: error: {tmp_path}/o/x.csv: No space left on device"]


def _frames_folder(folder: Path, n: int) -> Path:
    frames, _ = _moving_square_frames(n)
    folder.mkdir()
    for i, f in enumerate(frames):
        cv2.imwrite(str(folder / f"{i:04d}.png"), f)
    return folder


def test_bad_frame_mid_run_replaces_the_outputs_together(tmp_path: Path) -> None:
    """Issue 16 asked that a bad frame never leave a new MP4 beside old boxes; issue 28 that it
    end the run with complete outputs for the frames before it: all three are replaced
    together, for those frames, and no partial file is left."""
    folder = _frames_folder(tmp_path / "clip", 12)
    out = tmp_path / "o"
    good = cli("track", str(folder), "--box", "10,20,16,16", "--out", str(out))
    assert good.returncode == 0, good.stderr
    before = {p.name for p in out.iterdir() if not p.name.startswith(".")}
    assert before == {"clip.csv", "clip.txt", "clip.mp4"}
    (folder / "0005.png").write_bytes(b"")  # a 0-byte image mid-way
    _one_line_error(
        cli("track", str(folder), "--box", "10,20,16,16", "--out", str(out)),
        f"{folder / '0005.png'}: cannot decode image; the outputs in {out} hold the 5 frames",
    )
    assert {p.name for p in out.iterdir() if not p.name.startswith(".")} == before
    assert len((out / "clip.csv").read_text().splitlines()) == 1 + 5
    assert len((out / "clip.txt").read_text().splitlines()) == 5
    cap = cv2.VideoCapture(str(out / "clip.mp4"))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 5
    cap.release()
    assert not list(out.glob(".*partial*"))


def test_refused_track_writes_nothing(tmp_path: Path) -> None:
    folder = _frames_folder(tmp_path / "clip", 3)
    for box in ("0,0,99999,99999", "1e20,0,5,5", "0,0,1e308,5", "0,0,1e-300,5"):
        out = tmp_path / f"o{box.count('e')}{len(box)}"
        t0 = time.monotonic()
        res = cli("track", str(folder), f"--box={box}", "--out", str(out))
        _one_line_error(res, "box")
        assert time.monotonic() - t0 < 60 and not out.exists()


def test_two_tracks_into_one_folder_do_not_interleave(tmp_path: Path) -> None:
    folder = _frames_folder(tmp_path / "clip", 200)
    out = tmp_path / "o"
    args = [*EXE, "track", str(folder), "--box", "10,20,16,16", "--out", str(out)]
    first = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lock = out / ".tosd-track.lock"
    wait_for(
        lambda: lock.is_file() and lock.read_text().strip() == str(first.pid),
        "the first run's lock",
        proc=first,
    )
    # the first run paused while the second tries: it cannot end before the second one checks
    first.send_signal(signal.SIGSTOP)
    try:
        second = subprocess.run(args, capture_output=True, text=True, timeout=300)
    finally:
        first.send_signal(signal.SIGCONT)
    _one_line_error(second, f"another tosd-track run (pid {first.pid}) is writing here")
    _, err = first.communicate(timeout=600)
    assert first.returncode == 0, err
    csv_rows = (out / "clip.csv").read_text().splitlines()
    assert len(csv_rows) == 201 and len((out / "clip.txt").read_text().splitlines()) == 200
