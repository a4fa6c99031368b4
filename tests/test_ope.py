from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tosd_track.metrics.conventions import score_one_pass
from tosd_track.metrics.ope import evaluate_ope, score_sequence
from tosd_track.metrics.ope_rules import GOT10K
from tosd_track.results import find_result_file, read_otb_result

got10k_metrics = pytest.importorskip("got10k.utils.metrics")


def _got10k_curves(pred: np.ndarray, gt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """got10k's ExperimentOTB.report steps, called on the got10k package itself."""
    pred = pred.copy()
    pred[0] = gt[0]
    ious = got10k_metrics.rect_iou(pred, gt)
    ces = got10k_metrics.center_error(pred, gt)
    succ = np.mean(ious[:, None] > np.linspace(0, 1, 21)[None, :], axis=0)
    prec = np.mean(ces[:, None] <= np.arange(0, 51)[None, :], axis=0)
    return succ, prec


def _random_set(seed: int, n_seq: int = 12, integer: bool = False) -> tuple[list, list]:
    rng = np.random.default_rng(seed)
    gts, preds = [], []
    for _ in range(n_seq):
        n = int(rng.integers(5, 200))
        gt = np.c_[rng.uniform(0, 300, (n, 2)), rng.uniform(2, 80, (n, 2))]
        pred = gt + rng.normal(0, rng.uniform(1, 30), gt.shape)
        pred[:, 2:] = np.abs(pred[:, 2:]) + 1
        if integer:
            gt, pred = gt.round(), pred.round()
        gts.append(gt)
        preds.append(pred)
    return preds, gts


@settings(deadline=None, max_examples=25)
@given(st.integers(0, 2**31 - 1), st.booleans())
def test_equals_got10k_on_random_boxes(seed: int, integer: bool) -> None:
    preds, gts = _random_set(seed, integer=integer)
    ours = evaluate_ope(preds, gts)
    ref = [_got10k_curves(p, g) for p, g in zip(preds, gts, strict=True)]
    succ = np.mean([r[0] for r in ref], axis=0)
    prec = np.mean([r[1] for r in ref], axis=0)
    assert abs(ours.sr - np.mean(succ)) < 1e-9
    assert abs(ours.pr - prec[20]) < 1e-9
    np.testing.assert_allclose(ours.success_curve, succ, atol=1e-12)
    np.testing.assert_allclose(ours.precision_curve, prec, atol=1e-12)


def test_ground_truth_against_itself() -> None:
    _, gts = _random_set(3)
    s = evaluate_ope(gts, gts)
    assert s.sr == pytest.approx(20 / 21, abs=1e-12)  # IoU 1 is not > 1
    assert s.pr == 1.0 and s.norm_pr == 1.0


def test_first_frame_and_bad_predictions() -> None:
    """Frame 1 is the ground truth; a NaN or zero-size box is a miss (got10k), not carried on."""
    gt = np.array([[10, 10, 20, 20]] * 4, float)
    pred = np.array([[0, 0, 1, 1], [10, 10, 20, 20], [np.nan] * 4, [5, 5, 0, 7]], float)
    s = score_sequence(pred, gt)
    assert s.success_curve[0] == 0.5  # frames 1 and 2 overlap; the NaN and empty boxes do not
    # the empty box's centre (4.5, 8) is 18.9 px from (19.5, 19.5): within 19 px, not 18
    np.testing.assert_array_equal(s.precision_curve[18:21], [0.5, 0.75, 0.75])
    assert s.precision_curve[-1] == 0.75  # the NaN centre passes no threshold


def test_evaluate_ope_is_the_got10k_convention() -> None:
    """One scorer: evaluate_ope gives score_one_pass's got10k curves bit for bit."""
    preds, gts = _random_set(8, n_seq=5)
    preds[1][3:9] = np.nan
    preds[2][4:6, 2] = 0.0
    names = list("abcde")
    a = evaluate_ope(preds, gts, names, {"a": ["OCC"], "c": ["OCC"]})
    b = score_one_pass(preds, gts, GOT10K, names, {"a": ["OCC"], "c": ["OCC"]})
    for x, y in [(a, b), (a.attributes["OCC"], b.attributes["OCC"])]:
        for curve in ("success_curve", "precision_curve", "norm_precision_curve"):
            np.testing.assert_array_equal(getattr(x, curve), getattr(y, curve))
    assert a.sequences["b"].sr < evaluate_ope(gts[1:2], gts[1:2]).sr


def test_per_attribute_and_per_sequence() -> None:
    preds, gts = _random_set(5, n_seq=3)
    s = evaluate_ope(
        preds, gts, names=["a", "b", "c"], attributes={"a": ["OCC"], "b": ["OCC", "IV"]}
    )
    assert set(s.sequences) == {"a", "b", "c"}
    np.testing.assert_allclose(
        s.attributes["OCC"].success_curve,
        (s.sequences["a"].success_curve + s.sequences["b"].success_curve) / 2,
    )
    np.testing.assert_allclose(s.attributes["IV"].success_curve, s.sequences["b"].success_curve)
    assert s.sr == pytest.approx(np.mean([q.sr for q in s.sequences.values()]))


def test_equals_got10k_on_published_siamfc(published: Path) -> None:
    """Real boxes: SiamFC's published OTB100 results against the pysot JSON ground truth."""
    meta = json.loads((published / "OTB100.json").read_text())
    names = sorted(meta)
    folder = published / "results" / "OTB100" / "SiamFC"
    preds = []
    for n in names:
        path = find_result_file(folder, n)
        assert path is not None, n
        preds.append(read_otb_result(path))
    gts = [np.array(meta[n]["gt_rect"], float) for n in names]
    ours = evaluate_ope(preds, gts, names=names)
    ref = [_got10k_curves(p, g) for p, g in zip(preds, gts, strict=True)]
    succ = np.mean([r[0] for r in ref], axis=0)
    prec = np.mean([r[1] for r in ref], axis=0)
    assert abs(ours.sr - np.mean(succ)) < 1e-9 and abs(ours.pr - prec[20]) < 1e-9
    # the published reference figures (published/SOURCES.md, got10k definitions)
    assert round(ours.sr, 4) == 0.5868 and round(ours.pr, 4) == 0.7716
