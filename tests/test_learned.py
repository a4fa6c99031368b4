"""The learned TOSD descriptors: invariances, shapes, shipped weights, one training step."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
import torch

from tosd_track.descriptors.learned import WEIGHTS, TOSDNet, n_parameters, prepare_inputs
from tosd_track.descriptors.losses import object_level_loss, point_level_loss
from tosd_track.tracker.config import load_config


def _batch(seed: int = 0, b: int = 4, p: int = 24) -> tuple[torch.Tensor, ...]:
    g = torch.Generator().manual_seed(seed)
    pts = torch.rand(b, p, 2, generator=g) * 40
    w = torch.rand(b, p, generator=g)
    w[:, -3:] = 0  # padding
    return pts, w, torch.rand(b, p, 3, generator=g), torch.rand(b, 512, generator=g)


def test_shapes_dtypes_and_size() -> None:
    net = TOSDNet()
    out = net(*_batch())
    for d in (out.shape, out.color, out.fused):
        assert d.shape == (4, 64) and d.dtype == torch.float32
        torch.testing.assert_close(d.norm(dim=-1), torch.ones(4))
    assert n_parameters(net) < 2_000_000


@pytest.mark.parametrize("angle", [0.3, 1.7, 3.0])
def test_rotation_of_the_point_set_keeps_the_shape_descriptor(angle: float) -> None:
    net = TOSDNet().eval()
    pts, w, col, hist = _batch(1)
    rot = torch.tensor([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    with torch.no_grad():
        a = net(pts, w, col, hist)
        b = net(pts @ rot.T + 7.0, w, col, hist)  # rotated and moved
    assert float((a.shape * b.shape).sum(-1).min()) > 0.999


def test_brightness_keeps_the_colour_descriptor() -> None:
    net = TOSDNet.load() if WEIGHTS.is_file() else TOSDNet().eval()
    cfg = load_config("fusion")
    hsv = np.zeros((60, 60, 3), np.uint8)
    hsv[..., 0], hsv[..., 1], hsv[..., 2] = 10, 200, 180
    hsv[30:, :, 0] = 40
    img = cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)
    mask = np.zeros((1, 60, 60), bool)
    mask[0, 10:50, 10:50] = True
    win = np.array([[10.0, 10, 40, 40]])
    with torch.no_grad():
        a = net(*prepare_inputs(img, mask, win, cfg))
        b = net(*prepare_inputs(cv2.convertScaleAbs(img, alpha=1.1, beta=5), mask, win, cfg))
        hue = cv2.cvtColor(
            np.dstack([hsv[..., 0] + 60, hsv[..., 1], hsv[..., 2]]).astype(np.uint8),
            cv2.COLOR_HSV2BGR,
        )
        c = net(*prepare_inputs(hue, mask, win, cfg))
    bright, hue_sim = float((a.color * b.color).sum()), float((a.color * c.color).sum())
    # the brightening moves the value 180 -> 203 across a value-bin edge (192), so the histogram
    # itself changes; stated tolerance 0.85 (unrelated objects average about 0.0, positives 0.88)
    assert bright > 0.85
    assert hue_sim < bright - 0.4


def test_shipped_weights_load_without_download() -> None:
    assert WEIGHTS.is_file() and WEIGHTS.stat().st_size < 10_000_000
    net = TOSDNet.load()
    assert not net.training and n_parameters(net) < 2_000_000


def test_one_training_step_lowers_the_loss_on_a_tiny_batch() -> None:
    torch.manual_seed(0)
    net = TOSDNet()
    opt = torch.optim.Adam(net.parameters(), lr=1e-2)
    a = _batch(2)
    b = (a[0] + 0.5, a[1], a[2], a[3] * 1.05)  # a slightly moved, slightly brighter view
    losses = []
    for _ in range(5):
        oa, ob = net(*a), net(*b)
        loss = object_level_loss(oa, ob) + 0.9 * point_level_loss(oa, ob, (a[1] > 0) & (b[1] > 0))
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert all(math.isfinite(x) for x in losses) and losses[-1] < losses[0]
