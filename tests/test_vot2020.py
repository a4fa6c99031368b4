"""VOT2020-style sequences: per-frame ``.value`` files (anchors) and mask ground truth."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tosd_track.datasets.vot import load_vot_sequence
from tosd_track.datasets.vot2020_like import anchor_values, make_vot2020_like
from tosd_track.errors import DatasetError, OutputError
from tosd_track.regions.lists import MASK, POLYGON, SPECIAL
from tosd_track.regions.mask_raster import toolkit_overlaps
from tosd_track.regions.masks import MaskRegion, mask_text

from .conftest import write_images


def _mask_sequence(root: Path, lines: list[str], n: int | None = None) -> Path:
    seq = root / "s"
    write_images(seq / "color", range(1, (n or len(lines)) + 1), digits=8, size=(40, 30))
    (seq / "groundtruth.txt").write_text("".join(f"{ln}\n" for ln in lines))
    return seq


def test_mask_ground_truth_and_values_are_read(tmp_path: Path) -> None:
    m = MaskRegion(5, 6, np.array([[0, 1, 1], [1, 1, 0]], bool))
    seq = _mask_sequence(tmp_path, [mask_text(m), "0", "m0,0,0,0,0"])
    (seq / "anchor.value").write_text("1\n0\n-1\n")
    s = load_vot_sequence(seq)
    assert s.toolkit_regions is not None
    assert s.toolkit_regions.kinds.tolist() == [MASK, SPECIAL, MASK]
    assert np.array_equal(s.toolkit_regions.masks[0].mask, m.mask)
    # the toolkit's rectangle of a mask: w = right - left (no + 1); unknown and empty: NaN
    np.testing.assert_array_equal(s.boxes[0], [5, 6, 2, 1])
    assert np.isnan(s.boxes[1:]).all() and s.polygons is None
    assert s.values["anchor"].tolist() == [1.0, 0.0, -1.0]
    assert s.init_box == (5.0, 6.0, 2.0, 1.0)


def test_a_value_file_of_the_wrong_length_is_named(tmp_path: Path) -> None:
    seq = _mask_sequence(tmp_path, ["m1,1,2,2,0,4"] * 3)
    (seq / "anchor.value").write_text("1\n0\n")
    with pytest.raises(
        DatasetError, match=r"anchor\.value: 2 values but the sequence has 3 frames"
    ):
        load_vot_sequence(seq)
    (seq / "anchor.value").write_text("1\nx\n0\n")
    with pytest.raises(DatasetError, match=r"anchor\.value:2: expected a number, got 'x'"):
        load_vot_sequence(seq)


def test_bad_masks_in_ground_truth_are_named(tmp_path: Path) -> None:
    seq = _mask_sequence(tmp_path, ["m1,1,2,2,0,4", "m1,1,2,2,0,9"])
    with pytest.raises(DatasetError, match=r"groundtruth\.txt:2: malformed mask run-length code"):
        load_vot_sequence(seq)
    (seq / "groundtruth.txt").write_text("m1,1,2,2,0,4\nm38,1,4,2,0,8\n")
    with pytest.raises(DatasetError, match=r"groundtruth\.txt:2: mask pixels 38\.\.41 .* outside"):
        load_vot_sequence(seq)


def test_real_polygon_sequence_keeps_its_toolkit_regions(vot_root: Path) -> None:
    s = load_vot_sequence(vot_root / "book")
    assert s.toolkit_regions is not None and len(s.toolkit_regions) == 175
    assert (s.toolkit_regions.kinds == POLYGON).all() and s.values == {}


def test_anchors_every_n_frames_run_toward_the_longer_side() -> None:
    a = anchor_values(196)
    assert np.flatnonzero(a).tolist() == [0, 50, 100, 150]
    assert a[[0, 50, 100, 150]].tolist() == [1, 1, -1, -1]
    assert anchor_values(7, 3).tolist() == [1, 0, 0, 1, 0, 0, -1]


def test_vot2020_like_copy_of_the_real_sequences(vot_root: Path, tmp_path: Path) -> None:
    dst = tmp_path / "v20"
    assert make_vot2020_like(vot_root, dst, sequences=["ball1", "book"]) == ["ball1", "book"]
    assert (dst / "list.txt").read_text() == "ball1\nbook\n"
    assert (dst / "book/color/00000001.jpg").is_symlink() and (dst / "book/occlusion.tag").is_file()
    for name in ("ball1", "book"):
        src, copy = load_vot_sequence(vot_root / name), load_vot_sequence(dst / name)
        assert copy.toolkit_regions is not None and src.toolkit_regions is not None
        assert (copy.toolkit_regions.kinds == MASK).all() and len(copy) == len(src)
        assert np.array_equal(copy.values["anchor"], anchor_values(len(src)))
        # every mask is its polygon's pixels: overlap 1 as the toolkit counts it (vot-toolkit
        # 0.7.4's calculate_overlaps gave 1.0 on every frame of bag, ball1 and book too)
        ov = toolkit_overlaps(src.toolkit_regions, copy.toolkit_regions, src.size)
        assert (ov == 1.0).all()


def test_vot2020_like_copy_never_lands_in_the_source(vot_root: Path, tmp_path: Path) -> None:
    with pytest.raises(OutputError, match="inside the source dataset"):
        make_vot2020_like(vot_root, vot_root / "copy")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("")
    with pytest.raises(OutputError, match="not an empty folder"):
        make_vot2020_like(vot_root, tmp_path / "full")


def test_make_vot2020_like_script(vot_root: Path, tmp_path: Path) -> None:
    script = Path(__file__).resolve().parents[1] / "scripts/make_vot2020_like.py"
    cmd = [sys.executable, str(script), str(vot_root), str(tmp_path / "v"), "--sequences", "ball1"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    # 105 frames: anchors at 0 and 50 forward, 100 backward; the first mask's pixels
    assert "| ball1 | 105 | 2 | 1 | 2256 |" in out.stdout
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert again.returncode == 2 and "not an empty folder" in again.stderr
