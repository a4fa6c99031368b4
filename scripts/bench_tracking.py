"""One-pass benchmark of our configurations beside OpenCV peers, on an OTB folder.

    python scripts/bench_tracking.py ../shared/data/otb --trackers tosd:fusion tosd:shape tosd:color cv:CSRT

Runs every tracker on every sequence in one process, one thread (torch and OpenCV set to 1),
times each init/update, and prints per-sequence SR / PR@20 / FPS and the overall table (SR and
PR are means over sequences; FPS is the median of per-sequence speeds, as in the issue).
"""

from __future__ import annotations

import argparse
import resource
import statistics
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tosd_track.datasets import load_otb, select_sequences
from tosd_track.evaluation.runner import run_ope
from tosd_track.execution.threads import single_thread
from tosd_track.metrics.ope import evaluate_ope
from tosd_track.registry import make_tracker


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data")
    ap.add_argument(
        "--trackers", nargs="+", default=["tosd:fusion", "tosd:shape", "tosd:color", "cv:CSRT"]
    )
    ap.add_argument("--sequences", nargs="*", default=None)
    args = ap.parse_args()
    with single_thread():
        bench(args)


def bench(args: argparse.Namespace) -> None:
    """Every tracker on every sequence, one pass (one thread), and the tables."""
    seqs = select_sequences(load_otb(args.data), args.sequences)
    results: dict[str, dict[str, tuple[np.ndarray, float]]] = {}
    for name in args.trackers:
        results[name] = {}
        for seq in seqs:
            boxes, times = run_ope(make_tracker(name), seq)
            results[name][seq.name] = (boxes, len(seq) / float(times.sum()))
            print(
                f"  {name} {seq.name}: {results[name][seq.name][1]:.0f} fps",
                file=sys.stderr,
                flush=True,
            )
    scores = {
        n: evaluate_ope(
            [r[s.name][0] for s in seqs], [s.boxes for s in seqs], [s.name for s in seqs]
        )
        for n, r in results.items()
    }
    print("| sequence | " + " | ".join(f"{n} SR / PR / FPS" for n in args.trackers) + " |")
    print("|---|" + "---|" * len(args.trackers))
    for s in seqs:
        cells = [
            f"{scores[n].sequences[s.name].sr:.3f} / {scores[n].sequences[s.name].pr:.3f} / "
            f"{results[n][s.name][1]:.0f}"
            for n in args.trackers
        ]
        print(f"| {s.name} | " + " | ".join(cells) + " |")
    print()
    print("| tracker | SR (AUC) | PR@20 | median FPS |")
    print("|---|---|---|---|")
    for n in args.trackers:
        fps = statistics.median(r[1] for r in results[n].values())
        print(f"| {n} | {scores[n].sr:.3f} | {scores[n].pr:.3f} | {fps:.0f} |")
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"\npeak memory (max RSS of the process): {rss:.0f} MB")


if __name__ == "__main__":
    main()
