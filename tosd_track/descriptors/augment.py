"""Random views of an object for the descriptor studies and the self-supervised training: a
random homography about the image centre (rotation, scale, mild perspective), then a brightness,
contrast and gamma change and, half of the time, a blur.

Every draw comes from the :class:`numpy.random.Generator` passed in, in a fixed order (rotation,
scale, the two perspective terms, gain, bias, gamma, whether to blur, then the blur's sigma when
it is drawn), so a seeded generator gives the same views on every run.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = ["DESCRIPTOR_STUDY", "TRAINING", "ViewParams", "random_view", "warp_box"]


@dataclass(frozen=True)
class ViewParams:
    """The ranges the views are drawn from (uniformly).

    Attributes:
        rotation: the largest rotation, degrees either way.
        scale: the range of the scale factor.
        log_scale: draw the scale uniformly in log space (as many views shrink as grow).
        perspective: the largest perspective term (of the homography's last row), either way.
        gain: the range of the contrast factor.
        bias: the range of the brightness offset (grey levels).
        gamma: the range of the gamma exponent.
        blur: the chance of a Gaussian blur.
        blur_sigma: its sigma: a fixed value, or a ``(low, high)`` range drawn per view.
    """

    rotation: float = 30.0
    scale: tuple[float, float] = (0.8, 1.25)
    log_scale: bool = False
    perspective: float = 0.002
    gain: tuple[float, float] = (0.7, 1.3)
    bias: tuple[float, float] = (-20.0, 20.0)
    gamma: tuple[float, float] = (0.7, 1.4)
    blur: float = 0.5
    blur_sigma: float | tuple[float, float] = 1.0


#: the views of the descriptor studies (``scripts/bench_descriptors.py``,
#: ``scripts/bench_salient_points.py``): rotation +-30 deg, scale 0.8-1.25, blur sigma 1
DESCRIPTOR_STUDY = ViewParams()
#: the positive views of the training (``scripts/train_descriptors.py``): rotation +-45 deg,
#: scale 0.75-1.33 (log-uniform), blur sigma 0.5-1.5
TRAINING = ViewParams(rotation=45.0, scale=(0.75, 1.33), log_scale=True, blur_sigma=(0.5, 1.5))


def warp_box(win: NDArray[np.float64], hom: NDArray[np.float64]) -> NDArray[np.float64]:
    """The box ``(x, y, w, h)`` around the window ``win`` mapped by the 3x3 homography ``hom``."""
    x, y, bw, bh = win
    corners = np.array([[x, y, 1], [x + bw, y, 1], [x + bw, y + bh, 1], [x, y + bh, 1]]) @ hom.T
    corners = corners[:, :2] / corners[:, 2:]
    (x0, y0), (x1, y1) = corners.min(axis=0), corners.max(axis=0)
    return np.array([x0, y0, x1 - x0, y1 - y0])


def random_view(
    img: NDArray[np.uint8],
    win: NDArray[np.float64],
    rng: np.random.Generator,
    params: ViewParams = DESCRIPTOR_STUDY,
) -> tuple[NDArray[np.uint8], NDArray[np.float64], NDArray[np.float64]]:
    """A random view of ``img``: the warped image (same size, border replicated), the box
    around the warped window ``win`` ``(x, y, w, h)``, and the 3x3 homography (image -> view).

    The draws come from ``rng`` in the order given in the module's docstring.
    """
    h, w = img.shape[:2]
    c = np.array([[1, 0, -w / 2], [0, 1, -h / 2], [0, 0, 1]])
    a = np.deg2rad(rng.uniform(-params.rotation, params.rotation))
    lo, hi = params.scale
    s = np.exp(rng.uniform(np.log(lo), np.log(hi))) if params.log_scale else rng.uniform(lo, hi)
    r = np.array([[s * np.cos(a), -s * np.sin(a), 0], [s * np.sin(a), s * np.cos(a), 0], [0, 0, 1]])
    p = np.eye(3)
    p[2, :2] = rng.uniform(-params.perspective, params.perspective, 2)
    hom = np.linalg.inv(c) @ p @ r @ c
    out = cv2.warpPerspective(
        img, hom, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
    )
    out = out.astype(np.float32) * rng.uniform(*params.gain) + rng.uniform(*params.bias)
    out = 255 * (np.clip(out, 0, 255) / 255) ** rng.uniform(*params.gamma)
    if rng.random() < params.blur:
        sigma = params.blur_sigma
        sigma = rng.uniform(*sigma) if isinstance(sigma, tuple) else sigma
        out = cv2.GaussianBlur(out, (0, 0), sigma)
    view = np.asarray(np.clip(out, 0, 255).astype(np.uint8), dtype=np.uint8)
    return view, warp_box(win, hom), hom
