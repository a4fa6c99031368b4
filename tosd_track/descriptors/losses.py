"""Training losses of the learned descriptors (paper §3.3)."""

from __future__ import annotations

import torch
from torch.nn import functional as F

from .learned import LearnedTOSD

__all__ = ["nt_xent", "object_level_loss", "point_level_loss"]


def nt_xent(a: torch.Tensor, b: torch.Tensor, tau: float = 0.1) -> torch.Tensor:
    """NT-Xent (SimCLR) of unit descriptors: row i of ``a`` and of ``b`` are a positive pair,
    every other row of the batch a negative."""
    z = torch.cat([a, b])
    sim = z @ z.T / tau
    n = len(a)
    sim = sim.masked_fill(torch.eye(2 * n, dtype=torch.bool), -1e9)
    target = torch.cat([torch.arange(n, 2 * n), torch.arange(n)])
    return F.cross_entropy(sim, target)


def object_level_loss(
    a: LearnedTOSD, b: LearnedTOSD, alpha: float = 1.0, beta: float = 0.7
) -> torch.Tensor:
    """NT-Xent on fusion + alpha x NT-Xent on shape + beta x (1 - cos) on colour."""
    colour = (1 - (a.color * b.color).sum(-1)).mean()
    return nt_xent(a.fused, b.fused) + alpha * nt_xent(a.shape, b.shape) + beta * colour


def point_level_loss(a: LearnedTOSD, b: LearnedTOSD, valid: torch.Tensor) -> torch.Tensor:
    """(1 - cos) of the embeddings of matched points (``valid``: (B, P) pairs that exist)."""
    cos = F.cosine_similarity(a.point_features, b.point_features, dim=-1)
    return (1 - cos)[valid].mean() if bool(valid.any()) else cos.new_zeros(())
