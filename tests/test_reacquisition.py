"""Re-acquisition of a lost target by the full-frame search (tracking/redetect.py), and the
lost-flag benchmark script (scripts/bench_lost_flag.py), on generated videos."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from tosd_track.regions.overlap import box_iou
from tosd_track.tracker.config import load_config
from tosd_track.tracker.geometry import WorkingGeometry
from tosd_track.tracker.redetect import tile_centres
from tosd_track.tracker.tosd_tracker import Tracker

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"
SIZE = (320, 240)  # frame (W, H)
R = 16  # the target's radius: a 32 x 32 box


def _background(rng: np.random.Generator) -> np.ndarray:
    """A cluttered static scene: noise under 60 random rectangles in dull colours."""
    w, h = SIZE
    img = rng.integers(60, 120, (h, w, 3), dtype=np.uint8)
    for _ in range(60):
        x, y = int(rng.integers(0, w)), int(rng.integers(0, h))
        colour = tuple(int(c) for c in rng.integers(40, 160, 3))
        cv2.rectangle(
            img, (x, y), (x + int(rng.integers(8, 40)), y + int(rng.integers(8, 40))), colour, -1
        )
    return img


def _draw_target(img: np.ndarray, cx: int, cy: int) -> None:
    """A distinctive textured object: a red disc with a yellow checker and a white ring."""
    cv2.circle(img, (cx, cy), R, (30, 30, 230), -1)
    for i in range(-R, R, 8):
        for j in range(-R, R, 8):
            if (i // 8 + j // 8) % 2 == 0 and i * i + j * j < (R - 4) ** 2:
                cv2.rectangle(img, (cx + i, cy + j), (cx + i + 5, cy + j + 5), (0, 230, 240), -1)
    cv2.circle(img, (cx, cy), R, (255, 255, 255), 2)


def _video(
    path: list[tuple[int, int] | None], seed: int = 3
) -> tuple[list[np.ndarray], np.ndarray]:
    """Frames of the target at ``path``'s centres (None: absent) and the truth (NaN: absent)."""
    rng = np.random.default_rng(seed)
    bg = _background(rng)
    frames, truth = [], []
    for centre in path:
        img = cv2.add(bg, rng.integers(0, 12, bg.shape, dtype=np.uint8))
        if centre is None:
            truth.append((np.nan,) * 4)
        else:
            _draw_target(img, *centre)
            truth.append((centre[0] - R, centre[1] - R, 2 * R, 2 * R))
        frames.append(img)
    return frames, np.array(truth, float)


def _leave_and_return(back: tuple[int, int]) -> list[tuple[int, int] | None]:
    """20 frames moving right from (60, 80), 30 frames absent, 30 frames near ``back``."""
    there = [(60 + 2 * i, 80 + (i % 3)) for i in range(20)]
    return [*there, *([None] * 30), *[(back[0] + (i % 4), back[1]) for i in range(30)]]


def _reacquiring_tracker() -> Tracker:
    """The default configuration, with re-acquisition on if the default leaves it off."""
    cfg = load_config("fusion")
    if cfg.redetect_after <= 0:
        cfg = dataclasses.replace(cfg, redetect_after=5, redetect_tiles=1)
    return Tracker(cfg)


@pytest.mark.parametrize("back", [(240, 170), (R + 1, 240 - R - 2)], ids=["elsewhere", "border"])
def test_lost_while_absent_and_reacquired_on_return(back: tuple[int, int]) -> None:
    frames, truth = _video(_leave_and_return(back))
    t = _reacquiring_tracker()
    t.init(frames[0], tuple(truth[0]))
    res = [t.update(f) for f in frames[1:]]
    lost = np.array([r.lost for r in res])
    iou = np.nan_to_num(box_iou(np.array([r.box for r in res]), truth[1:]))
    # tracked while visible, lost while absent (a few frames' grace while the score falls)
    assert iou[:18].min() > 0.5, iou[:18]
    assert lost[24:49].all(), lost[19:49]
    # back on frame 50: found again within 10 frames, and kept
    found = np.flatnonzero(~lost[49:] & (iou[49:] > 0.5))
    assert len(found) and found[0] < 10, (lost[49:], iou[49:])
    assert (iou[49 + found[0] :] > 0.5).mean() > 0.9


def test_tiles_cover_the_frame_to_its_border() -> None:
    """Every frame pixel lies in a tile (the tiles overlap by one target); tiles stay centred
    within the frame; their number is what a 5-target gate needs."""
    shape = (240, 320, 3)
    for box in [(10.0, 20.0, 32.0, 32.0), (0.0, 0.0, 15.0, 40.0), (100.0, 50.0, 120.0, 90.0)]:
        geo = WorkingGeometry.from_box(shape, box, 40)
        for scale in (0.5, 1.0, 2.0):
            centres = tile_centres(geo, scale, 5.0)
            fe = geo.f / scale
            pad = 4.0 * np.sqrt(geo.tw * geo.th)
            half = ((geo.tw + pad) / fe / 2, (geo.th + pad) / fe / 2)
            covered = np.zeros(shape[:2], bool)
            for cx, cy in centres:
                assert 0 <= cx <= shape[1] and 0 <= cy <= shape[0]
                x0, y0 = max(int(np.floor(cx - half[0])), 0), max(int(np.floor(cy - half[1])), 0)
                covered[y0 : int(np.ceil(cy + half[1])), x0 : int(np.ceil(cx + half[0]))] = True
            assert covered.all(), (box, scale)


def test_bench_lost_flag(tmp_path: Path) -> None:
    """The script's table on a generated OTB sequence whose target jumps across the frame on
    frame 25 (a cut): the frames flagged lost and those with IoU 0, and their precision and
    recall (timing columns vary, never pinned): the 10 frames between the cut and the
    full-frame search's re-acquisition are all flagged lost, and no other."""
    frames, truth = _video([(70 + i, 90) for i in range(25)] + [(250, 180)] * 35, seed=5)
    seq = tmp_path / "otb" / "Cut"
    (seq / "img").mkdir(parents=True)
    for i, f in enumerate(frames):
        cv2.imwrite(str(seq / "img" / f"{i + 1:04d}.png"), f)
    text = "\n".join(",".join(f"{v:g}" for v in b) for b in truth)
    (seq / "groundtruth_rect.txt").write_text(text + "\n")
    cmd = [sys.executable, str(SCRIPTS / "bench_lost_flag.py"), str(tmp_path / "otb")]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    row = next(line for line in out.stdout.splitlines() if line.startswith("| Cut |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[:6] == ["Cut", "59", "10", "10", "1.000", "1.000"], cells
