"""Candidate windows: a dense proposal map over window centres, the motion prior, its peaks."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from .appearance import TemplateModel

__all__ = ["dense_score", "motion_prior", "peaks"]


def dense_score(
    feats: NDArray[np.float32],
    like: NDArray[np.float32],
    template: TemplateModel,
    w_color: float,
    w_template: float,
) -> NDArray[np.float32]:
    """Proposal map over window centres in [0, 1]: colour objectness (the likelihood inside a
    target-sized window against the ring around it) and template correlation, weighted."""
    tw, th = template.size
    inner = cv2.boxFilter(like, -1, (tw, th), borderType=cv2.BORDER_CONSTANT)
    outer = cv2.boxFilter(like, -1, (2 * tw, 2 * th), borderType=cv2.BORDER_CONSTANT)
    ring = (4 * outer - inner) / 3
    total = w_color * np.clip(inner - 0.5 * ring, 0, 1)
    if w_template > 0:
        ncc = np.zeros_like(like)
        if feats.shape[1] >= th and feats.shape[2] >= tw:
            r = template.correlation(feats)
            ncc[th // 2 : th // 2 + r.shape[0], tw // 2 : tw // 2 + r.shape[1]] = np.clip(r, 0, 1)
        total = total + w_template * ncc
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
