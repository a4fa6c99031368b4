"""Lost or found: the match confidence against two bars, with hysteresis, relative to the
target's own score level."""

from __future__ import annotations

__all__ = ["TargetState"]


class TargetState:
    """Whether the target is lost, and for how many frames.

    A tracked target is lost when the best match falls below the lost bar; once lost, the gate
    is wide and false matches abound, so it is taken back only by a match good enough to learn
    from (the update bar), not by one merely good enough to keep.

    The bars are ``min(threshold, ratio * level)``: ``level`` is the running mean of the
    confidence on found frames (rate ``level_lr``; the first update's confidence starts it, but
    no lower than the lost threshold: a blank or occluded first frame must not lower the bars
    for good), so
    that a target whose matches score low all along (a plain object, a grey video) is not
    declared lost for good the first time its score dips (its lost state would never end: a
    lost target's models do not learn, so its score only falls). With ``level_lr = 0`` the bars
    are the absolute thresholds.
    """

    def __init__(
        self,
        lost_threshold: float,
        update_threshold: float,
        lost_ratio: float = 1.0,
        update_ratio: float = 1.0,
        level_lr: float = 0.0,
    ) -> None:
        self.lost_threshold = lost_threshold
        self.update_threshold = update_threshold
        self.lost_ratio, self.update_ratio, self.level_lr = lost_ratio, update_ratio, level_lr
        self.level: float | None = None  # running mean confidence of found frames
        self.n_lost = 0  # consecutive frames lost

    def _bar(self, threshold: float, ratio: float) -> float:
        if self.level_lr <= 0 or self.level is None:
            return threshold
        return min(threshold, ratio * self.level)

    @property
    def lost_bar(self) -> float:
        """The confidence under which a tracked target is lost."""
        return self._bar(self.lost_threshold, self.lost_ratio)

    @property
    def update_bar(self) -> float:
        """The confidence a frame needs to teach the models or to take a lost target back."""
        return self._bar(self.update_threshold, self.update_ratio)

    def judge(self, confidence: float) -> bool:
        """Record this frame's confidence; True if the target is lost in it."""
        if self.level is None:
            self.level = max(confidence, self.lost_threshold)
        bar = self.lost_bar if self.n_lost == 0 else self.update_bar
        if confidence < bar:
            self.n_lost += 1
            return True
        self.n_lost = 0
        self.level += self.level_lr * (confidence - self.level)
        return False

    def learns(self, confidence: float) -> bool:
        """Whether a frame this confident updates the target's models."""
        return confidence >= self.update_bar
