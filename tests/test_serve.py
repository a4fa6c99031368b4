"""``tosd-track serve``'s JSON API without a browser (issue 27): jobs on a video, stop and resume,
two jobs at once, a stream URL; paths outside INPUT, uploads over the limit, bad boxes, unknown
trackers and unreadable videos answered with a JSON error while the server runs on; Ctrl-C.

Stops are made deterministic with a gate: a tracker that waits at a chosen frame until the
test lets it go, so that no test depends on how fast the machine tracks.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import threading
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from tosd_track.commands.serve import jobs as jobs_module
from tosd_track.commands.serve import make_server
from tosd_track.commands.serve.app import App, ServeSettings
from tosd_track.commands.serve.server import is_loopback
from tosd_track.commands.track import track
from tosd_track.registry import make_tracker

from .conftest import EXE, http_server
from .deadlines import STOP_BOUND_S, interrupt_mid_run, wait_for

BOX = (10.0, 20.0, 16.0, 16.0)


def _video(path: Path, n: int, size: tuple[int, int] = (96, 72)) -> Path:
    """A textured square moving right over noise, written with cv2.VideoWriter (mp4v)."""
    rng = np.random.default_rng(0)
    path.parent.mkdir(parents=True, exist_ok=True)
    w = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"mp4v"), 25.0, size)
    for i in range(n):
        img = rng.integers(0, 40, (size[1], size[0], 3), dtype=np.uint8)
        x = 10 + i % 50
        img[20:36, x : x + 16] = (30, 30, 220)
        img[26:30, x : x + 16] = (240, 240, 240)
        w.write(img)
    w.release()
    return path


@contextlib.contextmanager
def _served(root: Path, out: Path, **kw: Any) -> Iterator[tuple[str, App]]:
    srv, app = make_server(ServeSettings(root, out, **kw), "127.0.0.1", 0)
    thread = threading.Thread(target=srv.serve_forever, kwargs={"poll_interval": 0.05})
    thread.start()
    try:
        yield f"http://127.0.0.1:{srv.server_address[1]}", app
    finally:
        srv.shutdown()
        app.stop_all(30)
        srv.server_close()
        thread.join()


def _req(base: str, path: str, body: Any = None, raw: bytes | None = None) -> tuple[int, Any]:
    data = raw if raw is not None else None if body is None else json.dumps(body).encode()
    r = urllib.request.Request(base + path, data=data, method="GET" if data is None else "POST")
    try:
        with urllib.request.urlopen(r, timeout=60) as f:
            status, kind, payload = f.status, f.headers.get("Content-Type", ""), f.read()
    except urllib.error.HTTPError as e:
        status, kind, payload = e.code, e.headers.get("Content-Type", ""), e.read()
    return status, json.loads(payload) if kind.startswith("application/json") else payload


def _wait_state(base: str, jid: str, states: tuple[str, ...] = ("done",)) -> dict[str, Any]:
    out: dict[str, Any] = {}

    def ended() -> bool:
        out.update(_req(base, f"/api/jobs/{jid}")[1])
        return out["state"] != "running"

    wait_for(ended, f"job {jid} to end", 120)
    assert out["state"] in states, out
    return out


def _csv_rows(text: str | bytes) -> list[str]:
    if isinstance(text, bytes):
        text = text.decode()
    return text.replace("\r\n", "\n").splitlines()


def _track_rows(tmp: Path, source: str | Path, box: Any, **kw: Any) -> list[str]:
    """The rows ``track`` writes for the same input and box (the header left out)."""
    out = tmp / f"track-{len(list(tmp.glob('track-*')))}"
    res = track(source, tuple(box), out=out, video=False, progress=False, **kw)
    return _csv_rows(res.csv.read_text())[1:]


class _Gate:
    """Trackers that wait, at update ``at``, until :meth:`open` (and say they got there)."""

    def __init__(self, at: int) -> None:
        self.at, self.reached, self.go = at, threading.Semaphore(0), threading.Event()

    def make(self, name: str) -> Any:
        real, gate = make_tracker(name), self

        class Gated:
            calls = 0

            def init(self, frame: Any, box: Any) -> None:
                real.init(frame, box)

            def update(self, frame: Any) -> Any:
                Gated.calls += 1
                if Gated.calls == gate.at:
                    gate.reached.release()
                    assert gate.go.wait(120), "the test never opened the gate"
                return real.update(frame)

        return Gated()

    def wait_reached(self, n: int = 1) -> None:
        for _ in range(n):
            assert self.reached.acquire(timeout=120), "a job never reached the gate"


def test_job_on_a_video_gives_tracks_csv_and_exports(tmp_path: Path) -> None:
    video = _video(tmp_path / "in/clip.mp4", 24)
    out = tmp_path / "out"
    with _served(tmp_path / "in", out) as (base, _):
        assert _req(base, "/api/inputs")[1]["entries"] == [
            {"name": "clip.mp4", "path": "clip.mp4", "kind": "video"}
        ]
        info = _req(base, "/api/input?input=clip.mp4")[1]
        assert (info["frames"], info["width"], info["height"]) == (24, 96, 72)
        status, jpg = _req(base, "/api/frames/5.jpg?input=clip.mp4")
        assert status == 200 and cv2.imdecode(np.frombuffer(jpg, np.uint8), 1).shape == (72, 96, 3)
        status, job = _req(base, "/api/jobs", {"input": "clip.mp4", "box": list(BOX)})
        assert status == 201 and job["tracker"] == "tosd:fusion"
        state = _wait_state(base, job["id"])
        assert (state["frames_done"], state["total"], state["hand"]) == (24, 24, [0])
        assert "sr" not in state  # no ground truth
        csv = _req(base, f"/api/jobs/{job['id']}/boxes.csv")[1]
        assert _csv_rows(csv)[1:] == _track_rows(tmp_path, video, BOX)
        assert _req(base, f"/api/jobs/{job['id']}/frames/23.jpg")[0] == 200
        files = _req(base, f"/api/jobs/{job['id']}/export", {})[1]["files"]
        assert files == ["clip.csv", "clip.txt", "clip.json", "clip.mp4"]
        assert (out / "clip.csv").read_bytes() == csv
        assert len((out / "clip.txt").read_text().splitlines()) == 24
        assert _req(base, "/api/files/clip.csv")[1] == csv
        assert _req(base, "/api/files/.tosd-track.json")[0] == 404
        cap = cv2.VideoCapture(str(out / "clip.mp4"))
        assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 24
        cap.release()


def test_stop_and_resume_is_track_from_each_start(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    video = _video(tmp_path / "in/clip.mp4", 20)
    gate = _Gate(at=6)
    monkeypatch.setattr(jobs_module, "make_tracker", gate.make)
    with _served(tmp_path / "in", tmp_path / "out") as (base, app):
        job = _req(base, "/api/jobs", {"input": "clip.mp4", "box": list(BOX)})[1]
        gate.wait_reached()  # tracking frame 6, held
        app.job(job["id"]).stop()
        gate.go.set()
        stopped = _wait_state(base, job["id"], ("stopped",))
        assert (stopped["frames_done"], stopped["last"]) == (7, 6)
        assert _req(base, f"/api/jobs/{job['id']}/stop", {})[1]["state"] == "stopped"
        held = app.job(job["id"]).rows()[-1].box
        # resume: no box, from the frame after the last one tracked (the tracker restarts there)
        gate.go.clear()
        gate.at = 10**9
        again = _req(base, "/api/jobs", {"input": "clip.mp4", "after": job["id"], "start": 7})[1]
        done = _wait_state(base, again["id"])
        assert (done["first"], done["last"], done["hand"]) == (0, 19, [0, 7])
        rows = _csv_rows(_req(base, f"/api/jobs/{again['id']}/boxes.csv")[1])[1:]
        assert rows[:7] == _track_rows(tmp_path, video, BOX, max_frames=7)
        assert rows[7:] == _track_rows(tmp_path, video, held, start=7)
        # continuing past the frames a job reached is refused
        status, err = _req(
            base, "/api/jobs", {"input": "clip.mp4", "after": job["id"], "start": 15}
        )
        assert status == 400 and "ends at frame 6" in err["error"]


def test_two_jobs_at_once(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    videos = [_video(tmp_path / f"in/{n}.mp4", 12 + k * 4) for k, n in enumerate("ab")]
    gate = _Gate(at=3)
    monkeypatch.setattr(jobs_module, "make_tracker", gate.make)
    with _served(tmp_path / "in", tmp_path / "out") as (base, _):
        ids = [
            _req(base, "/api/jobs", {"input": v.name, "box": list(BOX)})[1]["id"] for v in videos
        ]
        gate.wait_reached(2)  # both are tracking their frame 3 at the same time
        running = _req(base, "/api/jobs")[1]["jobs"]
        assert [j["state"] for j in running] == ["running", "running"]
        status, err = _req(base, "/api/jobs", {"input": "a.mp4", "after": ids[0], "start": 1})
        assert status == 400 and "stop it first" in err["error"]
        gate.go.set()
        for jid, v in zip(ids, videos, strict=True):
            state = _wait_state(base, jid)
            assert state["frames_done"] == 12 + 4 * (v.stem == "b")
            rows = _csv_rows(_req(base, f"/api/jobs/{jid}/boxes.csv")[1])[1:]
            assert rows == _track_rows(tmp_path, v, BOX)


def test_job_on_a_stream_url(tmp_path: Path) -> None:
    _video(tmp_path / "www/clip.avi", 30)
    (tmp_path / "in").mkdir()
    with (
        http_server(tmp_path / "www") as files,
        _served(tmp_path / "in", tmp_path / "o") as (
            base,
            _,
        ),
    ):
        url = f"{files}/clip.avi"
        job = _req(base, "/api/jobs", {"input": url, "box": list(BOX), "max_frames": 12})[1]
        state = _wait_state(base, job["id"])
        assert (state["frames_done"], state["total"], state["input"]) == (12, None, url)
        rows = _csv_rows(_req(base, f"/api/jobs/{job['id']}/boxes.csv")[1])[1:]
        assert rows == _track_rows(tmp_path, url, BOX, max_frames=12)
        files_written = _req(base, f"/api/jobs/{job['id']}/export", {})[1]["files"]
        assert files_written == ["clip.csv", "clip.txt", "clip.json"]  # no video of a stream
        status, err = _req(base, "/api/jobs", {"input": url, "box": list(BOX), "start": 3})
        assert status == 400 and "a live stream starts at its frame 0" in err["error"]


def test_bad_input_is_a_json_error_and_the_server_runs_on(tmp_path: Path) -> None:
    root = tmp_path / "in"
    _video(root / "clip.mp4", 6)
    (root / "broken.mp4").write_bytes(b"not a video at all" * 50)
    secret = tmp_path / "secret"
    _video(secret / "private.mp4", 4)
    (root / "out-link").symlink_to(secret, target_is_directory=True)
    (root / "link.mp4").symlink_to(secret / "private.mp4")
    ok = (root / "clip.mp4").read_bytes()
    with _served(root, tmp_path / "out", max_upload=len(ok)) as (base, _):
        for name, words in [
            ("../secret/private.mp4", "'..' is not allowed"),
            (str(secret / "private.mp4"), "an absolute path"),
            ("out-link/private.mp4", "leads outside"),
            ("link.mp4", "leads outside"),
            ("none.mp4", "no such file"),
            (f"file://{secret}/private.mp4", "only network streams"),
        ]:
            status, err = _req(base, "/api/input?input=" + urllib.request.quote(name))
            assert status == 404 and words in err["error"], (name, err)
            status, err = _req(base, "/api/jobs", {"input": name, "box": list(BOX)})
            assert status == 400 and words in err["error"], (name, err)
        listed = [e["name"] for e in _req(base, "/api/inputs")[1]["entries"]]
        assert listed == ["broken.mp4", "clip.mp4"]  # the links out are not listed
        assert _req(base, "/api/inputs?dir=out-link")[0] == 404
        bad_boxes = [
            ([1, 2, 3], "expected [x, y, w, h]"),
            ("10,20,16,16", "expected [x, y, w, h]"),
            ([1, 2, "a", 4], "four numbers"),
            ([1, 2, 0, 4], "must be positive"),
            ([200, 20, 16, 16], "outside the frame (96 x 72 pixels)"),
            ([True, 2, 3, 4], "finite numbers"),
        ]
        for box, words in bad_boxes:
            status, err = _req(base, "/api/jobs", {"input": "clip.mp4", "box": box})
            assert status == 400 and words in err["error"], (box, err)
        raw = b'{"input": "clip.mp4", "box": [NaN, 2, 3, 4]}'
        assert "finite" in _req(base, "/api/jobs", raw=raw)[1]["error"]
        status, err = _req(base, "/api/jobs", {"input": "clip.mp4", "box": BOX, "tracker": "x:y"})
        assert status == 400 and "unknown tracker 'x:y'" in err["error"]
        status, err = _req(base, "/api/jobs", {"input": "broken.mp4", "box": list(BOX)})
        assert status == 400 and "broken.mp4: cannot decode video" in err["error"]
        assert _req(base, "/api/jobs", raw=b"{not json")[1]["error"].startswith("the request")
        assert _req(base, "/api/jobs/99")[0] == 404
        # uploads: over the limit refused before reading; a non-video one removed again
        status, err = _req(base, "/api/uploads?name=big.mp4", raw=ok + b"x")
        assert status == 413 and f"limit is {len(ok)} bytes" in err["error"]
        assert not (tmp_path / "out/uploads/big.mp4").exists()
        status, err = _req(base, "/api/uploads?name=small.mp4", raw=b"x" * 100)
        assert status == 400 and "cannot decode video" in err["error"]
        assert not (tmp_path / "out/uploads/small.mp4").exists()
        status, err = _req(base, "/api/uploads?name=../x.mp4", raw=b"x")
        assert status == 400 and "upload name" in err["error"]
        status, up = _req(base, "/api/uploads?name=clip2.mp4", raw=ok)
        assert status == 201 and (up["input"], up["frames"]) == ("upload:clip2.mp4", 6), up
        assert _req(base, "/api/settings")[0] == 200  # still serving
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.2")


def test_ctrl_c_stops_the_server_and_keeps_exports(tmp_path: Path) -> None:
    """Ctrl-C while a job runs: the server ends (exit 0) within the bound, the export written
    before it is whole; a second serve in the same folder starts."""
    _video(tmp_path / "in/short.mp4", 8)
    _video(tmp_path / "in/long.mp4", 800, (160, 120))
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [*EXE, "serve", str(tmp_path / "in"), "--port", "0", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert "serving" in line and "127.0.0.1" in line, line
        base = line.split(" at ", 1)[1].split()[0].rstrip("/")
        job = _req(base, "/api/jobs", {"input": "short.mp4", "box": list(BOX)})[1]
        _wait_state(base, job["id"])
        assert _req(base, f"/api/jobs/{job['id']}/export", {})[0] == 200
        exported = {p.name: p.read_bytes() for p in out.glob("short.*")}
        long = _req(base, "/api/jobs", {"input": "long.mp4", "box": list(BOX)})[1]

        def under_way() -> bool:
            return os.path.exists(out) and proc.poll() is None

        wait_for(
            lambda: _req(base, f"/api/jobs/{long['id']}")[1]["frames_done"] > 0,
            "the long job to track a frame",
            proc=proc,
        )
        t0 = interrupt_mid_run(proc, signal.SIGINT, under_way, "serve with a running job")
        proc.wait(STOP_BOUND_S + 20)
        took = time.monotonic() - t0
        assert proc.returncode == 0, proc.stderr.read() if proc.stderr else ""
        assert took < STOP_BOUND_S, f"serve took {took:.1f} s to stop"
        assert {p.name: p.read_bytes() for p in out.glob("short.*")} == exported
        assert not list(out.glob(".*partial*"))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(30)


def test_track_from_a_later_frame(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``track --start N``: the rows start at N, a sequence starts from its ground truth there;
    a start outside the input is a one-line error (exit 2) that writes nothing."""
    from tosd_track.commands.cli import main

    from .conftest import write_otb_sequence

    gt = np.array([[10 + i, 20, 16, 16] for i in range(12)], dtype=np.float64)
    seq = write_otb_sequence(tmp_path, "S", gt)
    res = track(seq, out=tmp_path / "o", video=False, progress=False, start=5)
    rows = _csv_rows(res.csv.read_text())[1:]
    assert [int(r.split(",")[0]) for r in rows] == list(range(5, 12))
    assert rows[0] == "5,15.00,20.00,16.00,16.00,1.0000,0,1.0000"
    assert len(res.otb.read_text().splitlines()) == 7 and res.frames == 7
    for start, words in (("12", "--start 12: "), ("-1", "--start -1: must be at least 0")):
        assert main(["track", str(seq), "--start", start, "--out", str(tmp_path / "bad")]) == 2
        err = capsys.readouterr().err
        assert words in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "bad").exists()


def test_serve_refuses_bad_options_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from tosd_track.commands.cli import main

    for args, words in [
        ([str(tmp_path / "none")], "none: no such file or folder"),
        ([str(tmp_path), "--tracker", "x:y"], "unknown tracker 'x:y'"),
        ([str(tmp_path), "--max-upload", "0"], "--max-upload 0: must be positive"),
    ]:
        assert main(["serve", *args, "--port", "0"]) == 2
        out = capsys.readouterr()
        assert words in out.err and len(out.err.strip().splitlines()) == 1, out.err
        assert not out.out
