"""Descriptor fusion (paper §3.2.4): shape and colour in one normalized vector."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["fuse", "similarity"]


def fuse(
    shape: NDArray[np.float64], color: NDArray[np.float64], w_shape: float, w_color: float
) -> NDArray[np.float64]:
    """``[sqrt(w_s) shape, sqrt(w_c) color]``, L2-normalized: for unit inputs the cosine of two
    fused descriptors is ``(w_s cos_shape + w_c cos_color) / (w_s + w_c)``."""
    f = np.concatenate([np.sqrt(w_shape) * shape, np.sqrt(w_color) * color], axis=1)
    return f / np.maximum(np.linalg.norm(f, axis=1, keepdims=True), 1e-12)


def similarity(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cosine similarity in [0, 1] of rows of ``a`` ``(K, D)`` with one descriptor ``b`` ``(D,)``."""
    return np.clip(a @ b, 0.0, 1.0)
