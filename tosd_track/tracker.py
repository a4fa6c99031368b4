"""The TOSD single-object tracker.

Each frame: predict the target with a Kalman filter and gate a search region around the
prediction; propose candidate windows from dense colour-likelihood and template maps weighted by
the motion prior; segment the region into class-free superpixel objects and give every candidate
its object mask; describe each mask by shape and colour, fuse the two (each weighted by its
reliability: how well it has told the target from candidates elsewhere), and match every
candidate against the target template; the best candidate gives the box, its score says how
sure we are, and a poor match marks the target lost (the filter coasts and the gate widens until it is found).

Coordinates: boxes are ``(x, y, w, h)`` float pixels in the frame; internally a search crop is
resampled so that the target measures about ``template_px`` pixels across (the working scale).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from .config import TrackerConfig, load_config
from .descriptors import hsv_bin_index
from .descriptors.fusion import similarity
from .descriptors.objects import ObjectDescriptors, describe_masks
from .errors import BoxError, FrameError, TrackerStateError
from .metrics.overlap import box_iou
from .motion import MotionModel
from .segmentation import Segmenter, SuperpixelSegmenter, candidate_masks

__all__ = ["TrackResult", "Tracker"]

Box = tuple[float, float, float, float]


@dataclass(frozen=True, eq=False)
class TrackResult:
    """What :meth:`Tracker.update` returns for one frame.

    Attributes:
        box: ``(x, y, w, h)`` float pixels, 0-based.
        score: match confidence in [0, 1].
        lost: True when no candidate matched well enough (the box is then the prediction).
        predicted_box: the Kalman prediction the search was gated on.
        mask: the chosen candidate's object mask over the part of ``box`` (rounded to whole
            pixels) inside the frame (``mask_offset`` is its top-left corner in the frame), or
            None when lost or when the box lies outside the frame.
    """

    box: Box
    score: float
    lost: bool
    predicted_box: Box
    mask: NDArray[np.bool_] | None = None
    mask_offset: tuple[int, int] = (0, 0)

    def full_mask(self, shape: tuple[int, int]) -> NDArray[np.bool_]:
        """The mask pasted into an all-False frame of ``shape`` ``(H, W)``."""
        out = np.zeros(shape, dtype=bool)
        if self.mask is None:
            return out
        x0, y0 = self.mask_offset
        h, w = self.mask.shape
        xa, ya, xb, yb = max(x0, 0), max(y0, 0), min(x0 + w, shape[1]), min(y0 + h, shape[0])
        if xa < xb and ya < yb:
            out[ya:yb, xa:xb] = self.mask[ya - y0 : yb - y0, xa - x0 : xb - x0]
        return out


#: the largest frame the tracker takes (8K video is 33 megapixels); past it, a clear error
MAX_FRAME_PIXELS = 1 << 27
#: how far a box may exceed the frame: at most this many frame widths (heights) across
MAX_BOX_FRAMES = 4.0


def _as_bgr(frame: NDArray[np.generic]) -> NDArray[np.uint8]:
    arr = np.asarray(frame)
    if arr.dtype != np.uint8:
        raise FrameError(f"frame must be uint8, got {arr.dtype}")
    if arr.ndim >= 2 and arr.shape[0] * arr.shape[1] > MAX_FRAME_PIXELS:
        raise FrameError(
            f"frame {arr.shape[1]}x{arr.shape[0]} is over the {MAX_FRAME_PIXELS >> 20} megapixel limit"
        )
    if arr.ndim == 2:
        return cv2.cvtColor(arr, cv2.COLOR_GRAY2BGR)
    if arr.ndim == 3 and arr.shape[2] == 3:
        return arr  # type: ignore[return-value]
    if arr.ndim == 3 and arr.shape[2] == 4:
        return cv2.cvtColor(arr, cv2.COLOR_BGRA2BGR)
    if arr.ndim == 3 and arr.shape[2] == 1:
        return cv2.cvtColor(arr[..., 0], cv2.COLOR_GRAY2BGR)
    raise FrameError(f"frame must be H x W, H x W x 3 or H x W x 4, got shape {arr.shape}")


def _crop(
    frame: NDArray[np.uint8], cx: float, cy: float, scale: float, size: tuple[int, int]
) -> NDArray[np.uint8]:
    """Resample the frame around ``(cx, cy)`` by ``scale`` into a ``size = (W, H)`` crop."""
    w, h = size
    m = np.array([[scale, 0, (w - 1) / 2 - scale * cx], [0, scale, (h - 1) / 2 - scale * cy]])
    return cv2.warpAffine(frame, m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


class Tracker:
    """TOSD tracker. ``Tracker(config="fusion")``, then ``init(frame, box)`` and ``update(frame)``.

    Args:
        config: a name from ``configs/`` (``fusion``, ``shape``, ``color``), a TOML path, or a
            :class:`~tosd_track.config.TrackerConfig`.
        segmenter: a :class:`~tosd_track.segmentation.Segmenter`; superpixels by default.
    """

    def __init__(
        self, config: str | Path | TrackerConfig = "fusion", segmenter: Segmenter | None = None
    ) -> None:
        self.config = load_config(config)
        self.segmenter = segmenter or SuperpixelSegmenter(self.config.superpixel_size)
        self._ready = False

    # -- public API -----------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the target; ``init`` must be called again."""
        self._ready = False

    def init(
        self,
        frame: NDArray[np.generic],
        box: tuple[float, float, float, float] | NDArray[np.floating],
    ) -> None:
        """Start tracking the object in ``box`` (``x, y, w, h`` float pixels) of ``frame``."""
        img = _as_bgr(frame)
        H, W = img.shape[:2]
        try:
            x, y, w, h = (float(v) for v in np.asarray(box, dtype=np.float64).reshape(4))
        except (ValueError, TypeError):
            raise BoxError(f"box must be 4 numbers x, y, w, h; got {box!r}") from None
        b = (x, y, w, h)
        if not all(math.isfinite(v) for v in b):
            raise BoxError(f"box {b} has a non-finite value (image {W}x{H})")
        if w < 1 or h < 1:
            raise BoxError(f"box {b} is under one pixel wide or high (image {W}x{H})")
        if x >= W or y >= H or x + w <= 0 or y + h <= 0:
            raise BoxError(f"box {b} lies outside the image ({W}x{H})")
        # every buffer the tracker allocates is sized by the box or the frame: bound the box
        if w > MAX_BOX_FRAMES * W or h > MAX_BOX_FRAMES * H:
            raise BoxError(f"box {b} is over {MAX_BOX_FRAMES:g} times the image ({W}x{H}) across")
        cfg = self.config
        self._shape = img.shape
        self._grey = bool(
            np.array_equal(img[..., 0], img[..., 1]) and np.array_equal(img[..., 1], img[..., 2])
        )
        self._n_bins = int(np.prod(cfg.color_bins))
        self._size0 = (w, h)
        self._scale = 1.0
        self._f = cfg.template_px / math.sqrt(w * h)  # working pixels per frame pixel at scale 1
        self._tw = max(int(round(w * self._f)), 4)
        self._th = max(int(round(h * self._f)), 4)
        cx, cy = x + w / 2, y + h / 2
        self._motion = MotionModel(
            cx,
            cy,
            math.sqrt(w * h),
            cfg.velocity_decay,
            cfg.process_noise,
            cfg.measurement_noise,
            cfg.scale_noise,
        )
        self._n_lost = 0
        crop, win = self._search_crop(img, cx, cy, cfg.search_factor)
        idx = hsv_bin_index(crop, cfg.color_bins, self._grey)
        inside = self._window_mask(crop.shape[:2], win)
        self._fg = np.bincount(idx[inside], minlength=self._n_bins).astype(np.float64)
        self._bg = np.bincount(idx[~inside], minlength=self._n_bins).astype(np.float64)
        self._fg /= max(self._fg.sum(), 1)
        self._bg /= max(self._bg.sum(), 1)
        grey = cv2.cvtColor(crop, cv2.COLOR_BGR2GRAY)
        x0, y0 = int(round(win[0])), int(round(win[1]))
        self._tmpl0 = self._features(grey)[:, y0 : y0 + self._th, x0 : x0 + self._tw].copy()
        self._tmpl = self._tmpl0.copy()
        like = self._likelihood(idx)
        labels = self.segmenter.segment(crop)
        desc, _ = self._describe(crop, grey, idx, like, labels, np.array([win]))
        # first and running templates of each descriptor: (shape, color, fused)
        self._desc0 = tuple(d[0] for d in desc)
        self._desc = tuple(d[0].copy() for d in desc)
        # each cue's reliability: running mean of its margin between target and distractors
        self._reliability = np.zeros(2)
        self._n_reliability = 0
        self._ready = True

    def update(self, frame: NDArray[np.generic]) -> TrackResult:
        """Locate the target in the next frame."""
        if not self._ready:
            raise TrackerStateError("update() called before init()")
        img = _as_bgr(frame)
        if img.shape != self._shape:
            raise FrameError(
                f"frame size changed from {self._shape[1]}x{self._shape[0]} to {img.shape[1]}x{img.shape[0]}"
            )
        cfg = self.config
        pcx, pcy, _ = self._motion.predict()
        pw, ph = self._size0[0] * self._scale, self._size0[1] * self._scale
        predicted = (pcx - pw / 2, pcy - ph / 2, pw, ph)
        gate = min(cfg.search_factor * (1 + cfg.lost_growth * self._n_lost), cfg.max_search_factor)
        gate = min(gate + 2 * self._motion.position_std / math.sqrt(pw * ph), cfg.max_search_factor)
        crop, _ = self._search_crop(img, pcx, pcy, gate)
        fe = self._f / self._scale
        grey = cv2.cvtColor(crop, cv2.COLOR_BGR2GRAY)
        idx = hsv_bin_index(crop, cfg.color_bins, self._grey)
        like = self._likelihood(idx)
        feats = self._features(grey)
        dense = self._dense_score(feats, like)
        hc, wc = crop.shape[:2]
        ys, xs = np.mgrid[0:hc, 0:wc]
        sigma = (0.6 * math.sqrt(self._tw * self._th) + self._motion.position_std * fe) * (
            1 + self._n_lost
        )
        prior = np.exp(-(((xs - (wc - 1) / 2) ** 2 + (ys - (hc - 1) / 2) ** 2) / (2 * sigma**2)))
        total = dense * ((1 - cfg.w_motion) + cfg.w_motion * prior)
        peaks = self._peaks(total)
        wins = np.array(
            [[px - self._tw / 2, py - self._th / 2, self._tw, self._th] for px, py in peaks]
        )
        labels = self.segmenter.segment(crop)
        desc, masks = self._describe(crop, grey, idx, like, labels, wins)
        cue_sims = np.stack([self._cue_similarity(desc, c) for c in range(2)])
        sim = self._fused_similarity(desc, cue_sims)
        dense_at = np.array([total[int(py), int(px)] for px, py in peaks])
        score = (1 - cfg.w_descriptor) * dense_at + cfg.w_descriptor * sim
        best = int(np.argmax(score))
        conf = float(np.clip(score[best], 0, 1))
        bx, by = peaks[best]
        # hysteresis: once lost, the gate is wide and false matches abound, so the target is taken
        # back only by a match good enough to learn from, not by one merely good enough to keep
        if conf < (cfg.lost_threshold if self._n_lost == 0 else cfg.update_threshold):
            self._n_lost += 1
            return TrackResult(predicted, conf, True, predicted)
        self._n_lost = 0
        cx = pcx + (bx - (wc - 1) / 2) / fe
        cy = pcy + (by - (hc - 1) / 2) / fe
        self._estimate_scale(img, cx, cy)
        self._motion.update(cx, cy, self._scale)
        w, h = self._size0[0] * self._scale, self._size0[1] * self._scale
        box = (cx - w / 2, cy - h / 2, w, h)
        if conf >= cfg.update_threshold:
            self._update_models(feats, idx, wins, best, desc, score)
            if self._weighs_cues:
                self._update_reliability(wins, best, cue_sims)
        mask, offset = self._frame_mask(masks[best], wins[best], box, img.shape)
        return TrackResult(box, conf, False, predicted, mask, offset)

    # -- internals ------------------------------------------------------------------------
    def _frame_mask(
        self,
        mask: NDArray[np.bool_],
        win: NDArray[np.float64],
        box: Box,
        shape: tuple[int, ...],
    ) -> tuple[NDArray[np.bool_] | None, tuple[int, int]]:
        """The candidate's working-pixel mask resampled onto the part of ``box`` inside the
        frame, and its top-left corner; bounded by the frame's size however large the box."""
        x0, y0 = int(round(win[0])), int(round(win[1]))
        sub = mask[max(y0, 0) : y0 + self._th, max(x0, 0) : x0 + self._tw].astype(np.uint8)
        bx, by = int(round(box[0])), int(round(box[1]))
        mw, mh = max(int(round(box[2])), 1), max(int(round(box[3])), 1)
        # the visible part of the box, in frame pixels
        xa, ya = max(bx, 0), max(by, 0)
        xb, yb = min(bx + mw, shape[1]), min(by + mh, shape[0])
        if not sub.size or xa >= xb or ya >= yb:
            return None, (bx, by)
        # the same nearest-neighbour sampling as resizing to the whole box, over its visible part
        cols = ((np.arange(xa, xb) - bx) * sub.shape[1] // mw).clip(0, sub.shape[1] - 1)
        rows = ((np.arange(ya, yb) - by) * sub.shape[0] // mh).clip(0, sub.shape[0] - 1)
        return sub[np.ix_(rows, cols)].astype(bool), (xa, ya)

    @property
    def _weighs_cues(self) -> bool:
        """Shape and colour are weighted by their reliability (hand-crafted descriptors only)."""
        return self.config.cue_reliability > 0 and self.config.descriptor == "handcrafted"

    def _cue_similarity(self, desc: ObjectDescriptors, cue: int) -> NDArray[np.float64]:
        """Similarity ``(K,)`` of the candidates' descriptor ``cue`` (0 shape, 1 colour, 2 fused)
        with the target: the mean of its first-frame and running templates."""
        return 0.5 * similarity(desc[cue], self._desc0[cue]) + 0.5 * similarity(
            desc[cue], self._desc[cue]
        )

    def _fused_similarity(
        self, desc: ObjectDescriptors, cue_sims: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """The candidates' descriptor match ``(K,)`` in [0, 1].

        With ``cue_reliability > 0`` (hand-crafted descriptors), shape and colour similarities
        are averaged with their configured weights scaled by ``1 + tanh(r / cue_reliability)``,
        ``r`` the cue's reliability: a cue that has told the target from its distractors counts
        up to twice, one that has preferred distractors fades out. Otherwise the fused
        descriptor's cosine (the configured weights, or the learned fusion) decides.
        """
        cfg = self.config
        if not self._weighs_cues:
            return self._cue_similarity(desc, 2)
        # bias-corrected running mean (as Adam's): the first margins count in full, not shrunk
        # toward the neutral start
        r = self._reliability / max(1 - (1 - cfg.reliability_lr) ** self._n_reliability, 1e-12)
        w = np.array([cfg.w_shape, cfg.w_color]) * (1 + np.tanh(r / cfg.cue_reliability))
        if w.sum() <= 1e-12:
            return self._cue_similarity(desc, 2)
        return np.asarray((w @ cue_sims) / w.sum())

    def _update_reliability(
        self, wins: NDArray[np.float64], best: int, cue_sims: NDArray[np.float64]
    ) -> None:
        """Learn from a confident frame how far each cue prefers the target to the candidates
        elsewhere (windows overlapping the target's by less than 0.3 IoU)."""
        ious = box_iou(wins, np.broadcast_to(wins[best], wins.shape))
        others = np.flatnonzero(ious < 0.3)
        if len(others) == 0:
            return
        margin = cue_sims[:, best] - cue_sims[:, others].max(axis=1)
        lr = self.config.reliability_lr
        self._reliability = (1 - lr) * self._reliability + lr * margin
        self._n_reliability += 1

    def _search_crop(
        self, img: NDArray[np.uint8], cx: float, cy: float, factor: float
    ) -> tuple[NDArray[np.uint8], NDArray[np.float64]]:
        pad = (factor - 1) * math.sqrt(self._tw * self._th)
        ws, hs = int(round(self._tw + pad)) | 1, int(round(self._th + pad)) | 1
        crop = _crop(img, cx, cy, self._f / self._scale, (ws, hs))
        win = np.array(
            [(ws - 1) / 2 - self._tw / 2, (hs - 1) / 2 - self._th / 2, self._tw, self._th]
        )
        return crop, win

    @staticmethod
    def _window_mask(shape: tuple[int, ...], win: NDArray[np.float64]) -> NDArray[np.bool_]:
        m = np.zeros(shape[:2], dtype=bool)
        x0, y0 = int(round(win[0])), int(round(win[1]))
        m[max(y0, 0) : y0 + int(win[3]), max(x0, 0) : x0 + int(win[2])] = True
        return m

    def _likelihood(self, idx: NDArray[np.intp]) -> NDArray[np.float32]:
        """Per-pixel probability of belonging to the target from its colour (fg vs bg histograms)."""
        lut = (self._fg + 1e-4) / (self._fg + self._bg + 2e-4)
        return lut[idx].astype(np.float32)

    def _features(self, grey: NDArray[np.uint8]) -> NDArray[np.float32]:
        """Template-matching channels ``(C, H, W)`` (channels first, so each is contiguous for
        ``matchTemplate``) of a grey crop: the grey levels, plus (with
        ``template_features = "gradient"``) gradient magnitude in 4 unsigned orientation bins,
        which a flat region (road, sky, wall) cannot imitate the way it can mimic grey levels."""
        g = grey.astype(np.float32)
        if self.config.template_features == "grey":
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
            cv2.boxFilter(b.reshape(g.shape).astype(np.float32), -1, (3, 3))
            for b in bins.reshape(4, n)
        ]
        return np.stack(chans)

    def _match(self, feats: NDArray[np.float32], tmpl: NDArray[np.float32]) -> NDArray[np.float32]:
        """Mean over channels of the normalized cross-correlation of ``tmpl`` over ``feats``."""
        r = sum(
            cv2.matchTemplate(f, t, cv2.TM_CCOEFF_NORMED) for f, t in zip(feats, tmpl, strict=True)
        )
        return np.nan_to_num(r / len(feats), nan=0.0, posinf=0.0, neginf=0.0)

    def _dense_score(
        self, feats: NDArray[np.float32], like: NDArray[np.float32]
    ) -> NDArray[np.float32]:
        """Proposal map over window centres: colour objectness and template correlation."""
        cfg = self.config
        tw, th = self._tw, self._th
        inner = cv2.boxFilter(like, -1, (tw, th), borderType=cv2.BORDER_CONSTANT)
        outer = cv2.boxFilter(like, -1, (2 * tw, 2 * th), borderType=cv2.BORDER_CONSTANT)
        ring = (4 * outer - inner) / 3
        color = np.clip(inner - 0.5 * ring, 0, 1)
        total = cfg.w_color_map * color
        if cfg.w_template_map > 0:
            ncc = np.zeros_like(like)
            if feats.shape[1] >= th and feats.shape[2] >= tw:
                r = 0.5 * (self._match(feats, self._tmpl0) + self._match(feats, self._tmpl))
                ncc[th // 2 : th // 2 + r.shape[0], tw // 2 : tw // 2 + r.shape[1]] = np.clip(
                    r, 0, 1
                )
            total = total + cfg.w_template_map * ncc
        return (total / (cfg.w_color_map + cfg.w_template_map)).astype(np.float32)

    def _peaks(self, score: NDArray[np.float32]) -> list[tuple[int, int]]:
        """Up to ``n_candidates`` local maxima (x, y), strongest first, at least half a target apart."""
        k = max(3, (min(self._tw, self._th) // 2) | 1)
        dil = cv2.dilate(score, np.ones((k, k), np.uint8))
        ys, xs = np.nonzero((score >= dil) & (score >= 0.3 * score.max()))
        order = np.argsort(-score[ys, xs], kind="stable")[: self.config.n_candidates]
        if len(order) == 0:
            h, w = score.shape
            return [((w - 1) // 2, (h - 1) // 2)]
        return [(int(xs[i]), int(ys[i])) for i in order]

    def _describe(
        self,
        crop: NDArray[np.uint8],
        grey: NDArray[np.uint8],
        idx: NDArray[np.intp],
        like: NDArray[np.float32],
        labels: NDArray[np.int32],
        wins: NDArray[np.float64],
    ) -> tuple[ObjectDescriptors, NDArray[np.bool_]]:
        """Descriptors and object masks ``(K, H, W)`` of the candidate windows."""
        masks = candidate_masks(labels, like, wins, self.config.mask_likelihood)
        if self.config.descriptor == "learned":
            import torch

            from .descriptors.learned import prepare_inputs, shipped_model

            with torch.no_grad():
                out = shipped_model()(*prepare_inputs(crop, masks, wins, self.config, self._grey))
            parts = (out.shape, out.color, out.fused)
            return ObjectDescriptors(*(t.numpy().astype(np.float64) for t in parts)), masks
        return describe_masks(grey, idx, masks, wins, self.config, self._grey), masks

    def _estimate_scale(self, img: NDArray[np.uint8], cx: float, cy: float) -> None:
        """Compare the template with the patch at three scales around the current one."""
        cfg = self.config
        best_s, best_v = 1.0, -np.inf
        tw, th = self._tw, self._th
        for s in (1 / cfg.scale_step, 1.0, cfg.scale_step):
            # the box and its surroundings (twice its size) at this scale
            ctx = _crop(img, cx, cy, self._f / (self._scale * s), (2 * tw, 2 * th))
            # features of the box alone, with the 2-pixel margin their 3x3 filters need (the same
            # values as over the whole context, at a third of the cost)
            y0, x0 = th // 2 - 2, tw // 2 - 2
            grey = cv2.cvtColor(ctx[y0 : y0 + th + 4, x0 : x0 + tw + 4], cv2.COLOR_BGR2GRAY)
            f = self._features(grey)[:, 2 : 2 + th, 2 : 2 + tw]
            v = float(self._match(np.ascontiguousarray(f), self._tmpl)[0, 0])
            like = self._likelihood(hsv_bin_index(ctx, cfg.color_bins, self._grey))
            inner = like[th // 2 : th // 2 + th, tw // 2 : tw // 2 + tw]
            ring = (float(like.sum()) - float(inner.sum())) / max(like.size - inner.size, 1)
            # objectness, not purity: the mean likelihood alone would favour ever smaller boxes
            colour = float(inner.mean()) - cfg.scale_context * ring
            v = (cfg.w_template_map * v + cfg.w_color_map * colour) / (
                cfg.w_template_map + cfg.w_color_map
            )
            if s != 1.0:
                v *= cfg.scale_penalty
            if v > best_v:
                best_s, best_v = s, v
        self._scale *= 1 + cfg.scale_lr * (best_s - 1)
        self._scale = float(np.clip(self._scale, 0.2, 5.0))

    def _update_models(
        self,
        feats: NDArray[np.float32],
        idx: NDArray[np.intp],
        wins: NDArray[np.float64],
        best: int,
        desc: ObjectDescriptors,
        score: NDArray[np.float64],
    ) -> None:
        """Learn from a confident frame: colour histograms, running template and descriptor."""
        cfg = self.config
        inside = self._window_mask(idx.shape, wins[best])
        fg = np.bincount(idx[inside], minlength=self._n_bins).astype(np.float64)
        bg = np.bincount(idx[~inside], minlength=self._n_bins).astype(np.float64)
        if cfg.use_topology:
            # scene topology: strong non-target candidates are distractors; their colours are
            # counted once more as background, so the likelihood learns to tell them apart
            for k in range(len(wins)):
                if k != best and score[k] > score[best] - cfg.distractor_margin:
                    d = self._window_mask(idx.shape, wins[k]) & ~inside
                    bg += np.bincount(idx[d], minlength=self._n_bins)
        self._fg = (1 - cfg.color_lr) * self._fg + cfg.color_lr * fg / max(fg.sum(), 1)
        self._bg = (1 - cfg.color_lr) * self._bg + cfg.color_lr * bg / max(bg.sum(), 1)
        x0, y0 = int(round(wins[best, 0])), int(round(wins[best, 1]))
        patch = feats[:, y0 : y0 + self._th, x0 : x0 + self._tw]
        if x0 >= 0 and y0 >= 0 and patch.shape == self._tmpl.shape:
            self._tmpl = (1 - cfg.template_lr) * self._tmpl + cfg.template_lr * patch
        running = []
        for old, new in zip(self._desc, desc, strict=True):
            d = (1 - cfg.template_lr) * old + cfg.template_lr * new[best]
            running.append(d / max(float(np.linalg.norm(d)), 1e-12))
        self._desc = (running[0], running[1], running[2])
