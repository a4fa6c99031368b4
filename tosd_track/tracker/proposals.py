"""Candidate windows: a dense proposal map over window centres, the motion prior, its peaks."""

from __future__ import annotations

from typing import Protocol

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = ["DenseMatcher", "dense_score", "motion_prior", "peaks"]


class DenseMatcher(Protocol):
    """What gives the proposals their appearance map: the NCC templates
    (:class:`~.appearance.TemplateModel`) or a correlation filter (:class:`~.dcf.FilterMatcher`)."""

    size: tuple[int, int]  # the target's window (tw, th) in working pixels

    def channels(self, grey: NDArray[np.uint8], like: NDArray[np.float32]) -> NDArray[np.float32]:
        """The matcher's channels ``(C, H, W)`` of a crop (grey levels, colour likelihood)."""
        ...

    def response_map(self, feats: NDArray[np.float32]) -> NDArray[np.float32]:
        """The match ``(H, W)`` in [0, 1] of a target window centred at every crop pixel."""
        ...

    def learn(
        self,
        feats: NDArray[np.float32],
        win: NDArray[np.float64],
        lr: float,
        mask: NDArray[np.bool_] | None = None,
    ) -> None:
        """Learn the target in window ``win`` of the crop (``mask``: its object mask)."""
        ...


def dense_score(
    feats: NDArray[np.float32],
    like: NDArray[np.float32],
    matcher: DenseMatcher,
    w_color: float,
    w_template: float,
) -> NDArray[np.float32]:
    """Proposal map over window centres in [0, 1]: colour objectness (the likelihood inside a
    target-sized window against the ring around it) and the matcher's map, weighted."""
    tw, th = matcher.size
    inner = cv2.boxFilter(like, -1, (tw, th), borderType=cv2.BORDER_CONSTANT)
    outer = cv2.boxFilter(like, -1, (2 * tw, 2 * th), borderType=cv2.BORDER_CONSTANT)
    ring = (4 * outer - inner) / 3
    total = w_color * np.clip(inner - 0.5 * ring, 0, 1)
    if w_template > 0:
        total = total + w_template * matcher.response_map(feats)
    return np.asarray(total / (w_color + w_template), dtype=np.float32)


def motion_prior(shape: tuple[int, ...], sigma: float) -> NDArray[np.float64]:
    """A Gaussian of ``sigma`` working pixels around the crop's centre (the prediction)."""
    hc, wc = shape[:2]
    ys, xs = np.mgrid[0:hc, 0:wc]
    return np.exp(-(((xs - (wc - 1) / 2) ** 2 + (ys - (hc - 1) / 2) ** 2) / (2 * sigma**2)))


def peaks(score: NDArray[np.floating], tw: int, th: int, n: int) -> list[tuple[int, int]]:
    """Up to ``n`` local maxima ``(x, y)`` of ``score``, strongest first, at least half a target
    apart and above 0.3 of the best; the centre when the map is flat."""
    k = max(3, (min(tw, th) // 2) | 1)
    dil = cv2.dilate(score, np.ones((k, k), np.uint8))
    ys, xs = np.nonzero((score >= dil) & (score >= 0.3 * score.max()))
    order = np.argsort(-score[ys, xs], kind="stable")[:n]
    if len(order) == 0:
        h, w = score.shape
        return [((w - 1) // 2, (h - 1) // 2)]
    return [(int(xs[i]), int(ys[i])) for i in order]
