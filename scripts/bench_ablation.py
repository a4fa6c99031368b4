"""Ablation of the default tracker: each of its parts switched off in turn, on an OTB folder.

    python scripts/bench_ablation.py ../shared/data/otb [--config fusion] [--workers 2]

Every variant is the default configuration with one group of keys changed (the part's
"off" setting, written in ``VARIANTS``), run on every sequence; the table gives SR / PR@20 on
the fixed tuning half (``configs/bench/otb-tuning.toml``), the checking half
(``otb-checking.toml``) and all sequences, with the CPU cost per frame (thread time of the
tracker's ``init`` and ``update`` calls, which other processes on a busy machine do not
inflate). Fork pool of ``--workers`` processes, one thread each; deterministic.
"""

from __future__ import annotations

import argparse
import dataclasses
import multiprocessing as mp
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tosd_track.datasets import load_otb, select_sequences
from tosd_track.execution.threads import single_thread
from tosd_track.metrics.ope import evaluate_ope
from tosd_track.tracker.config import CONFIG_DIR, TrackerConfig, load_config, tomllib
from tosd_track.tracker.tosd_tracker import Tracker

#: each part of the default and the setting that switches it off
VARIANTS: dict[str, dict[str, Any]] = {
    "default": {},
    "NCC template map (no DCF)": {"template_model": "ncc"},
    "no whole-frame re-acquisition": {"redetect_after": 0},
    "absolute lost / update bars": {"lost_ratio": 1.0, "update_ratio": 1.0, "level_lr": 0.0},
    "no descriptor match (w_descriptor 0)": {"w_descriptor": 0.0},
    "colour descriptor only": {"w_shape": 0.0},
    "shape descriptor only": {"w_color": 0.0},
    "fixed cue weights (no reliability)": {"cue_reliability": 0.0},
    "no scene topology (no distractors)": {"use_topology": False},
    "no motion prior": {"w_motion": 0.0},
    "SLICO, 2 passes (before)": {"superpixel_iterations": 2, "superpixel_algorithm": "slico"},
}

_SEQS: list[Any] = []


def _job(args: tuple[TrackerConfig, int]) -> tuple[np.ndarray, float, int]:
    cfg, i = args
    seq = _SEQS[i]
    frames = [seq.frame(k) for k in range(len(seq))]  # decoding is not the tracker's cost
    with single_thread():
        tracker = Tracker(cfg)
        t0 = time.thread_time()
        tracker.init(frames[0], seq.init_box)
        boxes = [np.asarray(seq.init_box, dtype=np.float64)]
        boxes += [np.asarray(tracker.update(f).box, dtype=np.float64) for f in frames[1:]]
        cpu = time.thread_time() - t0
    return np.array(boxes), cpu, len(frames)


def _half(name: str) -> list[str]:
    with open(CONFIG_DIR / "bench" / f"otb-{name}.toml", "rb") as f:
        return list(tomllib.load(f)["sequences"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data")
    ap.add_argument("--config", default="fusion")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--variants", nargs="*", default=None, help="only these (default: all)")
    ap.add_argument("--sequences", nargs="*", default=None, help="only these sequences")
    args = ap.parse_args()
    _SEQS[:] = select_sequences(load_otb(args.data), args.sequences)
    base = load_config(args.config)
    names = args.variants or list(VARIANTS)
    jobs = [(dataclasses.replace(base, **VARIANTS[v]), i) for v in names for i in range(len(_SEQS))]
    with mp.get_context("fork").Pool(args.workers) as pool:
        out = pool.map(_job, jobs, chunksize=1)
    halves = {"tuning": _half("tuning"), "checking": _half("checking")}
    print("| variant | tuning SR / PR | checking SR / PR | all SR / PR | CPU ms/frame |")
    print("|---|---|---|---|---|")
    n = len(_SEQS)
    for j, v in enumerate(names):
        res = out[j * n : (j + 1) * n]
        cells = []
        for keep in (halves["tuning"], halves["checking"], None):
            idx = [i for i, s in enumerate(_SEQS) if keep is None or s.name in keep]
            if not idx:
                cells.append("-")
                continue
            score = evaluate_ope([res[i][0] for i in idx], [_SEQS[i].boxes for i in idx])
            cells.append(f"{score.sr:.3f} / {score.pr:.3f}")
        ms = 1000 * sum(r[1] for r in res) / sum(r[2] for r in res)
        print(f"| {v} | {' | '.join(cells)} | {ms:.1f} |", flush=True)


if __name__ == "__main__":
    main()
