from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from shapely.geometry import Polygon, box

from tosd_track.regions.overlap import (
    box_iou,
    center_error,
    normalized_center_error,
    region_overlap,
)

coord = st.floats(-200, 200, allow_nan=False, width=64)
size = st.floats(0.5, 150, allow_nan=False, width=64)


@st.composite
def boxes(draw: st.DrawFn, n: int = 8) -> np.ndarray:
    xy = draw(arrays(np.float64, (n, 2), elements=coord))
    wh = draw(arrays(np.float64, (n, 2), elements=size))
    return np.concatenate([xy, wh], axis=1)


@st.composite
def int_boxes(draw: st.DrawFn, n: int = 8) -> np.ndarray:
    xy = draw(arrays(np.int64, (n, 2), elements=st.integers(-20, 20)))
    wh = draw(arrays(np.int64, (n, 2), elements=st.integers(1, 15)))
    return np.concatenate([xy, wh], axis=1).astype(np.float64)


def _pixels(b: np.ndarray) -> np.ndarray:
    """The unit cells of the grid [-20, 40)^2 that integer box ``b`` covers."""
    grid = np.zeros((60, 60), bool)
    x, y, w, h = (int(v) + 20 if i < 2 else int(v) for i, v in enumerate(b))
    grid[y : y + h, x : x + w] = True
    return grid


@given(int_boxes(), int_boxes())
def test_iou_of_integer_boxes_counts_pixels(a: np.ndarray, b: np.ndarray) -> None:
    # brute force: intersection and union counted cell by cell on a pixel grid
    ref = []
    for p, q in zip(a, b, strict=True):
        pa, pb = _pixels(p), _pixels(q)
        ref.append((pa & pb).sum() / (pa | pb).sum())
    np.testing.assert_allclose(box_iou(a, b), ref, rtol=0, atol=1e-12)


@given(boxes(), boxes())
def test_iou_matches_shapely_symmetric_one_and_zero(a: np.ndarray, b: np.ndarray) -> None:
    ab = box_iou(a, b)
    for i in range(len(a)):
        p = box(a[i, 0], a[i, 1], a[i, 0] + a[i, 2], a[i, 1] + a[i, 3])
        q = box(b[i, 0], b[i, 1], b[i, 0] + b[i, 2], b[i, 1] + b[i, 3])
        assert abs(ab[i] - p.intersection(q).area / p.union(q).area) < 1e-9
    np.testing.assert_array_equal(ab, box_iou(b, a))
    np.testing.assert_allclose(box_iou(a, a), 1.0, rtol=0, atol=1e-9)
    # b moved clear of a (right of its right edge): disjoint, IoU exactly 0
    apart = b + np.c_[a[:, 0] + a[:, 2] - b[:, 0] + 1, np.zeros((len(b), 3))]
    assert (box_iou(a, apart) == 0).all()


@given(boxes(), boxes(), coord, coord)
def test_shift_invariance(a: np.ndarray, b: np.ndarray, dx: float, dy: float) -> None:
    shift = np.array([dx, dy, 0, 0])
    np.testing.assert_allclose(box_iou(a + shift, b + shift), box_iou(a, b), atol=1e-7)
    np.testing.assert_allclose(center_error(a + shift, b + shift), center_error(a, b), atol=1e-7)
    np.testing.assert_allclose(
        normalized_center_error(a + shift, b + shift), normalized_center_error(a, b), atol=1e-6
    )


def test_iou_hand_cases() -> None:
    a = np.array([[0, 0, 10, 10], [0, 0, 10, 10], [0, 0, 10, 10]], float)
    b = np.array([[5, 0, 10, 10], [20, 20, 5, 5], [0, 0, 10, 10]], float)
    np.testing.assert_allclose(box_iou(a, b), [50 / 150, 0, 1])
    np.testing.assert_allclose(center_error(a, b), [5, np.hypot(17.5, 17.5), 0])


def _random_quads(rng: np.random.Generator, n: int) -> np.ndarray:
    c = rng.uniform(0, 100, (n, 2))
    half = rng.uniform(2, 40, (n, 2))[:, None, :] * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    th = rng.uniform(0, np.pi, n)
    rot = np.stack([np.cos(th), -np.sin(th), np.sin(th), np.cos(th)], 1).reshape(n, 2, 2)
    return (np.einsum("nkj,nij->nki", half, rot) + c[:, None, :]).reshape(n, 8)


@settings(deadline=None, max_examples=20)
@given(st.integers(0, 2**31 - 1))
def test_region_overlap_matches_shapely(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 50
    gt = _random_quads(rng, n)
    pred_box = np.c_[rng.uniform(-20, 100, (n, 2)), rng.uniform(1, 60, (n, 2))]
    pred_poly = _random_quads(rng, n)
    bound = box(0, 0, 90, 80)
    for pred in (pred_box, pred_poly):
        ours = region_overlap(pred, gt, (90, 80))
        for i in range(n):
            g = Polygon(gt[i].reshape(4, 2)).intersection(bound)
            p = (
                box(pred[i, 0], pred[i, 1], pred[i, 0] + pred[i, 2], pred[i, 1] + pred[i, 3])
                if pred.shape[1] == 4
                else Polygon(pred[i].reshape(4, 2))
            ).intersection(bound)
            u = g.union(p).area
            assert abs(ours[i] - (g.intersection(p).area / u if u > 0 else 0.0)) < 1e-9


def test_region_overlap_rects_nan_and_bounds() -> None:
    a = np.array([[0, 0, 10, 10], [np.nan] * 4, [-10, 0, 20, 10]], float)
    b = np.array([[0, 0, 10, 10], [0, 0, 1, 1], [0, 0, 10, 10]], float)
    ov = region_overlap(a, b, (100, 100))
    assert ov[0] == 1 and np.isnan(ov[1])
    assert ov[2] == 1.0  # the part of the prediction outside the image does not count
    assert region_overlap(a[2:], b[2:])[0] == 0.5
