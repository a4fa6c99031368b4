from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest

from tosd_track.datasets import Sequence, load_otb
from tosd_track.evaluation.runner import (
    SRE_PERTURBATIONS,
    prefetch_frames,
    run_ope,
    run_supervised,
    sre_init_boxes,
)
from tosd_track.metrics.vot import FAILURE, INIT, REGION, UNKNOWN
from tosd_track.tracker.tosd_tracker import Tracker, TrackResult

from .conftest import write_images


class _Scripted:
    """Returns the ground truth except on given frames, where it jumps away."""

    def __init__(self, gt: np.ndarray, bad: set[int]) -> None:
        self.gt, self.bad, self.i = gt, bad, 0

    def init(self, frame: np.ndarray, box: tuple[float, float, float, float]) -> None:
        self.i = int(np.flatnonzero((self.gt == box).all(axis=1))[0])

    def update(self, frame: np.ndarray) -> TrackResult:
        self.i += 1
        b = self.gt[self.i] + (np.array([500, 500, 0, 0]) if self.i in self.bad else 0)
        return TrackResult(tuple(b), 1.0, False, tuple(b))


def _seq(tmp_path: Path, n: int = 20) -> Sequence:
    write_images(tmp_path, range(1, n + 1), digits=8)
    gt = np.array([[10 + i, 5, 8, 8] for i in range(n)], float)
    return Sequence("s", tuple(sorted(tmp_path.glob("*.jpg"))), gt, (32, 24))


def test_supervised_protocol(tmp_path: Path) -> None:
    # seconds the tracker spends on every init and update: long beside a busy machine's
    # scheduling delays, which the skipped frames' times must stay under
    pause = 0.1

    class Slow(_Scripted):
        def init(self, frame: np.ndarray, box: tuple[float, float, float, float]) -> None:
            time.sleep(pause)
            super().init(frame, box)

        def update(self, frame: np.ndarray) -> TrackResult:
            time.sleep(pause)
            return super().update(frame)

    seq = _seq(tmp_path)
    traj, times = run_supervised(Slow(seq.boxes, {4}), seq)
    expected = [INIT, REGION, REGION, REGION, FAILURE, UNKNOWN, UNKNOWN, UNKNOWN, UNKNOWN, INIT]
    assert traj.codes[:10].tolist() == expected
    assert (traj.codes[10:] == REGION).all()
    tracked = traj.codes == REGION
    np.testing.assert_array_equal(traj.regions[tracked], seq.boxes[tracked])
    assert np.isnan(traj.regions[~tracked]).all()
    # each frame's time is the tracker's time on that frame: the pause where it ran, and
    # (much) less on the frames skipped after the failure, where it was not called
    ran = traj.codes != UNKNOWN
    assert len(times) == 20 and (times[ran] >= pause).all()
    assert (times[~ran] < pause).all()


def test_ope_run_on_real_sequence(otb_root: Path) -> None:
    seq = next(s for s in load_otb(otb_root) if s.name == "Crossing")
    boxes, times = run_ope(Tracker("fusion"), seq)
    assert boxes.shape == (len(seq), 4) and np.isfinite(boxes).all()
    assert (boxes[0] == seq.boxes[0]).all() and len(times) == len(seq)


def test_sre_boxes_follow_otb() -> None:
    boxes = np.array(sre_init_boxes((10.0, 20.0, 40.0, 20.0)))
    assert len(boxes) == len(SRE_PERTURBATIONS) == 12
    centres = boxes[:, :2] + boxes[:, 2:] / 2
    # 8 shifts by 10% of the size (4 px in x, 2 px in y), size kept; then 4 scalings, centre kept
    shifts = centres[:8] - (30.0, 30.0)
    assert set(map(tuple, np.round(shifts, 9))) == {
        (dx, dy) for dx in (-4.0, 0.0, 4.0) for dy in (-2.0, 0.0, 2.0) if (dx, dy) != (0.0, 0.0)
    }
    assert np.allclose(boxes[:8, 2:], (40, 20))
    assert np.allclose(centres[8:], (30, 30))
    assert np.allclose(boxes[8:, 2] / 40, (0.8, 0.9, 1.1, 1.2))


def test_ope_from_a_given_first_box(tmp_path: Path) -> None:
    seq = _seq(tmp_path)
    start = tuple(seq.boxes[0] + (1, 0, 0, 0))
    gt = seq.boxes.copy()
    gt[0] = start
    boxes, _ = run_ope(_Scripted(gt, set()), seq, start)
    assert tuple(boxes[0]) == start and (boxes[1:] == seq.boxes[1:]).all()


def test_prefetch_stops_its_thread_when_closed_early(tmp_path: Path) -> None:
    # a decode thread left inside OpenCV at interpreter exit aborts the process (Ctrl-C, SIGABRT)
    seq = _seq(tmp_path, 40)
    before = set(threading.enumerate())
    frames = prefetch_frames(seq, depth=2)
    first = next(frames)
    assert first.shape[:2] == (24, 32)
    assert len(set(threading.enumerate()) - before) == 1
    frames.close()
    assert set(threading.enumerate()) - before == set()


def test_prefetch_reraises_a_decoding_error_at_its_frame(tmp_path: Path) -> None:
    seq = _seq(tmp_path, 6)
    seq.frames[3].write_bytes(b"not an image")
    got = []
    with pytest.raises(ValueError, match=seq.frames[3].name):
        for f in prefetch_frames(seq, depth=1):
            got.append(f)
    assert len(got) == 3
    assert [t for t in threading.enumerate() if t.name.startswith("decode")] == []
