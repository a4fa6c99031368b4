"""The TraX server's regions (a mask in gives its bounding box; the tracker's mask, else its box,
goes out) and ``vot-workspace --stack``."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tosd_track.errors import BoxError, ConfigError
from tosd_track.integrations.trax import mask_box, result_mask
from tosd_track.integrations.vot_workspace import STACKS, write_workspace
from tosd_track.tracker.tosd_tracker import TrackResult


def test_mask_box_is_the_toolkits_rectangle_of_the_mask() -> None:
    m = np.zeros((6, 8), dtype=np.uint8)
    m[2:5, 3:7] = 1  # columns 3..6, rows 2..4
    m[3, 3] = 0  # holes do not matter
    # vot-toolkit 0.7.4 Mask.convert(RECTANGLE): (left, top, right - left, bottom - top)
    assert mask_box(m) == (3.0, 2.0, 3.0, 2.0)
    assert mask_box(m, (10, 20)) == (13.0, 22.0, 3.0, 2.0)
    with pytest.raises(BoxError, match="no pixel"):
        mask_box(np.zeros((3, 3), dtype=np.uint8))


def test_result_mask_is_the_trackers_mask_cut_to_the_frame_and_its_pixels() -> None:
    crop = np.zeros((4, 5), dtype=bool)
    crop[1:3, 2:4] = True
    res = TrackResult((8.0, 6.0, 5.0, 4.0), 0.9, False, (8.0, 6.0, 5.0, 4.0), crop, (8, 6))
    got = result_mask(res, (20, 20))
    assert got is not None
    m, off = got
    assert off == (10, 7) and m.dtype == np.uint8 and m.tolist() == [[1, 1], [1, 1]]
    assert mask_box(m, off) == (10.0, 7.0, 1.0, 1.0)
    half = TrackResult((17.0, 6.0, 5.0, 4.0), 0.9, False, (17.0, 6.0, 5.0, 4.0), crop, (17, 6))
    got = result_mask(half, (20, 20))  # the crop runs past the frame's right edge
    assert got is not None and got[1] == (19, 7) and got[0].tolist() == [[1], [1]]
    # no mask pixel in the frame, a lost target, an empty mask: no mask (the box is sent)
    edge = TrackResult((18.0, 6.0, 5.0, 4.0), 0.9, False, (18.0, 6.0, 5.0, 4.0), crop, (18, 6))
    assert result_mask(edge, (20, 20)) is None
    assert (
        result_mask(TrackResult((1.0, 2.0, 3.0, 4.0), 0.1, True, (1.0, 2.0, 3.0, 4.0)), (9, 9))
        is None
    )
    empty = TrackResult((1.0, 2.0, 3.0, 4.0), 0.1, False, (1.0, 2.0, 3.0, 4.0), crop & False)
    assert result_mask(empty, (20, 20)) is None


def test_trax_mask_regions_round_trip() -> None:
    trax = pytest.importorskip("trax")
    from tosd_track.integrations.trax import _box, _region

    m = np.zeros((5, 7), dtype=np.uint8)
    m[1:4, 2:6] = 1
    region = trax.Mask.create(m, x=30, y=40)
    assert _box(region) == (32.0, 41.0, 3.0, 2.0)
    crop = m.astype(bool)
    res = TrackResult((30.0, 40.0, 7.0, 5.0), 0.5, False, (30.0, 40.0, 7.0, 5.0), crop, (30, 40))
    out = _region(trax, res, (100, 100), as_mask=True)
    assert out.type == trax.Region.MASK and out.offset() == (32, 41)
    assert out.array().tolist() == [[1] * 4] * 3
    assert _region(trax, res, (100, 100), as_mask=False).type == trax.Region.RECTANGLE
    lost = TrackResult((30.5, 0.0, 5.0, 5.25), 0.1, True, (30.5, 0.0, 5.0, 5.25))
    rect = _region(trax, lost, (100, 100), as_mask=True)  # no mask: the box, as a rectangle
    assert rect.type == trax.Region.RECTANGLE and rect.bounds() == (30.5, 0.0, 5.0, 5.25)


def _vot2020_copy(vot_root: Path, tmp_path: Path) -> Path:
    from tosd_track.datasets.vot2020_like import make_vot2020_like

    data = tmp_path / "data"
    make_vot2020_like(vot_root, data, sequences=["ball1"])
    return data


def test_workspace_names_the_toolkits_stack(vot_root: Path, tmp_path: Path) -> None:
    data = _vot2020_copy(vot_root, tmp_path)
    ws = tmp_path / "ws"
    write_workspace(data, ws, stack="vot2020/shortterm")
    assert "stack: vot2020/shortterm\n" in (ws / "config.yaml").read_text()
    assert not (ws / "stack.yaml").exists()
    anchors = ws / "sequences/ball1/anchor.value"
    assert anchors.read_text() == (data / "ball1/anchor.value").read_text()
    assert (ws / "sequences/ball1/groundtruth.txt").read_text().startswith("m")
    # --force to another stack: the old entries go, the new ones come
    write_workspace(data, ws, stack="vot2018/shortterm", force=True)
    assert "stack: stack.yaml\n" in (ws / "config.yaml").read_text()
    assert (ws / "stack.yaml").is_file() and anchors.is_file()
    write_workspace(data, ws, stack="vot2022/longterm", force=True)
    assert not (ws / "stack.yaml").exists()
    assert {"vot2018/shortterm", "vot2020/shortterm", "vot2022/shorttermbox"} <= set(STACKS)


def test_unknown_stack_is_one_line_and_exit_2(vot_root: Path, tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="unknown stack 'vot2019/rgbd'"):
        write_workspace(vot_root, tmp_path / "ws", stack="vot2019/rgbd")
    assert not (tmp_path / "ws").exists()
    ws = tmp_path / "ws"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "tosd_track.commands.cli",
            "vot-workspace",
            str(vot_root),
            str(ws),
            "--stack",
            "nope",
        ],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1
    assert "unknown stack 'nope'" in done.stderr and not (tmp_path / "ws").exists()
