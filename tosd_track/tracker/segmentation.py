"""Class-free segmentation of the search region into object candidates.

The paper segments with FastSAM, whose weights cannot be downloaded here. The default segmenter
needs no weights: SLIC superpixels (OpenCV contrib's ``ximgproc``, about 4 ms on a 100 x 100
crop), which a candidate's window then groups into one object mask using the colour likelihood.
A learned zero-shot segmenter plugs in through the :class:`Segmenter` protocol: anything that
labels the pixels of a crop with region ids. :data:`SEGMENTERS` holds the segmenters a
configuration names (its ``segmenter`` key) with how each is built from the configuration;
:func:`register_segmenter` adds one.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import cv2
import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # the config imports this module's registry lazily: no cycle at run time
    from .config import TrackerConfig

__all__ = [
    "SEGMENTERS",
    "GridSegmenter",
    "Segmenter",
    "SuperpixelSegmenter",
    "candidate_masks",
    "make_segmenter",
    "register_segmenter",
    "segment_object",
    "window_likelihood",
]


@runtime_checkable
class Segmenter(Protocol):
    """Labels an H x W x 3 uint8 BGR crop with region ids (H x W int32, ids from 0)."""

    def segment(self, image: NDArray[np.uint8]) -> NDArray[np.int32]: ...


#: OpenCV ximgproc's SLIC variants by name: SLICO adapts its compactness per superpixel, SLIC
#: keeps it fixed (a quarter faster), MSLIC adapts to the image's manifold (slower).
SLIC_ALGORITHMS = {"slico": 101, "slic": 100, "mslic": 102}


class SuperpixelSegmenter:
    """SLIC superpixels of about ``region_size`` pixels across (OpenCV ximgproc), refined for
    ``iterations`` passes (each pass costs about as much as the seeding)."""

    def __init__(self, region_size: int = 8, iterations: int = 2, algorithm: str = "slico") -> None:
        self.region_size = int(region_size)
        self.iterations = int(iterations)
        self.algorithm = SLIC_ALGORITHMS[algorithm]

    def segment(self, image: NDArray[np.uint8]) -> NDArray[np.int32]:
        lab = cv2.cvtColor(image, cv2.COLOR_BGR2LAB)
        slic = cv2.ximgproc.createSuperpixelSLIC(
            lab, algorithm=self.algorithm, region_size=self.region_size
        )
        slic.iterate(self.iterations)
        return np.asarray(slic.getLabels(), dtype=np.int32)


class GridSegmenter:
    """Square cells of ``region_size`` pixels: no image content, a baseline against which a
    segmenter's masks can be measured (a candidate's mask is then its window's cells)."""

    def __init__(self, region_size: int = 8) -> None:
        self.region_size = int(region_size)

    def segment(self, image: NDArray[np.uint8]) -> NDArray[np.int32]:
        h, w = image.shape[:2]
        s = self.region_size
        cols = -(-w // s)
        rows = np.arange(h, dtype=np.int32)[:, None] // s
        return np.asarray(rows * cols + np.arange(w, dtype=np.int32)[None] // s, dtype=np.int32)


#: the segmenters a configuration may name, each built from the configuration
SEGMENTERS: dict[str, Callable[[TrackerConfig], Segmenter]] = {
    "superpixel": lambda cfg: SuperpixelSegmenter(
        cfg.superpixel_size, cfg.superpixel_iterations, cfg.superpixel_algorithm
    ),
    "grid": lambda cfg: GridSegmenter(cfg.superpixel_size),
}


def register_segmenter(name: str, build: Callable[[TrackerConfig], Segmenter]) -> None:
    """Make a segmenter available to configurations as ``segmenter = name`` (replacing one of
    that name); ``build`` makes it from a configuration."""
    SEGMENTERS[name] = build


def make_segmenter(config: TrackerConfig) -> Segmenter:
    """The segmenter the configuration names."""
    return SEGMENTERS[config.segmenter](config)


def candidate_masks(
    labels: NDArray[np.int32],
    likelihood: NDArray[np.float32],
    windows: NDArray[np.float64],
    threshold: float,
) -> NDArray[np.bool_]:
    """Group superpixels into one object mask per candidate window.

    A superpixel joins candidate ``k`` when at least half of it lies inside window ``k``
    (``x, y, w, h`` in crop pixels) and its mean colour likelihood is at least ``threshold``;
    when that leaves less than 15% of the window (a textureless or colourless target), every
    superpixel mostly inside the window is taken. Returns ``(K, H, W)`` bool.
    """
    h, w = labels.shape
    n_lab = int(labels.max()) + 1
    flat = labels.ravel()
    count = np.bincount(flat, minlength=n_lab).astype(np.float64)
    mean_like = np.bincount(flat, weights=likelihood.ravel(), minlength=n_lab) / np.maximum(
        count, 1
    )
    k = len(windows)
    xs, ys = np.arange(w)[None], np.arange(h)[None]
    x0, y0 = windows[:, 0, None], windows[:, 1, None]
    in_x = (xs >= x0) & (xs < x0 + windows[:, 2, None])  # (K, W)
    in_y = (ys >= y0) & (ys < y0 + windows[:, 3, None])  # (K, H)
    inside = in_y[:, :, None] & in_x[:, None, :]
    # fraction of each superpixel inside each window: (K, n_lab)
    ids = (np.arange(k)[:, None] * n_lab + flat[None, :])[inside.reshape(k, -1)]
    frac = np.bincount(ids, minlength=k * n_lab).reshape(k, n_lab) / np.maximum(count, 1)
    mostly = frac >= 0.5
    chosen = mostly & (mean_like[None, :] >= threshold)
    area = (chosen * count[None, :]).sum(axis=1)
    small = area < 0.15 * windows[:, 2] * windows[:, 3]
    chosen[small] = mostly[small]
    return chosen[:, labels]


def window_likelihood(
    bin_index: NDArray[np.intp], window: NDArray[np.float64], n_bins: int
) -> NDArray[np.float32]:
    """Per-pixel colour likelihood of belonging to the object in ``window`` (``x, y, w, h``):
    its colour histogram inside the window against the rest of the image, ``(H, W)`` in [0, 1]."""
    inside = np.zeros(bin_index.shape, dtype=bool)
    x, y, w, h = np.round(window).astype(int)
    inside[max(y, 0) : y + h, max(x, 0) : x + w] = True
    fg = np.bincount(bin_index[inside], minlength=n_bins) / max(inside.sum(), 1)
    bg = np.bincount(bin_index[~inside], minlength=n_bins) / max((~inside).sum(), 1)
    return ((fg + 1e-4) / (fg + bg + 2e-4))[bin_index].astype(np.float32)


def segment_object(
    image: NDArray[np.uint8],
    window: NDArray[np.float64],
    segmenter: Segmenter,
    color_bins: tuple[int, int, int],
    threshold: float,
    grey_image: bool = False,
) -> NDArray[np.bool_]:
    """The mask ``(H, W)`` of the object in ``window`` of a BGR image, cut out as the tracker
    does at its first frame: superpixels grouped by the window's colour likelihood."""
    from ..descriptors.color import hsv_bin_index

    idx = hsv_bin_index(image, color_bins, grey_image)
    like = window_likelihood(idx, window, int(np.prod(color_bins)))
    return candidate_masks(segmenter.segment(image), like, window[None], threshold)[0]
