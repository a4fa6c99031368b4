"""The VOT long-term stacks' ``redetection`` transformer (tosd_track.datasets.redetection)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest

from tosd_track.datasets import Sequence, load_vot_sequence, read_image
from tosd_track.datasets.redetection import (
    Redetection,
    make_redetection_sequence,
    redetection_frames,
    toolkit_cache_name,
)
from tosd_track.datasets.vot2020_like import make_vot2020_like
from tosd_track.errors import ConfigError, DatasetError
from tosd_track.integrations.vot_workspace import write_workspace
from tosd_track.metrics.unsupervised import sequence_accuracy
from tosd_track.regions.lists import MASK, POLYGON, RECTANGLE, RegionList, parse_region_lines
from tosd_track.regions.mask_raster import toolkit_overlaps
from tosd_track.regions.masks import MaskRegion

#: the long-term stacks' settings (vot-toolkit 0.7.4, vot/stack/vot2020/longterm.yaml)
STACK = Redetection(length=200, initialization=5, padding=2, scaling=3)


def _synthetic(folder: Path, name: str, size: tuple[int, int], gt: str, seed: int = 0) -> Path:
    """A two-frame sequence in the toolkit's layout: noise PNG frames (lossless, so both sides
    decode the same pixels), ``gt`` as each frame's ground-truth line."""
    seq = folder / name
    (seq / "color").mkdir(parents=True)
    rng = np.random.default_rng(seed)
    for i in (1, 2):
        img = rng.integers(0, 256, (size[1], size[0], 3), dtype=np.uint8)
        cv2.imwrite(str(seq / "color" / f"{i:08d}.png"), img)
    (seq / "groundtruth.txt").write_text(f"{gt}\n{gt}\n")
    (seq / "sequence").write_text(
        f"channels.color=color/%08d.png\nformat=default\nfps=30\nname={name}\n"
    )
    return seq


def test_settings_are_checked() -> None:
    assert STACK == Redetection() and isinstance(STACK.scaling, float)
    for bad, match in (
        ({"scaling": 0.05}, "scaling must be a number between 0.1 and 10, got 0.05"),
        ({"scaling": 11}, "scaling must be a number between 0.1 and 10"),
        ({"scaling": "3"}, "scaling must be a number"),
        ({"padding": -1}, "padding must be a number >= 0"),
        ({"initialization": 0}, "initialization must be an integer >= 1, got 0"),
        ({"length": 2.5}, "length must be an integer >= 1"),
        ({"initialization": True}, "initialization must be an integer"),
        ({"length": 5, "initialization": 5}, r"initialization \(5\) must be less than length"),
    ):
        with pytest.raises(ConfigError, match=match):
            Redetection(**bad)  # type: ignore[arg-type]


def test_intended_sequence_shows_the_target_then_moves_it(vot_root: Path, tmp_path: Path) -> None:
    src = load_vot_sequence(vot_root / "ball1")
    seq = make_redetection_sequence(src, tmp_path / "out")
    made = redetection_frames(src)
    initial, redetect = tmp_path / "out/initial.png", tmp_path / "out/redetect.png"
    assert list(seq.frames) == [initial] * 5 + [redetect] * 195
    assert seq.size == (3840, 2160) == made.size
    # lossless: the files hold the images exactly
    assert np.array_equal(read_image(initial), made.initial)
    assert np.array_equal(read_image(redetect), made.redetect)
    frame0 = src.frame(0)
    assert np.array_equal(made.initial[:720, :1280], frame0) and not made.initial[720:].any()
    # polygon 492..539 x 417..463: centre (515.5, 440), halfsize int(47 * 3 / 2) = 70; the
    # crop's corner 445.5 rounds (half to even) to 446; pasted at 3840 - 140, 2160 - 140
    assert made.crop == (446, 370, 586, 510) and made.offset == (3700, 2020)
    np.testing.assert_array_equal(
        made.redetect[2020:, 3700:], frame0[370:510, 446:586], strict=True
    )
    assert not made.redetect[:2020].any() and not made.redetect[:, :3700].any()
    assert seq.toolkit_regions is not None and seq.polygons is not None
    assert (seq.toolkit_regions.kinds == POLYGON).all()
    np.testing.assert_array_equal(seq.boxes[:5], [[492, 417, 47, 46]] * 5)
    np.testing.assert_array_equal(seq.boxes[5:], [[3746, 2067, 47, 46]] * 195)
    assert seq.init_box == (492.0, 417.0, 47.0, 46.0)
    # the region is where the target's pixels are: the same pixels as in frame 0
    np.testing.assert_array_equal(
        made.redetect[2067:2113, 3746:3793], frame0[417:463, 492:539], strict=True
    )
    # our scorers take it: the ground truth as a run scores 1 (burn-in 1)
    run = RegionList.build([1, *(seq.toolkit_regions.item(i) for i in range(1, len(seq)))])
    assert sequence_accuracy([run], seq.toolkit_regions, seq.size, burnin=1) == pytest.approx(1)


def test_toolkit_mode_keeps_vot_toolkit_0_7_4s_bugs(vot_root: Path, tmp_path: Path) -> None:
    src = load_vot_sequence(vot_root / "ball1")
    seq = make_redetection_sequence(src, tmp_path / "tk", mode="toolkit")
    # the frame map counts the two-frame cache: five copies of the initial frame, nothing else
    assert list(seq.frames) == [tmp_path / "tk/initial.png"] * 5
    assert seq.toolkit_regions is not None
    np.testing.assert_array_equal(
        seq.toolkit_regions.params, [[492, 463, 539, 463, 539, 417, 492, 417]] * 5
    )
    one = make_redetection_sequence(
        src, tmp_path / "tk1", Redetection(initialization=1), mode="toolkit"
    )
    assert [p.name for p in one.frames] == ["initial.png", "redetect.png"]
    assert one.toolkit_regions is not None
    # moved by the paste position (3700, 2020) only: off the pasted target, which the
    # intended region covers; the two do not overlap
    np.testing.assert_array_equal(one.boxes[1], [4192, 2437, 47, 46])
    intended = make_redetection_sequence(src, tmp_path / "in1", Redetection(initialization=1))
    assert intended.toolkit_regions is not None
    ov = toolkit_overlaps(
        intended.toolkit_regions.subset([1]), one.toolkit_regions.subset([1]), one.size
    )
    assert ov.tolist() == [0.0]
    # the name the toolkit gives it (its cache and results folder), checked against its run
    assert toolkit_cache_name("ball1", STACK) == "a8a014feac36d8231f93ebf7c88410909e6b9d28"


def test_crop_outside_the_frame_and_larger_than_the_canvas(tmp_path: Path) -> None:
    # a target near the corner: the crop reaches outside the frame, which is black in it
    seq = load_vot_sequence(_synthetic(tmp_path, "corner", (64, 48), "2.25,1.5,9.5,7"))
    made = redetection_frames(seq, Redetection(scaling=2.5))
    # centre (7, 5), halfsize int(9.5 * 2.5 / 2) = 11: crop -4..18 x -6..16 at (160 - 22, 120 - 22)
    assert made.crop == (-4, -6, 18, 16) and made.offset == (138, 98)
    frame0 = seq.frame(0)
    assert not made.redetect[98:104].any() and not made.redetect[:, 138:142].any()
    np.testing.assert_array_equal(made.redetect[104:, 142:], frame0[:16, :18], strict=True)
    b = make_redetection_sequence(seq, tmp_path / "o", Redetection(scaling=2.5)).boxes[-1]
    np.testing.assert_allclose(b, [2.25 + 142, 1.5 + 104, 9.5, 7])
    # a target wider than the frame is high: the crop overhangs the canvas, pasted clipped
    seq = load_vot_sequence(_synthetic(tmp_path, "wide", (200, 60), "10,40,100,10", seed=1))
    made = redetection_frames(seq, Redetection(scaling=1))
    # centre (60, 45), halfsize 50: crop 10..110 x -5..95, its rows 40.. on the canvas's 0..
    assert made.crop == (10, -5, 110, 95) and made.offset == (100, -40)
    np.testing.assert_array_equal(made.redetect[:25, 100:], seq.frame(0)[35:, 10:110], strict=True)
    assert not made.redetect[25:].any() and not made.redetect[:, :100].any()


def test_mask_ground_truth_moves_as_a_mask(vot_root: Path, tmp_path: Path) -> None:
    make_vot2020_like(vot_root, tmp_path / "v20", sequences=["ball1"])
    src = load_vot_sequence(tmp_path / "v20/ball1")
    seq = make_redetection_sequence(src, tmp_path / "out", Redetection(length=7))
    assert seq.toolkit_regions is not None and (seq.toolkit_regions.kinds == MASK).all()
    assert seq.polygons is None
    first, moved = seq.toolkit_regions.masks[0], seq.toolkit_regions.masks[6]
    made = redetection_frames(src)
    dx, dy = made.offset[0] - made.crop[0], made.offset[1] - made.crop[1]
    assert (moved.x, moved.y) == (first.x + dx, first.y + dy)
    assert np.array_equal(moved.mask, first.mask)
    left, top, right, bottom = moved.bounds
    np.testing.assert_array_equal(seq.boxes[6], [left, top, right - left, bottom - top])


def test_bad_input_is_one_line(vot_root: Path, tmp_path: Path) -> None:
    src = load_vot_sequence(vot_root / "ball1")
    with pytest.raises(ConfigError, match="mode must be 'intended' or 'toolkit', got 'pysot'"):
        make_redetection_sequence(src, tmp_path, mode="pysot")  # type: ignore[arg-type]
    boxes = src.boxes.copy()
    boxes[0] = np.nan
    unknown = Sequence("nobody", src.frames, boxes, src.size)
    with pytest.raises(DatasetError, match=r"^sequence nobody: frame 0 has no target"):
        redetection_frames(unknown)
    assert src.toolkit_regions is not None
    regions = RegionList.build([0, *(src.toolkit_regions.item(i) for i in range(1, len(src)))])
    coded = Sequence("coded", src.frames, src.boxes, src.size, toolkit_regions=regions)
    with pytest.raises(DatasetError, match="frame 0 has no target"):
        redetection_frames(coded)
    empty = Sequence(
        "flat",
        src.frames[:1],
        np.array([[5.0, 5.0, 0.0, 9.0]]),
        src.size,
        toolkit_regions=RegionList.build([MaskRegion(3, 3, np.zeros((2, 2), bool))]),
    )
    with pytest.raises(DatasetError, match=r"frame 0's target is empty \(0 x 0 px\)"):
        redetection_frames(empty)
    tiny = Sequence("tiny", src.frames[:1], np.array([[5.0, 5.0, 1.0, 1.0]]), src.size)
    with pytest.raises(DatasetError, match="gives an empty crop or canvas"):
        redetection_frames(tiny, Redetection(scaling=1))
    for e in (DatasetError, ConfigError):
        assert issubclass(e, ValueError)


TOOLKIT_SCRIPT = """\
import json, os, sys
import numpy as np
import vot.experiment.transformer as T
from vot.dataset.common import read_sequence
from vot.workspace.storage import LocalStorage

seq_dir, out, settings = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
images = {}
write_sequence = T.write_sequence

def keep(directory, sequence):  # the generated images before the cache's JPEG compression
    channel = list(sequence.channels())[0]
    for i in range(len(sequence)):
        images[i] = np.asarray(sequence.frame(i).channel(channel))
    return write_sequence(directory, sequence)

T.write_sequence = keep
transformer = T.Redetection(cache=LocalStorage(os.path.join(out, "cache")), **settings)
(made,) = transformer(read_sequence(seq_dir))
for i, image in images.items():
    np.save(os.path.join(out, "image%d.npy" % i), image)
json.dump({
    "name": made.name,
    "frames": [int(os.path.basename(made.frame(i).filename())[:8]) - 1 for i in range(len(made))],
    "groundtruth": [str(made.frame(i).groundtruth()) for i in range(len(made))],
}, open(os.path.join(out, "made.json"), "w"))
"""


@pytest.mark.slow
def test_toolkits_redetection_transformer_pixel_for_pixel(
    vot_root: Path, tmp_path: Path, vot_toolkit: Path
) -> None:
    """vot-toolkit 0.7.4's own ``Redetection`` (run in its environment, with a local cache) on
    ball1 (polygons), its VOT2020-like copy (masks) and two synthetic rectangles: its in-memory
    images (it writes them as JPEG) equal ours pixel for pixel, and its frames and regions are
    our ``mode="toolkit"`` sequence's (about 15 s)."""
    data = tmp_path / "data"
    data.mkdir()
    (data / "ball1").symlink_to(vot_root / "ball1")
    (data / "list.txt").write_text("ball1\n")
    write_workspace(data, tmp_path / "ws")
    make_vot2020_like(vot_root, tmp_path / "v20", sequences=["ball1"])
    cases = [
        (tmp_path / "ws/sequences/ball1", STACK),
        (tmp_path / "ws/sequences/ball1", Redetection(initialization=1, scaling=1)),
        (tmp_path / "v20/ball1", STACK),
        (_synthetic(tmp_path, "corner", (64, 48), "2.25,1.5,9.5,7"), Redetection(scaling=2.5)),
        (_synthetic(tmp_path, "wide", (200, 60), "10,40,100,10", 1), Redetection(scaling=1)),
    ]
    script = tmp_path / "toolkit_redetection.py"
    script.write_text(TOOLKIT_SCRIPT)
    python = vot_toolkit.with_name("python")
    for k, (seq_dir, settings) in enumerate(cases):
        out = tmp_path / f"toolkit{k}"
        out.mkdir()
        dumped = {
            "length": settings.length,
            "initialization": settings.initialization,
            "padding": settings.padding,
            "scaling": settings.scaling,
        }
        run = subprocess.run(
            [str(python), str(script), str(seq_dir), str(out), json.dumps(dumped)],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert run.returncode == 0, run.stderr
        theirs = json.loads((out / "made.json").read_text())
        src = load_vot_sequence(seq_dir)
        made = redetection_frames(src, settings)
        for i, ours in enumerate((made.initial, made.redetect)):  # theirs is RGB
            assert np.array_equal(np.load(out / f"image{i}.npy"), ours[..., ::-1]), (k, i)
        seq = make_redetection_sequence(src, tmp_path / f"ours{k}", settings, mode="toolkit")
        names = ["initial.png", "redetect.png"]
        assert [names[i] for i in theirs["frames"]] == [p.name for p in seq.frames], k
        assert theirs["name"] == toolkit_cache_name(src.name, settings)
        gt = parse_region_lines(theirs["groundtruth"])
        assert seq.toolkit_regions is not None
        ours_gt = seq.toolkit_regions
        assert gt.kinds.tolist() == ours_gt.kinds.tolist(), k
        shapes = np.isin(gt.kinds, (RECTANGLE, POLYGON))
        np.testing.assert_array_equal(  # float32, as the toolkit holds them
            gt.params[shapes].astype(np.float32), ours_gt.params[shapes].astype(np.float32)
        )
        for i, m in gt.masks.items():
            o = ours_gt.masks[i]
            assert (m.x, m.y) == (o.x, o.y) and np.array_equal(m.mask, o.mask), (k, i)
    # the bugs, as the toolkit ran them: the stack's settings give five initial frames
    assert json.loads((tmp_path / "toolkit0/made.json").read_text())["frames"] == [0] * 5
    one = json.loads((tmp_path / "toolkit1/made.json").read_text())
    assert one["frames"] == [0, 1]
    # scaling 1: halfsize 23, crop 492..538 (492.5 and 538.5 round to even), pasted at 1234, 674:
    # the region moved by the paste position only (not by 1234 - 492, 674 - 417)
    assert one["groundtruth"][1] == "1726.0,1137.0,1773.0,1137.0,1773.0,1091.0,1726.0,1091.0"
