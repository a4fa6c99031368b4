"""Leave-sequences-out cross-validation (tosd_track.evaluation.crossval) and the tuning script's
refusals (scripts/tune.py)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tosd_track.errors import ConfigError
from tosd_track.evaluation.crossval import (
    FoldError,
    Folds,
    SequenceFacts,
    balanced_folds,
    cross_validate,
    load_folds,
)

from .conftest import REPO, write_otb_sequence

FOLDS = Folds((("a", "b"), ("c", "d"), ("e",)))


def test_folds_refuse_overlap_empty_and_single() -> None:
    with pytest.raises(FoldError, match="'a' is in fold 1 and fold 2"):
        Folds((("a",), ("a", "b")))
    with pytest.raises(FoldError, match="fold 2 is empty"):
        Folds((("a",), ()))
    with pytest.raises(FoldError, match="at least 2 folds"):
        Folds((("a", "b"),))
    assert issubclass(FoldError, ConfigError) and issubclass(FoldError, ValueError)
    assert FOLDS.training(1) == ("a", "b", "e")


def test_cross_validation_scores_each_fold_with_the_setting_chosen_without_it() -> None:
    # "x" is best on a, b (fold 1) and poor elsewhere; "y" is best on c, d, e
    table = {
        "default": {"a": 0.5, "b": 0.5, "c": 0.5, "d": 0.5, "e": 0.5},
        "x": {"a": 0.9, "b": 0.9, "c": 0.1, "d": 0.1, "e": 0.1},
        "y": {"a": 0.2, "b": 0.2, "c": 0.7, "d": 0.7, "e": 0.7},
    }
    cv = cross_validate(table, FOLDS)
    # fold 1 held out: on c, d, e y wins; fold 2 held out: on a, b, e default 0.5 vs x 0.633
    # vs y 0.367 -> x; fold 3 held out: a..d: default 0.5, x 0.5, y 0.45 -> default (first)
    assert cv.chosen == ("y", "x", "default")
    assert cv.held_out == {"a": 0.2, "b": 0.2, "c": 0.1, "d": 0.1, "e": 0.5}
    assert cv.score == pytest.approx(0.22)
    assert cv.best == "default" and cv.best_score == pytest.approx(0.5)  # a tie: the first
    assert cv.gap == pytest.approx(0.28)


def test_cross_validation_of_one_candidate_is_its_mean() -> None:
    table = {"only": {"a": 0.1, "b": 0.2, "c": 0.3, "d": 0.4, "e": 0.5}}
    cv = cross_validate(table, FOLDS)
    assert cv.score == pytest.approx(0.3) and cv.gap == pytest.approx(0.0)


def test_cross_validation_refuses_a_missing_run() -> None:
    table = {"default": {"a": 0.5, "b": 0.5, "c": 0.5, "d": 0.5}}
    with pytest.raises(FoldError, match="'default' has no score on e"):
        cross_validate(table, FOLDS)
    with pytest.raises(FoldError, match="has no score on e"):
        cross_validate({"nan": {"a": 1, "b": 1, "c": 1, "d": 1, "e": float("nan")}}, FOLDS)


def test_balanced_folds_spread_grey_size_and_length() -> None:
    facts = [SequenceFacts(f"g{i}", 100 * (i + 1), True, 20.0 + i) for i in range(3)]
    facts += [SequenceFacts(f"c{i}", 50 * (i % 4 + 1), False, 10.0 * (i + 1)) for i in range(9)]
    folds = balanced_folds(facts, 3)
    grey = [sum(n.startswith("g") for n in g) for g in folds.groups]
    assert grey == [1, 1, 1]
    assert sorted(len(g) for g in folds.groups) == [4, 4, 4]
    # each size band of three colour sequences is spread over the three folds
    band = {f.name: i // 3 for i, f in enumerate(sorted(facts[3:], key=lambda f: f.target_px))}
    for g in folds.groups:
        assert sorted(band[n] for n in g if n in band) == [0, 1, 2]
    assert balanced_folds(list(reversed(facts)), 3) == folds  # the order given does not matter
    with pytest.raises(FoldError, match="2 to 12 sequences"):
        balanced_folds(facts, 13)


def test_load_folds_refuses_a_missing_sequence_and_a_malformed_file(tmp_path: Path) -> None:
    good = tmp_path / "folds.toml"
    good.write_text('folds = [["A", "B"], ["C"]]\n')
    assert load_folds(good, ["A", "B", "C", "D"]).groups == (("A", "B"), ("C",))
    with pytest.raises(FoldError, match=r"folds\.toml: sequences not in the dataset: B, C"):
        load_folds(good, ["A"])
    bad = tmp_path / "bad.toml"
    bad.write_text('folds = ["A", "B"]\n')
    with pytest.raises(FoldError, match="lists of sequence names"):
        load_folds(bad)
    with pytest.raises(FoldError, match="cannot read"):
        load_folds(tmp_path / "absent.toml")


def test_the_shipped_folds_name_sequences_of_the_shared_otb(otb_root: Path) -> None:
    names = [p.name for p in otb_root.iterdir() if (p / "groundtruth_rect.txt").is_file()]
    folds = load_folds(REPO / "configs/bench/folds.toml", names)
    assert len(folds.groups) >= 3
    sizes = [len(g) for g in folds.groups]
    assert max(sizes) - min(sizes) <= 1


def _tune(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(REPO / "scripts/tune.py"), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


@pytest.fixture
def tiny_otb(tmp_path: Path) -> Path:
    root = tmp_path / "otb"
    for name in ("One", "Two", "Three"):
        write_otb_sequence(root, name, np.array([[4, 4, 10, 8]] * 3, float))
    return root


def test_tune_refuses_a_fold_file_naming_a_missing_sequence(tmp_path: Path, tiny_otb: Path) -> None:
    folds = tmp_path / "folds.toml"
    folds.write_text('folds = [["One", "Two"], ["Gone"]]\n')
    run = _tune(str(tiny_otb), "--folds", str(folds), "--out", str(tmp_path / "t"), cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    assert run.stderr.strip().splitlines() == [f"tune: {folds}: sequence not in the dataset: Gone"]
    assert not (tmp_path / "t").exists()  # refused before anything ran


def test_tune_writes_no_setting_without_a_cross_validated_figure(
    tmp_path: Path, tiny_otb: Path
) -> None:
    folds = tmp_path / "folds.toml"
    folds.write_text('folds = [["One", "Two"], ["Three"]]\n')
    target = tmp_path / "tuned.toml"
    run = _tune(
        str(tiny_otb), "--folds", str(folds), "--out", str(tmp_path / "t"), "--no-run",
        "--write", str(target), cwd=tmp_path,
    )  # fmt: skip
    assert run.returncode == 2, run.stderr
    assert "no cross-validated figure without every run" in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and "Traceback" not in run.stderr
    assert not target.exists()
