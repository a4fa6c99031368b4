"""Figures of VOT-LT's ``redetection`` experiment, which the toolkit runs but never analyses.

The experiment's sequence (:mod:`tosd_track.datasets.redetection`) shows the target in place
for ``initialization`` frames, then moved to the canvas's bottom-right corner for the rest. As
the VOT-LT reports describe it, what counts is whether and how soon a tracker finds the target
again, and what its confidence does meanwhile (the long-term analyses rank frames on it):

* ``frames_to_redetect``: frames after the move until the first one whose overlap with the
  moved target is above 0 (0: found on the first moved frame); None if never found;
* ``confidence_before``: mean confidence on the frames before the move (the initialisation
  frame aside, which has none);
* ``confidence_lost``: mean confidence from the move until the target is found (all moved
  frames if it never is): where a long-term tracker's confidence should fall;
* ``confidence_found``: mean confidence from the redetection on (None if never found).

NaN confidences (frames the tracker gave none) are left out of the means.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["RedetectionScore", "average_redetection", "sequence_redetection"]


@dataclass(frozen=True)
class RedetectionScore:
    """One run's redetection figures (see the module docstring)."""

    frames_to_redetect: int | None
    confidence_before: float | None
    confidence_lost: float | None
    confidence_found: float | None


def _mean(values: np.ndarray) -> float | None:
    v = values[np.isfinite(values)]
    return float(v.mean()) if len(v) else None


def sequence_redetection(
    overlaps: ArrayLike, confidence: ArrayLike, initialization: int
) -> RedetectionScore:
    """The figures of one run: per-frame overlaps with the ground truth and confidences, the
    target moved on frame ``initialization`` (0-based)."""
    ov = np.asarray(overlaps, dtype=np.float64)
    conf = np.asarray(confidence, dtype=np.float64)
    if len(ov) != len(conf):
        raise ValueError(f"{len(ov)} overlaps but {len(conf)} confidences")
    if not 1 <= initialization < len(ov):
        raise ValueError(
            f"the target moves on frame {initialization}, outside the run's {len(ov)} frames"
        )
    found = np.flatnonzero(ov[initialization:] > 0)
    k = int(found[0]) if len(found) else None
    end = initialization + (k if k is not None else len(ov) - initialization)
    return RedetectionScore(
        frames_to_redetect=k,
        confidence_before=_mean(conf[1:initialization]),
        confidence_lost=_mean(conf[initialization:end]),
        confidence_found=_mean(conf[end:]) if k is not None else None,
    )


def average_redetection(scores: Sequence[RedetectionScore]) -> dict[str, float | None]:
    """Over sequences: ``redetected`` (the fraction found again), the mean
    ``frames_to_redetect`` of those found, and each confidence's mean over the sequences that
    have it (None where none has)."""

    def mean(values: list[float | int | None]) -> float | None:
        v = [float(x) for x in values if x is not None and not math.isnan(x)]
        return float(np.mean(v)) if v else None

    return {
        "redetected": float(np.mean([s.frames_to_redetect is not None for s in scores]))
        if scores
        else 0.0,
        "frames_to_redetect": mean([s.frames_to_redetect for s in scores]),
        "confidence_before": mean([s.confidence_before for s in scores]),
        "confidence_lost": mean([s.confidence_lost for s in scores]),
        "confidence_found": mean([s.confidence_found for s in scores]),
    }
