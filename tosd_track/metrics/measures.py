"""Described figures: what each analysis of an experiment reports, so that a report of any stack
is tabled and checked from the description alone (as vot-toolkit's ``Measure``: a name, which
way is better and the range).

An :class:`Analysis` names the figures (:class:`Measure`) it gives. A scalar measure is a column
of the report's tables (overall, and per sequence where ``per_sequence``); a curve is a list of
values, plotted and never tabled. ``low``/``high`` are the measure's range (None: unbounded).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

__all__ = ["ANALYSES", "Analysis", "Direction", "Measure", "analysis_for"]

Direction = Literal["higher", "lower"]


@dataclass(frozen=True)
class Measure:
    """One figure: report key ``name``, table header ``label``, ``direction`` (which is better),
    range ``[low, high]`` (None: unbounded), ``digits`` shown (None: a count, shown as ``%g``)."""

    name: str
    label: str
    direction: Direction
    low: float | None = 0.0
    high: float | None = 1.0
    digits: int | None = 4
    per_sequence: bool = False
    curve: bool = False

    def describe(self) -> dict[str, Any]:
        """The measure as the report's JSON describes it."""
        return {
            "name": self.name,
            "label": self.label,
            "direction": self.direction,
            "range": [self.low, self.high],
            "digits": self.digits,
            "per_sequence": self.per_sequence,
            "curve": self.curve,
        }

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> Measure:
        """The measure of a report's description (:meth:`describe`)."""
        low, high = d["range"]
        return cls(
            d["name"],
            d["label"],
            d["direction"],
            low,
            high,
            d.get("digits", 4),
            bool(d.get("per_sequence", False)),
            bool(d.get("curve", False)),
        )


@dataclass(frozen=True)
class Analysis:
    """An analysis of an experiment and the figures it gives."""

    name: str
    measures: tuple[Measure, ...]

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "measures": [m.describe() for m in self.measures]}


def _unit(name: str, label: str, per_sequence: bool = False, digits: int = 4) -> Measure:
    return Measure(name, label, "higher", 0.0, 1.0, digits, per_sequence)


def _curve(name: str, label: str, direction: Direction = "higher") -> Measure:
    return Measure(name, label, direction, 0.0, 1.0, None, curve=True)


_FPS = Measure("fps", "FPS", "higher", 0.0, None, 1)

#: every analysis by name: the toolkit's (vot-toolkit 0.7.4 ``vot/analysis``) and ours
ANALYSES: Mapping[str, Analysis] = {
    a.name: a
    for a in (
        # one-pass (OTB): success and precision plots, their scores, and the speed
        Analysis(
            "success",
            (
                _unit("sr", "SR (AUC)", per_sequence=True),
                _unit("sr50", "SR@0.5"),
                _curve("success_curve", "success"),
            ),
        ),
        Analysis(
            "precision", (_unit("pr", "PR@20", per_sequence=True), _curve("precision_curve", "PR"))
        ),
        Analysis(
            "normalized_precision",
            (_unit("norm_pr", "norm. PR"), _curve("norm_precision_curve", "norm. PR")),
        ),
        Analysis("speed", (_FPS,)),
        # VOT2018 supervised: EAO, accuracy and robustness (100 x failures / frames)
        Analysis("supervised_eao", (_unit("eao", "EAO"), _curve("eao_curve", "EAO"))),
        Analysis(
            "supervised_ar",
            (
                _unit("accuracy", "accuracy", per_sequence=True),
                Measure("robustness", "robustness", "lower", 0.0, None),
                Measure("failures", "failures", "lower", 0.0, None, None, per_sequence=True),
            ),
        ),
        # VOT2020 and later short-term
        Analysis("multistart_eao_score", (_unit("eao", "EAO"),)),
        Analysis("multistart_eao_curve", (_curve("eao_curve", "EAO"),)),
        Analysis(
            "multistart_average_ar",
            (
                _unit("accuracy", "accuracy", per_sequence=True),
                _unit("robustness", "robustness", per_sequence=True),
            ),
        ),
        Analysis("average_accuracy", (_unit("accuracy", "accuracy", per_sequence=True),)),
        # long-term
        Analysis(
            "average_tpr",
            (_unit("precision", "precision"), _unit("recall", "recall"), _unit("f", "F")),
        ),
        Analysis("pr_curve", (_curve("pr_curve", "precision-recall"),)),
        Analysis("f_curve", (_curve("f_curve", "F"),)),
        # ours: redetection (the toolkit does not analyse that experiment)
        Analysis(
            "redetection",
            (
                _unit("redetected", "redetected", digits=2),
                Measure("frames_to_redetect", "frames to redetect", "lower", 0.0, None, 1),
                _unit("confidence_before", "conf. before", digits=3),
                Measure("confidence_lost", "conf. lost", "lower", 0.0, 1.0, 3),
                _unit("confidence_found", "conf. found", digits=3),
            ),
        ),
    )
}


def analysis_for(name: str) -> Analysis:
    """The analysis called ``name`` (a KeyError names an unknown one)."""
    return ANALYSES[name]
