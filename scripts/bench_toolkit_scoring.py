"""Time OTB one-pass scoring by tosd-track and by the reference toolkits, side by side, on the
same result files, in one process.

    python scripts/bench_toolkit_scoring.py ../shared/data/published/OTB100.json \\
        ../shared/data/published/results/OTB100/SiamFC \\
        --pysot /tmp/tk/pysot --pytracking /tmp/tk/pytracking [--repeats 7]

``--pysot``: a checkout of STVIR/pysot with ``toolkit/utils/region`` built (Cython < 3,
``python setup.py build_ext --inplace``); ``--pytracking``: a checkout of visionml/pytracking
(needs torch); got10k is the installed package (a dev dependency). Any toolkit not given is
left out. The toolkits' code stays where it is: this script only imports it.

For each scorer, the median of ``--repeats`` runs "with loading" (result files read from disk
to the figures; the ground truth already in memory for all) and "without loading" (the boxes
already in memory), its AUC and precision at 20 px, and its time over ours. The toolkits are
run the way the published reference figures were made (../shared/data/published/SOURCES.md):
pysot's ``OPEBenchmark.eval_success`` + ``eval_precision`` (they read the files once each),
pytracking's ``extract_results`` (its pickle of curves written to a temporary folder), got10k's
``ExperimentOTB.report`` without its plots. The result files are reached through a temporary
folder of links named by the JSON's keys, since pysot and pytracking open exactly
``<key>.txt`` (SiamFC's ``human4-2.txt`` crashes pysot).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tosd_track.datasets import load_pysot_json
from tosd_track.evaluation.scoring import score_otb_results
from tosd_track.metrics.ope import evaluate_ope
from tosd_track.results import find_result_file, read_otb_result

Timed = tuple[float, float, float, float]  # with loading (s), without (s), AUC, P@20


def median_time(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def linked_results(results: Path, names: list[str], root: Path, tracker: str) -> Path:
    """``root/<tracker>/<key>.txt`` links to the result files, found as tosd-track matches them."""
    folder = root / tracker
    folder.mkdir(parents=True)
    for name in names:
        path = find_result_file(results, name)
        if path is None:
            raise SystemExit(f"no result file for {name} in {results}")
        (folder / f"{name}.txt").symlink_to(path.resolve())
    return folder


def ours(seqs: list[Any], folder: Path, repeats: int) -> Timed:
    gts, names = [q.boxes for q in seqs], [q.name for q in seqs]
    attrs = {q.name: q.attributes for q in seqs}
    with_t, res = median_time(lambda: score_otb_results(folder.parent, seqs), repeats)
    preds = [read_otb_result(folder / f"{n}.txt") for n in names]
    without, s = median_time(lambda: evaluate_ope(preds, gts, names, attrs), repeats)
    assert abs(res.scores[folder.name].sr - s.sr) < 1e-12
    return with_t, without, s.sr, s.pr


def pysot(checkout: Path, gt_json: Path, folder: Path, repeats: int) -> Timed:
    sys.path.insert(0, str(checkout))
    import toolkit.datasets.video as video_module
    from toolkit.datasets import OTBDataset
    from toolkit.evaluation import OPEBenchmark

    # the dataset reads each first image for its size, which scoring never uses (no images here)
    video_module.cv2.imread = lambda *_a, **_k: np.zeros((1, 1, 3), np.uint8)
    with open("/dev/null", "w") as quiet:
        stderr, sys.stderr = sys.stderr, quiet  # its tqdm bar
        dataset = OTBDataset(gt_json.stem, str(gt_json.parent), load_img=False)
        sys.stderr = stderr
    dataset.set_tracker(str(folder.parent), [folder.name])
    bench = OPEBenchmark(dataset)

    def run() -> tuple[float, float]:
        succ = bench.eval_success(folder.name)[folder.name]
        prec = bench.eval_precision(folder.name)[folder.name]
        auc = float(np.mean([np.mean(v) for v in succ.values()]))
        return auc, float(np.mean([v[20] for v in prec.values()]))

    with_t, _ = median_time(run, repeats)
    for v in dataset.videos.values():
        v.load_tracker(str(folder.parent), [folder.name], store=True)
    without, (auc, pr) = median_time(run, repeats)
    return with_t, without, auc, pr


def pytracking(checkout: Path, seqs: list[Any], folder: Path, repeats: int, tmp: Path) -> Timed:
    # its package __init__ files import the trackers (jpeg4py, ltr...): take the two modules
    # extract_results needs without them; pandas is imported by load_text, used only by its
    # pandas backend, which the default (numpy) never calls
    for name, sub in (
        ("pytracking", ""),
        ("pytracking.evaluation", "evaluation"),
        ("pytracking.utils", "utils"),
    ):
        package = types.ModuleType(name)
        package.__path__ = [str(checkout / "pytracking" / sub)]
        sys.modules.setdefault(name, package)
    sys.modules.setdefault("pandas", types.ModuleType("pandas"))
    import pytracking.analysis.extract_results as er
    import torch

    torch.set_num_threads(1)  # its per-sequence tensors are small; threads only contend here

    er.env_settings = lambda: types.SimpleNamespace(result_plot_path=str(tmp / "pytracking"))
    er.tqdm = lambda x, **_k: x  # no progress bar
    dataset = [
        types.SimpleNamespace(
            name=q.name, ground_truth_rect=q.boxes, target_visible=None, dataset="otb"
        )
        for q in seqs
    ]
    trk = types.SimpleNamespace(
        results_dir=str(folder),
        name=folder.name,
        parameter_name="",
        run_id=None,
        display_name=folder.name,
    )

    def run() -> tuple[float, float]:
        d = er.extract_results([trk], dataset, "bench", verbose=False)
        succ = np.array(d["ave_success_rate_plot_overlap"])[:, 0]
        prec = np.array(d["ave_success_rate_plot_center"])[:, 0]
        return float(succ.mean(axis=1).mean()), float(prec[:, 20].mean())

    with_t, _ = median_time(run, repeats)
    loaded = {
        f"{folder}/{q.name}.txt": er.load_text(
            f"{folder}/{q.name}.txt", delimiter=("\t", ","), dtype=np.float64
        )
        for q in seqs
    }
    reader = er.load_text
    er.load_text = lambda path, **_k: loaded[path]
    without, (auc, pr) = median_time(run, repeats)
    er.load_text = reader
    return with_t, without, auc, pr


_PYSOT_COMMAND = """
import sys, numpy as np
sys.path.insert(0, {checkout!r})
import toolkit.datasets.video as v
v.cv2.imread = lambda *a, **k: np.zeros((1, 1, 3), np.uint8)
from toolkit.datasets import OTBDataset
from toolkit.evaluation import OPEBenchmark
d = OTBDataset({name!r}, {root!r}, load_img=False)
d.set_tracker({results!r}, [{tracker!r}])
b = OPEBenchmark(d)
s, p = b.eval_success({tracker!r})[{tracker!r}], b.eval_precision({tracker!r})[{tracker!r}]
print(np.mean([np.mean(x) for x in s.values()]), np.mean([x[20] for x in p.values()]))
"""


def cold_runs(args: argparse.Namespace, folder: Path, tmp: Path) -> dict[str, float]:
    """Median wall time of fresh processes: ``tosd-track score otb`` (its report and plots
    written), and pysot's loading and evaluation (no report) when given."""
    commands = {
        "tosd-track score otb (report, plots, page)": [
            sys.executable,
            "-m",
            "tosd_track.commands.cli",
            "score",
            "otb",
            "--results",
            str(folder.parent),
            "--gt",
            str(args.gt),
            "--out",
            str(tmp / "report"),
            "--summary",
        ]
    }
    if args.pysot:
        code = _PYSOT_COMMAND.format(
            checkout=str(args.pysot),
            name=args.gt.stem,
            root=str(args.gt.parent),
            results=str(folder.parent),
            tracker=folder.name,
        )
        commands["pysot: load + eval_success + eval_precision"] = [sys.executable, "-c", code]
    # as an installed package runs: its modules' bytecode cached (the first run writes it)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    out = {}
    for name, cmd in commands.items():
        subprocess.run(cmd, check=True, capture_output=True, env=env)  # caches written
        times = []
        for _ in range(args.cold):
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True, env=env)
            times.append(time.perf_counter() - t0)
        out[name] = statistics.median(times)
    return out


class _Sequences:
    """What got10k's ``ExperimentOTB.report`` reads of its dataset: names, and (frames, gt)."""

    def __init__(self, seqs: list[Any]) -> None:
        self.seq_names = [q.name for q in seqs]
        self._pairs = [(None, q.boxes) for q in seqs]

    def __len__(self) -> int:
        return len(self._pairs)

    def __iter__(self) -> Any:
        return iter(self._pairs)


def got10k(seqs: list[Any], folder: Path, repeats: int, tmp: Path) -> Timed:
    import builtins

    from got10k.experiments import ExperimentOTB

    exp = ExperimentOTB.__new__(ExperimentOTB)  # its __init__ needs the OTB image folders
    exp.nbins_iou, exp.nbins_ce = 21, 51
    exp.result_dir, exp.report_dir = str(folder.parent), str(tmp / "got10k")
    exp.dataset = _Sequences(seqs)
    exp.plot_curves = lambda names: None  # timed without its matplotlib plots

    def run() -> tuple[float, float]:
        printer, builtins.print = builtins.print, lambda *_a, **_k: None  # its per-tracker line
        try:
            perf = exp.report([folder.name])[folder.name]["overall"]
        finally:
            builtins.print = printer
        return perf["success_score"], perf["precision_score"]

    with_t, (auc, pr) = median_time(run, repeats)
    loaded = {
        str(folder / f"{q.name}.txt"): np.loadtxt(folder / f"{q.name}.txt", delimiter=",")
        for q in seqs
    }
    loadtxt = np.loadtxt
    np.loadtxt = lambda path, **_k: loaded[str(path)].copy()  # report() calls np.loadtxt
    try:
        without, _ = median_time(run, repeats)
    finally:
        np.loadtxt = loadtxt
    return with_t, without, auc, pr


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("gt", type=Path, help="pysot dataset JSON (OTB100.json)")
    ap.add_argument("results", type=Path, help="one tracker's result folder (<Seq>.txt)")
    ap.add_argument("--pysot", type=Path, help="STVIR/pysot checkout, region extension built")
    ap.add_argument("--pytracking", type=Path, help="visionml/pytracking checkout")
    ap.add_argument("--no-got10k", action="store_true", help="leave got10k out")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--cold", type=int, default=0, help="also time N fresh processes of each")
    args = ap.parse_args()
    seqs = load_pysot_json(args.gt)
    r = args.repeats
    with tempfile.TemporaryDirectory(prefix="bench-toolkits-") as t:
        tmp = Path(t)
        folder = linked_results(args.results, [q.name for q in seqs], tmp / "results", "tracker")
        rows = {"tosd-track": ours(seqs, folder, r)}
        if args.pysot:
            rows["pysot (STVIR/pysot)"] = pysot(args.pysot, args.gt, folder, r)
        if args.pytracking:
            rows["pytracking"] = pytracking(args.pytracking, seqs, folder, r, tmp)
        if not args.no_got10k:
            rows["got10k (ExperimentOTB)"] = got10k(seqs, folder, r, tmp)
        cold = cold_runs(args, folder, tmp) if args.cold else {}
    base = rows["tosd-track"]
    n = sum(len(q) for q in seqs)
    print(f"{len(seqs)} sequences, {n:,} frames, one tracker; median of {r} runs")
    print()
    print("| scorer | with loading (s) | x ours | without loading (s) | x ours | AUC | P@20 |")
    print("|---|---|---|---|---|---|---|")
    for name, (w, wo, auc, pr) in rows.items():
        print(
            f"| {name} | {w:.4f} | {w / base[0]:.1f} | {wo:.4f} | {wo / base[1]:.1f} | "
            f"{auc:.6f} | {pr:.6f} |"
        )
    if cold:
        print()
        print(f"| fresh process (median of {args.cold}) | wall time (s) |")
        print("|---|---|")
        for name, t in cold.items():
            print(f"| {name} | {t:.3f} |")


if __name__ == "__main__":
    main()
