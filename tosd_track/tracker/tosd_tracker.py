"""The TOSD single-object tracker.

Each frame: predict the target with a Kalman filter and gate a search region around the
prediction; propose candidate windows from dense colour-likelihood and template maps weighted by
the motion prior; segment the region into class-free superpixel objects and give every candidate
its object mask; describe each mask by shape and colour, fuse the two (each weighted by its
reliability: how well it has told the target from candidates elsewhere), and match every
candidate against the target template; the best candidate gives the box, its score says how
sure we are, and a poor match marks the target lost (the filter coasts and the gate widens; after
a few lost frames the whole frame is searched too, a few tiles a frame, until a confident match).

Coordinates: boxes are ``(x, y, w, h)`` float pixels in the frame; internally a search crop is
resampled so that the target measures about ``template_px`` pixels across (the working scale).
"""

from __future__ import annotations

import contextlib
import math
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from ..descriptors import hsv_bin_index
from ..descriptors.fusion import similarity
from ..errors import TrackerStateError
from .appearance import ColourModel, TemplateModel
from .config import TrackerConfig, load_config
from .cues import CueFusion
from .dcf import FilterMatcher, ScaleFilter, make_matcher
from .describer import Describer, make_describer
from .geometry import Box, WorkingGeometry, as_bgr, check_box, is_grey
from .lost import LOST_WEIGHTS, LostModel, lost_signals
from .motion import MotionModel
from .proposals import DenseMatcher, motion_prior
from .redetect import Redetector
from .scale import MAX_SCALE, MIN_SCALE, search_scale
from .search import Candidates, Matcher
from .segmentation import Segmenter, candidate_masks, make_segmenter
from .state import TargetState

__all__ = ["TrackResult", "Tracker"]


@dataclass(frozen=True, eq=False)
class TrackResult:
    """What :meth:`Tracker.update` returns for one frame.

    Attributes:
        box: ``(x, y, w, h)`` float pixels, 0-based.
        score: match confidence in [0, 1].
        lost: True when no candidate reaches the lost bar (the box is then the prediction),
            or when the lost model (``lost_flag = "learned"``) says the box has lost the
            target. A target the hysteresis holds on a match between the bars (not yet good
            enough to be taken back) keeps the prediction as its box and is not reported lost.
        predicted_box: the Kalman prediction the search was gated on.
        mask: the chosen candidate's object mask over the part of ``box`` (rounded to whole
            pixels) inside the frame (``mask_offset`` is its top-left corner in the frame), or
            None when the match is held lost or when the box lies outside the frame.
        signals: the frame's lost-flag signals (:data:`~tosd_track.tracker.lost.SIGNALS`), or
            None (a tracker without them).
    """

    box: Box
    score: float
    lost: bool
    predicted_box: Box
    mask: NDArray[np.bool_] | None = None
    mask_offset: tuple[int, int] = (0, 0)
    signals: NDArray[np.float64] | None = None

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


@dataclass
class _Target:
    """What ``init`` learns about one target, and how it evolves."""

    geometry: WorkingGeometry
    grey: bool  # a grey video: colour statistics on the value channel only
    motion: MotionModel
    colour: ColourModel
    template: TemplateModel  # NCC templates: the scale search's
    dense: DenseMatcher  # the proposals' appearance map: ``template`` or a correlation filter
    scaler: ScaleFilter | None  # the DSST scale filter (``scale_model = "dsst"``)
    cues: CueFusion
    state: TargetState
    matcher: Matcher
    redetector: Redetector
    scale: float = 1.0  # the box is ``scale`` times the first one
    n_flagged: int = 0  # consecutive frames the lost model flagged


def _new_target(
    cfg: TrackerConfig,
    segmenter: Segmenter,
    describer: Describer,
    frame: NDArray[np.generic],
    box: tuple[float, float, float, float] | NDArray[np.floating],
) -> _Target:
    """Everything ``init`` learns about the target in ``box`` of ``frame``."""
    img = as_bgr(frame)
    x, y, w, h = check_box(box, img.shape)
    geo = WorkingGeometry.from_box(img.shape, (x, y, w, h), cfg.template_px, cfg.max_upsample)
    grey_image = is_grey(img)
    cx, cy = x + w / 2, y + h / 2
    motion = MotionModel(
        cx,
        cy,
        math.sqrt(w * h),
        cfg.velocity_decay,
        cfg.process_noise,
        cfg.measurement_noise,
        cfg.scale_noise,
    )
    crop, win = geo.search_crop(img, cx, cy, 1.0, cfg.search_factor)
    idx = hsv_bin_index(crop, cfg.color_bins, grey_image)
    colour = ColourModel(idx, win, int(np.prod(cfg.color_bins)))
    grey = np.asarray(cv2.cvtColor(crop, cv2.COLOR_BGR2GRAY), dtype=np.uint8)
    template = TemplateModel(
        TemplateModel.features_of(grey, cfg.template_features), win, cfg.template_features
    )
    like = colour.likelihood(idx)
    dense = make_matcher(cfg, template, grey, like, win)
    scaler = None
    if cfg.scale_model == "dsst":
        scaler = ScaleFilter(img, (cx, cy), (w, h), cfg.dsst_scales, cfg.dsst_step)
    labels = segmenter.segment(crop)
    wins = np.array([win])
    masks = candidate_masks(labels, like, wins, cfg.mask_likelihood)
    desc = describer.describe(crop, grey, idx, masks, wins, grey_image)
    cues = CueFusion(
        tuple(d[0] for d in desc.stacked),
        cfg.cue_weights(),
        cfg.cue_reliability,
        cfg.reliability_lr,
        cfg.template_lr,
        weighted=cfg.descriptor == "handcrafted",
    )
    state = TargetState(
        cfg.lost_threshold, cfg.update_threshold, cfg.lost_ratio, cfg.update_ratio, cfg.level_lr
    )
    matcher = Matcher(cfg, geo, grey_image, segmenter, describer)
    return _Target(
        geo,
        grey_image,
        motion,
        colour,
        template,
        dense,
        scaler,
        cues,
        state,
        matcher,
        Redetector(cfg, matcher),
    )


class Tracker:
    """TOSD tracker. ``Tracker(config="fusion")``, then ``init(frame, box)`` and ``update(frame)``.

    Args:
        config: a name from ``configs/`` (``fusion``, ``shape``, ``color``,
            ``fusion-learned``), a TOML path, or a :class:`~tosd_track.tracker.config.TrackerConfig`.
        segmenter: a :class:`~tosd_track.tracker.segmentation.Segmenter`; by default the one the
            config names (``segmenter``, superpixels unless told).

    One tracker follows one target from one thread at a time: ``init``, ``update`` or ``reset``
    called while another thread is inside one of them raises :class:`TrackerStateError` (make
    one ``Tracker`` per thread).
    """

    def __init__(
        self, config: str | Path | TrackerConfig = "fusion", segmenter: Segmenter | None = None
    ) -> None:
        self.config = load_config(config)
        cfg = self.config
        self.segmenter = segmenter or make_segmenter(cfg)
        self.describer = make_describer(self.config)
        self.lost_model = (
            LostModel.load(cfg.lost_weights or LOST_WEIGHTS) if cfg.lost_flag == "learned" else None
        )
        self._target: _Target | None = None
        self._busy = threading.Lock()

    def __getstate__(self) -> dict[str, object]:
        state = self.__dict__.copy()
        del state["_busy"]  # a lock cannot be pickled or copied
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._busy = threading.Lock()

    @contextlib.contextmanager
    def _one_thread(self, what: str) -> Iterator[None]:
        if not self._busy.acquire(blocking=False):
            raise TrackerStateError(
                f"{what}() called while another thread is inside this Tracker; use one Tracker "
                "per thread"
            )
        try:
            yield
        finally:
            self._busy.release()

    def reset(self) -> None:
        """Forget the target; ``init`` must be called again."""
        with self._one_thread("reset"):
            self._target = None

    def init(
        self,
        frame: NDArray[np.generic],
        box: tuple[float, float, float, float] | NDArray[np.floating],
    ) -> None:
        """Start tracking the object in ``box`` (``x, y, w, h`` float pixels) of ``frame``."""
        with self._one_thread("init"):
            self._target = _new_target(self.config, self.segmenter, self.describer, frame, box)

    def update(self, frame: NDArray[np.generic]) -> TrackResult:
        """Locate the target in the next frame."""
        with self._one_thread("update"):
            return self._update(frame)

    def _update(self, frame: NDArray[np.generic]) -> TrackResult:
        if self._target is None:
            raise TrackerStateError("update() called before init()")
        t = self._target
        img = t.geometry.check_frame(frame)
        # predict, and gate a search region around the prediction (wider while lost)
        pcx, pcy, _ = t.motion.predict()
        predicted = t.geometry.box(pcx, pcy, t.scale)
        crop, _ = t.geometry.search_crop(img, pcx, pcy, t.scale, self._gate(t, predicted))
        # candidates from the dense cues (weighted by the motion prior), segmented into
        # class-free objects, described and matched against the target
        prior = motion_prior(crop.shape, self._prior_sigma(t))
        models = (t.colour, t.dense, t.cues)
        cand, centre = t.matcher.evaluate(crop, *models, prior), (pcx, pcy)
        # lost a while: the whole frame, a few tiles a frame, for a confident match
        lost_for = max(t.state.n_lost, t.n_flagged if self.config.lost_feedback else 0)
        far = t.redetector.search(img, models, lost_for, t.scale, t.state.update_bar, cand)
        if far is not None:
            cand, centre = far
        conf, best = cand.confidence, cand.best
        level = t.state.level
        held = t.state.judge(conf)
        cx, cy = t.geometry.to_frame(cand.found[best], cand.crop_shape, *centre, t.scale)
        signals = self._signals(t, cand, level, math.hypot(cx - pcx, cy - pcy), held)
        flagged = self.lost_model is not None and self.lost_model.is_lost(signals)
        if held:
            # held until a match good enough to learn from, but reported lost only while no
            # match reaches the lost bar (or the lost model says so): a match between the bars
            # is the target seen doubtfully, and the prediction box still covers it (OTB
            # Diving, Freeman1, Girl: long holds at IoU 0.2-0.6)
            lost = flagged or conf < t.state.lost_bar
            return TrackResult(predicted, conf, lost, predicted, signals=signals)
        t.n_flagged = t.n_flagged + 1 if flagged else 0
        if far is not None:
            t.motion.restart(cx, cy)
        # a frame the lost model doubts teaches nothing (lost_feedback): a drifting tracker
        # would otherwise learn the background it drifted onto
        learns = t.state.learns(conf) and not (flagged and self.config.lost_feedback)
        # a doubtful match (an occluder, a look-alike) would pull the scale toward what is
        # visible of the target: with scale_confident the scale then holds
        if learns or not self.config.scale_confident:
            t.scale = self._rescale(t, img, cx, cy, learns)
        t.motion.update(cx, cy, t.scale)
        box = t.geometry.box(cx, cy, t.scale)
        if learns:
            self._learn(t, cand)
        mask, offset = t.geometry.frame_mask(cand.masks[best], cand.wins[best], box)
        return TrackResult(box, conf, flagged, predicted, mask, offset, signals)

    @staticmethod
    def _signals(
        t: _Target, cand: Candidates, level: float | None, jump_px: float, held: bool
    ) -> NDArray[np.float64]:
        """The frame's lost-flag signals (:data:`~tosd_track.tracker.lost.SIGNALS`)."""
        fused, best = t.cues.fused, cand.best
        d = cand.desc.stacked[fused][best : best + 1]
        w0, h0 = t.geometry.size0
        size = math.sqrt(w0 * h0) * t.scale  # frame px
        return lost_signals(
            cand.confidence,
            level,
            float(similarity(d, t.cues.first[fused])[0]),
            float(similarity(d, t.cues.running[fused])[0]),
            cand.margin(t.geometry.tw, t.geometry.th),
            jump_px / max(size, 1e-6),
            t.scale,
            held,
        )

    def _gate(self, t: _Target, predicted: Box) -> float:
        """The search region's size in target sizes: wider while lost or uncertain."""
        cfg = self.config
        pw, ph = predicted[2], predicted[3]
        gate = min(
            cfg.search_factor * (1 + cfg.lost_growth * t.state.n_lost), cfg.max_search_factor
        )
        return min(gate + 2 * t.motion.position_std / math.sqrt(pw * ph), cfg.max_search_factor)

    def _prior_sigma(self, t: _Target) -> float:
        """The motion prior's width in working pixels: the target's size plus the filter's
        uncertainty, growing while lost."""
        fe = t.geometry.f / t.scale
        size = 0.6 * math.sqrt(t.geometry.tw * t.geometry.th)
        return (size + t.motion.position_std * fe) * (1 + t.state.n_lost)

    def _rescale(
        self, t: _Target, img: NDArray[np.uint8], cx: float, cy: float, learns: bool
    ) -> float:
        """The new scale: the DSST scale filter's (learning from a confident frame), or the
        three-scale search's."""
        cfg = self.config
        if t.scaler is None:
            dcf = t.dense if isinstance(t.dense, FilterMatcher) else None
            return search_scale(
                img, cx, cy, t.scale, t.geometry, t.colour, t.template, t.grey, cfg, dcf
            )
        size0 = t.geometry.size0
        factor = t.scaler.estimate(img, (cx, cy), (size0[0] * t.scale, size0[1] * t.scale))
        new = float(np.clip(t.scale * factor, MIN_SCALE, MAX_SCALE))
        if learns:
            t.scaler.update(img, (cx, cy), (size0[0] * new, size0[1] * new), cfg.dsst_lr)
        return new

    def _learn(self, t: _Target, cand: Candidates) -> None:
        """Learn from a confident frame: colours (strong other candidates as distractors), the
        running template, and the descriptors' templates and cue reliabilities."""
        cfg, score, wins, best = self.config, cand.score, cand.wins, cand.best
        rivals = [
            wins[k]
            for k in range(len(wins))
            if cfg.use_topology and k != best and score[k] > score[best] - cfg.distractor_margin
        ]
        t.colour.update(cand.idx, wins[best], rivals, cfg.color_lr)
        t.dense.learn(cand.feats, wins[best], cfg.template_lr, cand.masks[best])
        if t.dense is not t.template and t.scaler is None:  # the scale search's templates
            t.template.update_from_grey(cand.grey, wins[best], cfg.template_lr)
        t.cues.learn(cand.desc, best, wins, cand.cue_sims)
