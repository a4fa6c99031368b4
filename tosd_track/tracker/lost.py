"""The lost flag a user can trust: a small logistic model over the frame's match signals.

The tracker's own hysteresis (:mod:`.state`) decides when to stop following the match (the box
then coasts on the prediction). It fires only when the match collapses; a tracker that has
drifted onto the background still matches its drifted templates well, so most frames whose
box misses the target entirely (IoU 0) are not flagged by it. The reported flag therefore also
asks a logistic model of signals that are comparable across videos (ratios and similarities,
not raw pixel values): the match score and its ratio to the running level, the best
candidate's similarity with the *first* frame's descriptor (drifting rewrites the running
templates, not the first), the margin over candidates elsewhere, the jump from the
prediction, the scale and whether the hysteresis already holds the target lost.

The model's weights come out of ``scripts/train_lost_flag.py`` (leave-sequences-out folds,
labels "IoU with the truth is 0"), shipped in ``tosd_track/weights/lost_flag.json``. The flag
changes nothing the tracker does: same boxes with or without it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError

__all__ = ["LOST_WEIGHTS", "SIGNALS", "LostModel", "lost_signals"]

LOST_WEIGHTS = Path(__file__).resolve().parents[1] / "weights" / "lost_flag.json"

#: the signals, in the order of the model's weights (each a float per frame)
SIGNALS = (
    "confidence",  # the best candidate's score, [0, 1]
    "relative_confidence",  # the score over the running level of found frames
    "first_similarity",  # fused-descriptor cosine of the best candidate with the first frame's
    "running_similarity",  # ... with the running template
    "margin",  # score above the best candidate a target size away (1: none)
    "jump",  # distance of the found centre from the prediction / target size
    "log_scale",  # log of the box size over the first box's
    "held_lost",  # 1 when the hysteresis holds the target lost
)


def lost_signals(
    confidence: float,
    level: float | None,
    first_similarity: float,
    running_similarity: float,
    margin: float,
    jump: float,
    scale: float,
    held_lost: bool,
) -> NDArray[np.float64]:
    """One frame's signals ``(len(SIGNALS),)``, each finite (see :data:`SIGNALS`)."""
    rel = confidence / level if level is not None and level > 1e-6 else 1.0
    values = [
        confidence,
        min(rel, 4.0),
        first_similarity,
        running_similarity,
        margin,
        min(jump, 10.0),
        math.log(max(scale, 1e-6)),
        1.0 if held_lost else 0.0,
    ]
    return np.nan_to_num(np.asarray(values, dtype=np.float64), nan=0.0, posinf=0.0, neginf=0.0)


@dataclass(frozen=True)
class LostModel:
    """``p(lost) = sigmoid(bias + weights . (x - mean) / scale)``; lost above ``threshold``
    (1: never, the model switched off: the hysteresis alone flags)."""

    mean: tuple[float, ...]
    scale: tuple[float, ...]
    weights: tuple[float, ...]
    bias: float
    threshold: float
    source: str = "lost model"

    def __post_init__(self) -> None:
        n = len(SIGNALS)
        for name in ("mean", "scale", "weights"):
            values = getattr(self, name)
            if len(values) != n or not all(math.isfinite(v) for v in values):
                raise ConfigError(f"{self.source}: {name} must be {n} finite numbers")
        if not all(s > 0 for s in self.scale):
            raise ConfigError(f"{self.source}: scale must be positive")
        if not (math.isfinite(self.bias) and 0 < self.threshold <= 1):
            raise ConfigError(f"{self.source}: bias must be finite and threshold in (0, 1]")

    def probability(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """``p(lost)`` of signals ``(..., len(SIGNALS))``."""
        z = (np.asarray(x) - np.asarray(self.mean)) / np.asarray(self.scale)
        logit = self.bias + z @ np.asarray(self.weights)
        return np.asarray(1.0 / (1.0 + np.exp(-np.clip(logit, -60, 60))))

    def is_lost(self, x: NDArray[np.float64]) -> bool:
        return bool(self.probability(x) > self.threshold)

    def to_json(self, provenance: dict[str, object]) -> str:
        data = {
            "signals": list(SIGNALS),
            "mean": list(self.mean),
            "scale": list(self.scale),
            "weights": list(self.weights),
            "bias": self.bias,
            "threshold": self.threshold,
            "provenance": provenance,
        }
        return json.dumps(data, indent=1) + "\n"

    @classmethod
    def load(cls, path: str | Path = LOST_WEIGHTS) -> LostModel:
        """The model of a JSON file as :meth:`to_json` writes it."""
        path = Path(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ConfigError(f"{path}: cannot read the lost-flag model ({exc})") from None
        if not isinstance(data, dict) or data.get("signals") != list(SIGNALS):
            raise ConfigError(f"{path}: the lost-flag model is for other signals")
        try:
            return cls(
                tuple(float(v) for v in data["mean"]),
                tuple(float(v) for v in data["scale"]),
                tuple(float(v) for v in data["weights"]),
                float(data["bias"]),
                float(data["threshold"]),
                str(path),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"{path}: malformed lost-flag model ({exc})") from None
