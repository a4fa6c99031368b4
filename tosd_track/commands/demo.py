"""``tosd-track demo``: a sequence made from scikit-image's bundled sample images, tracked.

A cat's face (``skimage.data.chelsea``) moves over a photograph (``skimage.data.coffee``) on a
smooth path, grows by half, and is hidden behind a grey bar for a few frames; the tracker runs
on it and the annotated video is written. No data of the user's is needed and nothing is
downloaded.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from ..evaluation.runner import OnePassSchedule, run_frames
from ..metrics.ope import score_sequence
from ..tracker.tosd_tracker import Tracker
from .annotate import VideoWriter, draw_result

__all__ = ["DemoOutput", "demo", "demo_sequence"]


def demo_sequence(
    n_frames: int = 150, size: tuple[int, int] = (480, 320)
) -> tuple[list[NDArray[np.uint8]], NDArray[np.float64]]:
    """Frames (BGR) and ground-truth boxes of the demo scene."""
    from skimage import data

    w, h = size
    bg = cv2.resize(
        cv2.cvtColor(data.coffee(), cv2.COLOR_RGB2BGR), (w, h), interpolation=cv2.INTER_AREA
    )
    cat = cv2.cvtColor(data.chelsea(), cv2.COLOR_RGB2BGR)[40:260, 100:320]  # the cat's face
    frames, boxes = [], []
    for i in range(n_frames):
        t = i / max(n_frames - 1, 1)
        scale = 1.0 + 0.5 * t
        ow, oh = int(round(56 * scale)), int(round(56 * scale))
        cx = w * (0.2 + 0.6 * t)
        cy = h * (0.5 + 0.25 * np.sin(2 * np.pi * t))
        x0, y0 = int(round(cx - ow / 2)), int(round(cy - oh / 2))
        img = bg.copy()
        obj = cv2.resize(cat, (ow, oh), interpolation=cv2.INTER_AREA)
        xa, ya = max(x0, 0), max(y0, 0)
        xb, yb = min(x0 + ow, w), min(y0 + oh, h)
        img[ya:yb, xa:xb] = obj[ya - y0 : yb - y0, xa - x0 : xb - x0]
        if 0.45 <= t <= 0.52:  # an occluder passes in front
            img[:, int(cx - 40) : int(cx + 40)] = (128, 128, 128)
        frames.append(img)
        boxes.append((x0, y0, ow, oh))
    return frames, np.array(boxes, dtype=np.float64)


@dataclass(frozen=True)
class DemoOutput:
    video: Path
    frames: int
    success_auc: float
    lost_frames: int


def demo(out: str | Path = "out/demo", config: str = "fusion") -> DemoOutput:
    """Track the demo scene; write ``<out>/demo.mp4``; return the video path and the score."""
    frames, gt = demo_sequence()
    tracker = Tracker(config)
    writer = VideoWriter(Path(out) / "demo.mp4", 30.0)
    boxes, lost = [], 0
    try:
        x, y, w, h = (float(v) for v in gt[0])
        first = (x, y, w, h)
        for step in run_frames(tracker, frames, OnePassSchedule(first)):
            res = step.result
            boxes.append(first if res is None else res.box)
            lost += bool(res is not None and res.lost)
            writer.write(draw_result(step.frame, res, step.index, first))
    finally:
        writer.close()
    score = score_sequence(np.array(boxes), gt)
    return DemoOutput(writer.path, len(frames), score.sr, lost)
