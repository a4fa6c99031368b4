"""``tosd-track serve``'s page in headless Chromium (issue 27): a box drawn with the mouse on a
shared OTB sequence, tracked to the end, redrawn at a later frame and tracked on from there;
the CSV the page offers is what ``track`` writes from each of those frames with those boxes,
row for row. No console error, no failed request, and every request stays on 127.0.0.1.

Chromium is driven over the DevTools protocol on a pipe (tests/cdp.py); the test skips
without ``/usr/bin/chromium`` (``.ci/run`` installs it) or without ../shared.
"""

from __future__ import annotations

import shutil
import signal
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tosd_track.commands.track import track

from .cdp import CHROMIUM, Browser
from .conftest import EXE, shared_path
from .deadlines import STOP_BOUND_S, wait_for

FRAMES = 30  # of Deer (71 frames, 704 x 400): the test stays short
REDRAW_AT = 20


def _short_sequence(tmp: Path) -> Path:
    """The first FRAMES frames of the shared OTB sequence Deer, copied into ``tmp``."""
    src = shared_path("otb", "Deer")
    seq = tmp / "Deer"
    (seq / "img").mkdir(parents=True)
    for k in range(1, FRAMES + 1):
        shutil.copy(src / "img" / f"{k:04d}.jpg", seq / "img")
    lines = (src / "groundtruth_rect.txt").read_text().splitlines()[:FRAMES]
    (seq / "groundtruth_rect.txt").write_text("\n".join(lines) + "\n")
    return seq


def _drag(page: Browser, box: list[float]) -> list[float]:
    """Draw ``box`` (image pixels) on the frame's canvas with the mouse; the box the page took."""
    r = page.eval(
        "(() => { const c = document.getElementById('frame'), r = c.getBoundingClientRect();"
        " return [r.left, r.top, r.width / c.width, r.height / c.height]; })()"
    )
    left, top, sx, sy = r
    x0, y0 = left + box[0] * sx, top + box[1] * sy
    x1, y1 = left + (box[0] + box[2]) * sx, top + (box[1] + box[3]) * sy
    page.mouse("mousePressed", x0, y0)
    for t in (0.3, 0.7, 1.0):
        page.mouse("mouseMoved", x0 + t * (x1 - x0), y0 + t * (y1 - y0))
    page.mouse("mouseReleased", x1, y1)
    took: list[float] = page.eval("window.tosd.box")
    assert np.allclose(took, box, atol=2), (took, box)
    return took


def _rows(path: Path) -> list[str]:
    return path.read_text().replace("\r\n", "\n").splitlines()[1:]


@pytest.mark.skipif(
    not CHROMIUM.is_file() or shutil.which(str(CHROMIUM)) is None,
    reason="headless Chromium not installed (/usr/bin/chromium: apt-get install chromium)",
)
def test_draw_track_redraw_continue_and_download_in_chromium(tmp_path: Path) -> None:
    seq = _short_sequence(tmp_path / "data")
    gt = np.loadtxt(seq / "groundtruth_rect.txt", delimiter=",")
    server = subprocess.Popen(
        [*EXE, "serve", str(seq), "--port", "0", "--out", str(tmp_path / "out")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    page = None
    try:
        assert server.stdout is not None
        line = server.stdout.readline()
        assert " at http://127.0.0.1:" in line, line
        base = line.split(" at ", 1)[1].split()[0].rstrip("/")
        page = Browser(tmp_path / "profile")
        page.send("Page.navigate", url=base + "/")
        page.wait("document.documentElement.dataset.ready === '1'")
        assert page.eval("window.tosd.info.frames") == FRAMES
        # a box a little off the ground truth, drawn by mouse; space starts tracking
        first = _drag(page, [float(v) for v in gt[0] + [3, -2, 4, 2]])
        page.key(" ", "Space", 32)
        page.wait("window.tosd.job && window.tosd.job.state === 'done'")
        assert page.eval("window.tosd.job.frames_done") == FRAMES
        assert page.eval("window.tosd.frame") == FRAMES - 1  # it followed the tracker
        assert "SR " in page.eval("document.getElementById('scores').textContent")
        assert page.eval("document.querySelectorAll('#plot polyline').length") == 1
        # back to frame REDRAW_AT with the keyboard, redraw there, continue
        for _ in range(FRAMES - 1 - REDRAW_AT):
            page.key("ArrowLeft", "ArrowLeft", 37)
        page.wait(f"window.tosd.frame === {REDRAW_AT} && !window.tosd.loading")
        second = _drag(page, [float(v) for v in gt[REDRAW_AT] + [-2, 2, 0, 0]])
        page.key(" ", "Space", 32)
        page.wait(f"window.tosd.job.state === 'done' && window.tosd.job.start === {REDRAW_AT}")
        assert page.eval("window.tosd.job.hand") == [0, REDRAW_AT]
        # the CSV the page offers, fetched as its link gives it
        csv = page.eval("fetch(document.getElementById('csv').href).then(r => r.text())")
        (tmp_path / "page.csv").write_text(csv, newline="")
        page.eval("document.getElementById('export').click()")
        page.wait("document.querySelectorAll('#files a').length === 4")
        exported: Any = page.eval(
            "fetch(document.querySelector('#files a').href).then(r => r.text())"
        )
        assert exported == csv
        problems, requests = page.problems(), page.requested()
        # a box typed outside the frame: the page says so in words, the server answers on
        page.eval(
            "(() => { const x = document.getElementById('bx'); x.value = 5000;"
            " x.dispatchEvent(new Event('change')); })()"
        )
        page.key(" ", "Space", 32)
        said = page.wait(
            "(() => { const t = document.getElementById('message').textContent;"
            " return t.includes('outside the frame') && t; })()"
        )
        assert "box [5000" in said and "(704 x 400 pixels)" in said, said
        later = page.problems()[len(problems) :]
        assert later and all("400" in p for p in later), later  # that request's answer only
        assert page.eval("fetch('/api/settings').then(r => r.status)") == 200
        requests = page.requested()
    finally:
        if page is not None:
            page.close()
        server.send_signal(signal.SIGINT)
        try:
            server.wait(STOP_BOUND_S)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait(30)
    assert server.returncode == 0, server.stderr.read() if server.stderr else ""
    assert not problems, problems
    assert requests and all(u.startswith(base + "/") for u in requests), requests
    # track from frame 0 with the first box and from REDRAW_AT with the second: the same rows
    a = track(
        seq, tuple(first), out=tmp_path / "a", video=False, progress=False, max_frames=REDRAW_AT
    )
    b = track(seq, tuple(second), out=tmp_path / "b", video=False, progress=False, start=REDRAW_AT)
    rows = _rows(tmp_path / "page.csv")
    assert len(rows) == FRAMES
    assert rows == _rows(a.csv) + _rows(b.csv)
    wait_for(lambda: (tmp_path / "out/Deer.mp4").is_file(), "the exported video", 5)
