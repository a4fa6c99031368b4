"""The candidates' match against the target, its cues (shape and colour by default) weighted by
their reliability."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..descriptors.fusion import similarity
from ..descriptors.objects import ObjectDescriptors
from ..regions.overlap import box_iou

__all__ = ["CueFusion"]


class CueFusion:
    """Templates of the target's descriptors and each cue's reliability.

    Args:
        first: the target's descriptors at ``init``: one ``(D_c,)`` per cue (in the config's
            order), then the fused one ``(D,)``.
        weights: the cues' configured weights ``(C,)``.
        reliability: the ``cue_reliability`` scale; 0 (or learned descriptors, ``weighted =
            False``) leaves the fused descriptor's own fusion in charge.
        reliability_lr, template_lr: learning rates of the reliability and the running templates.
    """

    def __init__(
        self,
        first: tuple[NDArray[np.float64], ...],
        weights: NDArray[np.float64],
        reliability: float,
        reliability_lr: float,
        template_lr: float,
        weighted: bool = True,
    ) -> None:
        if len(first) != len(weights) + 1:
            raise ValueError(f"CueFusion: {len(weights)} cue weights for {len(first) - 1} cues")
        self.first = first
        self.running = tuple(d.copy() for d in first)
        self.weights = np.asarray(weights, dtype=np.float64)
        self.fused = len(first) - 1  # the fused descriptor's index; the cues' are before it
        self.scale = reliability
        self.reliability_lr = reliability_lr
        self.template_lr = template_lr
        self.weighted = weighted and reliability > 0
        # each cue's reliability: running mean of its margin between target and distractors
        self.reliability = np.zeros(len(self.weights))
        self.n_reliability = 0

    def cue_similarity(self, desc: ObjectDescriptors, cue: int) -> NDArray[np.float64]:
        """Similarity ``(K,)`` of the candidates' descriptor ``cue`` (a cue's index, or
        :attr:`fused`) with the target: the mean over its two templates."""
        d = desc.stacked[cue]
        return 0.5 * similarity(d, self.first[cue]) + 0.5 * similarity(d, self.running[cue])

    def match(self, desc: ObjectDescriptors) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The cues' similarities ``(C, K)`` and the candidates' descriptor match ``(K,)``:
        :meth:`weigh` where the cues are weighted, else the fused descriptor's cosine (the
        configured weights, or the learned fusion)."""
        cue_sims = np.stack([self.cue_similarity(desc, c) for c in range(self.fused)])
        weighed = self.weigh(cue_sims)
        return cue_sims, self.cue_similarity(desc, self.fused) if weighed is None else weighed

    def weigh(self, cue_sims: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """The cues' similarities ``(C, K)`` averaged with their configured weights
        scaled by ``1 + tanh(r / reliability)``, ``r`` each cue's reliability: a cue that has
        told the target from its distractors counts up to twice, one that has preferred
        distractors fades out. None when the cues are not weighted (or both faded out)."""
        if not self.weighted:
            return None
        # bias-corrected running mean (as Adam's): the first margins count in full, not shrunk
        # toward the neutral start
        lr = self.reliability_lr
        r = self.reliability / max(1 - (1 - lr) ** self.n_reliability, 1e-12)
        w = self.weights * (1 + np.tanh(r / self.scale))
        if w.sum() <= 1e-12:
            return None
        return np.asarray((w @ cue_sims) / w.sum())

    def learn(
        self,
        desc: ObjectDescriptors,
        best: int,
        wins: NDArray[np.float64],
        cue_sims: NDArray[np.float64],
    ) -> None:
        """Learn from a confident frame in which candidate ``best`` is the target."""
        self.learn_templates(desc, best)
        if self.weighted:
            self.learn_reliability(wins, best, cue_sims)

    def learn_templates(self, desc: ObjectDescriptors, best: int) -> None:
        """Blend candidate ``best``'s descriptors into the running templates."""
        lr = self.template_lr
        running = []
        for old, new in zip(self.running, desc.stacked, strict=True):
            d = (1 - lr) * old + lr * new[best]
            running.append(d / max(float(np.linalg.norm(d)), 1e-12))
        self.running = tuple(running)

    def learn_reliability(
        self, wins: NDArray[np.float64], best: int, cue_sims: NDArray[np.float64]
    ) -> None:
        """How far each cue preferred candidate ``best`` to the candidates elsewhere (windows
        overlapping its window by less than 0.3 IoU): its margin, into the running mean."""
        ious = box_iou(wins, np.broadcast_to(wins[best], wins.shape))
        others = np.flatnonzero(ious < 0.3)
        if len(others) == 0:
            return
        margin = cue_sims[:, best] - cue_sims[:, others].max(axis=1)
        rl = self.reliability_lr
        self.reliability = (1 - rl) * self.reliability + rl * margin
        self.n_reliability += 1
