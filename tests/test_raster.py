"""Pixel-counted overlaps: hand-counted cases of both toolkits' rasterisation rules."""

from __future__ import annotations

import numpy as np
import pytest

from tosd_track.regions.overlap import region_overlap
from tosd_track.regions.raster import raster_overlap


def test_vot_rectangles_cover_x_to_x_plus_w_minus_1() -> None:
    a = np.array([[0, 0, 10, 10], [0, 0, 10, 10]], float)
    b = np.array([[0, 0, 10, 10], [5, 0, 10, 10]], float)
    # 10 x 10 pixels each; shifted by 5: 50 shared of 150
    np.testing.assert_allclose(raster_overlap(a, b, (100, 100), "vot"), [1.0, 50 / 150])


def test_pysot_rectangles_are_polygons_of_their_corners() -> None:
    a = np.array([[0, 0, 10, 10]], float)
    b = np.array([[5, 0, 10, 10]], float)
    # corners 0..10 inclusive: 11 x 11 pixels each, 6 x 11 shared
    np.testing.assert_allclose(
        raster_overlap(a, b, (100, 100), "pysot"), [66 / (242 - 66)], rtol=1e-6
    )


def test_image_bounds_and_special_rows() -> None:
    a = np.array([[-10, 0, 20, 10], [np.nan] * 4], float)
    b = np.array([[0, 0, 10, 10], [0, 0, 5, 5]], float)
    ov = raster_overlap(a, b, (100, 100), "vot")
    assert ov[0] == 1.0  # the part left of the image does not count
    assert np.isnan(ov[1])


@pytest.mark.parametrize("convention", ["vot", "pysot"])
def test_close_to_exact_areas_for_large_regions(convention: str) -> None:
    rng = np.random.default_rng(0)
    n = 200
    c = rng.uniform(150, 350, (n, 2))
    half = rng.uniform(40, 90, (n, 2))[:, None, :] * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    th = rng.uniform(0, np.pi, n)
    rot = np.stack([np.cos(th), -np.sin(th), np.sin(th), np.cos(th)], 1).reshape(n, 2, 2)
    gt = (np.einsum("nkj,nij->nki", half, rot) + c[:, None, :]).reshape(n, 8)
    pred = np.c_[c - 50 + rng.normal(0, 10, (n, 2)), np.full((n, 2), 100.0)]
    diff = raster_overlap(pred, gt, (500, 500), convention) - region_overlap(pred, gt, (500, 500))
    assert np.abs(diff).max() < 0.02  # a pixel's worth on objects ~100 px across


def test_raster_rules_hold_the_conventions_differences() -> None:
    from tosd_track.regions.raster import RASTER_RULES, PysotRaster, VOTRaster

    vot, pys = RASTER_RULES["vot"], RASTER_RULES["pysot"]
    assert isinstance(vot, VOTRaster) and isinstance(pys, PysotRaster)
    assert vot.flat_edges_give_nodes and not pys.flat_edges_give_nodes
    assert pys.equal_nodes_empty and not vot.equal_nodes_empty
    # fill loop on a row whose nodes are [5, 5, 8]: the toolkit stops past the window (vot) or
    # skips the equal node first (pysot)
    one = np.array([True])
    a, b, i, n, w = (np.array([v]) for v in (5, 5, 0, 3, 4))
    assert [x.tolist() for x in vot.fill_step(one, a, b, i, n, w)] == [[True], [False]]
    assert [x.tolist() for x in pys.fill_step(one, a, b, i, n, w)] == [[False], [True]]
    # no pixels: 0 for vot, NaN (0 / 0) as region.c's float for pysot
    assert vot.ratio(np.array([0.0]), np.array([0.0])).tolist() == [0.0]
    r = pys.ratio(np.array([1.0]), np.array([3.0]))
    assert r.dtype == np.float32 and np.isnan(pys.ratio(np.array([0.0]), np.array([0.0])))[0]
    with pytest.raises(ValueError, match="unknown convention"):
        raster_overlap([[0, 0, 1, 1]], [[0, 0, 1, 1]], (10, 10), "otb")  # type: ignore[arg-type]
