"""The scale search: the template and the colour objectness at three scales around the current."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from ..config import TrackerConfig
from ..descriptors import hsv_bin_index
from .appearance import ColourModel, TemplateModel, match
from .geometry import WorkingGeometry, affine_crop

__all__ = ["MAX_SCALE", "MIN_SCALE", "search_scale"]

#: the box stays between these multiples of the first box
MIN_SCALE, MAX_SCALE = 0.2, 5.0


def search_scale(
    img: NDArray[np.uint8],
    cx: float,
    cy: float,
    scale: float,
    geometry: WorkingGeometry,
    colour: ColourModel,
    template: TemplateModel,
    grey_image: bool,
    cfg: TrackerConfig,
) -> float:
    """The new scale of the target centred on ``(cx, cy)``: one of ``scale / step``, ``scale``,
    ``scale * step`` (the other two penalised), approached at ``scale_lr``."""
    best_s, best_v = 1.0, -np.inf
    tw, th = geometry.tw, geometry.th
    for s in (1 / cfg.scale_step, 1.0, cfg.scale_step):
        # the box and its surroundings (twice its size) at this scale
        ctx = affine_crop(img, cx, cy, geometry.f / (scale * s), (2 * tw, 2 * th))
        # features of the box alone, with the 2-pixel margin their 3x3 filters need (the same
        # values as over the whole context, at a third of the cost)
        y0, x0 = th // 2 - 2, tw // 2 - 2
        grey = cv2.cvtColor(ctx[y0 : y0 + th + 4, x0 : x0 + tw + 4], cv2.COLOR_BGR2GRAY)
        f = template.features(np.asarray(grey, dtype=np.uint8))[:, 2 : 2 + th, 2 : 2 + tw]
        v = float(match(np.ascontiguousarray(f), template.running)[0, 0])
        like = colour.likelihood(hsv_bin_index(ctx, cfg.color_bins, grey_image))
        inner = like[th // 2 : th // 2 + th, tw // 2 : tw // 2 + tw]
        ring = (float(like.sum()) - float(inner.sum())) / max(like.size - inner.size, 1)
        # objectness, not purity: the mean likelihood alone would favour ever smaller boxes
        objectness = float(inner.mean()) - cfg.scale_context * ring
        v = (cfg.w_template_map * v + cfg.w_color_map * objectness) / (
            cfg.w_template_map + cfg.w_color_map
        )
        if s != 1.0:
            v *= cfg.scale_penalty
        if v > best_v:
            best_s, best_v = s, v
    new = scale * (1 + cfg.scale_lr * (best_s - 1))
    return float(np.clip(new, MIN_SCALE, MAX_SCALE))
