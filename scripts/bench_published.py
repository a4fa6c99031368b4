"""Time each step of scoring the published sets: load the pysot JSON, read the result files,
score (the vectorised scorers).

    python scripts/bench_published.py ../shared/data/published

Prints the best of ``--repeats`` runs per step. For a side-by-side comparison, run the pysot
toolkit on the same files outside this repository (see the README's "Measured" section).
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tosd_track.datasets import load_pysot_json
from tosd_track.metrics.ope import evaluate_ope
from tosd_track.metrics.vot import evaluate_vot
from tosd_track.results import find_result_file, read_otb_result
from tosd_track.results.vot import find_vot_results, read_vot_result


def best(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def _result(folder: Path, name: str) -> Path:
    path = find_result_file(folder, name)
    if path is None:
        raise SystemExit(f"no result file for {name} in {folder}")
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("published", type=Path)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    pub, r = args.published, args.repeats
    rows = []
    t_load, otb = best(lambda: load_pysot_json(pub / "OTB100.json"), r)
    folder = pub / "results/OTB100/SiamFC"
    t_read, preds = best(lambda: [read_otb_result(_result(folder, q.name)) for q in otb], r)
    t_score, s = best(lambda: evaluate_ope(preds, [q.boxes for q in otb], [q.name for q in otb]), r)
    rows.append(
        ("OTB100, SiamFC (OPE)", t_load, t_read, t_score, f"AUC {s.sr:.4f}, PR@20 {s.pr:.4f}")
    )
    t_load, vot = best(lambda: load_pysot_json(pub / "VOT2018.json"), r)
    folder = pub / "results/VOT2018/siamban"
    t_read, runs = best(
        lambda: [[read_vot_result(p) for p in find_vot_results(folder, q.name)] for q in vot], r
    )
    regions, sizes, names = [q.regions for q in vot], [q.size for q in vot], [q.name for q in vot]
    for conv in ("vot", "pysot"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            score = partial(evaluate_vot, runs, regions, sizes, names, convention=conv)
            t_score, v = best(score, r)
        rows.append(
            (
                f"VOT2018, siamban ({conv} convention)",
                t_load,
                t_read,
                t_score,
                f"EAO {v.eao:.4f}, A {v.accuracy:.4f}, failures {v.failures:g}",
            )
        )
    print("| set | load JSON (s) | read results (s) | score (s) | figures |")
    print("|---|---|---|---|---|")
    for name, a, b, c, fig in rows:
        print(f"| {name} | {a:.3f} | {b:.3f} | {c:.3f} | {fig} |")


if __name__ == "__main__":
    main()
