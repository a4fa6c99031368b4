"""How far the tracker's lost flag can be trusted, and what a frame costs, on an OTB folder.

    python scripts/bench_lost_flag.py ../shared/data/otb --trackers tosd:fusion --sequences Dog Car4

Runs every tracker (made by the registry) one pass over every sequence through the library's
one tracker loop (:func:`tosd_track.evaluation.runner.run_frames`, one thread) and compares the lost flag of
each frame (``result.lost``; a tracker without one never reports lost) with the truth:

* precision: frames flagged lost where the box's IoU with the truth is 0, over frames flagged lost;
* recall: frames with IoU 0 that are flagged lost, over frames with IoU 0.

Frames with an unknown truth are left out. Overall figures pool the frames of all sequences
(``-`` where a denominator is 0). The cost columns are the median and the largest time of an
update (milliseconds; the first frame, the initialisation, is left out) and their ratio.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tosd_track.datasets import Sequence, load_otb, select_sequences
from tosd_track.evaluation.runner import OnePassSchedule, run_frames
from tosd_track.execution.threads import single_thread
from tosd_track.regions.overlap import box_iou
from tosd_track.registry import make_tracker


@dataclass(frozen=True)
class LostRun:
    """One tracker on one sequence: per update frame, the lost flag, the IoU and the seconds."""

    lost: NDArray[np.bool_]
    iou: NDArray[np.float64]
    seconds: NDArray[np.float64]


def run_lost(tracker_name: str, seq: Sequence) -> LostRun:
    """One pass of the registry's ``tracker_name`` over ``seq``, frames with a known truth only."""
    tracker = make_tracker(tracker_name)
    assert seq.init_box is not None
    lost, iou, secs = [], [], []
    # decoded between the timed calls, as the benchmark runs do (a decoding thread's wait
    # for the interpreter's lock would count in the cost columns)
    for step in run_frames(tracker, seq.iter_frames(), OnePassSchedule(seq.init_box)):
        gt = seq.boxes[step.index]
        if step.result is None or not (np.isfinite(gt).all() and gt[2] > 0 and gt[3] > 0):
            continue
        box = np.asarray(step.result.box, dtype=np.float64)
        lost.append(bool(getattr(step.result, "lost", False)))
        iou.append(float(box_iou(box[None], gt[None])[0]))
        secs.append(step.seconds)
    return LostRun(np.array(lost, bool), np.array(iou), np.array(secs))


def precision_recall(lost: NDArray[np.bool_], iou: NDArray[np.float64]) -> tuple[float, float]:
    """Precision and recall of the lost flag against 'IoU is 0' (NaN for a zero denominator)."""
    missed = iou <= 0
    hits = float(np.sum(lost & missed))
    precision = hits / lost.sum() if lost.any() else float("nan")
    recall = hits / missed.sum() if missed.any() else float("nan")
    return precision, recall


def _pct(v: float) -> str:
    return "-" if np.isnan(v) else f"{v:.3f}"


def _row(label: str, run: LostRun) -> str:
    p, r = precision_recall(run.lost, run.iou)
    ms = run.seconds * 1000
    med, top = (float(np.median(ms)), float(ms.max())) if len(ms) else (0.0, 0.0)
    cells = [
        label,
        str(len(run.lost)),
        str(int(run.lost.sum())),
        str(int(np.sum(run.iou <= 0))),
        _pct(p),
        _pct(r),
        f"{med:.1f}",
        f"{top:.1f}",
        f"{top / med:.1f}" if med > 0 else "-",
    ]
    return "| " + " | ".join(cells) + " |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", help="OTB folder")
    ap.add_argument("--trackers", nargs="+", default=["tosd:fusion"])
    ap.add_argument("--sequences", nargs="*", default=None)
    args = ap.parse_args()
    seqs = select_sequences(load_otb(args.data), args.sequences)
    head = "| sequence | frames | flagged lost | IoU 0 | precision | recall | median ms | max ms | max / median |"
    with single_thread():
        for name in args.trackers:
            print(f"\n{name}\n\n{head}\n|---|---|---|---|---|---|---|---|---|")
            runs = []
            for seq in seqs:
                runs.append(run_lost(name, seq))
                print(_row(seq.name, runs[-1]), flush=True)
            pooled = LostRun(
                np.concatenate([r.lost for r in runs]),
                np.concatenate([r.iou for r in runs]),
                np.concatenate([r.seconds for r in runs]),
            )
            print(_row("**all**", pooled))


if __name__ == "__main__":
    main()
