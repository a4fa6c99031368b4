"""One search crop through the whole TOSD pipeline: dense proposals (optionally weighted by the
motion prior), class-free superpixel objects for the candidates, their descriptors matched
against the target, and the fused scores."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from ..descriptors import hsv_bin_index
from ..descriptors.objects import ObjectDescriptors
from .appearance import ColourModel
from .config import TrackerConfig
from .cues import CueFusion
from .describer import Describer
from .geometry import WorkingGeometry
from .proposals import DenseMatcher, dense_score, peaks
from .segmentation import Segmenter, candidate_masks

__all__ = ["Candidates", "Matcher"]


@dataclass(frozen=True, eq=False)
class Candidates:
    """The candidates of one crop: their working-pixel centres, windows, descriptors, masks,
    cue similarities and final scores, and the crop's per-pixel bins, appearance-map channels
    and grey levels (what the models learn from)."""

    crop_shape: tuple[int, ...]
    found: list[tuple[int, int]]
    wins: NDArray[np.float64]
    desc: ObjectDescriptors
    masks: NDArray[np.bool_]
    cue_sims: NDArray[np.float64]
    score: NDArray[np.float64]
    feats: NDArray[np.float32]
    idx: NDArray[np.intp]
    grey: NDArray[np.uint8]

    @property
    def best(self) -> int:
        return int(np.argmax(self.score))

    @property
    def confidence(self) -> float:
        """The best candidate's score, clipped to [0, 1]."""
        return float(np.clip(self.score[self.best], 0, 1))

    def margin(self, tw: int, th: int) -> float:
        """How far the best candidate's score is above the best one at least a target size
        away from it (1 when there is none): small when a distractor looks as good."""
        bx, by = self.found[self.best]
        far = [
            s
            for (x, y), s in zip(self.found, self.score, strict=True)
            if abs(x - bx) >= tw or abs(y - by) >= th
        ]
        return float(self.score[self.best] - max(far)) if far else 1.0


@dataclass(frozen=True, eq=False)
class Matcher:
    """The target's models and the machinery that scores a crop's candidates against them."""

    cfg: TrackerConfig
    geometry: WorkingGeometry
    grey_image: bool
    segmenter: Segmenter
    describer: Describer

    def evaluate(
        self,
        crop: NDArray[np.uint8],
        colour: ColourModel,
        dense: DenseMatcher,
        cues: CueFusion,
        prior: NDArray[np.float64] | None,
    ) -> Candidates:
        """Score the candidates of ``crop``; ``prior`` (the motion prior over the crop, or None
        for a flat one) weights the proposals by ``w_motion``."""
        cfg, geo = self.cfg, self.geometry
        grey = np.asarray(cv2.cvtColor(crop, cv2.COLOR_BGR2GRAY), dtype=np.uint8)
        idx = hsv_bin_index(crop, cfg.color_bins, self.grey_image)
        like = colour.likelihood(idx)
        feats = dense.channels(grey, like)
        total = dense_score(feats, like, dense, cfg.w_color_map, cfg.w_template_map).astype(
            np.float64
        )
        if prior is not None:
            total = total * ((1 - cfg.w_motion) + cfg.w_motion * prior)
        found = peaks(total, geo.tw, geo.th, cfg.n_candidates)
        wins = geo.windows(found)
        labels = self.segmenter.segment(crop)
        masks = candidate_masks(labels, like, wins, cfg.mask_likelihood)
        desc = self.describer.describe(crop, grey, idx, masks, wins, self.grey_image)
        cue_sims, sim = cues.match(desc)
        dense_at = np.array([total[int(py), int(px)] for px, py in found])
        score = (1 - cfg.w_descriptor) * dense_at + cfg.w_descriptor * sim
        return Candidates(crop.shape, found, wins, desc, masks, cue_sims, score, feats, idx, grey)
