"""Mask regions, the toolkit's region files, and overlaps of any two region types.

Expected strings, bytes and overlaps were produced with vot-toolkit 0.7.4 (attributee 0.1.9,
installed in a venv of its own): ``str(Mask(...))``, ``write_trajectory_binary``,
``parse_region`` and ``vot.region.calculate_overlaps(A, B, (64, 48))`` on the regions built
below with the toolkit's ``Special``, ``Rectangle``, ``Polygon`` and ``Mask``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from tosd_track.errors import ResultFormatError
from tosd_track.regions.lists import (
    MASK,
    RegionList,
    parse_region_lines,
    read_region_binary,
    region_binary,
    region_lines,
)
from tosd_track.regions.mask_raster import toolkit_overlaps
from tosd_track.regions.masks import (
    MaskRegion,
    MaskRuns,
    mask_text,
    parse_mask,
    rle_decode,
    rle_encode,
)
from tosd_track.regions.raster import raster_overlap

SMALL = np.array([[0, 1, 1, 0], [1, 1, 1, 1], [0, 0, 1, 0]], dtype=bool)


def _ring() -> np.ndarray:
    yy, xx = np.mgrid[:30, :30]
    d = (yy - 15) ** 2 + (xx - 15) ** 2
    return (d < 196) & (d > 49)


def test_mask_text_is_the_toolkits() -> None:
    assert mask_text(MaskRegion(5, 7, SMALL)) == "m5,7,4,3,1,2,1,4,2,1,1"
    assert mask_text(MaskRegion(0, 0, np.ones((2, 3), bool))) == "m0,0,3,2,0,6"


def test_reading_a_text_mask_crops_it_as_the_toolkit() -> None:
    m = parse_mask("m10,10,4,3,5,2,1,3")
    assert (m.x, m.y) == (10, 11)
    assert m.mask.astype(int).tolist() == [[0, 1, 1], [1, 1, 1]]
    # the toolkit takes a mask whose set pixels are all in its array's column 0 for empty
    one_column = parse_mask("m10,10,1,5,0,5")
    assert (one_column.x, one_column.y, one_column.mask.shape) == (0, 0, (0, 0))


@pytest.mark.parametrize("text", ["m1,2,3", "m1,2,3,4,a", "m1,2,2,2,5", "m1,2,2,2,-1,3"])
def test_malformed_masks_are_named(text: str) -> None:
    with pytest.raises(ResultFormatError, match=r"^res.txt:3: "):
        parse_mask(text, ResultFormatError, "res.txt:3")


def test_binary_trajectory_is_the_toolkits_bytes() -> None:
    regions = RegionList.build(
        [
            1,
            np.array([1.5, 2.25, 10, 20]),
            np.array([0, 0, 10, 0.5, 5, 8.0]),
            MaskRegion(5, 7, SMALL),
            MaskRegion(3, 4, np.zeros((0, 0), bool)),
        ]
    )
    want = (
        "0100050000000001000000010000c03f00001040000020410000a0410203000000000000000000000020"
        "410000003f0000a040000000410305000700040003000700010002000100040002000100010003030004"
        "000000000001000000"
    )
    assert region_binary(regions).hex() == want
    back = read_region_binary(bytes.fromhex(want))
    assert back.kinds.tolist() == regions.kinds.tolist()
    assert np.array_equal(back.masks[3].mask, SMALL) and (back.masks[3].x, back.masks[3].y) == (
        5,
        7,
    )
    # long runs are split at 255 * 255 in the binary form (uint16 runs)
    big = np.ones((300, 300), bool)
    big[0, 0] = False
    data = region_binary(RegionList.build([MaskRegion(3, 4, big)]))
    assert (
        data.hex()[:50] == "01000100000003030004002c012c010400010001fe00008e61" and len(data) == 25
    )
    assert np.array_equal(read_region_binary(data).masks[0].mask, big)


def test_truncated_binary_is_an_error() -> None:
    data = region_binary(RegionList.build([MaskRegion(3, 4, SMALL)]))
    with pytest.raises(ResultFormatError, match=r"x\.bin: truncated"):
        read_region_binary(data[:-3], ResultFormatError, "x.bin")


@given(arrays(bool, st.tuples(st.integers(0, 12), st.integers(0, 12))), st.integers(1, 7))
def test_rle_round_trip(mask: np.ndarray, stride: int) -> None:
    runs = rle_encode(mask, stride)
    assert max(runs) <= stride
    h, w = mask.shape
    assert np.array_equal(rle_decode(runs, w, h), mask)


def test_text_lines_round_trip() -> None:
    regions = RegionList.build(
        [0, np.array([0.1, 2, 3, 4]), np.array([1, 2, 3, 4, 5, 6.0]), MaskRegion(2, 3, SMALL)]
    )
    lines = region_lines(regions)
    assert lines[:2] == ["0", "0.10000000149011612,2.0,3.0,4.0"]
    back = parse_region_lines(lines)
    assert back.kinds.tolist() == regions.kinds.tolist() and back.kinds[3] == MASK
    assert np.array_equal(back.masks[3].mask, SMALL)


def test_overlaps_of_any_two_region_types_are_the_toolkits() -> None:
    ring = _ring()
    first = RegionList.build(
        [
            MaskRegion(20, 10, ring),
            MaskRegion(20, 10, ring),
            MaskRegion(20, 10, ring),
            MaskRegion(-10, -5, ring),
            1,
            MaskRegion(0, 0, np.zeros((0, 0), bool)),
            MaskRegion(5, 7, SMALL),
            np.array([3.5, 2.5, 40.2, 30.7]),
        ]
    )
    second = RegionList.build(
        [
            np.array([25.5, 12.5, 20, 20]),
            np.array([22, 8, 52, 14, 40, 41, 18, 30.0]),
            MaskRegion(24, 13, ring),
            np.array([0, 0, 15, 2, 6, 20.0]),
            MaskRegion(20, 10, ring),
            0,
            MaskRegion(5, 7, SMALL),
            MaskRegion(20, 10, ring),
        ]
    )
    want = [
        0.3738019169329074,
        0.530690537084399,
        0.3813813813813814,
        0.16578947368421051,
        0.0,
        1.0,
        1.0,
        0.19465917076598735,
    ]
    np.testing.assert_allclose(toolkit_overlaps(first, second, (64, 48)), want, rtol=0, atol=1e-12)


def test_rectangle_and_polygon_pairs_agree_with_the_span_rasteriser() -> None:
    rng = np.random.default_rng(3)
    boxes = rng.uniform(0, 50, (200, 4)).round(1)
    polys = rng.uniform(0, 60, (200, 8)).round(2)
    got = toolkit_overlaps(RegionList.build(list(boxes)), RegionList.build(list(polys)), (64, 48))
    np.testing.assert_array_equal(got, raster_overlap(boxes, polys, (64, 48), "vot"))


def test_a_mask_drawn_as_its_image_is_the_same_mask() -> None:
    m = MaskRegion(-2, 3, SMALL)
    img = m.to_image(10, 8)
    assert img.sum() == SMALL[:, 2:].sum()
    again = MaskRegion.from_image(img)
    assert (again.x, again.y) == (0, 3) and np.array_equal(again.mask, SMALL[:, 2:])


def _as_drawn(regions: RegionList) -> RegionList:
    """The same regions with every mask drawn (runs found from the arrays, not the codes)."""
    return RegionList.build([regions.item(i) for i in range(len(regions))])


def _pixels(runs: MaskRuns) -> list[set[tuple[int, int]]]:
    """Each mask's set pixels ``(row, column)`` from its runs."""
    out = []
    for k0, k1 in zip(runs.start[:-1], runs.start[1:], strict=True):
        spans = zip(runs.row[k0:k1], runs.x0[k0:k1], runs.x1[k0:k1], strict=True)
        out.append({(int(r), c) for r, s, e in spans for c in range(s, e + 1)})
    return out


@settings(max_examples=40, deadline=None)
@given(
    arrays(bool, st.tuples(st.integers(0, 7), st.integers(0, 9))),
    st.integers(-3, 5),
    st.integers(-3, 5),
)
def test_runs_from_codes_equal_runs_from_masks(mask: np.ndarray, x: int, y: int) -> None:
    """Runs, bounds and emptiness found from the codes (text: cropped as the toolkit reads it,
    a mask set only in column 0 read empty; binary: as stored, a long run split at the binary
    stride) equal those of the drawn masks, and so do the masks themselves and the overlaps."""
    one_col = np.zeros((3, 4), dtype=bool)
    one_col[1:, 0] = True
    long_run = np.ones((280, 250), dtype=bool)  # a run of more than 255 * 255 pixels: split
    regions = RegionList.build(
        [1, MaskRegion(x, y, mask), MaskRegion(2, 1, one_col), MaskRegion(0, 0, long_run), 2]
    )
    for read in (
        parse_region_lines(region_lines(regions)),
        read_region_binary(region_binary(regions)),
    ):
        assert read.coded is not None
        drawn = _as_drawn(read)
        a, b = read.mask_runs, drawn.mask_runs
        assert np.array_equal(a.bounds, b.bounds) and np.array_equal(a.empty, b.empty)
        assert _pixels(a) == _pixels(b)
        for f in read.mask_frames:
            m, n = read.masks[int(f)], drawn.masks[int(f)]
            assert (m.x, m.y) == (n.x, n.y) and np.array_equal(m.mask, n.mask)
        sub = read.subset([3, 1, 1, 0])
        assert np.array_equal(sub.mask_runs.bounds, _as_drawn(sub).mask_runs.bounds)
        assert _pixels(sub.mask_runs) == _pixels(_as_drawn(sub).mask_runs)
        gt = RegionList.build([np.array([1.0, 1.0, 5.0, 4.0])] * len(read))
        np.testing.assert_array_equal(
            toolkit_overlaps(read, gt, (400, 400)), toolkit_overlaps(drawn, gt, (400, 400))
        )
        np.testing.assert_array_equal(toolkit_overlaps(read, read, (400, 400)), np.ones(5))
