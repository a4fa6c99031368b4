"""The scale search: the template and the colour objectness at three scales around the current."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from ..descriptors import hsv_bin_index
from .appearance import ColourModel, TemplateModel
from .config import TrackerConfig
from .dcf import FilterMatcher
from .geometry import WorkingGeometry, affine_crop

__all__ = ["MAX_SCALE", "MIN_SCALE", "search_scale", "zncc"]

#: the box stays between these multiples of the first box
MIN_SCALE, MAX_SCALE = 0.2, 5.0


def zncc(patches: NDArray[np.float32], template: NDArray[np.float32]) -> NDArray[np.float64]:
    """Zero-mean normalized cross-correlation of same-sized patches ``(N, C, H, W)`` with a
    template ``(C, H, W)``, averaged over channels: ``(N,)`` in [-1, 1] (OpenCV's
    ``TM_CCOEFF_NORMED`` at the one position; a flat channel counts 0)."""
    p = patches.reshape(len(patches), patches.shape[1], -1).astype(np.float64)
    t = template.reshape(template.shape[0], -1).astype(np.float64)
    p = p - p.mean(axis=2, keepdims=True)
    t = t - t.mean(axis=1, keepdims=True)
    num = np.einsum("ncp,cp->nc", p, t)
    den = np.sqrt(np.einsum("ncp,ncp->nc", p, p) * np.sum(t * t, axis=1)[None])
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(den > 1e-9, num / den, 0.0)
    return np.asarray(r.mean(axis=1))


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
    dcf: FilterMatcher | None = None,
) -> float:
    """The new scale of the target centred on ``(cx, cy)``: one of ``scale * step ** j`` for
    ``|j| <= k`` (``scale_count = 2 k + 1``; a change penalised by ``scale_penalty ** |j|``),
    approached at ``scale_lr``. Each scale is scored by the running template's ZNCC, the colour
    objectness and, with ``w_scale_filter`` and a correlation filter ``dcf``, the filter's
    response at that scale (SAMF's test)."""
    tw, th = geometry.tw, geometry.th
    k = cfg.scale_count // 2
    steps = np.arange(-k, k + 1)
    factors = cfg.scale_step ** steps.astype(np.float64)
    n = len(factors)
    # the box and its surroundings (twice its size) at each scale, stacked: one colour
    # conversion and one feature pass for them all
    ctx = np.concatenate(
        [affine_crop(img, cx, cy, geometry.f / (scale * s), (2 * tw, 2 * th)) for s in factors]
    )
    # one grey conversion for the template's features and the filter's (per pixel: the same
    # values as converting each part alone)
    ctx_grey = np.asarray(cv2.cvtColor(ctx, cv2.COLOR_BGR2GRAY), dtype=np.uint8)
    # features of the box alone, with the 2-pixel margin their 3x3 filters need (the same
    # values as over the whole context, at a third of the cost; stacked crops do not mix)
    y0, x0 = th // 2 - 2, tw // 2 - 2
    rows = np.concatenate([np.arange(y0, y0 + th + 4) + j * 2 * th for j in range(n)])
    grey = np.ascontiguousarray(ctx_grey[rows, x0 : x0 + tw + 4])
    f = template.features(grey).reshape(-1, n, th + 4, tw + 4)
    boxes = f[:, :, 2 : 2 + th, 2 : 2 + tw].transpose(1, 0, 2, 3)
    v = zncc(boxes, template.running)
    if cfg.scale_anchor > 0:
        # the running template drifts with the scale it is learnt at; the first one does not
        v = (1 - cfg.scale_anchor) * v + cfg.scale_anchor * zncc(boxes, template.first)
    like = colour.likelihood(hsv_bin_index(ctx, cfg.color_bins, grey_image)).reshape(
        n, 2 * th, 2 * tw
    )
    inner = like[:, th // 2 : th // 2 + th, tw // 2 : tw // 2 + tw].reshape(n, -1)
    total = like.reshape(n, -1).sum(axis=1, dtype=np.float64)
    ring = (total - inner.sum(axis=1, dtype=np.float64)) / max(like[0].size - inner.shape[1], 1)
    # objectness, not purity: the mean likelihood alone would favour ever smaller boxes
    objectness = inner.mean(axis=1, dtype=np.float64) - cfg.scale_context * ring
    value = cfg.w_template_map * v + cfg.w_color_map * objectness
    total_w = cfg.w_template_map + cfg.w_color_map
    if dcf is not None and cfg.w_scale_filter > 0:
        # the filter was learnt on a patch of dcf_padding target sizes; the context crops
        # are twice the target, the filter's padding by default (_patch pads or cuts)
        r = dcf.centre_response(ctx_grey.reshape(n, 2 * th, 2 * tw), like)
        value = value + cfg.w_scale_filter * r
        total_w += cfg.w_scale_filter
    value = value / total_w * cfg.scale_penalty ** np.abs(steps)
    best_s = float(factors[int(np.argmax(value))])
    new = scale * (1 + cfg.scale_lr * (best_s - 1))
    return float(np.clip(new, MIN_SCALE, MAX_SCALE))
