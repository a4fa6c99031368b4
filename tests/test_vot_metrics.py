from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from tosd_track.metrics.vot import Trajectory, eao_curve, evaluate_vot
from tosd_track.regions.shapes import regions_to_polygons
from tosd_track.results.vot import find_vot_results, read_vot_result, write_vot_result

# The protocol tests below use geometric overlaps (overlap="exact") so that their figures
# are easy to derive by hand; tests/test_raster.py covers the toolkits' pixel counting.
GT = np.array([[0, 0, 10, 10]] * 12, float)
SIZE = (100, 100)
A = 50 / 150  # IoU of [5, 0, 10, 10] with [0, 0, 10, 10]


def _no_failure() -> Trajectory:
    rows = [[1]] + [[0, 0, 10, 10]] * 9 + [[5, 0, 10, 10], [0, 0, 10, 10]]
    return Trajectory.from_rows(rows)


def _one_failure() -> Trajectory:
    rows = [
        [1],
        *[[0, 0, 10, 10]] * 3,
        [2],
        [0],
        [0],
        [0],
        [0],
        [1],
        [5, 0, 10, 10],
        [0, 0, 10, 10],
    ]
    return Trajectory.from_rows(rows)


def test_accuracy_burnin_and_failures() -> None:
    s = evaluate_vot([[_no_failure()]], [GT], [SIZE], ["s"], overlap="exact")
    # frames 0-9 are the burn-in of the initialization at frame 0
    assert s.accuracy == pytest.approx((A + 1) / 2)
    assert s.failures == 0 and s.robustness == 0
    f = evaluate_vot([[_one_failure()]], [GT], [SIZE], ["s"], overlap="exact")
    assert f.failures == 1 and f.robustness == pytest.approx(100 / 12)
    # every region frame is within 10 frames of an initialization: nothing left, the toolkit says 0
    assert f.accuracy == 0.0


def test_eao_curve_by_hand() -> None:
    t = _one_failure()
    vot = evaluate_vot([[t]], [GT], [SIZE], ["s"], interval=(1, 3), overlap="exact")
    # fragments [0,1,1,1] (failed) and [0, A, 1] (reached the end)
    np.testing.assert_allclose(vot.eao_curve, [0, (1 + A) / 2, (1 + (A + 1) / 2) / 2, 1])
    assert vot.eao == pytest.approx(np.mean([(1 + A) / 2, (1 + (A + 1) / 2) / 2, 1]))
    vot24 = evaluate_vot([[t]], [GT], [SIZE], ["s"], interval=(2, 4), overlap="exact")
    assert vot24.eao == pytest.approx(np.mean([(1 + (A + 1) / 2) / 2, 1]))
    # pysot: one index off, curve[0] = 1, fragments run to the re-initialization
    pys = evaluate_vot(
        [[t]], [GT], [SIZE], ["s"], interval=(2, 4), convention="pysot", overlap="exact"
    )
    assert pys.eao_curve[0] == 1
    assert pys.eao == pytest.approx(np.mean([(1 + A) / 2, (1 + (A + 1) / 2) / 2, 1]))
    assert len(pys.eao_curve) == 10


def test_eao_curve_weights() -> None:
    curve = eao_curve([np.array([0, 1.0, 1.0]), np.array([0, 0.5])], [False, False], [1, 3])
    np.testing.assert_allclose(curve[1], (1 * 1 + 3 * 0.5) / 4)
    assert curve[2] == 1.0


def test_accuracy_weighting_differs_between_conventions() -> None:
    short = Trajectory.from_rows(
        [[1]] + [[0, 0, 10, 10]] * 10 + [[5, 0, 10, 10]]
    )  # after burn-in: 1, A
    gt_long = np.array([[0, 0, 10, 10]] * 22, float)
    long = Trajectory.from_rows([[1]] + [[0, 0, 10, 10]] * 21)  # 12 frames of 1.0
    vot = evaluate_vot([[short], [long]], [GT, gt_long], [SIZE, SIZE], ["a", "b"], overlap="exact")
    assert vot.accuracy == pytest.approx(((1 + A) / 2 * 12 + 1.0 * 22) / 34)
    pys = evaluate_vot(
        [[short], [long]],
        [GT, gt_long],
        [SIZE, SIZE],
        ["a", "b"],
        convention="pysot",
        overlap="exact",
    )
    assert pys.accuracy == pytest.approx((1 + A + 12 * 1.0) / 14)


def test_length_mismatch(recwarn: pytest.WarningsRecorder) -> None:
    t = _no_failure()
    short = Trajectory(t.codes[:-1], t.regions[:-1])
    ok = evaluate_vot([[t], [short]], [GT, GT], [SIZE, SIZE], ["a", "b"])
    assert set(ok.sequences) == {"a"} and "b" in ok.skipped
    assert "11 result lines for 12 ground-truth frames" in str(recwarn.pop(UserWarning).message)
    pys = evaluate_vot([[t], [short]], [GT, GT], [SIZE, SIZE], ["a", "b"], convention="pysot")
    assert pys.n_frames == 23


def test_result_files_round_trip(tmp_path: Path) -> None:
    t = _one_failure()
    write_vot_result(tmp_path / "Trk", "seq", t, times=[0.01] * len(t))
    (path,) = find_vot_results(tmp_path / "Trk", "seq")
    assert path.name == "seq_001.txt"
    assert path.read_text().splitlines()[:5] == [
        "1",
        "0.0000,0.0000,10.0000,10.0000",
        *["0.0000,0.0000,10.0000,10.0000"] * 2,
        "2",
    ]
    assert (path.parent / "seq_001_time.value").is_file()
    back = read_vot_result(path)
    np.testing.assert_array_equal(back.codes, t.codes)
    s1 = evaluate_vot([[t]], [GT], [SIZE], interval=(1, 3))
    s2 = evaluate_vot([[back]], [GT], [SIZE], interval=(1, 3))
    assert (s1.eao, s1.accuracy, s1.failures) == (s2.eao, s2.accuracy, s2.failures)


def test_float_codes_and_bad_lines(tmp_path: Path) -> None:
    p = tmp_path / "x_001.txt"
    p.write_text("1.0\n1,2,3,4\n2.0\n0\n")
    assert read_vot_result(p).codes.tolist() == [1, -1, 2, 0]
    p.write_text("1\n1,2,3\n")
    with pytest.raises(ValueError, match=r"x_001\.txt:2: expected a code"):
        read_vot_result(p)
    p.write_text("1\n3\n")
    with pytest.raises(ValueError, match=r"x_001\.txt:2: code must be 0, 1 or 2"):
        read_vot_result(p)


def _published_runs(published: Path, tracker: str) -> tuple[list, list, list, list]:
    meta = json.loads((published / "VOT2018.json").read_text())
    names = sorted(meta)
    gts = []
    for n in names:
        rows = [np.array(r, float) for r in meta[n]["gt_rect"]]
        # a sequence annotated with rectangles stays rectangles, as the toolkits read it
        gts.append(np.stack(rows) if all(len(r) == 4 for r in rows) else regions_to_polygons(rows))
    sizes = [(meta[n]["width"], meta[n]["height"]) for n in names]
    folder = published / "results" / "VOT2018" / tracker
    runs = [[read_vot_result(p) for p in find_vot_results(folder, n)] for n in names]
    return runs, gts, sizes, names


def test_published_siamban(published: Path) -> None:
    """End to end on real files: SiamBAN's VOT2018 baseline against the pysot JSON, with the
    reference figures of published/SOURCES.md (vot-toolkit 0.9.0 and pysot)."""
    runs, gts, sizes, names = _published_runs(published, "siamban")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        vot = evaluate_vot(runs, gts, sizes, names)
    pys = evaluate_vot(runs, gts, sizes, names, convention="pysot")
    for s in (vot, pys):
        assert s.failures == 63 and s.n_frames == 21356
        assert round(s.robustness, 4) == 0.2950
    assert round(vot.failures_per_sequence, 4) == 1.2200
    assert abs(vot.eao - 0.335521) < 5e-6 and abs(vot.accuracy - 0.585390) < 5e-6
    assert abs(pys.eao - 0.340612) < 5e-6 and abs(pys.accuracy - 0.583054) < 5e-6
    # geometric areas instead of the toolkits' pixels: within 0.01 (README)
    exact = evaluate_vot(runs, gts, sizes, names, overlap="exact")
    assert 0 < vot.accuracy - exact.accuracy < 0.01


def test_published_ocean_length_mismatches(published: Path) -> None:
    runs, gts, sizes, names = _published_runs(published, "Ocean")
    pys = evaluate_vot(runs, gts, sizes, names, convention="pysot")
    assert pys.failures == 47 and pys.n_frames == 21355
    assert abs(pys.eao - 0.384938) < 5e-6 and abs(pys.accuracy - 0.585906) < 5e-6
    with pytest.warns(UserWarning) as caught:
        vot = evaluate_vot(runs, gts, sizes, names)
    messages = [str(w.message) for w in caught]
    assert any("bag: 195 result lines for 196 ground-truth frames" in m for m in messages)
    assert any("fish1: 436 result lines for 366 ground-truth frames" in m for m in messages)
    assert set(vot.skipped) == {"bag", "fish1"} and len(vot.sequences) == 58


def test_conventions_are_strategies() -> None:
    from tosd_track.metrics.vot import (
        CONVENTIONS,
        PysotConvention,
        VOTConvention,
        scoring_convention,
    )

    assert isinstance(scoring_convention("vot"), VOTConvention)
    assert isinstance(scoring_convention("pysot"), PysotConvention)
    assert scoring_convention(CONVENTIONS["pysot"]) is CONVENTIONS["pysot"]
    with pytest.raises(ValueError, match="unknown convention 'otb'"):
        evaluate_vot([[_no_failure()]], [GT], [SIZE], convention="otb")  # type: ignore[arg-type]
    vot, pys = CONVENTIONS["vot"], CONVENTIONS["pysot"]
    # only the VOT toolkit refuses a sequence whose lengths differ
    short = Trajectory(_no_failure().codes[:-1], _no_failure().regions[:-1])
    assert vot.mismatch([short], 12) == "11 result lines for 12 ground-truth frames"
    assert pys.mismatch([short], 12) is None
    # the EAO window: [low, high] against pysot's one index off
    curve = np.arange(10.0)
    assert vot.eao_window(curve, (2, 4)).tolist() == [2, 3, 4]
    assert pys.eao_window(curve, (2, 4)).tolist() == [1, 2, 3]
    # the curve's first point: left as computed (vot), 1 (pysot)
    a, b = curve.copy(), curve.copy()
    vot.start_curve(a)
    pys.start_curve(b)
    assert a[0] == 0 and b[0] == 1
    # fragments of one failure at frame 4, re-initialized at 9: [init, failure) against
    # [start, failure + 5], the latter weighted by its frames within the ground truth
    ov = np.linspace(0.1, 1.2, 12)
    f = VOTConvention.fragments(_one_failure(), ov)
    assert [len(x) for x in f.overlaps] == [4, 3] and f.failed == [True, False]
    g = PysotConvention.fragments(_one_failure(), ov, 12, 5)
    assert [len(x) for x in g.overlaps] == [10, 3] and g.failed == [True, False]
    assert g.weights == [1.0, 3 / (3 + 1e-16)]
    # the same curve from a strategy as from its name
    np.testing.assert_array_equal(
        eao_curve(f.overlaps, f.failed, f.weights, vot), eao_curve(f.overlaps, f.failed, f.weights)
    )


def test_per_tag_accuracy_and_failures() -> None:
    from tosd_track.metrics.vot import FAILURE, INIT, REGION, TagScore

    gt = np.array([[10.0, 10.0, 20.0, 20.0]] * 10)
    codes = np.array([INIT, REGION, REGION, REGION, REGION, FAILURE, 0, 0, 0, 0], np.int8)
    regions = gt.copy()
    regions[codes != REGION] = np.nan
    regions[4] = [20.0, 10.0, 20.0, 20.0]  # half overlapping: IoU 1/3
    traj = Trajectory(codes, regions)
    tags = {"t": np.array([0, 0, 0, 0, 1, 1, 1, 0, 0, 0], bool), "none": np.zeros(10, bool)}
    score = evaluate_vot([[traj]], [gt], [(64, 64)], ["s"], burnin=0, overlap="exact", tags=[tags])
    # tagged frames 4-6: frame 4 counts for accuracy (1/3), frame 5 is the failure
    t = score.tags["t"]
    assert t.accuracy == pytest.approx(1 / 3) and t.failures == 1 and t.n_frames == 3
    assert t.robustness == pytest.approx(100 / 3)
    assert np.isnan(score.tags["none"].accuracy) and score.tags["none"] == TagScore(
        score.tags["none"].accuracy, 0.0, 0
    )
    # without tags, none are scored
    assert not evaluate_vot([[traj]], [gt], [(64, 64)], ["s"], burnin=0).tags
