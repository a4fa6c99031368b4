"""Learned TOSD descriptors (paper §3.2.1-3.2.4): attention centre pooling, a centre-rooted graph
in polar coordinates, a GNN with GAFF edge filtering, a colour branch and a fusion head.

Inputs per object (batched, padded to ``P`` points): salient points ``(B, P, 2)`` with their
classical weights ``(B, P)`` (0 = padding), per-point colour ``(B, P, 3)`` (HSV in [0, 1]) and
the object's hand-crafted HSV histogram ``(B, H)`` (:mod:`.color`). Everything the network sees
about geometry is rotation invariant: radii are normalised by the object's scale and angles are
measured from the attention-weighted principal direction, so a rotated point set gives the same
shape descriptor (up to float round-off).

Weights are trained by ``scripts/train_descriptors.py`` and ship in ``tosd_track/weights``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import torch
from torch import nn
from torch.nn import functional as F

__all__ = ["WEIGHTS", "LearnedTOSD", "TOSDNet", "n_parameters", "prepare_inputs", "shipped_model"]

if TYPE_CHECKING:
    import numpy as np

    from .settings import DescriptorConfig

WEIGHTS = Path(__file__).resolve().parents[1] / "weights" / "tosd_descriptor.pt"


def _mlp(*sizes: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for a, b in itertools.pairwise(sizes):
        layers += [nn.Linear(a, b), nn.GELU()]
    return nn.Sequential(*layers[:-1])


@dataclass(frozen=True)
class LearnedTOSD:
    """The three descriptors of a batch: ``shape``, ``color``, ``fused``, each ``(B, D)`` unit."""

    shape: torch.Tensor
    color: torch.Tensor
    fused: torch.Tensor
    centre: torch.Tensor  # (B, 2) attention-weighted centre
    point_features: torch.Tensor  # (B, P, C) node embeddings (for the low-level loss)
    edge_keep: torch.Tensor  # (B, P, K) GAFF gates after pruning


class TOSDNet(nn.Module):
    """Shape GNN + colour branch + fusion head; about 0.11 M parameters (0.14 M with the MLP head)."""

    def __init__(
        self,
        hist_bins: int = 512,
        width: int = 48,
        out: int = 64,
        neighbors: int = 4,
        layers: int = 2,
        prune: float = 0.1,
        fusion: str = "mlp",
    ) -> None:
        super().__init__()
        self.fusion_kind = fusion
        self.k, self.prune = neighbors, prune
        # centre pooling: importance of each point from rotation-invariant cues
        self.attn = _mlp(5, 32, 1)
        self.node_in = _mlp(3 + 3 + 1, width, width)  # (r, sin, cos of angle) + colour + weight
        self.edge_in = _mlp(3, width)
        self.msg = nn.ModuleList([_mlp(3 * width, width, width) for _ in range(layers)])
        self.gate = nn.ModuleList([nn.Linear(3 * width, 1) for _ in range(layers)])
        self.upd = nn.ModuleList([_mlp(2 * width, width) for _ in range(layers)])
        self.shape_head = _mlp(2 * width + 3, width, out)
        self.color_head = _mlp(hist_bins, 128, out)
        if fusion == "mlp":
            self.fusion = _mlp(2 * out, 2 * out, out)
        else:  # "weighted": the two unit descriptors concatenated with learned weights
            self.fusion_logits = nn.Parameter(torch.zeros(2))

    def forward(
        self, points: torch.Tensor, weights: torch.Tensor, colours: torch.Tensor, hist: torch.Tensor
    ) -> LearnedTOSD:
        b, p, _ = points.shape
        valid = weights > 0
        vf = valid.float()
        # rotation-invariant geometry about the box centre for the attention
        mean = (points * vf[..., None]).sum(1) / vf.sum(1, keepdim=True).clamp(min=1)
        d0 = points - mean[:, None]
        scale0 = ((d0.pow(2).sum(-1) * vf).sum(1) / vf.sum(1).clamp(min=1)).sqrt().clamp(min=1e-6)
        r0 = d0.norm(dim=-1) / scale0[:, None]
        logits = self.attn(torch.cat([r0[..., None], colours, weights[..., None]], -1)).squeeze(-1)
        a = torch.softmax(logits.masked_fill(~valid, -1e9), dim=1) * vf
        a = a / a.sum(1, keepdim=True).clamp(min=1e-9)
        centre = (a[..., None] * points).sum(1)  # centre pooling (§3.2.1)
        d = points - centre[:, None]
        r = d.norm(dim=-1)
        scale = (a * r.pow(2)).sum(1).sqrt().clamp(min=1e-6)
        rn = r / scale[:, None]
        theta = torch.atan2(d[..., 1], d[..., 0])
        # reference direction: the attention-weighted doubled-angle mean (principal axis), so a
        # rotation of the object shifts every angle and the reference alike
        ref = 0.5 * torch.atan2(
            (a * rn * torch.sin(2 * theta)).sum(1), (a * rn * torch.cos(2 * theta)).sum(1)
        )
        dt = theta - ref[:, None]
        h = self.node_in(
            torch.cat(
                [
                    rn[..., None],
                    torch.sin(2 * dt)[..., None],
                    torch.cos(2 * dt)[..., None],
                    colours,
                    weights[..., None],
                ],
                -1,
            )
        )
        # sparse point -> point edges: nearest neighbours, features (dr, sin/cos dtheta)
        dist = torch.cdist(points, points) + torch.eye(p)[None] * 1e6
        dist = dist.masked_fill(~valid[:, None, :], 1e6)
        k = min(self.k, max(p - 1, 1))
        nbr = dist.topk(k, dim=-1, largest=False).indices  # (B, P, K)
        nvalid = valid[:, :, None] & torch.gather(valid[:, None, :].expand(b, p, p), 2, nbr)
        rj = torch.gather(rn[:, None, :].expand(b, p, p), 2, nbr)
        tj = torch.gather(theta[:, None, :].expand(b, p, p), 2, nbr)
        dth = tj - theta[..., None]
        e = self.edge_in(torch.stack([rj - rn[..., None], torch.sin(dth), torch.cos(dth)], -1))
        keep = nvalid.float()
        for msg, gate, upd in zip(self.msg, self.gate, self.upd, strict=True):
            hj = torch.gather(
                h[:, None].expand(b, p, p, h.shape[-1]),
                2,
                nbr[..., None].expand(b, p, k, h.shape[-1]),
            )
            z = torch.cat([h[:, :, None].expand_as(hj), hj, e], -1)
            g = torch.sigmoid(gate(z)).squeeze(-1) * keep  # GAFF: attention on every edge...
            keep = keep * (g > self.prune).float()  # ...and weak edges pruned for the next layers
            g = g * keep
            m = (g[..., None] * msg(z)).sum(2) / g.sum(2, keepdim=True).clamp(min=1e-6)
            h = h + upd(torch.cat([h, m], -1))
        pooled = torch.cat(
            [(a[..., None] * h).sum(1), h.masked_fill(~valid[..., None], -1e4).amax(1)], -1
        )
        centre_edges = torch.stack([(a * rn).sum(1), (a * rn.pow(2)).sum(1), vf.sum(1) / p], -1)
        shape = F.normalize(self.shape_head(torch.cat([pooled, centre_edges], -1)), dim=-1)
        color = F.normalize(self.color_head(hist), dim=-1)
        if self.fusion_kind == "mlp":
            fused = F.normalize(self.fusion(torch.cat([shape, color], -1)), dim=-1)
        else:
            wsc = torch.softmax(self.fusion_logits, 0).sqrt()
            fused = F.normalize(torch.cat([wsc[0] * shape, wsc[1] * color], -1), dim=-1)
        return LearnedTOSD(shape, color, fused, centre, h, keep)

    @classmethod
    def load(cls, path: str | Path = WEIGHTS) -> TOSDNet:
        """The shipped (or given) weights; no download."""
        state = torch.load(Path(path), map_location="cpu", weights_only=True)
        net = cls(**state["config"])
        net.load_state_dict(state["weights"])
        net.eval()
        return net

    def save(self, path: str | Path, config: dict) -> None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        torch.save({"config": config, "weights": self.state_dict()}, Path(path))


_SHIPPED: TOSDNet | None = None


def shipped_model() -> TOSDNet:
    """The shipped model, loaded once per process (single-threaded, as the tracker is)."""
    global _SHIPPED
    if _SHIPPED is None:
        if not WEIGHTS.is_file():
            from ..errors import ConfigError

            raise ConfigError(
                f"{WEIGHTS}: learned descriptor weights not found (scripts/train_descriptors.py)"
            )
        _SHIPPED = TOSDNet.load(WEIGHTS)
    return _SHIPPED


def n_parameters(net: nn.Module) -> int:
    return sum(math.prod(p.shape) for p in net.parameters())


def prepare_inputs(
    image: np.ndarray,
    masks: np.ndarray,
    windows: np.ndarray,
    cfg: DescriptorConfig,
    grey_image: bool = False,
    points: list[np.ndarray] | None = None,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """Network inputs for K objects (masks ``(K, H, W)`` over one BGR image).

    Salient points are detected in each mask as for the hand-crafted shape descriptor (or given,
    e.g. mapped through a known homography for training); the histogram is the hand-crafted
    colour descriptor. Returns ``points (K, P, 2)``, ``weights (K, P)``, ``colours (K, P, 3)``,
    ``hist (K, bins)``.
    """
    import cv2
    import numpy as np

    from .color import color_descriptors, hsv_bin_index
    from .keypoints import detect_salient_points
    from .objects import window_attention

    grey = np.asarray(cv2.cvtColor(image, cv2.COLOR_BGR2GRAY), dtype=np.uint8)
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV).astype(np.float32) / np.array(
        [180, 255, 255], np.float32
    )
    idx = hsv_bin_index(image, cfg.color_bins, grey_image)
    n_bins = int(np.prod(cfg.color_bins))
    k, p = len(masks), cfg.shape_points
    h, w = grey.shape
    att = window_attention((h, w), windows)
    hist = color_descriptors(idx, masks, att, n_bins, None if grey_image else cfg.color_bins)
    pts = np.zeros((k, p, 2), np.float32)
    wts = np.zeros((k, p), np.float32)
    col = np.zeros((k, p, 3), np.float32)
    if points is None:
        det_pts, det_wts = detect_salient_points(grey, masks, p, cfg.salient_detector)
    for i in range(k):
        if points is None:
            keep = det_wts[i] > 0
            q, qw = det_pts[i][keep], det_wts[i][keep]
        else:
            q = points[i][:p]
            qw = np.ones(len(q))
        q = q[:p]
        pts[i, : len(q)], wts[i, : len(q)] = q, qw[: len(q)]
        qi = np.clip(np.round(q).astype(int), 0, [w - 1, h - 1])
        col[i, : len(q)] = hsv[qi[:, 1], qi[:, 0]]
    return (
        torch.from_numpy(pts),
        torch.from_numpy(wts),
        torch.from_numpy(col),
        torch.from_numpy(hist.astype(np.float32)),
    )
