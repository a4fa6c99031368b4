"""What the user owns is never overwritten and tracked work survives every kind of stop (issue
28, items 1, 3, 5, 11, 12, 13 and the messages of 14), each through the real command in a
subprocess where a user would meet it."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from tosd_track.commands.annotate import VideoWriter
from tosd_track.errors import TrackerStateError
from tosd_track.files.outputs import MANIFEST_NAME
from tosd_track.report.tables import md_cell, report_table

from .conftest import write_otb_sequence
from .test_commands import EXE, _one_line_error, cli

posix = pytest.mark.skipif(os.name != "posix", reason="POSIX signals")
BOX = "10,20,16,16"


def _frames(n: int, size: tuple[int, int] = (64, 48)) -> list[np.ndarray]:
    """A square moving right and back, so that a long input stays inside the image."""
    rng = np.random.default_rng(0)
    out = []
    for i in range(n):
        img = rng.integers(0, 40, (size[1], size[0], 3), dtype=np.uint8)
        x = 10 + (i % 30 if (i // 30) % 2 == 0 else 29 - i % 30)
        img[20:36, x : x + 16] = (30, 30, 220)
        img[26:30, x : x + 16] = (240, 240, 240)
        out.append(img)
    return out


def _folder(folder: Path, n: int, size: tuple[int, int] = (64, 48)) -> Path:
    folder.mkdir(parents=True)
    for i, f in enumerate(_frames(n, size)):
        cv2.imwrite(str(folder / f"{i:04d}.png"), f)
    return folder


def _video(path: Path, n: int) -> Path:
    w = VideoWriter(path, 25)
    for f in _frames(n):
        w.write(f)
    w.close()
    return path


def _md5(path: Path) -> str:
    return hashlib.md5(path.read_bytes()).hexdigest()


def _visible(folder: Path) -> dict[str, str]:
    return {p.name: _md5(p) for p in sorted(folder.iterdir()) if not p.name.startswith(".")}


def _frame_count(video: Path) -> int:
    cap = cv2.VideoCapture(str(video))
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    return n


def _outputs_hold(out: Path, name: str, video: bool = True) -> int:
    """The CSV, the OTB file (and the video) agree on their frames; returns how many."""
    rows = (out / f"{name}.csv").read_text().splitlines()[1:]
    n = len(rows)
    assert [int(r.split(",")[0]) for r in rows] == list(range(n))
    assert len((out / f"{name}.txt").read_text().splitlines()) == n
    if video:
        assert _frame_count(out / f"{name}.mp4") == n
    assert not list(out.glob(".*partial*"))
    return n


# -- item 1: an output never replaces an input -------------------------------------------------


def test_output_never_replaces_the_input_video(tmp_path: Path) -> None:
    clip = _video(tmp_path / "cross.mp4", 20)
    digest = _md5(clip)
    # in the video's own folder, with and without --force: refused before anything is written
    for extra in ((), ("--force",)):
        res = cli(
            "track",
            "cross.mp4",
            "--box",
            BOX,
            "--out",
            ".",
            "--max-frames",
            "5",
            *extra,
            cwd=tmp_path,
        )
        _one_line_error(res, "cross.mp4: is the input cross.mp4; an output never replaces an input")
        assert _md5(clip) == digest
        assert sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith(".")) == [
            "cross.mp4"
        ]
    # a hard link and a symbolic link to the input at the output path are the input too
    for how, make in (("hard", os.link), ("sym", os.symlink)):
        out = tmp_path / how
        out.mkdir()
        make(clip, out / "cross.mp4")
        res = cli("track", str(clip), "--box", BOX, "--out", str(out), "--force")
        _one_line_error(res, f"{out / 'cross.mp4'}: is the input {clip}")
        assert _md5(clip) == digest
    # the same through a file:// URL
    res = cli("track", clip.as_uri(), "--box", BOX, "--out", str(tmp_path), "--max-frames", "3")
    _one_line_error(res, "is the input")
    assert _md5(clip) == digest


def test_output_never_replaces_a_frame_or_annotation_of_a_folder(tmp_path: Path) -> None:
    boxes = np.array([(10.0, 20.0, 16.0, 16.0)] * 4)
    seq = write_otb_sequence(tmp_path, "groundtruth_rect", boxes)  # the OTB file's own name
    gt = seq / "groundtruth_rect.txt"
    before = gt.read_bytes()
    res = cli("track", str(seq), "--out", str(seq), "--no-video", "--force")
    _one_line_error(res, f"{gt}: is the input {gt}")
    assert gt.read_bytes() == before


# -- item 5: a file tosd-track did not write is the user's ----------------------------------------


def test_user_files_at_the_output_paths_are_refused_unless_force(tmp_path: Path) -> None:
    clip = _video(tmp_path / "clip.mp4", 8)
    out = tmp_path / "o"
    out.mkdir()
    (out / "clip.csv").write_text("my notes\n")
    (out / "clip.mp4").write_text("my video\n")
    (out / "notes.txt").write_text("unrelated\n")
    before = _visible(out)
    args = ["track", str(clip), "--box", BOX, "--out", str(out)]
    _one_line_error(
        cli(*args),
        f"{out / 'clip.csv'} (and 1 more): exists and tosd-track did not write it, or it changed "
        f"since (see {out / MANIFEST_NAME}); pass --force to replace it",
    )
    assert _visible(out) == before and not (out / MANIFEST_NAME).exists()
    # --force replaces the run's own outputs and nothing else
    res = cli(*args, "--force")
    assert res.returncode == 0, res.stderr
    assert _outputs_hold(out, "clip") == 8
    assert (out / "notes.txt").read_text() == "unrelated\n"
    listed = json.loads((out / MANIFEST_NAME).read_text())["files"]
    assert sorted(listed) == ["clip.csv", "clip.mp4", "clip.txt"]
    # now ours: a rerun needs no --force ...
    assert cli(*args).returncode == 0
    # ... until the user edits one of them
    with (out / "clip.txt").open("a") as f:
        f.write("# checked by hand\n")
    edited = _visible(out)
    _one_line_error(cli(*args), f"{out / 'clip.txt'}: exists and tosd-track did not write it")
    assert _visible(out) == edited


def test_no_video_rerun_removes_only_our_own_stale_video(tmp_path: Path) -> None:
    clip = _video(tmp_path / "clip.mp4", 8)
    other = _video(tmp_path / "other.mp4", 4)
    out = tmp_path / "o"
    for src in (clip, other):
        assert cli("track", str(src), "--box", BOX, "--out", str(out)).returncode == 0
    (out / "mine.mp4").write_text("the user's\n")
    res = cli(
        "track", str(clip), "--box", BOX, "--out", str(out), "--no-video", "--max-frames", "3"
    )
    assert res.returncode == 0, res.stderr
    # the previous run's clip.mp4 is gone; another run's video and the user's file stay
    assert sorted(_visible(out)) == [
        "clip.csv",
        "clip.txt",
        "mine.mp4",
        "other.csv",
        "other.mp4",
        "other.txt",
    ]
    assert _outputs_hold(out, "clip", video=False) == 3
    assert _frame_count(out / "other.mp4") == 4
    # a clip.mp4 that is not ours is not this run's output: left alone by a --no-video run
    (out / "clip.mp4").write_text("the user's again\n")
    res = cli("track", str(clip), "--box", BOX, "--out", str(out), "--no-video")
    assert res.returncode == 0, res.stderr
    assert (out / "clip.mp4").read_text() == "the user's again\n"


# -- item 3: SIGTERM and SIGHUP as Ctrl-C; partial files of dead runs ----------------------------


def _signal_when_tracking(args: list[str], out: Path, sig: int, rows: int = 6) -> subprocess.Popen:
    """Start ``args``; send ``sig`` once the staged CSV in ``out`` has ``rows`` rows."""
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 180
    while proc.poll() is None:
        staged = list(out.glob(".*.partial-*.csv")) if out.is_dir() else []
        if staged and len(staged[0].read_text().splitlines()) > rows:
            break
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail("the run tracked no frames within 180 s (deadline passed)")
        time.sleep(0.05)
    if proc.poll() is not None:
        pytest.fail(f"the run ended (exit {proc.returncode}) before it could be signalled")
    proc.send_signal(sig)
    return proc


@posix
@pytest.mark.parametrize("sig", ["SIGTERM", "SIGHUP"])
def test_sigterm_and_sighup_keep_the_frames_tracked(tmp_path: Path, sig: str) -> None:
    signum = int(getattr(signal, sig))
    folder = _folder(tmp_path / "long", 1500)
    out = tmp_path / "o"
    args = [*EXE, "track", str(folder), "--box", BOX, "--out", str(out), "--quiet"]
    proc = _signal_when_tracking(args, out, signum)
    stdout, err = proc.communicate(timeout=180)
    assert proc.returncode == 128 + signum, err
    assert "Traceback" not in err and f"interrupted ({sig})" in err
    n = _outputs_hold(out, "long")
    assert 6 <= n < 1500 and stdout.startswith(f"{n} frames at ")


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_partial_files_of_dead_runs_are_removed(tmp_path: Path) -> None:
    folder = _folder(tmp_path / "clip", 4)
    out = tmp_path / "o"
    out.mkdir()
    dead = _dead_pid()
    stale = [out / f".clip.partial-{dead}.csv", out / f".clip.partial-{dead}.mp4"]
    live = out / f".clip.partial-{os.getpid()}.csv"  # a live process's: kept
    theirs = out / ".clip.partial-notes.csv"  # not our pattern: kept
    for p in (*stale, live, theirs):
        p.write_text("x")
    res = cli("track", str(folder), "--box", BOX, "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert not any(p.exists() for p in stale)
    assert live.exists() and theirs.exists()


# -- item 11: a video that decodes fewer frames than its container claims -----------------------


def _truncated_avi(path: Path, n: int = 120) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    full = path.with_name("full.avi")
    vw = cv2.VideoWriter(str(full), cv2.VideoWriter.fourcc(*"MJPG"), 25, (64, 48))
    for f in _frames(n):
        vw.write(f)
    vw.release()
    data = full.read_bytes()
    path.write_bytes(data[: len(data) // 2])  # the header still claims n frames
    full.unlink()
    return path


def test_truncated_video_warns_with_both_counts(tmp_path: Path) -> None:
    from .conftest import http_server  # a local server on 127.0.0.1

    avi = _truncated_avi(tmp_path / "www" / "cut.avi")
    cap = cv2.VideoCapture(str(avi))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 120
    cap.release()
    decoded = _frame_count(avi)
    assert 0 < decoded < 120
    res = cli("track", str(avi), "--box", BOX, "--out", str(tmp_path / "o"), "--no-video")
    assert res.returncode == 0, res.stderr
    want = f"only {decoded} of the 120 frames its container claims could be decoded"
    assert want in res.stderr and "Traceback" not in res.stderr
    assert _outputs_hold(tmp_path / "o", "cut", video=False) == decoded
    with http_server(avi.parent) as base:
        res = cli(
            "track", f"{base}/cut.avi", "--box", BOX, "--out", str(tmp_path / "h"), "--no-video"
        )
    assert res.returncode == 0, res.stderr
    assert want in res.stderr
    # a complete video: no warning
    res = cli(
        "track", str(_video(tmp_path / "ok.mp4", 9)), "--box", BOX, "--out", str(tmp_path / "k")
    )
    assert res.returncode == 0 and "warning" not in res.stderr, res.stderr


# -- item 12: a resized or unreadable frame mid-way ---------------------------------------------


@pytest.mark.parametrize("fault", ["resized", "garbage"])
def test_bad_frame_ends_the_run_with_the_frames_before_it(tmp_path: Path, fault: str) -> None:
    folder = _folder(tmp_path / "clip", 16)
    bad = folder / "0010.png"
    if fault == "resized":
        cv2.imwrite(str(bad), _frames(1, (80, 60))[0])
        why = "frame size changed from 64x48 to 80x60"
    else:
        bad.write_bytes(b"not a png")
        why = "cannot decode image"
    out = tmp_path / "o"
    res = cli("track", str(folder), "--box", BOX, "--out", str(out))
    _one_line_error(res, f"{bad}: {why}; the outputs in {out} hold the 10 frames before it")
    assert res.returncode == 2
    assert _outputs_hold(out, "clip") == 10


# -- item 13: one tracker twice -------------------------------------------------------------------


def test_a_tracker_given_twice_is_refused(tmp_path: Path) -> None:
    boxes = np.array([(10.0, 20.0, 16.0, 16.0)] * 3)
    write_otb_sequence(tmp_path / "ds", "S", boxes)
    out = tmp_path / "b"
    res = cli(
        "bench",
        "otb",
        str(tmp_path / "ds"),
        "--trackers",
        "tosd:color",
        "tosd:color",
        "--out",
        str(out),
    )
    _one_line_error(res, "trackers: 'tosd:color' is given twice; give each tracker once")
    assert res.returncode == 2 and not out.exists()


# -- item 14: messages ------------------------------------------------------------------------------


def test_box_and_file_url_messages(tmp_path: Path) -> None:
    clip = _video(tmp_path / "clip.mp4", 3)
    for box, needle in (
        ("nan,nan,10,10", "x and y must be finite, got nan, nan"),
        ("1,inf,10,10", "y must be finite, got inf"),
        ("1,1,-5,10", "width must be positive and finite"),
        ("1,1,5,inf", "height must be positive and finite"),
    ):
        _one_line_error(
            cli("track", str(clip), f"--box={box}", "--out", str(tmp_path / "o")), needle
        )
    gone = (tmp_path / "nope.mp4").as_uri()
    _one_line_error(
        cli("track", gone, "--box", BOX, "--out", str(tmp_path / "o")),
        f"{gone}: video file not found",
    )
    assert not (tmp_path / "o").exists()


def test_http_mp4_that_cannot_be_read_gets_the_index_hint(tmp_path: Path) -> None:
    from .conftest import http_server

    www = tmp_path / "www"
    www.mkdir()
    data = _video(tmp_path / "full.mp4", 30).read_bytes()
    (www / "cut.mp4").write_bytes(data[len(data) // 2 :])  # no header, no index
    with http_server(www) as base:
        res = cli("track", f"{base}/cut.mp4", "--box", BOX, "--out", str(tmp_path / "o"))
    _one_line_error(res, "needs its index at the start")
    assert "range requests" in res.stderr


def test_unreadable_tracker_folder_is_named_with_its_reason(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import tosd_track.evaluation.scoring as scoring

    boxes = np.array([(10.0, 20.0, 16.0, 16.0)] * 3)
    write_otb_sequence(tmp_path / "ds", "S", boxes)
    for t in ("good", "locked"):
        (tmp_path / "res" / t).mkdir(parents=True)
        (tmp_path / "res" / t / "S.txt").write_text("10,20,16,16\n" * 3)
    locked = tmp_path / "res" / "locked"
    real = os.scandir

    def scandir(path: Any = ".") -> Any:  # as chmod 000 does for a user who is not root
        if Path(str(path)) == locked:
            raise PermissionError(13, "Permission denied", str(path))
        return real(path)

    monkeypatch.setattr(scoring.os, "scandir", scandir)
    notes: list[str] = []
    with pytest.warns(UserWarning):
        dirs = scoring.tracker_dirs(tmp_path / "res", layout=scoring.OTB_LAYOUT, notes=notes)
    assert [name for _, name in dirs] == ["good"]
    assert notes == [f"{locked}: cannot read the folder (Permission denied); skipped"]


@pytest.mark.skipif(
    not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root reads a chmod 000 folder"
)
def test_chmod_000_tracker_folder_through_the_command(tmp_path: Path) -> None:
    boxes = np.array([(10.0, 20.0, 16.0, 16.0)] * 3)
    write_otb_sequence(tmp_path / "ds", "S", boxes)
    for t in ("good", "locked"):
        (tmp_path / "res" / t).mkdir(parents=True)
        (tmp_path / "res" / t / "S.txt").write_text("10,20,16,16\n" * 3)
    (tmp_path / "res" / "locked").chmod(0)
    try:
        res = cli(
            "score",
            "otb",
            "--results",
            str(tmp_path / "res"),
            "--data",
            str(tmp_path / "ds"),
            "--out",
            str(tmp_path / "o"),
        )
    finally:
        (tmp_path / "res" / "locked").chmod(0o755)
    assert res.returncode == 0, res.stderr
    assert "locked: cannot read the folder (Permission denied)" in res.stderr


def test_tracker_names_are_escaped_in_the_tables(tmp_path: Path) -> None:
    assert md_cell("a|b\nc\\d\x07") == "a\\|b\\nc\\\\d\\x07"
    boxes = np.array([(10.0, 20.0, 16.0, 16.0)] * 3)
    write_otb_sequence(tmp_path / "ds", "S", boxes)
    names = ["a|b", "new\nline", "plain"]
    for t in names:
        (tmp_path / "res" / t).mkdir(parents=True)
        (tmp_path / "res" / t / "S.txt").write_text("10,20,16,16\n" * 3)
    out = tmp_path / "o"
    res = cli(
        "score",
        "otb",
        "--results",
        str(tmp_path / "res"),
        "--data",
        str(tmp_path / "ds"),
        "--out",
        str(out),
    )
    assert res.returncode == 0, res.stderr
    md = (out / "report.md").read_text()
    for text in (res.stdout, md):
        rows = [line for line in text.splitlines() if line.startswith("|")]
        # every row of a table has as many cells as its header: no name split a row or a line
        tables: list[list[str]] = [[]]
        for line in text.splitlines():
            if line.startswith("|"):
                tables[-1].append(line)
            elif tables[-1]:
                tables.append([])
        for table in (t for t in tables if t):
            cells = {len(line.replace("\\|", "").split("|")) for line in table}
            assert len(cells) == 1, table
        assert any(r.startswith("| a\\|b |") for r in rows) and any(
            r.startswith("| new\\nline |") for r in rows
        )
    report = json.loads((out / "report.json").read_text())
    assert "| a\\|b |" in report_table(report)


class _GatedSegmenter:
    """Superpixels, but an armed call waits (inside ``update``) until the test lets it go."""

    def __init__(self) -> None:
        from tosd_track.tracker.segmentation import SuperpixelSegmenter

        self.inner = SuperpixelSegmenter(12, 4, "slico")
        self.armed, self.inside, self.go = False, threading.Event(), threading.Event()

    def segment(self, image: np.ndarray) -> np.ndarray:
        if self.armed:
            self.inside.set()
            assert self.go.wait(120), "never let go"
        return self.inner.segment(image)


def test_one_tracker_from_two_threads_is_a_clear_error() -> None:
    from tosd_track import Tracker

    frames = _frames(4, (160, 120))
    seg = _GatedSegmenter()
    tracker = Tracker("color", segmenter=seg)
    tracker.init(frames[0], (10, 20, 16, 16))
    seg.armed = True
    first: list[object] = []
    worker = threading.Thread(target=lambda: first.append(tracker.update(frames[1])))
    worker.start()
    try:
        assert seg.inside.wait(120), "the first update never reached the segmenter in 120 s"
        # a second thread while the first is inside update (or init, or reset): refused
        for call in (
            lambda: tracker.update(frames[2]),
            lambda: tracker.init(frames[2], (10, 20, 16, 16)),
            tracker.reset,
        ):
            with pytest.raises(TrackerStateError, match="another thread is inside this Tracker"):
                call()
    finally:
        seg.go.set()
        worker.join(120)
    assert not worker.is_alive() and len(first) == 1  # the first update finished normally
    seg.armed = False
    tracker.update(frames[3])  # one thread at a time is fine
