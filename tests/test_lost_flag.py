"""The lost flag's logistic model (tosd_track/tracker/lost.py, weights/lost_flag.json)."""

from __future__ import annotations

import dataclasses
import json
from contextlib import closing
from pathlib import Path

import numpy as np
import pytest

from tosd_track.datasets import load_otb, select_sequences
from tosd_track.errors import ConfigError
from tosd_track.evaluation.runner import OnePassSchedule, prefetch_frames, run_frames
from tosd_track.tracker.config import load_config
from tosd_track.tracker.lost import LOST_WEIGHTS, SIGNALS, LostModel, lost_signals
from tosd_track.tracker.tosd_tracker import Tracker


def test_the_shipped_model_loads_and_says_how_it_was_made() -> None:
    model = LostModel.load()
    assert 0 < model.threshold <= 1 and len(model.weights) == len(SIGNALS)
    provenance = json.loads(LOST_WEIGHTS.read_text())["provenance"]
    assert provenance["command"].startswith("python scripts/train_lost_flag.py")
    assert 0 <= provenance["cross_validated_precision"] <= 1


def test_a_collapsed_match_is_more_lost_than_a_good_one() -> None:
    model = LostModel.load()
    good = lost_signals(0.75, 0.75, 0.95, 0.97, 0.4, 0.05, 1.0, False)
    bad = lost_signals(0.40, 0.75, 0.60, 0.70, 0.0, 1.5, 1.0, False)
    assert model.probability(bad) > model.probability(good)
    assert not model.is_lost(good)
    assert np.isfinite(lost_signals(float("nan"), None, 0.5, 0.5, 1.0, 1e9, 0.0, True)).all()


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"signals": ["confidence"]}, "for other signals"),
        ({"weights": [1.0]}, "weights must be 8 finite numbers"),
        ({"threshold": 1.5}, r"threshold in \(0, 1\]"),
        ({"scale": [0.0] * 8}, "scale must be positive"),
    ],
)
def test_a_malformed_model_is_one_clear_error(tmp_path: Path, edit: dict, message: str) -> None:
    data = json.loads(LOST_WEIGHTS.read_text())
    data.update(edit)
    path = tmp_path / "lost.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ConfigError, match=message):
        LostModel.load(path)
    path.write_text("{")
    with pytest.raises(ConfigError, match="cannot read the lost-flag model"):
        LostModel.load(path)


def test_the_flag_changes_no_box(otb_root: Path) -> None:
    """The learned flag only adds flags: the same boxes and scores as the hysteresis alone, and
    every frame the hysteresis holds lost still flagged."""
    seq = select_sequences(load_otb(otb_root), ["Crossing"])[0]
    runs = []
    for flag in ("learned", "hysteresis"):
        tracker = Tracker(dataclasses.replace(load_config("fusion"), lost_flag=flag))
        with closing(prefetch_frames(seq)) as frames:
            assert seq.init_box is not None
            steps = run_frames(tracker, frames, OnePassSchedule(seq.init_box))
            runs.append([s.result for s in steps if s.result is not None])
    learned, held = runs
    assert [r.box for r in learned] == [r.box for r in held]
    assert [r.score for r in learned] == [r.score for r in held]
    assert all(a.lost for a, b in zip(learned, held, strict=True) if b.lost)
    assert all(r.signals is not None and r.signals.shape == (len(SIGNALS),) for r in learned)
