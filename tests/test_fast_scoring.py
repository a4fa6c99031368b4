"""What makes ``tosd-track score`` start and finish fast, and what it must not change: the
one-call reader of regular result files gives exactly the line reader's values and errors,
the plots are drawn without matplotlib, and the command imports no tracker, torch, filterpy or
kornia (nor matplotlib)."""

from __future__ import annotations

import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.conftest import SHARED
from tosd_track.errors import ResultFormatError
from tosd_track.files import textio
from tosd_track.report.charts import Chart, Curve, figure_png, figure_svg, nice_ticks

HEAVY = ("torch", "filterpy", "kornia", "tosd_track.tracker.tosd_tracker", "matplotlib")

# values as result files write them: integers, decimals, exponents, signs, nan, junk
value = st.one_of(
    st.integers(-10_000, 10_000).map(str),
    st.floats(-1e6, 1e6, allow_nan=False).map(lambda v: f"{v:.4f}"),
    st.floats(allow_nan=False, allow_infinity=True).map(repr),
    st.sampled_from(["nan", "-0", "+5", ".5", "5.", "1e3", "1_0", "0x5", "", "x", "1e400"]),
)
line = st.tuples(
    st.lists(value, min_size=1, max_size=5), st.sampled_from([",", ", ", "\t", " ", ",,"])
).map(lambda t: t[1].join(t[0]))


def _line_reader(lines: list[str]) -> list[list[float]] | str:
    """What the line-by-line reader makes of the lines: rows, or the error's text."""
    rows = []
    for lineno, text in enumerate(lines, start=1):
        fields = [f for f in textio._SPLIT.split(text.strip()) if f]
        try:
            values = [float(f) for f in fields]
        except ValueError:
            return f"line {lineno}"
        if np.isinf(values).any() or not values:
            return f"line {lineno}"
        rows.append(values)
    return rows


@given(lines=st.lists(line, min_size=1, max_size=6))
def test_one_call_reader_gives_the_line_readers_values(lines: list[str]) -> None:
    table = textio._uniform_table(lines)
    if table is None:
        return  # left to the line reader
    expected = _line_reader(lines)
    assert isinstance(expected, list), (lines, table)
    assert table.shape == (len(expected), len(expected[0]))
    ref = np.array(expected)
    assert (
        np.array_equal(table, ref, equal_nan=True) and (np.signbit(table) == np.signbit(ref)).all()
    )


@pytest.mark.parametrize(
    ("text", "error"),
    [
        ("1,2,3,4\n,1,2,3\n", ":2: expected 4 values"),
        ("1,2,3,4\n\n1,2,3,4\n", ":2: expected 4 values"),
        ("1,2,3,4\n1,2,3,1e400\n", ":2: infinite value"),
        ("1,2,3,4\n1,2,3,4 # note\n", ":2: expected 4 values"),
        ("1,2,3\n", ":1: expected 4 values"),
    ],
)
def test_one_call_reader_leaves_every_error_to_the_line_reader(
    tmp_path: Path, text: str, error: str
) -> None:
    path = tmp_path / "r.txt"
    path.write_text(text)
    with pytest.raises(ResultFormatError, match=re.escape(error)):
        textio.parse_number_table(path, ResultFormatError, 4, "4 values x,y,w,h")


def test_real_result_files_read_the_same(tmp_path: Path) -> None:
    folder = SHARED / "published" / "results" / "OTB100" / "SiamFC"
    if not folder.is_dir():
        pytest.skip(f"real benchmark data not available: {folder} is absent")
    for name in ("Basketball", "Human4-2", "Board"):
        path = next(
            p
            for p in folder.iterdir()
            if p.stem.lower().replace("-", "_") == name.lower().replace("-", "_")
        )
        lines = textio.read_lines(path, ResultFormatError)
        table = textio.parse_number_table(path, ResultFormatError, 4, "x")
        assert np.array_equal(table, np.array(_line_reader(lines)))


def test_ticks_and_charts() -> None:
    assert nice_ticks(0, 1) == [0, 0.2, 0.4, 0.6, 0.8, 1]
    assert nice_ticks(0, 50) == [0, 10, 20, 30, 40, 50]
    assert nice_ticks(0, 0.5) == [0, 0.1, 0.2, 0.3, 0.4, 0.5]
    x = np.linspace(0, 1, 21)
    y = np.where(x > 0.8, np.nan, 1 - x)  # NaN breaks the line
    chart = Chart(
        (Curve(x, y, "odd<b>&'tracker [0.500]", "#1f77b4"),),
        "Success",
        "t",
        "rate",
        (0.0, 1.0),
        band=(0.2, 0.4),
        band_label="interval",
    )
    svg = figure_svg((chart, chart))
    root = ET.fromstring(svg)  # well-formed, the label escaped
    assert root.get("width") == "1200" and root.get("height") == "480"
    texts = [t.text for t in root.iter("{http://www.w3.org/2000/svg}text")]
    assert "odd<b>&'tracker [0.500]" in texts and texts.count("Success") == 2
    assert len(list(root.iter("{http://www.w3.org/2000/svg}polyline"))) == 2


def test_png_is_drawn_with_its_curve(tmp_path: Path) -> None:
    x = np.linspace(0, 1, 21)
    chart = Chart((Curve(x, 1 - x, "a [0.500]", "#d62728"),), "Success", "t", "rate", (0.0, 1.0))
    path = figure_png((chart,), tmp_path / "success.png")
    img = cv2.imread(str(path))
    assert img.shape == (480, 600, 3) and not list(tmp_path.glob(".*partial*"))
    red = (img[:, :, 2] > 180) & (img[:, :, 1] < 90) & (img[:, :, 0] < 90)
    xs = np.nonzero(red)[1]
    assert red.sum() > 300 and xs.min() < 80 and xs.max() > 560  # the diagonal, end to end
    assert (img < 100).all(axis=2).sum() > 1000  # the frame, ticks and text in black


def _modules_after(code: str, cwd: Path) -> set[str]:
    import subprocess

    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd, timeout=120
    )
    assert out.returncode == 0, out.stderr
    return set(out.stdout.rsplit("MODULES", 1)[1].split())


def test_cli_and_score_import_no_tracker_torch_or_matplotlib(tmp_path: Path) -> None:
    gt = SHARED / "published" / "OTB100.json"
    folder = SHARED / "published" / "results" / "OTB100" / "SiamFC"
    if not gt.is_file() or not folder.is_dir():
        pytest.skip(f"real benchmark data not available: {gt} or {folder} is absent")
    (tmp_path / "res").mkdir()
    (tmp_path / "res" / "SiamFC").symlink_to(folder)
    show = "import sys; print('MODULES', *(m for m in sys.modules if m.split('.')[0] in {'torch', 'filterpy', 'kornia', 'matplotlib'} or m == 'tosd_track.tracker.tosd_tracker'))"
    assert _modules_after("import tosd_track.commands.cli\n" + show, tmp_path) == set()
    run = (
        "import sys\nfrom tosd_track.commands.cli import main\n"
        f"rc = main(['score', 'otb', '--results', 'res', '--gt', {str(gt)!r}, '--out', 'out', '--summary'])\n"
        "assert rc == 0\n" + show
    )
    assert _modules_after(run, tmp_path) == set()
    assert (tmp_path / "out" / "success.png").is_file() and (
        tmp_path / "out" / "report.html"
    ).is_file()


def test_folder_index_sees_every_change(tmp_path: Path) -> None:
    import os

    from tosd_track.results.otb import _INDEXES, find_result_file

    folder = tmp_path / "tracker"
    folder.mkdir()
    (folder / "Crossing.txt").write_text("1,2,3,4\n")
    os.utime(folder, ns=(0, 1_000_000_000))  # settled long ago: its index is kept
    assert find_result_file(folder, "crossing") == folder / "Crossing.txt"
    assert (str(folder), ".txt") in _INDEXES
    (folder / "jogging_1.txt").write_text("1,2,3,4\n")  # changes the folder's mtime
    assert find_result_file(folder, "Jogging-1") == folder / "jogging_1.txt"
    (folder / "Crossing.txt").rename(folder / "CROSSING.txt")
    assert find_result_file(folder, "Crossing") == folder / "CROSSING.txt"
    (folder / "crossing.txt").write_text("1,2,3,4\n")  # now two files match: refused
    with pytest.raises(ResultFormatError, match="both match sequence 'Crossing'"):
        find_result_file(folder, "Crossing")
