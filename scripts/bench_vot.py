"""VOT2018 supervised benchmark of our configurations beside OpenCV peers, on a VOT folder.

    python scripts/bench_vot.py ../shared/data/vot --trackers tosd:fusion cv:CSRT

Failure at zero overlap, re-initialisation 5 frames later, burn-in 10; prints accuracy,
failures, robustness (100 x failures / frames) and EAO (VOT toolkit convention) per tracker.
The three local sequences are shorter than VOT2018's EAO interval (100-356), so the EAO is the
mean of the curve over the indices that exist.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tosd_track.datasets import load_vot
from tosd_track.evaluation.runner import run_supervised
from tosd_track.execution.threads import single_thread
from tosd_track.metrics.vot import evaluate_vot
from tosd_track.registry import make_tracker


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data")
    ap.add_argument("--trackers", nargs="+", default=["tosd:fusion", "cv:CSRT"])
    args = ap.parse_args()
    with single_thread():
        bench(args)


def bench(args: argparse.Namespace) -> None:
    """Every tracker on every sequence, supervised (one thread), and the table."""
    seqs = load_vot(args.data)
    print("| tracker | accuracy | failures | robustness | EAO | per sequence (A / failures) |")
    print("|---|---|---|---|---|---|")
    for name in args.trackers:
        runs = [[run_supervised(make_tracker(name), s)[0]] for s in seqs]
        score = evaluate_vot(
            runs, [s.regions for s in seqs], [s.size for s in seqs], [s.name for s in seqs]
        )
        per = ", ".join(f"{k} {v.accuracy:.2f}/{v.failures:g}" for k, v in score.sequences.items())
        print(
            f"| {name} | {score.accuracy:.3f} | {score.failures:g} | {score.robustness:.2f} | {score.eao:.3f} | {per} |"
        )


if __name__ == "__main__":
    main()
