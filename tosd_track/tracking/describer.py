"""TOSD descriptors of the candidates' object masks, hand-crafted or learned, chosen once."""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ..config import TrackerConfig
from ..descriptors.objects import ObjectDescriptors, describe_masks

__all__ = ["Describer", "HandcraftedDescriber", "LearnedDescriber", "make_describer"]


class Describer(Protocol):
    """The (shape, colour, fused) descriptors, each ``(K, D)`` of unit rows, of the object masks
    ``(K, H, W)`` of candidate windows ``(K, 4)`` in a crop."""

    def describe(
        self,
        crop: NDArray[np.uint8],
        grey: NDArray[np.uint8],
        idx: NDArray[np.intp],
        masks: NDArray[np.bool_],
        wins: NDArray[np.float64],
        grey_image: bool,
    ) -> ObjectDescriptors: ...


class HandcraftedDescriber:
    """The paper's descriptors: salient-point shape graph and HSV colour statistics."""

    def __init__(self, config: TrackerConfig) -> None:
        self.config = config

    def describe(
        self,
        crop: NDArray[np.uint8],
        grey: NDArray[np.uint8],
        idx: NDArray[np.intp],
        masks: NDArray[np.bool_],
        wins: NDArray[np.float64],
        grey_image: bool,
    ) -> ObjectDescriptors:
        return describe_masks(grey, idx, masks, wins, self.config, grey_image)


class LearnedDescriber:
    """The shipped learned TOSD network (torch, imported once here, not per frame)."""

    def __init__(self, config: TrackerConfig) -> None:
        import torch

        from ..descriptors.learned import prepare_inputs, shipped_model

        self.config = config
        self._torch = torch
        self._prepare = prepare_inputs
        self._model = shipped_model()

    def describe(
        self,
        crop: NDArray[np.uint8],
        grey: NDArray[np.uint8],
        idx: NDArray[np.intp],
        masks: NDArray[np.bool_],
        wins: NDArray[np.float64],
        grey_image: bool,
    ) -> ObjectDescriptors:
        with self._torch.no_grad():
            out = self._model(*self._prepare(crop, masks, wins, self.config, grey_image))
        parts = (out.shape, out.color, out.fused)
        return ObjectDescriptors(*(t.numpy().astype(np.float64) for t in parts))


def make_describer(config: TrackerConfig) -> Describer:
    """The describer the config names (``descriptor = "handcrafted"`` or ``"learned"``)."""
    if config.descriptor == "learned":
        return LearnedDescriber(config)
    return HandcraftedDescriber(config)
