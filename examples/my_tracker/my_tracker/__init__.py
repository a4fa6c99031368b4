"""A template-matching tracker: the target's first appearance is looked for, by normalised
cross-correlation, in a window twice its size around its last position; the box keeps its
first size. Boxes are ``(x, y, w, h)`` in 0-based pixels, frames H x W x 3 uint8 BGR.

tosd-track runs it through the entry point ``my:template`` (pyproject.toml) or, uninstalled,
as ``py:my_tracker:make`` from this folder.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["Result", "TemplateTracker", "make"]


@dataclass(frozen=True)
class Result:
    """What ``update`` returns: the box, the match score in [-1, 1], and whether it is lost."""

    box: tuple[float, float, float, float]
    score: float
    lost: bool


class TemplateTracker:
    """``init(frame, box)``, then ``update(frame) -> Result`` for every later frame."""

    def __init__(self, threshold: float = 0.3) -> None:
        self.threshold = threshold  # below this match score the target counts as lost

    def init(self, frame: np.ndarray, box: tuple[float, float, float, float]) -> None:
        x, y, w, h = (int(round(v)) for v in box)
        gray = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        x0, y0 = max(x, 0), max(y, 0)
        self.template = gray[y0 : y0 + max(h, 1), x0 : x0 + max(w, 1)].copy()
        self.box = (
            float(x0),
            float(y0),
            float(self.template.shape[1]),
            float(self.template.shape[0]),
        )

    def update(self, frame: np.ndarray) -> Result:
        gray = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        x, y, w, h = self.box
        th, tw = self.template.shape
        ax, ay = int(max(x - w / 2, 0)), int(max(y - h / 2, 0))
        bx, by = int(min(x + 1.5 * w, gray.shape[1])), int(min(y + 1.5 * h, gray.shape[0]))
        window = gray[ay:by, ax:bx]
        if window.shape[0] < th or window.shape[1] < tw:
            return Result(self.box, 0.0, True)
        scores = cv2.matchTemplate(window, self.template, cv2.TM_CCOEFF_NORMED)
        _, best, _, (mx, my) = cv2.minMaxLoc(scores)
        best = float(best) if np.isfinite(best) else 0.0
        if best < self.threshold:
            return Result(self.box, best, True)
        self.box = (float(ax + mx), float(ay + my), float(tw), float(th))
        return Result(self.box, best, False)


def make() -> TemplateTracker:
    """The factory tosd-track calls for a fresh tracker."""
    return TemplateTracker()
