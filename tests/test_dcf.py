"""The correlation filters (tosd_track.tracker.dcf): translation, learning rate, scale, and the
tracker with ``template_model = "dcf"`` and ``scale_model = "dsst"``."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tosd_track import ConfigError
from tosd_track.tracker.config import TrackerConfig
from tosd_track.tracker.dcf import (
    CorrelationFilter,
    FilterMatcher,
    ScaleFilter,
    dcf_features,
    gaussian_label,
)
from tosd_track.tracker.tosd_tracker import Tracker

from .test_tracker import _scene


def _texture(size: tuple[int, int] = (200, 200), seed: int = 0) -> np.ndarray:
    """Smooth random grey texture (uint8, full range)."""
    rng = np.random.default_rng(seed)
    img = cv2.GaussianBlur(rng.random(size).astype(np.float32), (0, 0), 2)
    return np.asarray(cv2.normalize(img, None, 0, 255, cv2.NORM_MINMAX), dtype=np.uint8)


def _peak(r: np.ndarray) -> tuple[int, int]:
    y, x = np.unravel_index(int(np.argmax(r)), r.shape)
    return int(x), int(y)


def test_features_shape_and_range() -> None:
    img = _texture((60, 80))
    f = dcf_features(img, None)
    assert f.shape == (10, 60, 80) and f.dtype == np.float32
    assert f.min() >= -0.5 and f.max() <= 0.5
    like = np.full((60, 80), 0.75, np.float32)
    assert dcf_features(img, like).shape == (11, 60, 80)


def test_gaussian_label_peaks_at_origin() -> None:
    g = gaussian_label((9, 12), 2.0)
    assert g[0, 0] == 1.0 and np.unravel_index(np.argmax(g), g.shape) == (0, 0)
    assert g[1, 0] == pytest.approx(g[-1, 0]) and g[0, 1] == pytest.approx(g[0, -1])


@pytest.mark.parametrize("shift", [(0, 0), (7, -5), (-11, 13), (20, 3)])
def test_peak_follows_a_translated_pattern(shift: tuple[int, int]) -> None:
    img = _texture()
    flt = CorrelationFilter(dcf_features(img, None), (100.0, 100.0), (40, 40))
    moved = np.roll(img, (shift[1], shift[0]), axis=(0, 1))
    r = flt.response(dcf_features(moved, None))
    assert r.shape == img.shape
    assert _peak(r) == (100 + shift[0], 100 + shift[1])
    assert r.max() == pytest.approx(1.0, abs=0.05)  # the training sample regresses onto the label


def test_response_on_a_larger_crop_is_the_windowed_patch_response() -> None:
    img = _texture((240, 260))
    feats = dcf_features(img, None)
    flt = CorrelationFilter(feats, (130.0, 120.0), (30, 40))
    full = flt.response(feats)
    # the response at one position is the filter dotted with the patch centred there
    x, y = 90, 140
    patch = feats[:, y - flt.ph // 2 : y + flt.ph // 2 + 1, x - flt.pw // 2 : x + flt.pw // 2 + 1]
    assert full[y, x] == pytest.approx(float(np.sum(flt.spatial * patch)), rel=1e-3, abs=1e-4)


def test_learning_rate_zero_keeps_the_filter() -> None:
    img = _texture()
    feats = dcf_features(img, None)
    flt = CorrelationFilter(feats, (100.0, 100.0), (40, 40))
    before = (flt.num.copy(), flt.den.copy(), flt.spatial.copy())
    other = dcf_features(_texture(seed=3), None)
    flt.update(other, (80.0, 90.0), 0.0)
    assert np.array_equal(flt.num, before[0]) and np.array_equal(flt.den, before[1])
    assert np.array_equal(flt.spatial, before[2])
    flt.update(other, (80.0, 90.0), 0.5)
    assert not np.array_equal(flt.num, before[0])


def test_mask_confines_the_filter() -> None:
    img = _texture()
    feats = dcf_features(img, None)
    mask = np.zeros(img.shape, bool)
    mask[90:110, 85:115] = True
    flt = CorrelationFilter(feats, (100.0, 100.0), (40, 40), mask=mask)
    support = np.abs(flt.spatial).sum(axis=0) > 0
    ys, xs = np.nonzero(support)
    # inside the (dilated) mask, in patch coordinates (the patch's centre on (100, 100))
    c = flt.pw // 2
    assert xs.min() >= 85 - 100 + c - 10 and xs.max() <= 115 - 100 + c + 10
    assert ys.min() >= 90 - 100 + c - 10 and ys.max() <= 110 - 100 + c + 10
    moved = np.roll(img, (4, -6), axis=(0, 1))
    assert _peak(flt.response(dcf_features(moved, None))) == (94, 104)


@pytest.mark.parametrize("zoom", [1.0, 1.0609, 0.9426, 1.0927])
def test_scale_filter_finds_a_known_scale_change(zoom: float) -> None:
    img = cv2.cvtColor(_texture(), cv2.COLOR_GRAY2BGR)
    sf = ScaleFilter(img, (100.0, 100.0), (40.0, 40.0), n=17, step=1.03)
    m = np.array([[zoom, 0, 100 - 100 * zoom], [0, zoom, 100 - 100 * zoom]])
    zoomed = cv2.warpAffine(img, m, (200, 200), flags=cv2.INTER_LINEAR)
    # the nearest rung of the ladder
    assert sf.estimate(zoomed, (100.0, 100.0), (40.0, 40.0)) == pytest.approx(zoom, rel=0.016)


def test_config_keys_checked() -> None:
    with pytest.raises(
        ConfigError, match="template_model must be one of 'dcf', 'ncc', got 'mosse'"
    ):
        TrackerConfig(template_model="mosse")
    with pytest.raises(
        ConfigError, match="scale_model must be one of 'search', 'dsst', got 'pyramid'"
    ):
        TrackerConfig(scale_model="pyramid")
    with pytest.raises(ConfigError, match=r"dcf_lr must be in \[0, 1\], got 2.0"):
        TrackerConfig(dcf_lr=2.0)


@pytest.mark.parametrize("mask", [False, True])
def test_tracker_with_filters_tracks_and_is_deterministic(mask: bool) -> None:
    frames, gt = _scene()
    cfg = TrackerConfig(template_model="dcf", scale_model="dsst", dcf_mask=mask)
    runs = []
    for _ in range(2):
        t = Tracker(cfg)
        t.init(frames[0], tuple(gt[0]))
        runs.append([t.update(f) for f in frames[1:]])
    res = runs[0]
    centres = np.array([[r.box[0] + r.box[2] / 2, r.box[1] + r.box[3] / 2] for r in res])
    err = np.linalg.norm(centres - (gt[1:, :2] + gt[1:, 2:] / 2), axis=1)
    assert np.median(err) < 4, err
    assert all(0.8 < r.box[2] / 28 < 1.25 for r in res)  # the disc keeps its size
    assert [r.box for r in runs[0]] == [r.box for r in runs[1]]


@pytest.mark.parametrize("stride", [1, 2])
@pytest.mark.parametrize("shift", [(0, 0), (6, -8), (-10, 4)])
def test_matcher_map_peaks_on_the_moved_target(stride: int, shift: tuple[int, int]) -> None:
    grey = _texture((121, 141))
    like = np.full(grey.shape, 0.5, np.float32)
    win = np.array([70 - 20, 60 - 15, 40, 30], float)  # centred on (70, 60)
    m = FilterMatcher(grey, like, win, TrackerConfig(template_model="dcf", dcf_stride=stride))
    moved = np.roll(grey, (shift[1], shift[0]), axis=(0, 1))
    r = m.response_map(m.channels(moved, like))
    assert r.shape == grey.shape and 0 <= r.min() and r.max() <= 1
    px, py = _peak(r)
    assert abs(px - (70 + shift[0])) <= stride - 1 and abs(py - (60 + shift[1])) <= stride - 1


@pytest.mark.parametrize("stride", [1, 2])
def test_the_scale_test_prefers_the_scale_the_filter_learnt(stride: int) -> None:
    """SAMF's scale test (``FilterMatcher.centre_response``, the scale search's
    ``w_scale_filter`` term): the filter answers a crop resampled at the learnt scale more
    strongly than one zoomed in or out, and the same crop the same way every time."""
    grey = _texture((121, 141))
    like = np.full(grey.shape, 0.5, np.float32)
    win = np.array([70 - 20, 60 - 15, 40, 30], float)  # centred on (70, 60)
    m = FilterMatcher(grey, like, win, TrackerConfig(template_model="dcf", dcf_stride=stride))

    def crop(zoom: float) -> np.ndarray:  # the target's surroundings, twice its size
        a = np.array([[zoom, 0, 39.5 - 70 * zoom], [0, zoom, 29.5 - 60 * zoom]])
        return np.asarray(cv2.warpAffine(grey, a, (80, 60), flags=cv2.INTER_LINEAR))

    flat = np.full((60, 80), 0.5, np.float32)
    zooms = (0.8, 0.9, 1.0, 1.1, 1.25)
    stack = m.centre_response(np.stack([crop(z) for z in zooms]), np.stack([flat] * 5))
    r = dict(zip(zooms, stack, strict=True))
    assert max(r, key=r.__getitem__) == 1.0, r
    assert r[1.0] > 0.5 and r[0.8] < r[0.9] < r[1.0] > r[1.1] > r[1.25], r
    # each crop answers as if alone, every time
    assert m.centre_response(crop(1.0)[None], flat[None])[0] == r[1.0]


@pytest.mark.parametrize("crop", [(30, 24), (9, 40), (61, 61)])
def test_the_response_at_each_position_is_the_windowed_patch_there(crop: tuple[int, int]) -> None:
    """``CorrelationFilter.response`` (one FFT over the crop, the smallest size that wraps
    nothing onto it) equals the spatial filter's dot product with the patch centred at each
    position, zeros beyond the crop: the crop's edges and corners included."""
    rng = np.random.default_rng(5)
    feats = rng.standard_normal((3, 40, 50)).astype(np.float32)
    flt = CorrelationFilter(feats, (25.0, 20.0), (9, 7))
    hc, wc = crop
    z = rng.standard_normal((3, hc, wc)).astype(np.float32)
    r = flt.response(z)
    assert r.shape == crop
    ph, pw = flt.ph, flt.pw
    padded = np.pad(z, ((0, 0), (ph // 2, ph // 2), (pw // 2, pw // 2)))
    for y, x in [(0, 0), (hc - 1, wc - 1), (0, wc - 1), (hc // 2, wc // 3), (hc - 1, 0)]:
        direct = float(np.sum(padded[:, y : y + ph, x : x + pw] * flt.spatial))
        assert r[y, x] == pytest.approx(direct, rel=1e-4, abs=1e-4), (y, x)


def test_the_box_mean_is_scipys_uniform_filter() -> None:
    """The features' cell sums (OpenCV's box filter over planes as channels, in chunks of
    128) are scipy's ``uniform_filter`` over the last two axes (mode ``nearest``)."""
    from scipy.ndimage import uniform_filter

    from tosd_track.tracker.dcf import _box_mean

    rng = np.random.default_rng(2)
    for shape, k in [((9, 31, 20), 2), ((2, 9, 17, 40), 4), ((300, 5, 6), 8), ((1, 1, 7), 2)]:
        a = rng.random(shape).astype(np.float32)
        ref = uniform_filter(a, size=(1,) * (a.ndim - 2) + (k, k), mode="nearest")
        np.testing.assert_allclose(_box_mean(a, k), ref, atol=1e-6)
