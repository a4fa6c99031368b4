"""Stop time of an interrupted ``tosd-track bench``: Ctrl-C and SIGTERM, with 1 and 2 workers,
with 0 and 2 CPU-burning processes beside it. The target is 2 s; the tests assert a generous
bound only (tests/deadlines.py STOP_BOUND_S), this table is where the target is checked.

    python scripts/bench_stop_time.py --repeats 3
    python scripts/bench_stop_time.py --workers 2 --busy 2 --signals SIGINT

Each run benches ``tosd:fusion`` on synthetic sequences (80 frames of 128 x 96) and is signalled
as soon as its first result file is written (and, with 2 workers, both workers are up):
SIGINT to the whole process group, as a terminal's Ctrl-C; SIGTERM to the parent alone, as
``kill``. The stop time is from the signal until the parent has exited and every worker is gone.
Prints one row per case: median and worst of the repeats, and whether the worst is within 2 s.

Measured with ``--repeats 2`` on a 2-core machine that other jobs were also using (load
average about 10 before any burner; "busy processes" counts this script's burners only):

| signal | workers | busy processes | stop time median (s) | worst (s) | exit | within 2 s |
|---|---|---|---|---|---|---|
| SIGINT | 1 | 0 | 1.09 | 1.35 | 130 | yes |
| SIGINT | 2 | 0 | 0.54 | 0.58 | 130 | yes |
| SIGTERM | 1 | 0 | 1.00 | 1.20 | 130 | yes |
| SIGTERM | 2 | 0 | 0.66 | 0.69 | 130 | yes |
| SIGINT | 1 | 2 | 1.24 | 1.28 | 130 | yes |
| SIGINT | 2 | 2 | 0.76 | 0.82 | 130 | yes |
| SIGTERM | 1 | 2 | 1.49 | 1.79 | 130 | yes |
| SIGTERM | 2 | 2 | 0.83 | 0.95 | 130 | yes |

Before the pool's workers skipped the interpreter's teardown on SIGTERM (about 2 s each
under this load) and shared one grace period, 2 workers took 1.93 / 2.06 s (SIGINT, median /
worst) and 1.90 / 2.05 s (SIGTERM) with no burner, 2.15 / 2.20 and 2.19 / 2.26 s with two.
With 1 worker the bench tracks in its own process and the time is mostly its own exit.
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from run_busy import burners

#: the stop time the bench aims for (seconds)
TARGET_S = 2.0
#: seconds a run may take to write its first result before the measurement is given up
START_S = 300.0


def write_dataset(root: Path, n_seq: int, n_frames: int = 80) -> Path:
    """``n_seq`` OTB-layout sequences of a red square on seeded noise."""
    rng = np.random.default_rng(1)
    for s in range(n_seq):
        seq = root / f"S{s:02d}"
        (seq / "img").mkdir(parents=True)
        boxes = [(10 + i % 40, 20, 16, 16) for i in range(n_frames)]
        (seq / "groundtruth_rect.txt").write_text(
            "".join(f"{x},{y},{w},{h}\n" for x, y, w, h in boxes)
        )
        for i, (x, y, w, h) in enumerate(boxes):
            img = rng.integers(0, 40, (96, 128, 3), dtype=np.uint8)
            img[y : y + h, x : x + w] = (30, 30, 220)
            cv2.imwrite(str(seq / "img" / f"{i + 1:04d}.jpg"), img)
    return root


def workers_of(pid: int) -> list[int]:
    """The pool's worker processes of ``pid`` (not multiprocessing's resource tracker)."""
    kids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            cmd = (stat.parent / "cmdline").read_bytes()
        except (OSError, IndexError, ValueError):
            continue
        if ppid == pid and b"spawn_main" in cmd and b"resource_tracker" not in cmd:
            kids.append(int(stat.parent.name))
    return kids


def running(pid: int) -> bool:
    """The process exists and is not a zombie."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def stop_time(data: Path, out: Path, workers: int, sig: signal.Signals) -> tuple[float, int]:
    """Seconds from ``sig`` until the bench and its workers are gone; the bench's exit status."""
    cmd = [sys.executable, "-m", "tosd_track.commands.cli", "bench", "otb", str(data)]
    cmd += ["--trackers", "tosd:fusion", "--out", str(out), "--workers", str(workers)]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    results = out / "results/tosd-fusion"
    deadline = time.monotonic() + START_S
    try:
        while not (
            any(results.glob("*.txt")) and (workers == 1 or len(workers_of(proc.pid)) >= workers)
        ):
            if proc.poll() is not None or time.monotonic() > deadline:
                raise SystemExit(
                    f"bench_stop_time: the bench ended or stalled before its first result (exit {proc.poll()})"
                )
            time.sleep(0.01)
        kids = workers_of(proc.pid)
        t0 = time.monotonic()
        if sig == signal.SIGINT:
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
        code = proc.wait(timeout=120)
        while any(running(k) for k in kids):
            if time.monotonic() - t0 > 120:
                raise SystemExit("bench_stop_time: workers still running 120 s after the signal")
            time.sleep(0.005)
        return time.monotonic() - t0, code
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--busy", type=int, nargs="+", default=[0, 2], help="burner counts")
    ap.add_argument(
        "--signals", nargs="+", default=["SIGINT", "SIGTERM"], choices=["SIGINT", "SIGTERM"]
    )
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    if args.repeats < 1 or min(args.workers) < 1 or min(args.busy) < 0:
        ap.error("--repeats and --workers take counts >= 1, --busy counts >= 0")
    print(
        "| signal | workers | busy processes | stop time median (s) | worst (s) | exit | within 2 s |"
    )
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        data = write_dataset(Path(tmp) / "ds", 12)
        for busy in args.busy:
            with burners(busy):
                for name in args.signals:
                    sig = signal.Signals[name]
                    for w in args.workers:
                        times, codes = [], set()
                        for r in range(args.repeats):
                            t, code = stop_time(
                                data, Path(tmp) / f"b-{busy}-{name}-{w}-{r}", w, sig
                            )
                            times.append(t)
                            codes.add(code)
                        worst = max(times)
                        print(
                            f"| {name} | {w} | {busy} | {statistics.median(times):.2f} | {worst:.2f} "
                            f"| {', '.join(map(str, sorted(codes)))} | {'yes' if worst < TARGET_S else 'NO'} |",
                            flush=True,
                        )


if __name__ == "__main__":
    main()
