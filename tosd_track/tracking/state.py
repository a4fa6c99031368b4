"""Lost or found: the match confidence against two thresholds, with hysteresis."""

from __future__ import annotations

__all__ = ["TargetState"]


class TargetState:
    """Whether the target is lost, and for how many frames.

    A tracked target is lost when the best match falls below ``lost_threshold``; once lost,
    the gate is wide and false matches abound, so it is taken back only by a match good
    enough to learn from (``update_threshold``), not by one merely good enough to keep.
    """

    def __init__(self, lost_threshold: float, update_threshold: float) -> None:
        self.lost_threshold = lost_threshold
        self.update_threshold = update_threshold
        self.n_lost = 0  # consecutive frames lost

    def judge(self, confidence: float) -> bool:
        """Record this frame's confidence; True if the target is lost in it."""
        bar = self.lost_threshold if self.n_lost == 0 else self.update_threshold
        if confidence < bar:
            self.n_lost += 1
            return True
        self.n_lost = 0
        return False

    def learns(self, confidence: float) -> bool:
        """Whether a frame this confident updates the target's models."""
        return confidence >= self.update_threshold
