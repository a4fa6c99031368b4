"""Multistart (VOT-ST2020-2022 baseline) scoring against vot-toolkit 0.7.4's analyses.

The pinned figures were produced by vot-toolkit 0.7.4 (attributee 0.1.9, its own venv): a
workspace on the VOT2020-like copy of ``../shared/data/vot`` made by
:func:`make_vot2020_like` (bag, ball1, book), with the result files written by
:func:`write_runs` below, and a stack with the VOT2020 ``baseline`` analyses
(``multistart_eao_score`` low 115 high 755, ``multistart_eao_curve`` high 755,
``multistart_average_ar``); ``vot analysis --workspace WS masks boxes --format json``.
"""

from __future__ import annotations

import json
import math
import struct
from pathlib import Path

import cv2
import numpy as np
import pytest

from tosd_track.commands.score import score_stack
from tosd_track.datasets.vot import load_vot, load_vot_sequence
from tosd_track.datasets.vot2020_like import anchor_values, make_vot2020_like
from tosd_track.errors import DatasetError, ResultFormatError
from tosd_track.evaluation.multistart_run import run_multistart, write_multistart_runs
from tosd_track.metrics.multistart import (
    anchor_frames,
    evaluate_multistart,
    failure_frame,
    multistart_sequence,
    run_frames,
)
from tosd_track.regions.lists import RECTANGLE, SPECIAL, RegionList
from tosd_track.regions.masks import MaskRegion
from tosd_track.results import read_vot_result
from tosd_track.results.multistart import (
    read_multistart_runs,
    read_region_file,
    write_multistart_run,
)
from tosd_track.tracker.tosd_tracker import TrackResult

from .conftest import run_cli, shared_path


def write_runs(data: Path, results: Path, seed: int = 7) -> None:
    """Seeded synthetic multistart results of two trackers for the sequences in ``data``: masks
    (the ground truth moved by jitter and, from a random frame on, a growing drift) and
    rectangles (the masks' boxes, rescaled, drifting half as fast), with unknown frames now and
    then."""
    rng = np.random.default_rng(seed)
    for seq in load_vot(data):
        gt = seq.toolkit_regions
        assert gt is not None
        forward, backward = anchor_frames(seq.values["anchor"])
        for a, rev in [(f, False) for f in forward] + [(b, True) for b in backward]:
            frames = run_frames(len(seq), a, rev)
            drift_at = int(rng.integers(5, 3 * len(frames))) if rng.uniform() < 0.7 else 10**9
            masks: list[int | np.ndarray | MaskRegion] = [1]
            boxes: list[int | np.ndarray | MaskRegion] = [1]
            dx = 0.0
            for k, f in enumerate(frames[1:], 1):
                m = gt.masks[int(f)]
                dx += rng.uniform(2, 9) if k >= drift_at else 0.0
                jx, jy = rng.normal(0, 2, 2)
                if rng.uniform() < 0.03:
                    masks.append(0)
                    boxes.append(0)
                    continue
                masks.append(MaskRegion(int(m.x + dx + jx), int(m.y + jy), m.mask))
                h, w = m.mask.shape
                s = rng.uniform(0.8, 1.2, 2)
                boxes.append(np.array([m.x + dx / 2 + jx, m.y + jy, w * s[0], h * s[1]]))
            for name, items in (("masks", masks), ("boxes", boxes)):
                write_multistart_run(results / name, seq.name, a, RegionList.build(items))


def _anchors(values: np.ndarray) -> list[int]:
    forward, backward = anchor_frames(values)
    return [*forward, *backward]


@pytest.fixture(scope="module")
def vot2020_like(tmp_path_factory: pytest.TempPathFactory) -> Path:
    dst = tmp_path_factory.mktemp("v20") / "data"
    make_vot2020_like(shared_path("vot"), dst, sequences=["bag", "ball1", "book"])
    return dst


# vot-toolkit 0.7.4 on the files write_runs makes (see the module docstring):
# tracker: (eaoscore, accuracy, robustness, curve[115], curve[200])
TOOLKIT = {
    "masks": (
        0.15648079251330754,
        0.8521921074120324,
        0.8830134565070407,
        0.6776632172709312,
        0.20826139080998898,
    ),
    "boxes": (
        0.12354432055482145,
        0.603339761999627,
        0.9007389687509187,
        0.48250643541555904,
        0.17580962410541853,
    ),
}


@pytest.mark.parametrize("tracker", ["masks", "boxes"])
def test_multistart_figures_are_the_toolkits(
    vot2020_like: Path, tmp_path: Path, tracker: str
) -> None:
    write_runs(vot2020_like, tmp_path)
    seqs = load_vot(vot2020_like)
    runs = [
        read_multistart_runs(tmp_path / tracker, s.name, _anchors(s.values["anchor"])) for s in seqs
    ]
    score = evaluate_multistart(
        runs,
        [s.toolkit_regions for s in seqs],  # type: ignore[misc]
        [s.values["anchor"] for s in seqs],
        [s.size for s in seqs],
        [s.name for s in seqs],
    )
    eao, acc, rob, c115, c200 = TOOLKIT[tracker]
    assert len(score.eao_curve) == 755
    got = (score.eao, score.accuracy, score.robustness, score.eao_curve[115], score.eao_curve[200])
    np.testing.assert_allclose(got, (eao, acc, rob, c115, c200), rtol=0, atol=1e-9)


def test_failure_counts_the_initialisation_frame() -> None:
    # frame 0 (the initialisation, overlap 0) starts the run of 3 low frames: failure at 0
    assert failure_frame([0, 0.05, 0.1, 0.9], [False] * 4, grace=3) == 0
    assert failure_frame([0, 0.5, 0.1, 0.0, 0.05, 0.9], [False] * 6, grace=3) == 2
    # low overlaps on empty ground truth do not count
    assert failure_frame([0, 0.5, 0.1, 0.0, 0.05], [False, False, True, False, False], 3) == 5
    assert failure_frame([0, 0, 0], [False] * 3, grace=0) == 3


def test_eao_curve_of_one_failed_run() -> None:
    # overlaps 0, 1, 1, 0 ... failed at frame 3 (grace 1, threshold 0.1): phi[j] = mean of
    # o[1..j] inside the run; past its end, sum(o[1:3]) / (j - 1) (the toolkit's divisor)
    s = multistart_sequence([[0.0, 1.0, 1.0, 0.0, 1.0]], [[False] * 5], 5, high=8, grace=1)
    assert s.progress == 0 and s.accuracy == 0.0  # frame 0 already fails with grace 1
    s = multistart_sequence([[0.5, 1.0, 1.0, 0.0, 1.0]], [[False] * 5], 5, high=8, grace=1)
    assert s.progress == 3 and s.accuracy == pytest.approx(2.5 / 3)
    np.testing.assert_allclose(s.phi, [0, 1, 1, 2 / 3, 0.5, 2 / 4, 2 / 5, 2 / 6])


def test_missing_runs_and_anchors_are_named(vot2020_like: Path, tmp_path: Path) -> None:
    seq = load_vot(vot2020_like)[0]
    with pytest.raises(ResultFormatError, match=r"bag_00000050\.bin: missing"):
        read_multistart_runs(tmp_path, "bag", [50])
    gt = seq.toolkit_regions
    assert gt is not None
    with pytest.raises(DatasetError, match="sequence bag: no anchor frames"):
        evaluate_multistart([{}], [gt], [np.zeros(len(seq))], [seq.size], ["bag"])
    short = {0: RegionList.build([1, 0])}
    with pytest.raises(ResultFormatError, match="the run from anchor 0 has 2 frames, expected 196"):
        evaluate_multistart([short], [gt], [seq.values["anchor"]], [seq.size], ["bag"])


class _Recorder:
    """A tracker that keeps its first box and notes the frames it is shown (their grey level)."""

    def __init__(self) -> None:
        self.seen: list[int] = []
        self.box = (0.0, 0.0, 0.0, 0.0)

    def init(self, frame: np.ndarray, box: tuple[float, float, float, float]) -> None:
        self.seen.append(int(frame[0, 0, 0]))
        self.box = box

    def update(self, frame: np.ndarray) -> TrackResult:
        self.seen.append(int(frame[0, 0, 0]))
        mask = np.ones((2, 3), bool)
        return TrackResult(self.box, 1.0, False, self.box, mask, (4, 5))


def _graded_sequence(root: Path, n: int) -> Path:
    seq = root / "g"
    (seq / "color").mkdir(parents=True)
    for i in range(n):  # frame i has grey level 10 * i
        cv2.imwrite(str(seq / "color" / f"{i + 1:08d}.png"), np.full((30, 40, 3), 10 * i, np.uint8))
    (seq / "groundtruth.txt").write_text("m10,8,6,5,0,30\n" * n)
    (seq / "anchor.value").write_text("".join(f"{int(v)}\n" for v in anchor_values(n, 3)))
    return seq


def test_multistart_runs_go_forward_and_backward_from_each_anchor(tmp_path: Path) -> None:
    seq = load_vot_sequence(_graded_sequence(tmp_path, 7))  # anchors 0, 3 forward; 6 backward
    tracker = _Recorder()
    runs = run_multistart(tracker, seq, output="mask")
    assert [(r.anchor, r.reverse, len(r.regions)) for r in runs] == [
        (0, False, 7),
        (3, False, 4),
        (6, True, 7),
    ]
    assert tracker.seen == [0, 10, 20, 30, 40, 50, 60, 30, 40, 50, 60, 60, 50, 40, 30, 20, 10, 0]
    # the toolkit's rectangle of the 6 x 5 mask at (10, 8): w = right - left = 5, h = 4
    assert tracker.box == (10.0, 8.0, 5.0, 4.0)
    first = runs[0].regions
    assert first.kinds[0] == 0 and first.codes[0] == 1 and first.masks[1].x == 4
    write_multistart_runs(tmp_path / "res" / "t", seq, runs)
    back = read_multistart_runs(tmp_path / "res" / "t", "g", [0, 3, 6])
    assert back[6].kinds.tolist() == runs[2].regions.kinds.tolist()
    assert (tmp_path / "res/t/baseline/g/g_00000006_time.value").read_text().count("\n") == 7
    boxes = run_multistart(_Recorder(), seq)[1].regions
    np.testing.assert_array_equal(boxes.params[1], [10, 8, 5, 4])


def test_multistart_needs_anchors(tmp_path: Path) -> None:
    seq_dir = _graded_sequence(tmp_path, 4)
    (seq_dir / "anchor.value").write_text("0\n0\n0\n0\n")
    with pytest.raises(DatasetError, match="sequence g: no anchor frames"):
        run_multistart(_Recorder(), load_vot_sequence(seq_dir))


def test_score_vot_stack_command(vot2020_like: Path, tmp_path: Path) -> None:
    write_runs(vot2020_like, tmp_path / "results")
    out = tmp_path / "out"
    args = ["score", "vot", "--stack", "vot2020/shortterm", "--results", str(tmp_path / "results")]
    done = run_cli(*args, "--data", str(vot2020_like), "--out", str(out))
    assert done.returncode == 0, done.stderr
    report = json.loads((out / "report.json").read_text())
    assert report["schema"] == "tosd-track-report" and report["stack"] == "vot2020/shortterm"
    for tracker, (eao, acc, rob, _, _) in TOOLKIT.items():
        f = report["trackers"][tracker]["baseline"]
        np.testing.assert_allclose(
            [f["eao"], f["accuracy"], f["robustness"]], [eao, acc, rob], atol=1e-9
        )
    assert "## baseline (multistart)" in done.stdout
    assert "| masks | 0.1565 | 0.8522 | 0.8830 |" in done.stdout
    # results of another stack (VOT2018's supervised files): one line naming a missing run
    sup = tmp_path / "sup" / "t" / "baseline" / "bag"
    sup.mkdir(parents=True)
    (sup / "bag_001.txt").write_text("1\n")
    bad = run_cli(*args[:4], "--results", str(tmp_path / "sup"), "--data", str(vot2020_like))
    assert bad.returncode == 2 and "bag_00000000.bin: missing" in bad.stderr
    assert "Traceback" not in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
    # a dataset without anchors (VOT2018's sequences as they are)
    plain = run_cli(*args, "--data", str(shared_path("vot")))
    assert plain.returncode == 2 and "no anchor.value (multistart needs anchors)" in plain.stderr


def test_multistart_results_scored_as_supervised_say_so(vot2020_like: Path, tmp_path: Path) -> None:
    write_runs(vot2020_like, tmp_path / "results")
    done = run_cli(
        "score", "vot", "--results", str(tmp_path / "results"), "--data", str(vot2020_like)
    )
    assert done.returncode == 2
    assert "a multistart (VOT2020+) run, not a supervised one" in done.stderr
    assert "--stack vot2020/shortterm" in done.stderr and "Traceback" not in done.stderr


def _rectangles_bin(rows: list[tuple[float, float, float, float]]) -> bytes:
    """A binary trajectory: the initialisation code, then one rectangle a frame."""
    head = struct.pack("<hI", 1, len(rows) + 1) + struct.pack("<BI", 0, 1)
    return head + b"".join(struct.pack("<Bffff", 1, *r) for r in rows)


def test_non_finite_regions_read_alike_in_bin_and_txt(tmp_path: Path) -> None:
    """NaN: unknown (code 0) in both forms, as the toolkit's text reader reads it; infinity:
    an error naming the frame or line (issue 28, 7)."""
    rows = [(10.0, 10.0, 20.0, 20.0), (math.nan, 10.0, 20.0, 20.0), (1e30, 1e30, 1e30, 1e30)]
    (tmp_path / "a.bin").write_bytes(_rectangles_bin(rows))
    (tmp_path / "a.txt").write_text("1\n" + "".join(",".join(map(str, r)) + "\n" for r in rows))
    b, t = read_region_file(tmp_path / "a.bin"), read_region_file(tmp_path / "a.txt")
    assert b.kinds.tolist() == t.kinds.tolist() == [SPECIAL, RECTANGLE, SPECIAL, RECTANGLE]
    assert b.codes.tolist() == t.codes.tolist() == [1, 0, 0, 0]
    np.testing.assert_allclose(b.params, t.params, rtol=1e-6)
    (tmp_path / "b.bin").write_bytes(_rectangles_bin([rows[0], (1.0, 2.0, math.inf, 4.0)]))
    (tmp_path / "b.txt").write_text("1\n10,10,20,20\n1,2,-inf,4\n")
    with pytest.raises(ResultFormatError, match=r"b\.bin: frame 3: infinite coordinate"):
        read_region_file(tmp_path / "b.bin")
    with pytest.raises(ResultFormatError, match=r"b\.txt:3: infinite value in '1,2,-inf,4'"):
        read_region_file(tmp_path / "b.txt")


def test_score_stack_on_non_finite_bin_rectangles(tmp_path: Path) -> None:
    make_vot2020_like(shared_path("vot"), tmp_path / "data", sequences=["ball1"])
    good = (10.0, 10.0, 20.0, 20.0)
    reports = {}
    for name, bad in (("nan", math.nan), ("inf", math.inf), ("txt", math.nan)):
        run = tmp_path / name / "t" / "unsupervised" / "ball1"
        run.mkdir(parents=True)
        rows = [good] * 50 + [(bad, 10.0, 20.0, 20.0)] + [good] * 53
        if name == "txt":
            text = "1\n" + "".join(",".join(map(str, r)) + "\n" for r in rows)
            (run / "ball1_001.txt").write_text(text)
        else:
            (run / "ball1_001.bin").write_bytes(_rectangles_bin(rows))
        args = ["score", "vot", "--stack", "vot2020/shortterm", "--results", str(tmp_path / name)]
        done = run_cli(*args, "--data", str(tmp_path / "data"), "--out", str(tmp_path / f"o{name}"))
        assert "Traceback" not in done.stderr, done.stderr
        if name == "inf":
            assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
            assert "ball1_001.bin: frame 52: infinite coordinate in a rectangle" in done.stderr
        else:
            assert done.returncode == 0, done.stderr
            reports[name] = json.loads((tmp_path / f"o{name}" / "report.json").read_text())
    assert reports["nan"]["trackers"] == reports["txt"]["trackers"]


def test_supervised_runs_refuse_an_infinity_in_bin_as_in_txt(tmp_path: Path) -> None:
    """``score vot`` (supervised): a .bin infinity was scored while the same .txt row was
    refused; both are refused now, naming the frame or line; NaN reads alike in both."""
    rows = [(10.0, 10.0, 20.0, 20.0), (math.inf, 10.0, 20.0, 20.0)]
    (tmp_path / "s_001.bin").write_bytes(_rectangles_bin(rows))
    (tmp_path / "s_001.txt").write_text("1\n10,10,20,20\ninf,10,20,20\n")
    with pytest.raises(ResultFormatError, match=r"s_001\.bin: frame 3: infinite coordinate"):
        read_vot_result(tmp_path / "s_001.bin")
    with pytest.raises(ResultFormatError, match=r"s_001\.txt:3: infinite value"):
        read_vot_result(tmp_path / "s_001.txt")
    (tmp_path / "n_001.bin").write_bytes(_rectangles_bin([rows[0], (math.nan, 1.0, 2.0, 3.0)]))
    (tmp_path / "n_001.txt").write_text("1\n10,10,20,20\nnan,1,2,3\n")
    b, t = read_vot_result(tmp_path / "n_001.bin"), read_vot_result(tmp_path / "n_001.txt")
    np.testing.assert_array_equal(b.codes, t.codes)
    np.testing.assert_array_equal(b.regions, t.regions)


def test_stack_report_and_plots_replaced_together(
    vot2020_like: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A stack report whose plots fail leaves the previous report.json and plots as they were
    (issue 28, 8: the report's files are replaced together or not at all)."""
    write_runs(vot2020_like, tmp_path / "results")
    out = tmp_path / "out"
    score_stack("vot2020/shortterm", tmp_path / "results", vot2020_like, out=out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert "report.json" in before and any(n.endswith(".png") for n in before)
    write_runs(vot2020_like, tmp_path / "results", seed=8)  # other figures

    def broken(*args: object, **kwargs: object) -> list[Path]:
        raise RuntimeError("a plot failed")

    monkeypatch.setattr("tosd_track.report.charts.figure_png", broken)
    with pytest.raises(RuntimeError, match="a plot failed"):
        score_stack("vot2020/shortterm", tmp_path / "results", vot2020_like, out=out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
