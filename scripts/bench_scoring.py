"""Time the OTB scorer on an OTB100-size set: 100 sequences x 600 frames x 20 trackers.

    python scripts/bench_scoring.py [--repeats 5]

Random boxes (seeded); prints the median wall time of scoring all 20 trackers, and the time per
tracker. Goal: under 1 second on the 2-core machine.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from tosd_track.metrics.ope import evaluate_ope


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sequences", type=int, default=100)
    ap.add_argument("--frames", type=int, default=600)
    ap.add_argument("--trackers", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    gts = [
        np.c_[rng.uniform(0, 600, (args.frames, 2)), rng.uniform(5, 120, (args.frames, 2))]
        for _ in range(args.sequences)
    ]
    trackers = [[g + rng.normal(0, 10, g.shape) for g in gts] for _ in range(args.trackers)]
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        scores = [evaluate_ope(preds, gts) for preds in trackers]
        times.append(time.perf_counter() - t0)
    med = statistics.median(times)
    n = args.sequences * args.frames * args.trackers
    print("| set | frames scored | median time (s) | per tracker (ms) | frames/s |")
    print("|---|---|---|---|---|")
    print(
        f"| {args.sequences} seq x {args.frames} frames x {args.trackers} trackers | {n:,} | "
        f"{med:.3f} | {1000 * med / args.trackers:.1f} | {n / med:,.0f} |"
    )
    print(
        f"(mean SR of tracker 0: {scores[0].sr:.4f}; goal < 1 s: {'met' if med < 1 else 'NOT met'})"
    )


if __name__ == "__main__":
    main()
