"""Spatial robustness (OTB's SRE) beside the one-pass figures, for several trackers.

    python scripts/bench_robustness.py ../shared/data/otb --trackers tosd:fusion cv:CSRT [--perturbations 12]

Every tracker runs every sequence once from the true first box (OPE) and once from each of the
first ``--perturbations`` boxes of ``tosd_track.evaluation.runner.SRE_PERTURBATIONS`` (OTB's 8 shifts by
10% of the target size and 4 scalings 0.8-1.2). Scored against the true boxes of every frame.
A one-pass run over so few sequences hinges on a handful of frames where a tracker keeps or
loses its target; the mean over perturbed starts says how it fares on sequences it has not
been tuned on. Runs on a fork pool of ``--workers`` processes, one thread each; deterministic.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tosd_track.datasets import load_otb, select_sequences
from tosd_track.evaluation.runner import SRE_PERTURBATIONS, run_ope, sre_init_boxes
from tosd_track.execution.threads import single_thread
from tosd_track.metrics.ope import evaluate_ope
from tosd_track.registry import make_tracker

_SEQS: list = []


def _job(args: tuple[str, int, int]) -> np.ndarray:
    name, i, k = args
    seq = _SEQS[i]
    box = None if k < 0 else sre_init_boxes(seq.init_box)[k]
    with single_thread():  # one core per worker process
        return run_ope(make_tracker(name), seq, box)[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data")
    ap.add_argument("--trackers", nargs="+", default=["tosd:fusion", "cv:CSRT"])
    ap.add_argument("--perturbations", type=int, default=len(SRE_PERTURBATIONS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--sequences", nargs="*", default=None, help="only these sequences")
    args = ap.parse_args()
    _SEQS.extend(select_sequences(load_otb(args.data), args.sequences))
    n = len(_SEQS)
    kinds = [-1, *range(min(args.perturbations, len(SRE_PERTURBATIONS)))]
    gt, names = [s.boxes for s in _SEQS], [s.name for s in _SEQS]
    rows = {}
    with mp.get_context("fork").Pool(args.workers) as pool:
        for t in args.trackers:
            out = pool.map(_job, [(t, i, k) for k in kinds for i in range(n)])
            runs = [evaluate_ope(out[j * n : (j + 1) * n], gt, names) for j in range(len(kinds))]
            rows[t] = runs
            print(f"  {t}: done", file=sys.stderr, flush=True)
    print(f"{n} sequences; OPE and {len(kinds) - 1} perturbed starts (SRE)\n")
    print("| tracker | OPE SR | OPE PR@20 | SRE SR (mean) | SRE PR@20 (mean) | SRE SR min-max |")
    print("|---|---|---|---|---|---|")
    for t, runs in rows.items():
        sre = runs[1:] or runs
        srs = [r.sr for r in sre]
        print(
            f"| {t} | {runs[0].sr:.3f} | {runs[0].pr:.3f} | {np.mean(srs):.3f} | "
            f"{np.mean([r.pr for r in sre]):.3f} | {min(srs):.3f}-{max(srs):.3f} |"
        )
    print("\nSRE SR per sequence (mean over the perturbed starts):\n")
    print("| sequence | " + " | ".join(rows) + " |")
    print("|---|" + "---|" * len(rows))
    for s in names:
        cells = [
            f"{np.mean([r.sequences[s].sr for r in runs[1:] or runs]):.3f}"
            for runs in rows.values()
        ]
        print(f"| {s} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
