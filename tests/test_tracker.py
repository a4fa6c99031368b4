from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from tosd_track import BoxError, ConfigError, FrameError, TrackerStateError
from tosd_track.descriptors import (
    color_descriptors,
    hsv_bin_index,
    salient_points,
    shape_descriptors,
)
from tosd_track.descriptors.fusion import fuse, similarity
from tosd_track.tracker.config import TrackerConfig, available_configs, load_config
from tosd_track.tracker.tosd_tracker import Tracker


def _scene(n: int = 30, size: tuple[int, int] = (160, 120)) -> tuple[list[np.ndarray], np.ndarray]:
    """A textured red disc with a white cross moving right over a noisy green background."""
    rng = np.random.default_rng(1)
    w, h = size
    frames, boxes = [], []
    for i in range(n):
        img = np.zeros((h, w, 3), np.uint8)
        img[:] = (40, 120, 40)
        img = cv2.add(img, rng.integers(0, 30, img.shape, dtype=np.uint8))
        cx, cy = 40 + 2 * i, 60 + (i % 5)
        cv2.circle(img, (cx, cy), 14, (30, 30, 220), -1)
        cv2.line(img, (cx - 8, cy), (cx + 8, cy), (255, 255, 255), 2)
        cv2.line(img, (cx, cy - 8), (cx, cy + 8), (255, 255, 255), 2)
        frames.append(img)
        boxes.append((cx - 14, cy - 14, 28, 28))
    return frames, np.array(boxes, float)


@pytest.mark.parametrize("config", ["fusion", "shape", "color"])
def test_tracks_a_moving_object(config: str) -> None:
    frames, gt = _scene()
    t = Tracker(config)
    t.init(frames[0], tuple(gt[0]))
    res = [t.update(f) for f in frames[1:]]
    centres = np.array([[r.box[0] + r.box[2] / 2, r.box[1] + r.box[3] / 2] for r in res])
    err = np.linalg.norm(centres - (gt[1:, :2] + gt[1:, 2:] / 2), axis=1)
    assert np.median(err) < 4, err
    assert all(0 <= r.score <= 1 for r in res)
    r = res[-1]
    assert not r.lost and r.mask is not None and r.mask.any()
    full = r.full_mask(frames[0].shape[:2])
    assert full.shape == frames[0].shape[:2] and full.sum() == r.mask.sum()


def test_deterministic() -> None:
    frames, gt = _scene(15)
    runs = []
    for _ in range(2):
        t = Tracker("fusion")
        t.init(frames[0], tuple(gt[0]))
        runs.append([t.update(f).box for f in frames[1:]])
    assert runs[0] == runs[1]


def test_grey_and_bgra_frames() -> None:
    frames, gt = _scene(5)
    for conv in (cv2.COLOR_BGR2GRAY, cv2.COLOR_BGR2BGRA):
        t = Tracker()
        t.init(cv2.cvtColor(frames[0], conv), tuple(gt[0]))
        assert not t.update(cv2.cvtColor(frames[1], conv)).lost


def test_bad_input() -> None:
    frames, gt = _scene(3)
    t = Tracker()
    with pytest.raises(TrackerStateError, match="before init"):
        t.update(frames[0])
    for box, msg in [
        ((10, 10, 0, 5), "under one pixel"),
        ((10, 10, 1e-300, 5), "under one pixel"),
        ((0, 0, 99999, 99999), "over 4 times the image"),
        ((1e20, 0, 10, 10), "outside the image"),
        ((0, 0, 1e308, 10), "over 4 times the image"),
        ((np.nan, 1, 5, 5), "non-finite"),
        ((500, 500, 10, 10), "outside the image"),
    ]:
        with pytest.raises(BoxError, match=msg) as exc:
            t.init(frames[0], box)
        assert "160x120" in str(exc.value)
    t.init(frames[0], tuple(gt[0]))
    with pytest.raises(FrameError, match="frame size changed"):
        t.update(frames[1][:100])
    t.reset()
    with pytest.raises(TrackerStateError):
        t.update(frames[1])
    assert issubclass(BoxError, ValueError)


def test_hard_cases_do_not_crash() -> None:
    frames, gt = _scene(20)
    # a uniform frame, a fully occluded target, a tiny target, a target leaving the image
    t = Tracker()
    t.init(frames[0], tuple(gt[0]))
    uniform = np.full_like(frames[0], 90)
    r = t.update(uniform)
    assert np.isfinite(r.box).all()
    occl = frames[2].copy()
    occl[:, :] = (40, 120, 40)
    lost = [t.update(occl) for _ in range(5)]
    assert lost[-1].lost and lost[-1].mask is None
    back = [t.update(f) for f in frames[3:]]
    assert not back[-1].lost  # re-acquired once it reappears
    tiny = Tracker()
    tiny.init(frames[0], (40, 55, 5, 6))
    assert np.isfinite(tiny.update(frames[1]).box).all()
    edge = Tracker()
    edge.init(frames[0], (150, 50, 20, 20))  # partly outside
    for _ in range(3):
        assert np.isfinite(edge.update(np.roll(frames[0], 10, axis=1)).box).all()


def test_configs() -> None:
    assert {"fusion", "shape", "color"} <= set(available_configs())
    assert load_config("fusion").name == "fusion"
    with pytest.raises(ConfigError, match="unknown configuration 'nope'; known: color, fusion"):
        load_config("nope")
    with pytest.raises(
        ConfigError, match=r"^config 'fusion': w_motion must be in \[0, 1\], got -1$"
    ):
        TrackerConfig(w_motion=-1)
    with pytest.raises(
        ConfigError, match="template_features must be one of 'gradient', 'grey', got 'hog'"
    ):
        TrackerConfig(template_features="hog")


def test_grey_template_features_still_track() -> None:
    frames, gt = _scene()
    t = Tracker(TrackerConfig(template_features="grey"))
    t.init(frames[0], tuple(gt[0]))
    res = [t.update(f) for f in frames[1:]]
    centres = np.array([[r.box[0] + r.box[2] / 2, r.box[1] + r.box[3] / 2] for r in res])
    assert np.median(np.linalg.norm(centres - (gt[1:, :2] + gt[1:, 2:] / 2), axis=1)) < 4


def test_unknown_config_keys_rejected(tmp_path: Path) -> None:
    p = tmp_path / "mine.toml"
    p.write_text("template_px = 32\nbogus = 1\nalso_bad = 2\n")
    with pytest.raises(ConfigError, match="unknown keys: also_bad, bogus"):
        Tracker(p)
    p.write_text("template_px = 32\n")
    assert Tracker(p).config.template_px == 32


# -- descriptors ------------------------------------------------------------------------------


def _shape_mask(kind: str, angle: float = 0.0) -> np.ndarray:
    m = np.zeros((120, 120), np.uint8)
    if kind == "L":
        pts = np.array([[30, 20], [55, 20], [55, 75], [95, 75], [95, 100], [30, 100]], np.float64)
    else:  # a plain square
        pts = np.array([[30, 30], [90, 30], [90, 90], [30, 90]], np.float64)
    c = np.array([60, 60])
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    pts = (pts - c) @ rot.T + c
    cv2.fillPoly(m, [pts.round().astype(np.int32)], 1)
    return m.astype(bool)


def _shape_desc(mask: np.ndarray) -> np.ndarray:
    grey = (mask * 200).astype(np.uint8)
    p, w = salient_points(grey, mask, 32)
    pts, wts = np.zeros((1, 32, 2)), np.zeros((1, 32))
    pts[0, : len(p)], wts[0, : len(p)] = p, w
    return shape_descriptors(pts, wts)


def test_shape_descriptor_rotation_invariant() -> None:
    ref = _shape_desc(_shape_mask("L"))
    angles = (0.3, 0.5, 0.9, 1.3, 2.0, 2.6, 3.0)
    rotated = [float(similarity(_shape_desc(_shape_mask("L", a)), ref[0])[0]) for a in angles]
    other = float(similarity(_shape_desc(_shape_mask("square")), ref[0])[0])
    # the rasterised, rotated mask gives other corners and contour samples: not exact
    assert np.mean(rotated) > 0.85 and min(rotated) > 0.75, rotated
    assert other < min(rotated) - 0.1, (other, rotated)


def test_shape_descriptor_of_points_is_exactly_rotation_invariant() -> None:
    rng = np.random.default_rng(0)
    p = rng.uniform(-20, 20, (1, 24, 2))
    w = rng.uniform(0.2, 1, (1, 24))
    a = 2 * np.pi / 8 * 3  # a multiple of the angular bin: the polar histogram shifts exactly
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    d0 = shape_descriptors(p, w)
    d1 = shape_descriptors(p @ rot.T, w)
    assert float(d0[0] @ d1[0]) > 0.97


def _patch_hsv(hue: int, value: int) -> np.ndarray:
    hsv = np.zeros((40, 40, 3), np.uint8)
    hsv[..., 0] = hue
    hsv[..., 1] = 200
    hsv[..., 2] = value
    hsv[20:, :, 0] = (hue + 20) % 180  # two colours
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)


def _color_desc(img: np.ndarray) -> np.ndarray:
    bins = (16, 8, 4)
    idx = hsv_bin_index(img, bins, grey=False)
    m = np.ones((1, *img.shape[:2]), bool)
    return color_descriptors(idx, m, np.ones(m.shape), int(np.prod(bins)), bins)


def test_color_descriptor_brightness_and_hue() -> None:
    ref = _color_desc(_patch_hsv(10, 200))
    brighter = _color_desc(
        np.clip(_patch_hsv(10, 200).astype(float) * 1.1 + 5, 0, 255).astype(np.uint8)
    )
    gamma = _color_desc((255 * (_patch_hsv(10, 200) / 255.0) ** 0.8).astype(np.uint8))
    hue = _color_desc(_patch_hsv(60, 200))
    assert float(brighter[0] @ ref[0]) > 0.7
    assert float(gamma[0] @ ref[0]) > 0.65
    assert float(hue[0] @ ref[0]) < 0.3


def test_fusion_is_weighted_cosine() -> None:
    rng = np.random.default_rng(0)
    s = rng.normal(size=(3, 5))
    c = rng.normal(size=(3, 7))
    s /= np.linalg.norm(s, axis=1, keepdims=True)
    c /= np.linalg.norm(c, axis=1, keepdims=True)
    f = fuse([s, c], [0.4, 0.6])
    np.testing.assert_allclose(f[0] @ f[1], 0.4 * (s[0] @ s[1]) + 0.6 * (c[0] @ c[1]))


def test_cue_reliability_fades_a_cue_that_prefers_distractors() -> None:
    from tosd_track.tracker.cues import CueFusion

    d = np.ones(4) / 2
    cues = CueFusion(
        (d, d, d), np.array([0.4, 0.6]), reliability=0.02, reliability_lr=0.1, template_lr=0.1
    )
    wins = np.array([[10, 10, 20, 20], [60, 10, 20, 20], [12, 10, 20, 20]], float)
    # rows: shape, colour; columns: the target, a distractor far away, a near duplicate
    sims = np.array([[0.6, 0.9, 0.95], [0.9, 0.5, 0.2]])
    neutral = cues.weigh(sims)
    assert neutral is not None and np.allclose(neutral, (0.4 * sims[0] + 0.6 * sims[1]) / 1.0)
    for _ in range(5):
        cues.learn_reliability(wins, 0, sims)
    # the near duplicate (IoU >= 0.3 with the target) is not a distractor: margins 0.9-0.6, 0.9-0.5
    assert cues.reliability[0] < 0 < cues.reliability[1]
    trusted = cues.weigh(sims)
    assert trusted is not None and trusted[0] - trusted[1] > neutral[0] - neutral[1] + 0.1
    assert np.isclose(trusted[0], 0.9, atol=0.01)  # colour alone decides
    # unweighted (learned descriptors, or cue_reliability = 0): the fused descriptor decides
    fixed = CueFusion((d, d, d), np.array([0.4, 0.6]), 0.0, 0.1, 0.1)
    assert fixed.weigh(sims) is None


def test_lost_flag_hysteresis() -> None:
    from tosd_track.tracker.state import TargetState

    s = TargetState(lost_threshold=0.45, update_threshold=0.55)
    # tracked: lost below 0.45; once lost, found again only at 0.55 (a match to learn from)
    assert [s.judge(c) for c in (0.5, 0.44, 0.5, 0.54, 0.56, 0.46)] == [
        False,
        True,
        True,
        True,
        False,
        False,
    ]
    assert s.n_lost == 0 and s.learns(0.55) and not s.learns(0.54)


def test_largest_allowed_box_is_bounded_by_the_frame() -> None:
    # a box four frames across: every buffer (the mask included) stays frame-sized
    frames, _ = _scene(3)
    h, w = frames[0].shape[:2]
    t = Tracker()
    t.init(frames[0], (-1.5 * w, -1.5 * h, 4 * w, 4 * h))
    r = t.update(frames[1])
    assert np.isfinite(r.box).all()
    if r.mask is not None:
        assert r.mask.shape[0] <= h and r.mask.shape[1] <= w
        assert r.full_mask((h, w)).sum() == r.mask.sum()


def test_huge_frame_is_refused() -> None:
    from tosd_track.errors import FrameError

    big = np.broadcast_to(np.zeros((1, 1, 3), np.uint8), (12000, 12000, 3))
    with pytest.raises(FrameError, match="megapixel limit"):
        Tracker().init(big, (0, 0, 10, 10))
