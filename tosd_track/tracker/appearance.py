"""The target's appearance models: colour histograms and correlation templates.

Both are learnt at ``init`` and updated only on confident frames, at rates from the config.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from .geometry import window_mask

__all__ = ["ColourModel", "TemplateModel", "template_features"]


def _histogram(idx: NDArray[np.intp], where: NDArray[np.bool_], n_bins: int) -> NDArray[np.float64]:
    return np.bincount(idx[where], minlength=n_bins).astype(np.float64)


class ColourModel:
    """Foreground and background colour histograms over ``n_bins`` HSV bins.

    ``idx`` arrays are per-pixel bin indices of a crop (:func:`~tosd_track.descriptors.hsv_bin_index`).
    """

    def __init__(self, idx: NDArray[np.intp], win: NDArray[np.float64], n_bins: int) -> None:
        self.n_bins = n_bins
        inside = window_mask(idx.shape, win)
        self.fg = _histogram(idx, inside, n_bins)
        self.bg = _histogram(idx, ~inside, n_bins)
        self.fg /= max(self.fg.sum(), 1)
        self.bg /= max(self.bg.sum(), 1)

    def likelihood(self, idx: NDArray[np.intp]) -> NDArray[np.float32]:
        """Per-pixel probability of belonging to the target from its colour (fg vs bg)."""
        lut = (self.fg + 1e-4) / (self.fg + self.bg + 2e-4)
        return lut[idx].astype(np.float32)

    def update(
        self,
        idx: NDArray[np.intp],
        win: NDArray[np.float64],
        distractors: list[NDArray[np.float64]],
        lr: float,
    ) -> None:
        """Blend in the histograms of a confident frame: the target in ``win``; the rest, with
        the ``distractors``' windows counted once more as background (scene topology: their
        colours are what the likelihood must learn to reject)."""
        inside = window_mask(idx.shape, win)
        fg = _histogram(idx, inside, self.n_bins)
        bg = _histogram(idx, ~inside, self.n_bins)
        for d in distractors:
            bg += np.bincount(idx[window_mask(idx.shape, d) & ~inside], minlength=self.n_bins)
        self.fg = (1 - lr) * self.fg + lr * fg / max(fg.sum(), 1)
        self.bg = (1 - lr) * self.bg + lr * bg / max(bg.sum(), 1)


def template_features(grey: NDArray[np.uint8], kind: str) -> NDArray[np.float32]:
    """Template-matching channels ``(C, H, W)`` of a grey crop (channels first, so that each is
    contiguous for ``matchTemplate``): the grey levels, plus with ``kind = "gradient"`` the
    gradient magnitude in 4 unsigned orientation bins, which a flat region (road, sky, wall)
    cannot imitate the way it can mimic grey levels."""
    g = grey.astype(np.float32)
    if kind == "grey":
        return g[None]
    gx = cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=3)
    mag, ang = cv2.cartToPolar(gx, gy)
    pos = (ang % np.pi) / np.pi * 4  # unsigned orientation in bins 0..4
    fl = np.floor(pos)
    lo = fl.astype(np.intp) % 4
    frac = (pos - fl).ravel()
    n = g.size
    pix = np.arange(n)
    # soft binning between the two nearest orientations, all bins in two scatters
    bins = np.bincount(lo.ravel() * n + pix, weights=mag.ravel() * (1 - frac), minlength=4 * n)
    bins += np.bincount(
        ((lo.ravel() + 1) % 4) * n + pix, weights=mag.ravel() * frac, minlength=4 * n
    )
    chans = [g] + [
        np.asarray(cv2.boxFilter(b.reshape(g.shape).astype(np.float32), -1, (3, 3)))
        for b in bins.reshape(4, n)
    ]
    return np.stack(chans)


def match(feats: NDArray[np.float32], tmpl: NDArray[np.float32]) -> NDArray[np.float32]:
    """Mean over channels of the normalized cross-correlation of ``tmpl`` over ``feats``."""
    r = sum(
        np.asarray(cv2.matchTemplate(f, t, cv2.TM_CCOEFF_NORMED))
        for f, t in zip(feats, tmpl, strict=True)
    )
    return np.nan_to_num(np.asarray(r) / len(feats), nan=0.0, posinf=0.0, neginf=0.0)


class TemplateModel:
    """The first-frame and the running template of the target's correlation channels."""

    def __init__(self, feats: NDArray[np.float32], win: NDArray[np.float64], kind: str) -> None:
        self.kind = kind
        x0, y0 = int(round(win[0])), int(round(win[1]))
        self.size = tw, th = int(win[2]), int(win[3])
        self.first = feats[:, y0 : y0 + th, x0 : x0 + tw].copy()
        self.running = self.first.copy()

    features_of = staticmethod(template_features)

    def features(self, grey: NDArray[np.uint8]) -> NDArray[np.float32]:
        """The correlation channels of a grey crop (:func:`template_features`)."""
        return template_features(grey, self.kind)

    def correlation(self, feats: NDArray[np.float32]) -> NDArray[np.float32]:
        """Mean correlation of both templates over ``feats`` (the 'valid' positions)."""
        return 0.5 * (match(feats, self.first) + match(feats, self.running))

    def channels(self, grey: NDArray[np.uint8], like: NDArray[np.float32]) -> NDArray[np.float32]:
        """The proposal map's channels of a crop (:meth:`features`; the colour is not used)."""
        return self.features(grey)

    def response_map(self, feats: NDArray[np.float32]) -> NDArray[np.float32]:
        """The correlation at every window centre of the crop, clipped to [0, 1] (0 where a
        target-sized window does not fit)."""
        tw, th = self.size
        out = np.zeros(feats.shape[1:], dtype=np.float32)
        if feats.shape[1] >= th and feats.shape[2] >= tw:
            r = self.correlation(feats)
            out[th // 2 : th // 2 + r.shape[0], tw // 2 : tw // 2 + r.shape[1]] = np.clip(r, 0, 1)
        return out

    def learn(
        self,
        feats: NDArray[np.float32],
        win: NDArray[np.float64],
        lr: float,
        mask: NDArray[np.bool_] | None = None,
    ) -> None:
        """:meth:`update` (the proposal maps' learning; NCC has no use for the ``mask``)."""
        self.update(feats, win, lr)

    def update(self, feats: NDArray[np.float32], win: NDArray[np.float64], lr: float) -> None:
        """Blend the patch under ``win`` into the running template (skipped at the border)."""
        x0, y0 = int(round(win[0])), int(round(win[1]))
        tw, th = self.size
        patch = feats[:, y0 : y0 + th, x0 : x0 + tw]
        if x0 >= 0 and y0 >= 0 and patch.shape == self.running.shape:
            self.running = (1 - lr) * self.running + lr * patch

    def update_from_grey(
        self, grey: NDArray[np.uint8], win: NDArray[np.float64], lr: float
    ) -> None:
        """:meth:`update` from a grey crop, describing only the window and the 2-pixel margin
        the 3x3 filters need (the same values as over the whole crop, at a fraction of the
        cost); skipped where the margin leaves the crop, as :meth:`update` skips the border."""
        x0, y0 = int(round(win[0])), int(round(win[1]))
        tw, th = self.size
        if x0 < 2 or y0 < 2 or x0 + tw + 2 > grey.shape[1] or y0 + th + 2 > grey.shape[0]:
            return
        feats = self.features(grey[y0 - 2 : y0 + th + 2, x0 - 2 : x0 + tw + 2])
        self.update(feats, np.array([2.0, 2.0, tw, th]), lr)
