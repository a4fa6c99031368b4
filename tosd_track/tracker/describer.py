"""TOSD descriptors of the candidates' object masks, hand-crafted or learned, chosen once."""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ..descriptors.objects import ObjectDescriptors, describe_masks
from ..errors import ConfigError
from .config import TrackerConfig

__all__ = ["Describer", "HandcraftedDescriber", "LearnedDescriber", "make_describer"]


class Describer(Protocol):
    """The descriptors (one per cue, then the fused one), each ``(K, D)`` of unit rows, of the
    object masks ``(K, H, W)`` of candidate windows ``(K, 4)`` in a crop."""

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
    """The shipped learned TOSD network (torch, imported once here, not per frame): its shape
    and colour branches are the cues ``"shape"`` and ``"color"``, its fusion head the fused."""

    CUES = ("shape", "color")

    def __init__(self, config: TrackerConfig) -> None:
        missing = [c for c in config.cues if c not in self.CUES]
        if missing:
            raise ConfigError(
                f"config {config.name!r}: the learned descriptor has no cue {missing[0]!r}; "
                f"its cues: {', '.join(self.CUES)}"
            )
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
        branches = {"shape": out.shape, "color": out.color}
        parts = tuple(branches[c].numpy().astype(np.float64) for c in self.config.cues)
        return ObjectDescriptors(self.config.cues, parts, out.fused.numpy().astype(np.float64))


def make_describer(config: TrackerConfig) -> Describer:
    """The describer the config names (``descriptor = "handcrafted"`` or ``"learned"``)."""
    if config.descriptor == "learned":
        return LearnedDescriber(config)
    return HandcraftedDescriber(config)
