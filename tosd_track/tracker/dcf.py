"""Discriminative correlation filters: a translation filter for the proposal map and a 1-D
scale filter (the MOSSE / KCF / DSST family, linear kernel, multi-channel).

Both solve a ridge regression in the Fourier domain: the filter ``H`` whose correlation with the
training sample ``X`` (``C`` channels, windowed) gives a Gaussian label ``G``::

    H_c = conj(G) X_c / (sum_k conj(X_k) X_k + lambda)

and learn online by blending the numerator ``A_c = conj(G) X_c`` and the denominator
``B = sum_k |X_k|^2`` of each confident frame at a learning rate.

The translation filter (:class:`CorrelationFilter`) is learnt on a patch ``padding`` target sizes
across and evaluated over a whole search crop at once: its spatial form times the cosine window
(the window every candidate patch would be multiplied by) is correlated linearly with the crop,
so any crop size works and every position's response is that of its own windowed patch. With a
spatial reliability mask (CSR-DCF's idea, here the candidate's superpixel object mask) the
spatial filter is confined to the mask's support (dilated), as CSR-DCF constrains it.

The scale filter (:class:`ScaleFilter`) correlates, along a ladder of ``n`` scales, the features
of the target patch resampled at each scale (DSST): the peak is the scale change.

Everything is in working pixels (the crop resolution of :mod:`.geometry`).
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import scipy.fft as sfft
from numpy.typing import NDArray

from .appearance import TemplateModel
from .config import TrackerConfig
from .proposals import DenseMatcher

__all__ = [
    "CorrelationFilter",
    "FilterMatcher",
    "ScaleFilter",
    "dcf_features",
    "gaussian_label",
    "make_matcher",
]

F32 = NDArray[np.float32]
C64 = NDArray[np.complex64]


def dcf_features(
    grey: NDArray[np.uint8], like: NDArray[np.float32] | None, bins: int = 9, cell: int = 4
) -> F32:
    """Dense HOG-like channels ``(C, H, W)`` at pixel stride of a grey crop ``(H, W)``, or
    ``(N, C, H, W)`` of a stack of crops ``(N, H, W)`` (each crop on its own, as if alone).

    ``bins`` unsigned gradient orientations (soft-binned magnitudes summed over a ``cell`` x
    ``cell`` neighbourhood, divided by the gradient energy of the surrounding block and
    truncated at 0.2, as HOG), the grey level centred on 0, and the colour likelihood centred on 0
    when ``like`` (the shape of ``grey``) is given. Each value is about in [-0.5, 0.5].
    """
    stack = grey.ndim == 3
    greys = grey if stack else grey[None]
    g = greys.astype(np.float32) / 255.0
    # the gradients of each crop alone (a 3-pixel filter would mix stacked crops' edges)
    gx = np.stack([cv2.Sobel(c, cv2.CV_32F, 1, 0, ksize=1) for c in g])
    gy = np.stack([cv2.Sobel(c, cv2.CV_32F, 0, 1, ksize=1) for c in g])
    mag, ang = cv2.cartToPolar(gx.reshape(-1, gx.shape[-1]), gy.reshape(-1, gy.shape[-1]))
    mag, ang = mag.reshape(g.shape)[:, None], ang.reshape(g.shape)[:, None]
    pos = (ang % np.pi) * (bins / np.pi)  # orientation in [0, bins)
    d = np.abs(pos - np.arange(bins, dtype=np.float32)[:, None, None])
    d = np.minimum(d, bins - d)  # circular distance to each bin centre
    hist = np.clip(1 - d, 0, 1) * mag
    hist = _box_mean(hist, cell)
    energy = _box_mean(np.sum(hist * hist, axis=1), 2 * cell)
    hog = np.minimum(hist / np.sqrt(bins * energy[:, None] + 1e-4), 0.2) * 2.5
    chans = [hog, (g - 0.5)[:, None]]
    if like is not None:
        likes = like if stack else like[None]
        chans.append((likes.astype(np.float32) - 0.5)[:, None])
    out = np.ascontiguousarray(np.concatenate(chans, axis=1), dtype=np.float32)
    return out if stack else out[0]


def _box_mean(a: F32, k: int) -> F32:
    """The mean over ``k`` x ``k`` windows along the last two axes of ``a`` (``(..., H, W)``),
    the border replicated (scipy's ``uniform_filter``, mode ``nearest``, to a float's last
    bit): OpenCV's box filter over the planes as channels, at a quarter of scipy's cost."""
    if k <= 1:
        return a
    planes = a.reshape(-1, *a.shape[-2:])
    out = np.empty_like(planes)
    for i in range(0, len(planes), 128):  # OpenCV's Python binding: at most 128 channels
        hwc = np.ascontiguousarray(planes[i : i + 128].transpose(1, 2, 0))
        blurred = cv2.blur(hwc, (k, k), borderType=cv2.BORDER_REPLICATE)
        out[i : i + 128] = np.asarray(blurred).reshape(hwc.shape).transpose(2, 0, 1)
    return out.reshape(a.shape)


def gaussian_label(shape: tuple[int, ...], sigma: float) -> NDArray[np.float64]:
    """A Gaussian of ``sigma`` pixels peaked at index 0 (wrapping around), ``shape`` as given."""
    axes = [np.minimum(np.arange(n), n - np.arange(n)) ** 2 for n in shape]
    r2 = sum(np.meshgrid(*axes, indexing="ij", sparse=True))
    return np.asarray(np.exp(-np.asarray(r2) / (2 * sigma**2)))


def _hann(n: int) -> NDArray[np.float64]:
    return np.asarray(np.hanning(n + 2)[1:-1])


def _patch(feats: F32, cx: float, cy: float, w: int, h: int) -> F32:
    """The ``(..., h, w)`` patch of ``feats`` ``(..., H, W)`` centred on ``(cx, cy)``, its
    border replicated where it leaves the crop."""
    x0, y0 = int(round(cx - (w - 1) / 2)), int(round(cy - (h - 1) / 2))
    hc, wc = feats.shape[-2:]
    lead = ((0, 0),) * (feats.ndim - 2)
    pad = (*lead, (max(-y0, 0), max(y0 + h - hc, 0)), (max(-x0, 0), max(x0 + w - wc, 0)))
    if any(p != (0, 0) for p in pad):
        feats = np.pad(feats, pad, mode="edge")
        x0, y0 = x0 + pad[-1][0], y0 + pad[-2][0]
    return feats[..., y0 : y0 + h, x0 : x0 + w]


class CorrelationFilter:
    """A multi-channel translation DCF for target-sized windows of ``size = (tw, th)`` pixels.

    Args:
        feats: the crop's channels (:func:`dcf_features`), learnt around ``centre`` ``(x, y)``.
        size: the target's size ``(tw, th)`` in crop pixels.
        padding: the training patch's side in target sides (context learnt as background).
        sigma: the label's width as a fraction of the target's size (``sqrt(tw * th)``).
        lam: ridge regularisation (relative to the mean energy of a training sample).
        mask: optional spatial reliability (crop-sized bool) the filter is confined to.
    """

    def __init__(
        self,
        feats: F32,
        centre: tuple[float, float],
        size: tuple[int, int],
        padding: float = 2.0,
        sigma: float = 0.1,
        lam: float = 1e-2,
        mask: NDArray[np.bool_] | None = None,
    ) -> None:
        self.size = size
        tw, th = size
        self.pw = int(round(tw * padding)) | 1
        self.ph = int(round(th * padding)) | 1
        self.window = np.outer(_hann(self.ph), _hann(self.pw)).astype(np.float32)
        self.label = sfft.rfft2(gaussian_label((self.ph, self.pw), sigma * math.sqrt(tw * th)))
        self.lam = lam
        self.num, self.den = self._sample(feats, centre)
        self.spatial = self._spatial(mask, centre)
        self._hf: tuple[tuple[int, int], C64] | None = None  # the filter's FFT at one size

    def _sample(self, feats: F32, centre: tuple[float, float]) -> tuple[C64, NDArray[np.float64]]:
        """The numerator and denominator of one training sample centred on ``centre``."""
        x = _patch(feats, centre[0], centre[1], self.pw, self.ph) * self.window
        xf = sfft.rfft2(x)
        num = np.conj(self.label)[None] * xf
        den = np.sum((xf * np.conj(xf)).real, axis=0)
        return num.astype(np.complex64), den

    def _spatial(self, mask: NDArray[np.bool_] | None, centre: tuple[float, float]) -> F32:
        """The spatial filter ``(C, ph, pw)`` in patch coordinates (it weighs the patch's
        pixel ``x`` when the patch is centred on the target) times the cosine window, confined
        to the reliability ``mask`` when one is given."""
        lam = self.lam * float(self.den.mean()) + 1e-12
        h = sfft.irfft2(self.num / (self.den + lam)[None], s=(self.ph, self.pw)) * self.window
        if mask is not None:
            m = _patch(mask[None].astype(np.float32), centre[0], centre[1], self.pw, self.ph)[0]
            k = max(3, (min(self.size) // 4) | 1)
            m = cv2.dilate(m, np.ones((k, k), np.uint8))
            if m.sum() > 0.05 * m.size:
                h = h * m[None]
        return np.asarray(h, dtype=np.float32)

    def response(self, feats: F32) -> F32:
        """The filter's response ``(H, W)`` at every position of a crop's channels: the
        response of the windowed patch centred there (zeros beyond the crop)."""
        _, hc, wc = feats.shape
        # a circular correlation this size wraps nothing onto the crop: the crop's positions
        # reach at most half the filter beyond it (ph // 2, pw // 2) on either side
        shape = (
            sfft.next_fast_len(max(hc + self.ph // 2, self.ph), real=True),
            sfft.next_fast_len(max(wc + self.pw // 2, self.pw), real=True),
        )
        zf = sfft.rfft2(feats, s=shape)
        if self._hf is None or self._hf[0] != shape:
            self._hf = (shape, np.conj(sfft.rfft2(self.spatial, s=shape)))
        hf = self._hf[1]
        full = sfft.irfft2(np.sum(zf * hf, axis=0), s=shape)
        # full[v, u] correlates the filter's top-left at (u, v): its centre is (ph//2, pw//2) on
        shifted = np.roll(full, (self.ph // 2, self.pw // 2), axis=(0, 1))
        return np.asarray(shifted[:hc, :wc], dtype=np.float32)

    def update(
        self,
        feats: F32,
        centre: tuple[float, float],
        lr: float,
        mask: NDArray[np.bool_] | None = None,
    ) -> None:
        """Blend the sample centred on ``centre`` into the filter at learning rate ``lr``."""
        if lr <= 0:
            return
        num, den = self._sample(feats, centre)
        self.num = ((1 - lr) * self.num + lr * num).astype(np.complex64)
        self.den = (1 - lr) * self.den + lr * den
        self.spatial = self._spatial(mask, centre)
        self._hf = None


class ScaleFilter:
    """A DSST-style 1-D scale filter over ``n`` scales ``step ** k`` around the current one.

    Each scale's sample is the target's box at that scale (with ``context`` around it) resampled
    to a fixed ``model`` size and described by :func:`dcf_features` (without colour); the
    samples, Hann-windowed along the ladder, are regressed onto a 1-D Gaussian label.
    """

    def __init__(
        self,
        frame: NDArray[np.uint8],
        centre: tuple[float, float],
        box_size: tuple[float, float],
        n: int = 17,
        step: float = 1.03,
        lam: float = 1e-2,
        model_px: int = 24,
    ) -> None:
        self.n, self.step, self.lam = n, step, lam
        k = np.arange(n) - (n - 1) // 2
        self.factors = step ** k.astype(np.float64)
        w, h = box_size
        f = model_px / math.sqrt(w * h)
        self.model = (max(int(round(w * f)), 4), max(int(round(h * f)), 4))
        self.window = _hann(n)[:, None]
        self.label = sfft.fft(gaussian_label((n,), 0.25 * math.sqrt(n)))[:, None]
        self.num, self.den = self._sample(frame, centre, box_size)

    def _features(
        self, frame: NDArray[np.uint8], centre: tuple[float, float], box_size: tuple[float, float]
    ) -> NDArray[np.float64]:
        """``(n, D)`` features of the box at every scale, Hann-windowed along the ladder."""
        grey = frame if frame.ndim == 2 else cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        mw, mh = self.model
        big = self.factors[-1]
        # one crop at the largest scale, then each scale's box resized (area) to the model size
        sw = int(math.ceil(box_size[0] * big)) + 2
        sh = int(math.ceil(box_size[1] * big)) + 2
        region = cv2.getRectSubPix(grey, (sw, sh), centre)
        rows = []
        for s in self.factors:
            w, h = box_size[0] * s, box_size[1] * s
            sub = cv2.getRectSubPix(
                region, (max(int(round(w)), 2), max(int(round(h)), 2)), ((sw - 1) / 2, (sh - 1) / 2)
            )
            patch = cv2.resize(sub, (mw, mh), interpolation=cv2.INTER_AREA)
            rows.append(dcf_features(np.asarray(patch, dtype=np.uint8), None, cell=2).ravel())
        return np.asarray(rows, dtype=np.float64) * self.window

    def _sample(
        self, frame: NDArray[np.uint8], centre: tuple[float, float], box_size: tuple[float, float]
    ) -> tuple[NDArray[np.complex128], NDArray[np.float64]]:
        xf = sfft.fft(self._features(frame, centre, box_size), axis=0)
        return np.conj(self.label) * xf, np.sum((xf * np.conj(xf)).real, axis=1)

    def estimate(
        self, frame: NDArray[np.uint8], centre: tuple[float, float], box_size: tuple[float, float]
    ) -> float:
        """The scale change (a factor of the ladder) whose response is highest."""
        zf = sfft.fft(self._features(frame, centre, box_size), axis=0)
        lam = self.lam * float(self.den.mean()) + 1e-12
        resp = sfft.ifft(np.sum(np.conj(self.num) * zf, axis=1) / (self.den + lam)).real
        # resp[k] peaks where the sample is the training one shifted by k scales
        best = int(np.argmax(resp))
        shift = best if best <= self.n // 2 else best - self.n
        return float(self.step**shift)

    def update(
        self,
        frame: NDArray[np.uint8],
        centre: tuple[float, float],
        box_size: tuple[float, float],
        lr: float,
    ) -> None:
        """Blend the ladder around ``box_size`` into the filter at learning rate ``lr``."""
        if lr <= 0:
            return
        num, den = self._sample(frame, centre, box_size)
        self.num = (1 - lr) * self.num + lr * num
        self.den = (1 - lr) * self.den + lr * den


class FilterMatcher:
    """The translation filter as the proposals' appearance map (a :class:`~.proposals.DenseMatcher`):
    :func:`dcf_features` channels (on the crop halved by a Gaussian pyramid step when
    ``dcf_stride = 2``: a quarter of the cost, the response resampled back), the response
    clipped to [0, 1], learning at ``dcf_lr`` with the candidate's object mask as spatial
    reliability when ``dcf_mask`` is set."""

    def __init__(
        self,
        grey: NDArray[np.uint8],
        like: NDArray[np.float32],
        win: NDArray[np.float64],
        cfg: TrackerConfig,
    ) -> None:
        self.size = (int(win[2]), int(win[3]))
        self.colour, self.use_mask, self.lr = cfg.dcf_color, cfg.dcf_mask, cfg.dcf_lr
        self.stride = cfg.dcf_stride
        self._shape = grey.shape
        st = self.stride
        self.filter = CorrelationFilter(
            self.channels(grey, like),
            self._centre(win),
            (max(int(round(win[2] / st)), 2), max(int(round(win[3] / st)), 2)),
            cfg.dcf_padding,
            cfg.dcf_sigma,
            cfg.dcf_lambda,
        )

    def _centre(self, win: NDArray[np.float64]) -> tuple[float, float]:
        """The filter-grid pixel at the centre of a crop window ``(x, y, w, h)``."""
        return (win[0] + win[2] / 2) / self.stride, (win[1] + win[3] / 2) / self.stride

    def channels(self, grey: NDArray[np.uint8], like: NDArray[np.float32]) -> F32:
        """:func:`dcf_features` of a crop (with the colour likelihood when ``dcf_color``), on
        the filter's grid: pixel ``j`` of a halved crop is the crop's pixel ``2 j``."""
        self._shape = grey.shape
        return self._grid_channels(grey, like)

    def centre_response(
        self, grey: NDArray[np.uint8], like: NDArray[np.float32], reach: int = 1
    ) -> NDArray[np.float64]:
        """The filter's response to crops ``(N, H, W)`` centred on the target (scale
        hypotheses: the frame resampled at each scale around the located centre), each the best
        within ``reach`` grid cells of the centre: SAMF's scale test, ``(N,)``."""
        feats = self._grid_channels(grey, like)
        f = self.filter
        hc, wc = feats.shape[-2:]
        patches = _patch(feats, (wc - 1) / 2, (hc - 1) / 2, f.pw + 2 * reach, f.ph + 2 * reach)
        out = np.empty(len(feats))
        for j, patch in enumerate(patches):
            # (2 reach + 1)^2 dot products: a few microseconds each, where matchTemplate's
            # transform costs more than the whole patch
            out[j] = max(
                np.vdot(patch[:, dy : dy + f.ph, dx : dx + f.pw], f.spatial)
                for dy in range(2 * reach + 1)
                for dx in range(2 * reach + 1)
            )
        return out

    def _grid_channels(self, grey: NDArray[np.uint8], like: NDArray[np.float32]) -> F32:
        """:func:`dcf_features` of a crop ``(H, W)`` or a stack of crops ``(N, H, W)`` on the
        filter's grid (each crop halved alone when ``dcf_stride = 2``)."""
        if self.stride == 2:
            if grey.ndim == 3:
                grey = np.stack([cv2.pyrDown(c) for c in grey]).astype(np.uint8, copy=False)
                like = np.stack([cv2.pyrDown(c) for c in like]).astype(np.float32, copy=False)
            else:
                grey = np.asarray(cv2.pyrDown(grey), dtype=np.uint8)
                like = np.asarray(cv2.pyrDown(like), dtype=np.float32)
        return dcf_features(grey, like if self.colour else None, cell=4 // self.stride)

    def response_map(self, feats: F32) -> F32:
        """The filter's response at every window centre of the last crop, clipped to [0, 1]."""
        r = np.clip(self.filter.response(feats), 0, 1)
        if self.stride == 1:
            return r
        h, w = self._shape
        m = np.array([[1 / self.stride, 0, 0], [0, 1 / self.stride, 0]])
        flags = cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP  # out(x, y) = r(x / 2, y / 2)
        out = cv2.warpAffine(r, m, (w, h), flags=flags, borderMode=cv2.BORDER_REPLICATE)
        return np.asarray(out, dtype=np.float32)

    def learn(
        self,
        feats: F32,
        win: NDArray[np.float64],
        lr: float,
        mask: NDArray[np.bool_] | None = None,
    ) -> None:
        """Learn the window ``win`` at ``dcf_lr`` (``lr``, the templates' rate, is not used)."""
        m = mask[:: self.stride, :: self.stride] if mask is not None and self.use_mask else None
        self.filter.update(feats, self._centre(win), self.lr, m)


def make_matcher(
    cfg: TrackerConfig,
    template: TemplateModel,
    grey: NDArray[np.uint8],
    like: NDArray[np.float32],
    win: NDArray[np.float64],
) -> DenseMatcher:
    """The proposals' appearance map the config names: the NCC ``template`` itself
    (``template_model = "ncc"``) or a correlation filter learnt on ``win`` (``"dcf"``)."""
    if cfg.template_model == "dcf":
        return FilterMatcher(grey, like, win, cfg)
    return template
