"""VOT's unsupervised experiment (VOT2020-2022 stacks): ``average_accuracy`` as the toolkit.

The pinned figures were produced by vot-toolkit 0.7.4 (attributee 0.1.9, its own venv) on a
workspace over the VOT2020-like copy of ``../shared/data/vot`` (bag, ball1, book) holding the
files :func:`write_unsupervised` writes, with a stack ``unsupervised: type: unsupervised,
repetitions: 1, analyses: [average_accuracy, burnin: 1]``; ``vot analysis --format json``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tosd_track.commands.score import score_stack
from tosd_track.datasets.vot import load_vot
from tosd_track.datasets.vot2020_like import make_vot2020_like
from tosd_track.metrics.unsupervised import kept_frames
from tosd_track.regions.lists import RegionList, region_binary
from tosd_track.regions.masks import MaskRegion

from .conftest import shared_path


def write_unsupervised(data: Path, results: Path, seed: int = 11) -> None:
    """Seeded runs of two made-up trackers, ``<seq>_001.bin``: the ground-truth masks moved by
    jitter and a drift from a random frame on (``masks``), or their boxes (``boxes``); now and
    then an unknown frame, a re-initialisation code or a failure code."""
    rng = np.random.default_rng(seed)
    for seq in load_vot(data):
        gt = seq.toolkit_regions
        assert gt is not None
        drift_at = int(rng.integers(5, 2 * len(seq)))
        masks: list[int | np.ndarray | MaskRegion] = [1]
        boxes: list[int | np.ndarray | MaskRegion] = [1]
        dx = 0.0
        for f in range(1, len(seq)):
            m = gt.masks[f]
            dx += rng.uniform(1, 5) if f >= drift_at else 0.0
            jx, jy = rng.normal(0, 2, 2)
            u = rng.uniform()
            if u < 0.05:
                code = 0 if u < 0.03 else 1 if u < 0.04 else 2
                masks.append(code)
                boxes.append(code)
                continue
            masks.append(MaskRegion(int(m.x + dx + jx), int(m.y + jy), m.mask))
            h, w = m.mask.shape
            boxes.append(np.array([m.x + dx / 2 + jx, m.y + jy, w, h * rng.uniform(0.8, 1.2)]))
        for name, items in (("masks", masks), ("boxes", boxes)):
            folder = results / name / "unsupervised" / seq.name
            folder.mkdir(parents=True, exist_ok=True)
            (folder / f"{seq.name}_001.bin").write_bytes(region_binary(RegionList.build(items)))


@pytest.fixture(scope="module")
def vot2020_like(tmp_path_factory: pytest.TempPathFactory) -> Path:
    dst = tmp_path_factory.mktemp("v20") / "data"
    make_vot2020_like(shared_path("vot"), dst, sequences=["bag", "ball1", "book"])
    return dst


# vot-toolkit 0.7.4's average_accuracy on the files write_unsupervised makes
TOOLKIT = {"masks": 0.2762241811177272, "boxes": 0.24487153556694735}


def test_average_accuracy_is_the_toolkits(vot2020_like: Path, tmp_path: Path) -> None:
    write_unsupervised(vot2020_like, tmp_path)
    report = score_stack("vot2020/shortterm", tmp_path, vot2020_like)
    for tracker, want in TOOLKIT.items():
        got = report["trackers"][tracker]["unsupervised"]["accuracy"]
        assert abs(got - want) < 1e-9, tracker


def test_kept_frames_follow_the_toolkits_order_of_tests() -> None:
    box = np.array([1.0, 1, 5, 5])
    gt = RegionList.build([box, 0, box, box, box, box])  # frame 1: unknown ground truth
    traj = RegionList.build([1, 1, box, 0, 2, box])
    # burn-in 2 from frame 0 drops 0 and 1; the init on frame 1 is not seen (unknown truth);
    # frame 3 (reported unknown) and 4 (a failure) drop out
    assert kept_frames(traj, gt, 2).tolist() == [False, False, True, False, False, True]
    assert kept_frames(traj, gt, 0).tolist() == [True, False, True, False, False, True]
