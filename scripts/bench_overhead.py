"""Runner overhead of ``tosd-track bench``: everything but the trackers' own init/update.

    python scripts/bench_overhead.py ../shared/data/otb --tracker tosd:fusion --workers 1 2

For each worker count, runs the benchmark from scratch (``force``), and compares the wall time
of the whole run (process start-up, frame decoding, result writing, scoring and report) with
the time the tracker itself spent in ``init``/``update`` (the per-frame times it recorded),
divided by the number of workers. Prints a table.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tosd_track.commands.bench import BenchConfig, run_benchmark, tracker_folder


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data")
    ap.add_argument("--tracker", default="tosd:fusion")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = ap.parse_args()
    print("| workers | wall time (s) | tracker init/update (s, per worker) | overhead |")
    print("|---|---|---|---|")
    for w in args.workers:
        with tempfile.TemporaryDirectory() as tmp:
            cfg = BenchConfig(
                kind="otb",
                data=Path(args.data),
                trackers=(args.tracker,),
                out=Path(tmp),
                workers=w,
                force=True,
            )
            t0 = time.perf_counter()
            run_benchmark(cfg, log=lambda m: None)
            wall = time.perf_counter() - t0
            times = Path(tmp) / "results" / tracker_folder(args.tracker) / "times"
            spent = sum(float(np.loadtxt(p).sum()) for p in times.glob("*_time.txt")) / w
        print(f"| {w} | {wall:.2f} | {spent:.2f} | {100 * (1 - spent / wall):.1f}% |")


if __name__ == "__main__":
    main()
