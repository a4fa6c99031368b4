"""A scored set as the report's per-tracker figures: JSON-ready dicts of plain numbers (NaN as
None), per tracker, per sequence, per attribute and per tag."""

from __future__ import annotations

import math
import statistics
from collections.abc import Mapping
from typing import Any

from ..metrics.ope import OPEScore
from ..metrics.vot import SequenceVOTScore, VOTScore
from .scoring import ScoredSet

__all__ = ["tracker_entries"]


def _num(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _ope_figures(s: OPEScore, fps: float | None) -> dict[str, Any]:
    return {
        "sr": s.sr,
        "pr": s.pr,
        "norm_pr": s.norm_pr,
        "sr50": s.sr50,
        "fps": _num(fps),
        "success_curve": [float(v) for v in s.success_curve],
        "precision_curve": [float(v) for v in s.precision_curve],
        "norm_precision_curve": [float(v) for v in s.norm_precision_curve],
        "n_frames": s.n_frames,
    }


def _vot_seq_figures(s: SequenceVOTScore, fps: float | None, convention: str) -> dict[str, Any]:
    return {
        "eao": _num(s.eao),
        "accuracy": s.accuracy,
        "robustness": _num(s.robustness),
        "failures": s.failures,
        "fps": _num(fps),
        "convention": convention,
        "n_frames": s.n_frames,
    }


def _overall_fps(per_seq: Mapping[str, float]) -> float | None:
    # the mean of the per-sequence speeds (frames / tracking seconds) over those that have one
    return float(statistics.fmean(per_seq.values())) if per_seq else None


def tracker_entries(
    scored: ScoredSet, failed: Mapping[str, Mapping[str, str]]
) -> dict[str, dict[str, Any]]:
    """Each scored tracker's figures of a one-pass or supervised
    :class:`~tosd_track.evaluation.scoring.ScoredSet`; ``failed`` (tracker -> sequence -> why) names the
    runs that failed in ``bench``, which are not ``missing``."""
    trackers: dict[str, Any] = {}
    for name, score in scored.scores.items():
        fps = scored.fps.get(name, {})
        if isinstance(score, OPEScore):
            entry = _ope_figures(score, _overall_fps(fps))
            entry["sequences"] = {
                q: _ope_figures(s, fps.get(q)) for q, s in score.sequences.items()
            }
            entry["attributes"] = {a: _ope_figures(s, None) for a, s in score.attributes.items()}
        else:
            assert isinstance(score, VOTScore)
            entry = {
                "eao": _num(score.eao),
                "accuracy": score.accuracy,
                "robustness": _num(score.robustness),
                "failures": score.failures,
                "failures_per_sequence": score.failures_per_sequence,
                "eao_curve": [_num(float(v)) for v in score.eao_curve],
                "fps": _num(_overall_fps(fps)),
                "convention": score.convention,
                "interval": list(score.interval),
                "n_frames": score.n_frames,
            }
            entry["sequences"] = {
                q: _vot_seq_figures(s, fps.get(q), score.convention)
                for q, s in score.sequences.items()
            }
            if score.tags:
                entry["tags"] = {
                    g: {
                        "accuracy": _num(s.accuracy),
                        "robustness": _num(s.robustness),
                        "failures": s.failures,
                        "n_frames": s.n_frames,
                    }
                    for g, s in score.tags.items()
                }
        entry["sequences_scored"] = len(entry["sequences"])
        gone = failed.get(name, {})
        entry["missing"] = [q for q in scored.missing.get(name, []) if q not in gone]
        entry["not_scored"] = scored.skipped.get(name, {})
        trackers[name] = entry
    return trackers
