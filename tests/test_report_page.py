"""``report.html``: the self-contained page that ``bench`` and ``score`` write beside report.json.

The unit tests read the page with the standard library's HTML parser (tables, images, links);
the browser test opens it in headless Chromium (``/usr/bin/chromium``, Debian's ``chromium``
package; ``.ci/run`` installs it), takes a screenshot and reads the page's own check of its
images and script errors (``<html data-check="images-ok:N/M errors:K">``).
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import cv2
import numpy as np
import pytest

from tosd_track.commands.score import score
from tosd_track.evaluation.experiments import one_pass_stack
from tosd_track.report.html import render_html_report, worst_frames
from tosd_track.report.tables import write_report

from .conftest import run_cli, write_otb_sequence

CHROMIUM = Path("/usr/bin/chromium")
# a tracker folder name that HTML must escape
ODD = "odd<b>&'tracker"


class _Page(HTMLParser):
    """Rows (cell texts) of each table by id, every img src, every href/src value."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: dict[str, list[list[str]]] = {}
        self.images: list[str] = []
        self.links: list[str] = []
        self.check: str | None = None
        self._table: str | None = None
        self._in_body = False
        self._cell: list[str] | None = None
        self._depth = 0  # nested tags inside a cell

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if tag == "html":
            self.check = a.get("data-check")
        for key in ("src", "href"):
            if a.get(key) is not None:
                self.links.append(str(a[key]))
        if tag == "img":
            self.images.append(str(a.get("src")))
        if tag == "table":
            self._table = a.get("id") or ""
            self.tables[self._table] = []
        elif tag == "tbody":
            self._in_body = True
        elif tag == "tr" and self._in_body and self._table is not None:
            self.tables[self._table].append([])
        elif tag == "td" and self._in_body:
            self._cell = []

    def handle_endtag(self, tag: str) -> None:
        if tag == "td" and self._cell is not None and self._table is not None:
            self.tables[self._table][-1].append(" ".join("".join(self._cell).split()))
            self._cell = None
        elif tag == "tbody":
            self._in_body = False
        elif tag == "table":
            self._table = None

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)


def _parse(html: str) -> _Page:
    page = _Page()
    page.feed(html)
    return page


def _textured(rng: np.random.Generator, w: int = 96, h: int = 72) -> np.ndarray:
    img = rng.integers(0, 255, (h // 8, w // 8, 3), dtype=np.uint8)
    return cv2.resize(img, (w, h), interpolation=cv2.INTER_NEAREST)


def _otb(tmp_path: Path) -> tuple[Path, Path]:
    """Two sequences (A: 30 frames, B: 20) of textured frames and two trackers' results:
    ``good`` near the ground truth, and ``ODD``, off by a growing shift."""
    rng = np.random.default_rng(0)
    data, results = tmp_path / "data", tmp_path / "results"
    for name, n in (("A", 30), ("B", 20)):
        gt = np.array([[20 + i, 15 + i / 2, 24, 18] for i in range(n)], dtype=np.float64)
        seq = write_otb_sequence(data, name, gt)
        for k in range(n):
            cv2.imwrite(str(seq / "img" / f"{k + 1:04d}.jpg"), _textured(rng))
        good = gt + rng.normal(0, 1, gt.shape)
        bad = gt + np.arange(n)[:, None] * np.array([1.5, 0.5, 0, 0])
        for tracker, boxes in (("good", good), (ODD, bad)):
            boxes[0] = gt[0]
            (results / tracker).mkdir(parents=True, exist_ok=True)
            np.savetxt(results / tracker / f"{name}.txt", boxes, fmt="%.2f", delimiter=",")
    return data, results


def _no_external(page: _Page, html: str) -> None:
    assert page.links, "the page has no src/href at all"
    external = [u for u in page.links if not (u.startswith("data:") or u.startswith("#"))]
    assert not external, f"external src/href: {external[:3]}"
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", html, re.I)
    assert "<link" not in html and "@import" not in html


def test_page_of_a_scored_otb_folder(tmp_path: Path) -> None:
    data, results = _otb(tmp_path)
    report = score("otb", results, data=data, out=tmp_path / "out")
    html = (tmp_path / "out/report.html").read_text(encoding="utf-8")
    page = _parse(html)
    # the summary: one row per tracker, the name escaped, figures as in report.json
    rows = page.tables["summary-table"]
    assert [r[0] for r in rows] == list(report["trackers"]) == ["good", ODD]
    assert rows[0][1] == f"{report['trackers']['good']['onepass']['sr']:.4f}"
    assert "odd&lt;b&gt;&amp;&#39;tracker" in html and ODD not in html
    # one row per sequence, with both trackers' SR and PR and three thumbnails
    seq_rows = page.tables["sequence-table"]
    assert [r[0] for r in seq_rows] == ["A", "B"] and seq_rows[0][1] == "30"
    b = report["trackers"]["good"]["onepass"]["sequences"]["B"]
    assert seq_rows[1][2] == f"{b['sr']:.3f} / {b['pr']:.3f}"
    thumbs = [s for s in page.images if s.startswith("data:image/jpeg;base64,")]
    plots = [s for s in page.images if s.startswith("data:image/svg+xml;base64,")]
    assert len(thumbs) == 6 and len(plots) == 3  # success, precision, normalized precision
    assert len(page.images) == len(thumbs) + len(plots)
    jpg = cv2.imdecode(
        np.frombuffer(__import__("base64").b64decode(thumbs[0].split(",", 1)[1]), np.uint8),
        cv2.IMREAD_COLOR,
    )
    assert jpg.shape[1] == 160 and jpg.shape[0] == 120
    assert "no thumbnails" not in html
    _no_external(page, html)
    assert page.check == "pending"  # set by the page's script once loaded in a browser


def test_page_without_frames_and_with_attributes(tmp_path: Path) -> None:
    """A pysot JSON scored without its images: attribute plots, and a note instead of
    thumbnails."""
    _, results = _otb(tmp_path)
    gt = {
        name: {
            "video_dir": name,
            "init_rect": [20, 15, 24, 18],
            "img_names": [f"{name}/img/{k + 1:04d}.jpg" for k in range(n)],
            "gt_rect": [[20 + i, 15 + i / 2, 24, 18] for i in range(n)],
            "attr": attrs,
        }
        for name, n, attrs in (("A", 30, ["Occlusion", "Fast Motion"]), ("B", 20, ["Occlusion"]))
    }
    (tmp_path / "set.json").write_text(json.dumps(gt))
    score("otb", results, gt=tmp_path / "set.json", out=tmp_path / "out")
    html = (tmp_path / "out/report.html").read_text(encoding="utf-8")
    page = _parse(html)
    assert "frames are not on disk" in html
    assert not [s for s in page.images if s.startswith("data:image/jpeg")]
    assert 'alt="attribute Fast Motion"' in html and 'alt="attribute Occlusion"' in html
    assert len(page.images) == 3 + 2
    assert page.tables["sequence-table"][0][-1] == ""  # no strip
    _no_external(page, html)


def test_page_of_a_vot_report(tmp_path: Path) -> None:
    """A supervised report: the EAO curve, accuracy and failures per sequence, thumbnails from
    the frames where the tracker has a box."""
    rng = np.random.default_rng(1)
    root, n = tmp_path / "vot", 40
    (root / "S").mkdir(parents=True)
    (root / "list.txt").write_text("S\n")
    gt = np.array([[20 + i / 2, 15, 24, 18] for i in range(n)])
    for k in range(n):
        cv2.imwrite(str(root / "S" / f"{k + 1:08d}.jpg"), _textured(rng))
    poly = [f"{x},{y},{x + w},{y},{x + w},{y + h},{x},{y + h}" for x, y, w, h in gt]
    (root / "S/groundtruth.txt").write_text("\n".join(poly) + "\n")
    shift = np.array([[i % 3, 0, 0, 0] for i in range(n)])  # a jitter of 0-2 px
    lines = ["1"] + [",".join(f"{v:.2f}" for v in b) for b in (gt + shift)[1:]]
    lines[10:16] = ["2", "0", "0", "0", "0", "1"]
    res = tmp_path / "res/T/baseline/S"
    res.mkdir(parents=True)
    (res / "S_001.txt").write_text("\n".join(lines) + "\n")
    report = score("vot", tmp_path / "res", data=root, out=tmp_path / "out", interval=(5, 30))
    assert report["trackers"]["T"]["baseline"]["failures"] == 1
    html = (tmp_path / "out/report.html").read_text(encoding="utf-8")
    page = _parse(html)
    assert page.tables["summary-table"][0][0] == "T"
    assert page.tables["sequence-table"][0][:2] == ["S", "40"]
    a = report["trackers"]["T"]["baseline"]["sequences"]["S"]["accuracy"]
    assert page.tables["sequence-table"][0][2] == f"{a:.3f} / 1"  # accuracy / failures
    assert 'alt="EAO curve"' in html and "attribute" not in html
    assert len([s for s in page.images if s.startswith("data:image/jpeg")]) == 3
    _no_external(page, html)


def test_page_without_sequences_or_results(tmp_path: Path) -> None:
    """Existing callers of write_report (no sequences, no result folders) get a page too."""
    data, results = _otb(tmp_path)
    report = score("otb", results, data=data)
    stack = one_pass_stack("otb")
    paths = write_report(report, tmp_path / "out", stack)
    assert tmp_path / "out/report.html" in paths
    html = (tmp_path / "out/report.html").read_text(encoding="utf-8")
    assert "No sequences were given" in html
    assert "result folders were not given" in render_html_report(
        report, stack, sequences=stack.load(data)
    )


def test_worst_frames() -> None:
    ious = np.array([[1.0, 1.0], [0.2, np.nan], [0.1, 0.3], [0.9, 0.8], [np.nan, np.nan], [0.5, 0]])
    assert worst_frames(ious, 2) == [1, 2]  # means 0.2, 0.2, 0.25 (frame 0 never)
    assert worst_frames(ious, 10) == [1, 2, 3, 5]  # frame 4 unknown
    assert worst_frames(np.full((5, 1), np.nan)) == [] and worst_frames(np.zeros((0, 2))) == []


def _chromium(*args: str, profile: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [
            str(CHROMIUM),
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={profile}",
            "--enable-logging=stderr",
            "--v=0",
            *args,
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.mark.skipif(
    not CHROMIUM.is_file() or shutil.which(str(CHROMIUM)) is None,
    reason="headless Chromium not installed (/usr/bin/chromium: apt-get install chromium)",
)
def test_page_in_headless_chromium(tmp_path: Path) -> None:
    data, results = _otb(tmp_path)
    score("otb", results, data=data, out=tmp_path / "out")
    page_path = tmp_path / "out/report.html"
    n_images = len(_parse(page_path.read_text(encoding="utf-8")).images)
    url = page_path.resolve().as_uri()
    shot = tmp_path / "page.png"
    out = _chromium(
        f"--screenshot={shot}", "--window-size=1280,2000", url, profile=tmp_path / "profile"
    )
    assert shot.is_file(), out.stderr[-2000:]
    png = cv2.imread(str(shot), cv2.IMREAD_COLOR)
    assert png is not None and png.shape[:2] == (2000, 1280)
    assert shot.stat().st_size > 20_000 and float(png.std()) > 10  # not a blank page
    dom = _chromium("--dump-dom", url, profile=tmp_path / "profile")
    assert dom.returncode == 0, dom.stderr[-2000:]
    check = re.search(r'<html[^>]*data-check="([^"]*)"', dom.stdout)
    assert check is not None, dom.stdout[:500]
    assert check.group(1) == f"images-ok:{n_images}/{n_images} errors:0"
    for run in (out, dom):
        console = [
            line
            for line in run.stderr.splitlines()
            if "CONSOLE" in line or "Uncaught" in line or "Content Security Policy" in line
        ]
        assert not console, console


@pytest.mark.parametrize("line", ["1e308,1e308,1e308,1e308", "1e10,1e10,10,10", "-1e300,5,1e300,9"])
def test_huge_boxes_never_break_the_page(tmp_path: Path, line: str) -> None:
    """Issue 28, 8: boxes far outside the frame are drawn clipped (OpenCV takes 32-bit
    coordinates); the command exits 0 with the whole report."""
    data, results = _otb(tmp_path)
    n = len((results / "good" / "A.txt").read_text().splitlines())
    first = (results / "good" / "A.txt").read_text().splitlines()[0]
    (results / "good" / "A.txt").write_text(first + "\n" + f"{line}\n" * (n - 1))
    out = tmp_path / "o"
    done = run_cli(
        "score", "otb", "--results", str(results), "--data", str(data), "--out", str(out)
    )
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    page = _parse((out / "report.html").read_text(encoding="utf-8"))
    assert len([s for s in page.images if s.startswith("data:image/jpeg;base64,")]) == 6


def test_report_files_are_replaced_together_or_not_at_all(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    data, results = _otb(tmp_path)
    out = tmp_path / "out"
    score("otb", results, data=data, out=out)
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert {"report.json", "report.md", "report.html", "success.png"} <= set(before)
    shutil.rmtree(results / ODD)  # a different report...

    def broken(*args: object, **kwargs: object) -> str:
        raise RuntimeError("the page failed")

    monkeypatch.setattr("tosd_track.report.html.render_html_report", broken)
    with pytest.raises(RuntimeError, match="the page failed"):  # ...whose page fails last
        score("otb", results, data=data, out=out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # nothing touched or left
    monkeypatch.undo()
    paths = write_report(score("otb", results, data=data), out, one_pass_stack("otb"), plots=True)
    assert all(p.parent == out and p.is_file() for p in paths)
    after = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert all(after[n] != before[n] for n in ("report.json", "report.md", "report.html"))
    assert not [p for p in out.iterdir() if p.name.startswith(".report.")]
