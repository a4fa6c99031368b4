"""One-pass conventions against the figures the toolkits' own code gave on the same inputs.

The reference figures were measured outside the repository (scripts under /tmp, not kept) by
running each toolkit's code on the shared SiamFC OTB100 results (ground truth from
``published/OTB100.json``) and on :func:`tests.conventions_cases.generated_case`:

* pysot: STVIR/pysot @ d04028f8e18c6b27ee150a7c0d8aab9a1807219e, ``toolkit.evaluation.
  OPEBenchmark`` (eval_success / eval_precision / eval_norm_precision, then show_result's
  means) on ``OTBVideo`` / ``LaSOTVideo`` objects, C extension built with Cython < 3, numpy
  1.26; SiamFC files read by ``OTBVideo.load_tracker`` (Human4-2's ``human4-2.txt``, which it
  cannot find, read the way load_tracker reads files);
* pytracking: visionml/pytracking @ 7eb9e74bd3d40e29dbcec444902237da13de247b,
  ``analysis/extract_results.extract_results`` (default settings) and ``plot_results``'
  ``get_auc_curve`` / ``get_prec_curve``, torch 2.13 CPU, sequences with dataset ``otb``,
  ``uav`` or ``lasot`` (target_visible = not absent); its curves are float32, hence 1e-6;
* got10k 0.1.3 (PyPI): ``ExperimentOTB.report``, ``ExperimentUAV123.report`` and
  ``ExperimentGOT10k.report`` (``val``; cover 0 on absent frames, resolution 260 x 240);
* LaSOT toolkit: HengLan/LaSOT_Evaluation_Toolkit @ 95bf38ae4f75965739546ae1fd7d5556dfc6e5c6,
  ``utils/eval_tracker.m`` (norm_dst 0 and 1) then ``plot_draw_save``'s ranking (mean of the
  mean curve, index 21), run in GNU Octave 7.3 (no MATLAB here): Octave's ``0:0.05:1`` is
  ``i * 0.05`` where MATLAB's colon is symmetric (MathWorks' COLONOP), so these figures are
  compared under the rules with Octave's thresholds;
* TrackingNet devkit: SilvioGiancola/TrackingNet-devkit @
  79783f27ba91db8570e89799668836cb22921cdf, ``metrics.evaluate`` on zips (pandas 1.5.3; file
  names prefixed with ``_`` because the devkit matches names by substring: ``Car1.txt`` also
  matches ``BlurCar1.txt`` and would leave Car1 unscored).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tosd_track.datasets.sequence import Sequence
from tosd_track.errors import ConfigError, ResultFormatError
from tosd_track.metrics.conventions import ConventionScore, score_one_pass
from tosd_track.metrics.ope import evaluate_ope
from tosd_track.metrics.ope_rules import CONVENTIONS, one_pass_rules

from .conventions_cases import SIZE, generated_case, without_refused

# (case, convention, benchmark) -> the toolkit's figures
MEASURED = {
    ("siamfc", "got10k", "otb"): {
        "sr": 0.5867642121828595,
        "pr": 0.7716313829653998,
        "sr50": 0.7304648882072005,
    },
    ("siamfc", "pysot", "otb"): {
        "sr": 0.5867642121828595,
        "pr": 0.7716668960536422,
        "norm_pr": 0.7187147184714823,
        "sr50": 0.7304648882072005,
    },
    ("siamfc", "pytracking", "otb"): {
        "sr": 0.5864867401123047,
        "pr": 0.771109619140625,
        "norm_pr": 0.7190668487548828,
        "sr50": 0.7302248382568359,
    },
    ("siamfc", "official:trackingnet", "otb"): {
        "sr": 0.5986437048915095,
        "pr": 0.711264722658443,
        "norm_pr": 0.6465964263565124,
    },
    ("gen", "got10k", "otb"): {
        "sr": 0.2703022501903641,
        "pr": 0.61629225679883,
        "sr50": 0.22819544725064048,
    },
    ("gen", "got10k", "uav123"): {
        "sr": 0.275645493977137,
        "pr": 0.6284138191085452,
        "sr50": 0.2328048880913993,
    },
    ("gen", "pysot", "otb"): {
        "sr": 0.2573991200382972,
        "pr": 0.739016235673518,
        "norm_pr": 0.28150622072494197,
        "sr50": 0.21320398671898408,
    },
    ("gen", "pysot", "lasot"): {
        "sr": 0.2573991200382972,
        "pr": 0.6627902309452666,
        "norm_pr": 0.2052802159966903,
        "sr50": 0.21320398671898408,
    },
    ("clean", "pytracking", "otb"): {
        "sr": 0.27094648361206053,
        "pr": 0.5933547592163086,
        "norm_pr": 0.3577322006225586,
        "sr50": 0.2281954765319824,
    },
    ("uav", "pytracking", "uav123"): {
        "sr": 0.27094648361206053,
        "pr": 0.779854736328125,
        "norm_pr": 0.3577322006225586,
        "sr50": 0.2281954765319824,
    },
    ("clean", "pytracking", "lasot"): {
        "sr": 0.27094648361206053,
        "pr": 0.5933547592163086,
        "norm_pr": 0.281506233215332,
        "sr50": 0.2281954765319824,
    },
    ("gen", "official:trackingnet", "trackingnet"): {
        "sr": 0.27615904859733736,
        "pr": 0.5817643399453468,
        "norm_pr": 0.22351014451845316,
    },
    ("clean", "official", "got10k"): {
        "ao": 0.273789489806899,
        "sr50": 0.22525597269624573,
        "sr75": 0.04778156996587031,
    },
}


def _generated(case: str) -> tuple[list[str], list, list, list]:
    names, gts, preds, absent = generated_case()
    gc, pc = without_refused(gts, preds)
    if case == "clean":  # what pytracking and GOT-10k accept
        return names, gc, pc, absent
    if case == "uav":  # pytracking's uav accepts NaN ground truth, not NaN predictions
        return names, gts, pc, absent
    return names, gts, preds, absent


def _figures(s: ConventionScore) -> dict[str, float]:
    return {
        "sr": s.sr,
        "pr": s.pr,
        "norm_pr": s.norm_pr,
        "sr50": s.sr50,
        "sr75": s.sr75,
        "ao": s.ao,
    }


@pytest.mark.parametrize("key", [k for k in MEASURED if k[0] != "siamfc"], ids=str)
def test_generated_cases_equal_the_toolkits(key: tuple[str, str, str]) -> None:
    case, convention, benchmark = key
    names, gts, preds, absent = _generated(case)
    rules = one_pass_rules(convention, benchmark)
    flagged = benchmark in ("lasot", "got10k")  # the benchmarks that annotate absence
    s = score_one_pass(
        preds, gts, rules, names, absent=absent if flagged else None, sizes=[SIZE] * 6
    )
    ours = _figures(s)
    for k, v in MEASURED[key].items():
        assert ours[k] == pytest.approx(v, abs=1e-6), k


@pytest.mark.parametrize("key", [k for k in MEASURED if k[0] == "siamfc"], ids=str)
def test_siamfc_otb100_equals_the_toolkits(key: tuple[str, str, str], published: Path) -> None:
    from tosd_track.datasets import load_pysot_json
    from tosd_track.results import find_result_file, read_otb_result

    seqs = load_pysot_json(published / "OTB100.json")
    res = published / "results/OTB100/SiamFC"
    preds = []
    for q in seqs:
        path = find_result_file(res, q.name)
        assert path is not None
        preds.append(read_otb_result(path))
    s = score_one_pass(preds, [q.boxes for q in seqs], one_pass_rules(key[1], key[2]))
    ours = _figures(s)
    for k, v in MEASURED[key].items():
        assert ours[k] == pytest.approx(v, abs=1e-6), k


def test_pytracking_refuses_nan_predictions_with_one_line() -> None:
    # pytracking's calc_seq_err_robust raises 'Error: Invalid results' on the same file
    names, gts, preds, _ = generated_case()
    with pytest.raises(ResultFormatError) as err:
        score_one_pass(preds, gts, CONVENTIONS["pytracking"], names)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith("sequence seq0, frame ") and "pytracking" in msg
    _, clean = without_refused(gts, preds)
    with pytest.raises(ResultFormatError, match="ground truth is NaN"):
        score_one_pass(clean, gts, CONVENTIONS["pytracking"], names)


def test_box_touching_x0_is_invalid_for_pytracking_and_lasot_only() -> None:
    gt = np.array([[10, 10, 20, 20], [0, 10, 20, 20]], float)
    pred = gt + np.array([1.0, 0, 0, 0])
    got = score_one_pass([pred], [gt], CONVENTIONS["got10k"])
    pyt = score_one_pass([pred], [gt], CONVENTIONS["pytracking"])
    las = score_one_pass([pred], [gt], CONVENTIONS["official:lasot"])
    assert got.sr50 == 1.0 and pyt.sr50 == 0.5 and las.sr50 == 0.5
    assert got.pr == 1.0 and pyt.pr == 0.5 and las.pr == 1.0  # LaSOT: invalid = a hit
    assert pyt.norm_pr == 1.0  # pytracking's normalized precision: invalid = a hit


def test_got10k_rules_equal_evaluate_ope_without_bad_predictions() -> None:
    rng = np.random.default_rng(4)
    gts = [np.c_[rng.uniform(0, 300, (n, 2)), rng.uniform(2, 80, (n, 2))] for n in (30, 70)]
    preds = [g + rng.normal(0, 9, g.shape) for g in gts]
    for p in preds:
        p[:, 2:] = np.abs(p[:, 2:]) + 1
    a = evaluate_ope(preds, gts)
    b = score_one_pass(preds, gts, CONVENTIONS["got10k"])
    np.testing.assert_allclose(b.success_curve, a.success_curve, atol=1e-12)
    np.testing.assert_allclose(b.precision_curve, a.precision_curve, atol=1e-12)
    assert b.sr == pytest.approx(a.sr, abs=1e-12) and b.sr50 == pytest.approx(a.sr50)


def test_pytracking_thresholds_are_torch_arange() -> None:
    torch = pytest.importorskip("torch")
    ref = torch.arange(0.0, 1.05, 0.05, dtype=torch.float64).tolist()
    assert list(CONVENTIONS["pytracking"].success_thresholds) == ref


def test_official_and_unknown_conventions() -> None:
    assert one_pass_rules("official", "lasot").name == "official:lasot"
    assert one_pass_rules("official", "got10k").pooling == "frame"
    with pytest.raises(ConfigError, match="no official one-pass rules known for 'otb'"):
        one_pass_rules("official", "otb")
    with pytest.raises(ConfigError, match="unknown one-pass convention 'vot'"):
        one_pass_rules("vot")


def test_absent_frames_miss_or_excluded() -> None:
    gt = np.array([[10, 10, 20, 20]] * 4, float)
    absent = np.array([False, False, True, True])
    s_pysot = score_one_pass([gt], [gt], CONVENTIONS["pysot"], absent=[absent])
    s_got = score_one_pass(
        [gt], [gt], CONVENTIONS["official:got10k"], absent=[absent], sizes=[(100, 100)]
    )
    assert s_pysot.pr == 0.5  # left out of the numerator only
    assert s_got.ao == pytest.approx(1.0) and s_got.n_frames == 4  # frame 1 and absent excluded


def test_score_otb_under_pytracking_writes_its_name_and_figures(
    published: Path, tmp_path: Path
) -> None:
    from tosd_track.commands.score import score

    report = score(
        "otb",
        published / "results/OTB100",
        gt=published / "OTB100.json",
        convention="pytracking",
        out=tmp_path / "out",
    )
    assert report["experiments"]["onepass"]["convention"] == "pytracking"
    got = report["trackers"]["SiamFC"]["onepass"]
    ref = MEASURED[("siamfc", "pytracking", "otb")]
    assert got["sr"] == pytest.approx(ref["sr"], abs=1e-6)
    assert got["norm_pr"] == pytest.approx(ref["norm_pr"], abs=1e-6)
    import json

    from jsonschema import validate

    schema = Path(__file__).parents[1] / "tosd_track/report/schemas/report-v3.schema.json"
    validate(json.loads((tmp_path / "out/report.json").read_text()), json.loads(schema.read_text()))


def test_a_refused_sequence_is_left_out_with_the_reason(tmp_path: Path) -> None:
    from tosd_track.commands.score import score

    from .conftest import write_otb_sequence

    data = tmp_path / "data"
    for name in ("Crossing", "Dog"):
        write_otb_sequence(data, name, np.array([[10, 10, 20, 20]] * 6, float))
    (tmp_path / "res/T").mkdir(parents=True)
    (tmp_path / "res/T/Crossing.txt").write_text("10,10,20,20\n" * 3 + "nan,nan,nan,nan\n" * 3)
    (tmp_path / "res/T/Dog.txt").write_text("10,10,20,20\n" * 6)
    got10k = score("otb", tmp_path / "res", data=data, convention="got10k")
    t = got10k["trackers"]["T"]["onepass"]
    assert t["sequences_scored"] == 2  # got10k: NaN rows are misses
    assert t["sequences"]["Crossing"]["pr"] == 0.5
    pyt = score("otb", tmp_path / "res", data=data, convention="pytracking")
    why = pyt["trackers"]["T"]["onepass"]["not_scored"]["Crossing"]
    assert why.endswith(
        "Crossing.txt: sequence Crossing, frame 4: prediction [nan, nan, nan, nan] "
        "(NaN or negative size boxes are not allowed by the pytracking convention)"
    )


def test_conventions_all_table_and_rules(published: Path, tmp_path: Path) -> None:
    from .conftest import run_cli

    out = tmp_path / "cmp"
    r = run_cli(
        "score", "otb", "--results", str(published / "results/OTB100"),
        "--gt", str(published / "OTB100.json"), "--conventions", "all", "--out", str(out),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "| SiamFC | pytracking | 0.5865 | 0.7711 | 0.7191 |" in r.stdout
    import json

    table = json.loads((out / "conventions.json").read_text())
    rows = table["trackers"]["SiamFC"]["conventions"]
    assert table["base"] == "got10k" and "official:got10k" not in rows  # no image sizes
    assert rows["pysot"]["pr"] == pytest.approx(MEASURED[("siamfc", "pysot", "otb")]["pr"])
    # pysot's one PR difference from got10k on OTB100 is its validity rule ([0,0,0,0] a hit)
    effect = rows["pysot"]["rules"]["ground-truth validity"]["pr"]
    assert effect == pytest.approx(rows["pysot"]["pr"] - rows["got10k"]["pr"], abs=1e-12)
    assert rows["pysot"]["together"] is None
    assert (out / "conventions.md").read_text().startswith("| tracker | convention |")


def test_official_on_otb_and_conventions_on_vot_are_one_line_errors(published: Path) -> None:
    from .conftest import run_cli

    base = ["--results", str(published / "results/OTB100"), "--gt", str(published / "OTB100.json")]
    r = run_cli("score", "otb", *base, "--convention", "official")
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "no official one-pass rules known for 'otb'" in r.stderr
    r = run_cli("score", "vot", *base, "--conventions", "all")
    assert r.returncode == 2 and "not one-pass" in r.stderr and r.stderr.count("\n") == 1


# the LaSOT toolkit's eval_tracker.m in Octave 7.3: (case, figures)
LASOT_OCTAVE = {
    "gen": {"sr": 0.27094645695690062, "pr": 0.70362871851730835, "norm_pr": 0.28150622072494197},
    "siamfc": {
        "sr": 0.58648678392454889,
        "pr": 0.77166689605364225,
        "norm_pr": 0.71906683114753855,
    },
}


@pytest.mark.parametrize("case", sorted(LASOT_OCTAVE))
def test_lasot_toolkit_in_octave(case: str, request: pytest.FixtureRequest) -> None:
    from tosd_track.datasets import load_pysot_json
    from tosd_track.results import find_result_file, read_otb_result

    octave = CONVENTIONS["official:lasot"].replace(
        success_thresholds=tuple(np.arange(21) * 0.05)  # Octave's range, see the module doc
    )
    if case == "gen":
        names, gts, preds, absent = generated_case()
        s = score_one_pass(preds, gts, octave, names, absent=absent)
    else:
        published = request.getfixturevalue("published")
        seqs = load_pysot_json(published / "OTB100.json")
        res = published / "results/OTB100/SiamFC"
        preds = [read_otb_result(find_result_file(res, q.name) or res) for q in seqs]
        s = score_one_pass(preds, [q.boxes for q in seqs], octave)
    for k, v in LASOT_OCTAVE[case].items():
        assert _figures(s)[k] == pytest.approx(v, abs=1e-9), k


def test_matlab_colon_is_symmetric() -> None:
    th = np.array(CONVENTIONS["official:lasot"].success_thresholds)
    assert th[0] == 0 and th[-1] == 1 and len(th) == 21
    np.testing.assert_array_equal(th[:11], np.arange(11) * 0.05)  # a + k d from the start
    np.testing.assert_array_equal(th[11:], 1 - np.arange(9, -1, -1) * 0.05)  # b - k d from the end


def test_cli_choices_are_the_conventions_that_fit_the_report() -> None:
    from tosd_track.commands.cli import _SCORE_CONVENTIONS
    from tosd_track.evaluation.protocols import OnePass

    fit = [
        n
        for n, r in CONVENTIONS.items()
        if len(r.success_thresholds) == 21 and len(r.precision_thresholds) == 51
    ]
    assert set(_SCORE_CONVENTIONS) == {"vot", "official", *fit}
    for name in fit:
        assert OnePass(convention=name).rules.name == name
    with pytest.raises(ConfigError, match="do not fit the report"):
        OnePass(convention="official:trackingnet")


def test_a_sequence_with_no_counted_frame_is_a_dataset_error() -> None:
    from tosd_track.errors import DatasetError

    gt = np.array([[10, 10, 20, 20]] * 3, float)
    with pytest.raises(DatasetError, match="sequence 0: no frame counts under the official:got10k"):
        score_one_pass(
            [gt], [gt], CONVENTIONS["official:got10k"], absent=[np.ones(3, bool)], sizes=[(50, 50)]
        )


def test_rule_effects_and_the_rest_add_up_to_each_difference() -> None:
    from tosd_track.commands.conventions import _Inputs, _row, _score

    names, gts, preds, absent = generated_case()
    gc, pc = without_refused(gts, preds)
    x = _Inputs(names, pc, gc, list(absent), [(260, 240)] * 6)
    base = CONVENTIONS["got10k"]
    base_figs = _score(x, base)
    for rules in CONVENTIONS.values():
        row = _row(x, base, rules, base_figs)
        total = np.array(row.figures.values()) - np.array(base_figs.values())
        parts = sum((np.array(e.delta.values()) for e in row.effects), np.zeros(5))
        if row.together is not None:
            parts = parts + np.array(row.together.values())
        np.testing.assert_allclose(parts, total, atol=1e-12)
        assert (row.effects == ()) == (rules is base)  # every other convention differs here


# --- real tracker results on the shared DTB70 and UAV123@10fps sequences -------------------------
#
# Inputs: our cv:KCF, cv:CSRT and tosd:color outputs (``tosd-track bench dtb70|uav123_10fps ...
# --workers 1``, deterministic), kept in tests/data/conventions/<dataset>/<tracker>/<seq>.txt so
# no test tracks; ground truth from ../shared/data: DTB70 Surfing06 (106 frames), UAV123@10fps
# wakeboard7 (67 frames) and ``uavnan``: wakeboard7 in the UAV123 layout (frames symlinked) with
# ground-truth rows 20-29, 45 and 67 set to NaN (out of view), :data:`UAV_NAN_ROWS`. The
# toolkits' figures were measured by scripts under /tmp (not kept), each toolkit's own code:
#
# * got10k 0.1.3 (PyPI, numpy 2.4.6): ``ExperimentDTB70(<shared dtb70>).report`` as it stands
#   (its own DTB70 loader); ``ExperimentUAV123.report`` on a two-method dataset stand-in
#   (iteration -> (None, anno), anno = np.loadtxt of the annotation file): got10k's UAV123 class
#   knows UAV123 and UAV20L only, not the 10 fps release; plot_curves skipped;
# * pysot @ d04028f8e18c6b27ee150a7c0d8aab9a1807219e (numpy 1.26.4): ``OPEBenchmark``
#   eval_success / eval_precision / eval_norm_precision and show_result's means, on
#   ``UAVVideo`` objects (pysot has no DTB70 class; DTB70 scored the same way) with gt_traj the
#   annotation rows (NaN rows as NaN) and the result files read by ``Video.load_tracker``;
# * pytracking @ 7eb9e74bd3d40e29dbcec444902237da13de247b (torch 2.13 CPU): ``extract_results``
#   (defaults) + ``get_auc_curve`` / ``get_prec_curve``, sequences with dataset ``uav`` (its UAV
#   branch: NaN ground truth accepted) for UAV123@10fps and ``dtb70`` (no branch) for DTB70,
#   target_visible None as its UAV dataset gives; float32 curves, hence 1e-6;
# * TrackingNet devkit @ 79783f27ba91db8570e89799668836cb22921cdf (pandas 1.5.3):
#   ``metrics.evaluate`` on zips of the same rows (file names prefixed with ``_``);
# * LaSOT toolkit @ 95bf38ae4f75965739546ae1fd7d5556dfc6e5c6 in GNU Octave 7.3: ``eval_tracker``
#   (norm_dst 0 and 1) with absent files 1 on the NaN rows, then the mean of the mean curve and
#   index 21; compared under official:lasot with Octave's ``0:0.05:1`` (see the module doc).
#
# Found on ``uavnan``: pysot's and pytracking's UAV loaders carry no absent flags, so on UAV123 a
# NaN row is invalid ground truth to them (a success miss, a precision and normalized-precision
# hit), not an absent frame (a miss everywhere) as our readers' tags had made it;
# ``one_pass_rules(..., "uav123*")`` now says ``absent="scored"`` for both.
UAV_NAN_ROWS = [*range(19, 29), 44, 66]  # 0-based
FIXTURES = Path(__file__).parent / "data" / "conventions"
REAL_TRACKERS = ("cv-CSRT", "cv-KCF", "tosd-color")

REAL_MEASURED = {
    ("dtb70", "got10k"): {
        "cv-CSRT": {"sr": 0.5444743935309974, "pr": 1.0, "sr50": 0.5660377358490566},
        "cv-KCF": {
            "sr": 0.07951482479784369,
            "pr": 0.10377358490566038,
            "sr50": 0.08490566037735849,
        },
        "tosd-color": {
            "sr": 0.11545372866127586,
            "pr": 0.2169811320754717,
            "sr50": 0.09433962264150944,
        },
    },
    ("uav", "got10k"): {
        "cv-CSRT": {"sr": 0.287135749822317, "pr": 0.5671641791044776, "sr50": 0.2835820895522388},
        "cv-KCF": {
            "sr": 0.07889125799573561,
            "pr": 0.11940298507462686,
            "sr50": 0.1044776119402985,
        },
        "tosd-color": {
            "sr": 0.3233830845771144,
            "pr": 0.8656716417910447,
            "sr50": 0.26865671641791045,
        },
    },
    ("uavnan", "got10k"): {
        "cv-CSRT": {"sr": 0.2744588744588744, "pr": 0.509090909090909, "sr50": 0.3090909090909091},
        "cv-KCF": {
            "sr": 0.0961038961038961,
            "pr": 0.14545454545454545,
            "sr50": 0.12727272727272726,
        },
        "tosd-color": {
            "sr": 0.3194805194805194,
            "pr": 0.8545454545454545,
            "sr50": 0.32727272727272727,
        },
    },
    ("dtb70", "pysot"): {
        "cv-CSRT": {
            "sr": 0.5444743935309974,
            "pr": 1.0,
            "norm_pr": 0.6132075471698113,
            "sr50": 0.5660377358490566,
        },
        "cv-KCF": {
            "sr": 0.07951482479784369,
            "pr": 0.10377358490566038,
            "norm_pr": 0.08490566037735849,
            "sr50": 0.08490566037735849,
        },
        "tosd-color": {
            "sr": 0.11545372866127586,
            "pr": 0.2169811320754717,
            "norm_pr": 0.04716981132075472,
            "sr50": 0.09433962264150944,
        },
    },
    ("uav", "pysot"): {
        "cv-CSRT": {
            "sr": 0.287135749822317,
            "pr": 0.5671641791044776,
            "norm_pr": 0.4925373134328358,
            "sr50": 0.2835820895522388,
        },
        "cv-KCF": {
            "sr": 0.07889125799573561,
            "pr": 0.11940298507462686,
            "norm_pr": 0.07462686567164178,
            "sr50": 0.1044776119402985,
        },
        "tosd-color": {
            "sr": 0.3233830845771144,
            "pr": 0.8656716417910447,
            "norm_pr": 0.7611940298507462,
            "sr50": 0.26865671641791045,
        },
    },
    ("uavnan", "pysot"): {
        "cv-CSRT": {
            "sr": 0.22530206112295664,
            "pr": 0.5970149253731343,
            "norm_pr": 0.5522388059701493,
            "sr50": 0.2537313432835821,
        },
        "cv-KCF": {
            "sr": 0.07889125799573561,
            "pr": 0.29850746268656714,
            "norm_pr": 0.2537313432835821,
            "sr50": 0.1044776119402985,
        },
        "tosd-color": {
            "sr": 0.2622601279317697,
            "pr": 0.8805970149253731,
            "norm_pr": 0.7910447761194029,
            "sr50": 0.26865671641791045,
        },
    },
    ("dtb70", "pytracking"): {
        "cv-CSRT": {
            "sr": 0.5444744110107422,
            "pr": 1.0,
            "norm_pr": 0.6132075119018555,
            "sr50": 0.566037712097168,
        },
        "cv-KCF": {
            "sr": 0.07951482295989991,
            "pr": 0.10377358436584473,
            "norm_pr": 0.08490566253662109,
            "sr50": 0.08490566253662109,
        },
        "tosd-color": {
            "sr": 0.1154537296295166,
            "pr": 0.2169811248779297,
            "norm_pr": 0.04716981410980225,
            "sr50": 0.0943396282196045,
        },
    },
    ("uav", "pytracking"): {
        "cv-CSRT": {
            "sr": 0.2871357345581055,
            "pr": 0.567164192199707,
            "norm_pr": 0.4925373077392578,
            "sr50": 0.2835820960998535,
        },
        "cv-KCF": {
            "sr": 0.07889125823974609,
            "pr": 0.11940298080444336,
            "norm_pr": 0.07462686538696289,
            "sr50": 0.10447761535644531,
        },
        "tosd-color": {
            "sr": 0.3233830642700195,
            "pr": 0.8656716156005859,
            "norm_pr": 0.7611940765380859,
            "sr50": 0.26865673065185547,
        },
    },
    ("uavnan", "pytracking"): {
        "cv-CSRT": {
            "sr": 0.2253020477294922,
            "pr": 0.5970149230957031,
            "norm_pr": 0.5522388076782226,
            "sr50": 0.25373134613037107,
        },
        "cv-KCF": {
            "sr": 0.07889125823974609,
            "pr": 0.29850746154785157,
            "norm_pr": 0.25373134613037107,
            "sr50": 0.10447761535644531,
        },
        "tosd-color": {
            "sr": 0.26226009368896486,
            "pr": 0.8805970001220703,
            "norm_pr": 0.7910447692871094,
            "sr50": 0.26865673065185547,
        },
    },
    ("dtb70", "official:trackingnet"): {
        "cv-CSRT": {
            "sr": 0.5478773584905661,
            "pr": 0.8846698113207547,
            "norm_pr": 0.6165094339622641,
        },
        "cv-KCF": {
            "sr": 0.10070754716981131,
            "pr": 0.10731132075471697,
            "norm_pr": 0.07334905660377358,
        },
        "tosd-color": {
            "sr": 0.1370283018867925,
            "pr": 0.16863207547169815,
            "norm_pr": 0.09575471698113207,
        },
    },
    ("uav", "official:trackingnet"): {
        "cv-CSRT": {
            "sr": 0.29701492537313434,
            "pr": 0.5175373134328358,
            "norm_pr": 0.4171641791044776,
        },
        "cv-KCF": {
            "sr": 0.10074626865671639,
            "pr": 0.11865671641791044,
            "norm_pr": 0.07388059701492536,
        },
        "tosd-color": {
            "sr": 0.3186567164179105,
            "pr": 0.794776119402985,
            "norm_pr": 0.6884328358208955,
        },
    },
    ("uavnan", "official:trackingnet"): {
        "cv-CSRT": {
            "sr": 0.23507462686567165,
            "pr": 0.3869402985074626,
            "norm_pr": 0.31119402985074623,
        },
        "cv-KCF": {
            "sr": 0.09626865671641789,
            "pr": 0.11865671641791044,
            "norm_pr": 0.07388059701492536,
        },
        "tosd-color": {
            "sr": 0.2611940298507463,
            "pr": 0.6481343283582089,
            "norm_pr": 0.5634328358208955,
        },
    },
    ("dtb70", "octave:lasot"): {
        "cv-CSRT": {
            "sr": 0.5444743935309972,
            "pr": 1.0,
            "norm_pr": 0.6132075471698113,
            "sr50": 0.5660377358490566,
        },
        "cv-KCF": {
            "sr": 0.0795148247978437,
            "pr": 0.10377358490566038,
            "norm_pr": 0.08490566037735849,
            "sr50": 0.08490566037735849,
        },
        "tosd-color": {
            "sr": 0.11545372866127587,
            "pr": 0.2169811320754717,
            "norm_pr": 0.04716981132075472,
            "sr50": 0.09433962264150944,
        },
    },
    ("uav", "octave:lasot"): {
        "cv-CSRT": {
            "sr": 0.28713574982231693,
            "pr": 0.5671641791044776,
            "norm_pr": 0.4925373134328358,
            "sr50": 0.2835820895522388,
        },
        "cv-KCF": {
            "sr": 0.07889125799573563,
            "pr": 0.11940298507462686,
            "norm_pr": 0.07462686567164178,
            "sr50": 0.1044776119402985,
        },
        "tosd-color": {
            "sr": 0.3233830845771144,
            "pr": 0.8656716417910447,
            "norm_pr": 0.7611940298507462,
            "sr50": 0.26865671641791045,
        },
    },
    ("uavnan", "octave:lasot"): {
        "cv-CSRT": {
            "sr": 0.22530206112295664,
            "pr": 0.417910447761194,
            "norm_pr": 0.373134328358209,
            "sr50": 0.2537313432835821,
        },
        "cv-KCF": {
            "sr": 0.07889125799573563,
            "pr": 0.11940298507462686,
            "norm_pr": 0.07462686567164178,
            "sr50": 0.1044776119402985,
        },
        "tosd-color": {
            "sr": 0.2622601279317697,
            "pr": 0.7014925373134329,
            "norm_pr": 0.6119402985074627,
            "sr50": 0.26865671641791045,
        },
    },
}


def _real_sequence(case: str, tmp_path: Path) -> tuple[Sequence, str, Path]:
    """(the shared sequence, or its NaN copy in tmp_path; its benchmark; the fixtures folder)."""
    from tosd_track.datasets import load_dtb70, load_uav123

    from .conftest import shared_path

    if case == "dtb70":
        return load_dtb70(shared_path("dtb70"))[0], "dtb70", FIXTURES / "dtb70"
    root = shared_path("uav123_10fps")
    if case == "uavnan":
        root = _uav_with_nan_rows(root, tmp_path)
    return load_uav123(root)[0], "uav123_10fps", FIXTURES / "uav123_10fps"


def _uav_with_nan_rows(shared: Path, tmp_path: Path) -> Path:
    """wakeboard7 in the UAV123@10fps layout, its frames symlinked, :data:`UAV_NAN_ROWS` NaN."""
    root = tmp_path / "uavnan"
    (root / "anno/UAV123_10fps").mkdir(parents=True)
    (root / "data_seq/UAV123_10fps").mkdir(parents=True)
    frames = shared / "data_seq/UAV123_10fps/wakeboard7"
    (root / "data_seq/UAV123_10fps/wakeboard7").symlink_to(frames.resolve())
    lines = (shared / "anno/UAV123_10fps/wakeboard7.txt").read_text().splitlines()
    for r in UAV_NAN_ROWS:
        lines[r] = "NaN,NaN,NaN,NaN"
    (root / "anno/UAV123_10fps/wakeboard7.txt").write_text("\n".join(lines) + "\n")
    return root


@pytest.mark.parametrize("key", sorted(REAL_MEASURED), ids=str)
def test_real_dtb70_and_uav123_results_equal_the_toolkits(
    key: tuple[str, str], tmp_path: Path
) -> None:
    from tosd_track.results import read_otb_result

    case, convention = key
    seq, bench, results = _real_sequence(case, tmp_path)
    if convention == "octave:lasot":  # the LaSOT toolkit in Octave: Octave's thresholds
        rules = one_pass_rules("official:lasot", bench).replace(
            success_thresholds=tuple(np.arange(21) * 0.05)
        )
    else:
        rules = one_pass_rules(convention, bench)
    if case == "uavnan":
        assert int(seq.tags["absent"].sum()) == len(UAV_NAN_ROWS)
    for tracker, theirs in REAL_MEASURED[key].items():
        pred = read_otb_result(results / tracker / f"{seq.name}.txt")
        # as `tosd-track score` calls it: the reader's absent tags and image size
        s = score_one_pass(
            [pred],
            [seq.boxes],
            rules,
            [seq.name],
            absent=[seq.tags.get("absent")],
            sizes=[seq.size],
        )
        ours = _figures(s)
        for k, v in theirs.items():
            assert ours[k] == pytest.approx(v, abs=1e-6), (tracker, k)


def test_score_uav_with_nan_rows_under_pysot_equals_pysot(tmp_path: Path) -> None:
    """`score uav123_10fps --conventions all` on the NaN copy: pysot's figures, not misses."""
    import json

    from .conftest import run_cli, shared_path

    root = _uav_with_nan_rows(shared_path("uav123_10fps"), tmp_path)
    out = tmp_path / "cmp"
    r = run_cli(
        "score", "uav123_10fps", "--results", str(FIXTURES / "uav123_10fps"), "--data", str(root),
        "--conventions", "all", "--out", str(out),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    rows = json.loads((out / "conventions.json").read_text())["trackers"]
    for tracker in REAL_TRACKERS:
        for conv in ("pysot", "pytracking", "got10k"):
            got = rows[tracker]["conventions"][conv]
            for k, v in REAL_MEASURED[("uavnan", conv)][tracker].items():
                assert got[k] == pytest.approx(v, abs=1e-6), (tracker, conv, k)
