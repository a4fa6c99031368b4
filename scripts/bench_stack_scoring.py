"""Time ``tosd-track score vot`` against the official VOT toolkit's ``vot analysis`` on the same
synthetic results of the vot2020/shortterm, vot2020/longterm and VOT2018 stacks, in one run.

    python scripts/bench_stack_scoring.py ../shared/data/vot [--trackers 4] [--copies 1] \\
        [--repeats 3] [--vot /tmp/vot18env/bin/vot | --no-toolkit] [--baseline CHECKOUT]

In a temporary folder the script builds, from the VOT dataset given (``list.txt`` layout; each
sequence taken ``--copies`` times under new names):

* a VOT2020-like copy (:func:`~tosd_track.datasets.vot2020_like.make_vot2020_like`: mask ground
  truth, anchors 50 frames apart) and its toolkit workspace (``vot2020/shortterm``), with, per
  tracker, the ``baseline``, ``realtime`` (one run per anchor) and ``unsupervised`` runs;
* a long-term copy (the polygons' min-max rectangles, a few stretches with the target absent as
  ``nan,nan,nan,nan``) and its workspace (``vot2020/longterm``), one ``longterm`` run per
  sequence with its ``_confidence.value``;
* the dataset's own VOT2018 workspace (the local ``baseline`` stack, supervised runs with
  failures and re-initialisations 5 frames later, ``--repetitions`` of them).

Tracker answers are seeded and deterministic: the ground truth perturbed (masks shifted and
grown or shrunk a pixel, boxes and polygons jittered by a few percent of their size), with
failures (the answer jumps off the target for a while); even trackers answer masks (or
polygons), odd ones rectangles; every third tracker's files are text, the others the toolkit's
binary ``.bin``. Then, for each stack, it times (the minimum of ``--repeats`` runs, after one
untimed run that writes the bytecode and numba caches):

* ours in-process: ``score_stack`` (``score`` for VOT2018) in one Python process that has
  already imported tosd-track;
* ours cold: ``python -m tosd_track.commands.cli score vot [--stack NAME]`` as a fresh process (the
  interpreter's start included; it writes its report, for VOT2018 also the plots and page);
* the toolkit: ``vot analysis --workspace WS TRACKERS --format json`` as a fresh process, its
  workspace ``cache/`` deleted before each run;

checks that our figures equal the toolkit's to 1e-9 (EAO, accuracy, robustness and the EAO
curve; unsupervised accuracy; precision, recall, F and the curves) and prints a Markdown table.
``--baseline CHECKOUT`` adds the same timings of another checkout of tosd-track (say, the
commit before a speed-up), so that before and after come from one run on one machine.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tosd_track.datasets.sequence import Sequence  # noqa: E402
from tosd_track.datasets.vot import load_vot  # noqa: E402
from tosd_track.datasets.vot2020_like import make_vot2020_like  # noqa: E402
from tosd_track.integrations.vot_workspace import write_workspace  # noqa: E402
from tosd_track.metrics.multistart import anchor_frames, run_frames  # noqa: E402
from tosd_track.regions.lists import MASK, RegionList, region_binary, region_lines  # noqa: E402
from tosd_track.regions.masks import MaskRegion  # noqa: E402
from tosd_track.report.tables import upgrade_report  # noqa: E402

ST, LT, V18 = "vot2020/shortterm", "vot2020/longterm", "vot2018"
Item = int | NDArray[np.float64] | MaskRegion

# ---------------------------------------------------------------------------------------------
# data and results


def copied_source(src: Path, copies: int, root: Path) -> Path:
    """``src`` (a VOT ``list.txt`` dataset) with each sequence linked ``copies`` times."""
    names = [n.strip() for n in (src / "list.txt").read_text().splitlines() if n.strip()]
    if copies == 1:
        return src
    root.mkdir(parents=True)
    listed = []
    for k in range(copies):
        for n in names:
            (root / f"{n}_{k}").symlink_to((src / n).resolve())
            listed.append(f"{n}_{k}")
    (root / "list.txt").write_text("".join(f"{n}\n" for n in listed))
    return root


def write_run(path: Path, items: list[Item], text: bool) -> None:
    """One trajectory as the toolkit writes it (``.bin``) or as text (``.txt``)."""
    regions = RegionList.build(items)
    path.parent.mkdir(parents=True, exist_ok=True)
    if text:
        path.with_suffix(".txt").write_text("".join(f"{ln}\n" for ln in region_lines(regions)))
    else:
        path.with_suffix(".bin").write_bytes(region_binary(regions))


def _grown(mask: NDArray[np.bool_], step: int) -> NDArray[np.bool_]:
    """``mask`` (padded by one pixel) grown (``step`` 1) or shrunk (-1) by one pixel, 4-connected."""
    m = np.pad(mask, 1)
    if step == 0:
        return m
    nb = [m[1:-1, :-2], m[1:-1, 2:], m[:-2, 1:-1], m[2:, 1:-1], m[1:-1, 1:-1]]
    inner = np.logical_or.reduce(nb) if step > 0 else np.logical_and.reduce(nb)
    return np.pad(inner, 1)


class Answers:
    """A synthetic tracker's answers on one sequence: the ground truth perturbed, and off the
    target (shifted by half the image) for ``lost`` frames."""

    def __init__(self, seq: Sequence, rng: np.random.Generator, mask: bool) -> None:
        self.seq, self.rng, self.mask = seq, rng, mask
        self.w, self.h = seq.size

    def box(self, f: int, lost: bool) -> NDArray[np.float64]:
        b = self.seq.boxes[f].copy()
        if not np.isfinite(b).all():
            b = np.array([self.w / 3, self.h / 3, self.w / 5, self.h / 5])
        size = np.maximum(b[2:], 4.0)
        b[:2] += self.rng.normal(0, 0.04, 2) * size
        b[2:] = size * np.exp(self.rng.normal(0, 0.06, 2))
        if lost:
            b[:2] = (b[:2] + np.array([self.w, self.h]) / 2) % [self.w, self.h]
        return np.round(b, 2)

    def polygon(self, f: int, lost: bool) -> NDArray[np.float64]:
        assert self.seq.polygons is not None
        p = self.seq.polygons[f].reshape(-1, 2).copy()
        c = p.mean(axis=0)
        size = np.ptp(p, axis=0).max() + 4
        p = (p - c) * np.exp(self.rng.normal(0, 0.05)) + c + self.rng.normal(0, 0.03, 2) * size
        if lost:
            p = p + np.array([self.w, self.h]) / 2
        return np.round(p.ravel(), 2)

    def region(self, f: int, lost: bool) -> Item:
        gt = self.seq.toolkit_regions
        assert gt is not None
        if not self.mask or gt.kinds[f] != MASK:
            return self.box(f, lost)
        m = gt.masks[f]
        grown = _grown(m.mask, int(self.rng.integers(-1, 2)))
        dx, dy = (int(v) for v in np.round(self.rng.normal(0, 2.0, 2)))
        if lost:
            dx, dy = dx + self.w // 2, dy + self.h // 2
        full = MaskRegion(m.x - 1 + dx, m.y - 1 + dy, grown).to_image(self.w, self.h)
        if not full.any():
            return self.box(f, lost)
        return MaskRegion.from_image(full)


def lost_frames(n: int, rng: np.random.Generator, hazard: float) -> NDArray[np.bool_]:
    """Frames a tracker is off the target: stretches of 12 to 60 frames starting at random."""
    lost = np.zeros(n, dtype=bool)
    for start in np.flatnonzero(rng.random(n) < hazard):
        lost[start : start + int(rng.integers(12, 60))] = True
    lost[:2] = False
    return lost


def shortterm_results(seqs: list[Sequence], results: Path, n_trackers: int, seed: int) -> None:
    """``baseline``, ``realtime`` (a run per anchor) and ``unsupervised`` runs per tracker."""
    for t in range(n_trackers):
        rng = np.random.default_rng([seed, 2020, t])
        hazard = 0.004 * (1 + t)
        for seq in seqs:
            ans = Answers(seq, rng, mask=t % 2 == 0)
            anchor = seq.values["anchor"]
            fw, bw = anchor_frames(anchor)
            for exp in ("baseline", "realtime"):
                for a, reverse in [(f, False) for f in fw] + [(b, True) for b in bw]:
                    frames = run_frames(len(seq), a, reverse)
                    lost = lost_frames(len(frames), rng, hazard)
                    items: list[Item] = [1]
                    items += [
                        ans.region(int(f), bool(x))
                        for f, x in zip(frames[1:], lost[1:], strict=True)
                    ]
                    path = results / f"T{t}" / exp / seq.name / f"{seq.name}_{a:08d}"
                    write_run(path, items, text=t % 3 == 2)
            lost = lost_frames(len(seq), rng, hazard)
            items = [1] + [ans.region(f, bool(lost[f])) for f in range(1, len(seq))]
            path = results / f"T{t}" / "unsupervised" / seq.name / f"{seq.name}_001"
            write_run(path, items, text=t % 3 == 2)


def longterm_source(src_seqs: list[Sequence], root: Path, seed: int) -> Path:
    """A long-term dataset: the sequences' min-max rectangles, the target absent (NaN) in a
    stretch of about a tenth of each sequence; frames linked."""
    rng = np.random.default_rng([seed, 2022])
    root.mkdir(parents=True)
    for seq in src_seqs:
        d = root / seq.name
        (d / "color").mkdir(parents=True)
        for i, frame in enumerate(seq.frames, 1):
            (d / "color" / f"{i:08d}{Path(frame).suffix}").symlink_to(Path(frame).resolve())
        n = len(seq)
        absent = np.zeros(n, dtype=bool)
        start = int(rng.integers(1, max(2, n - n // 10)))
        absent[start : start + max(n // 10, 1)] = True
        lines = [
            "nan,nan,nan,nan" if a or not np.isfinite(b).all() else ",".join(f"{v:.2f}" for v in b)
            for a, b in zip(absent, seq.boxes, strict=True)
        ]
        lines[0] = ",".join(f"{v:.2f}" for v in seq.boxes[0])
        (d / "groundtruth.txt").write_text("".join(f"{ln}\n" for ln in lines))
        (d / "sequence").write_text(
            f"channels.color=color/%08d{Path(seq.frames[0]).suffix}\nformat=default\nfps=30\n"
            f"name={seq.name}\n"
        )
    (root / "list.txt").write_text("".join(f"{s.name}\n" for s in src_seqs))
    return root


def longterm_results(seqs: list[Sequence], results: Path, n_trackers: int, seed: int) -> None:
    """One ``longterm`` run per sequence and tracker, with per-frame confidences: high while on
    the target, low while lost; nothing (code 0) reported in about half the frames it is lost
    or the target is absent."""
    for t in range(n_trackers):
        rng = np.random.default_rng([seed, 2021, t])
        for seq in seqs:
            gt = seq.toolkit_regions
            assert gt is not None
            ans = Answers(seq, rng, mask=False)
            n = len(seq)
            lost = lost_frames(n, rng, 0.004 * (1 + t))
            absent = gt.kinds == 0
            items: list[Item] = [1]
            conf = [""]
            for f in range(1, n):
                off = bool(lost[f] or absent[f])
                if off and rng.random() < 0.5:
                    items.append(0)
                    conf.append(f"{rng.uniform(0, 0.3):.6f}")
                else:
                    items.append(ans.box(f, off))
                    c = rng.uniform(0.1, 0.5) if off else rng.uniform(0.4, 1.0)
                    conf.append(f"{c:.6f}")
            path = results / f"T{t}" / "longterm" / seq.name / f"{seq.name}_001"
            write_run(path, items, text=t % 3 == 2)
            path.with_name(f"{seq.name}_001_confidence.value").write_text(
                "".join(f"{c}\n" for c in conf)
            )


def supervised_results(
    seqs: list[Sequence], results: Path, n_trackers: int, repetitions: int, seed: int
) -> None:
    """VOT2018 ``baseline`` runs: a failure (code 2) ends a stretch on the target, then four
    skipped frames (0) and a re-initialisation (1)."""
    for t in range(n_trackers):
        for r in range(1, repetitions + 1):
            rng = np.random.default_rng([seed, 2018, t, r])
            for seq in seqs:
                ans = Answers(seq, rng, mask=False)
                n = len(seq)
                fail = rng.random(n) < 0.01 * (1 + t)
                items: list[Item] = []
                f = 0
                while f < n:
                    items.append(1)
                    f += 1
                    while f < n and not fail[f]:
                        poly = t % 2 == 0 and seq.polygons is not None
                        items.append(ans.polygon(f, False) if poly else ans.box(f, False))
                        f += 1
                    if f < n:
                        items.append(2)
                        skip = min(4, n - f - 1)
                        items += [0] * skip
                        f += 1 + skip
                path = results / f"T{t}" / "baseline" / seq.name / f"{seq.name}_{r:03d}"
                write_run(path, items, text=t % 3 == 2)


def longterm_stack(vot: Path, ws: Path) -> None:
    """Point the workspace at a local copy of the toolkit's ``vot2020/longterm`` stack without
    its ``redetection`` experiment (no analyses; the toolkit 0.7.4 cannot build its transformer
    for a stack named in ``config.yaml``: "Local cache is required for redetection
    transformer")."""
    found = glob.glob(str(vot.parent.parent / "lib/python3*/site-packages/vot/stack/vot2020"))
    text = (Path(found[0]) / "longterm.yaml").read_text()
    (ws / "stack.yaml").write_text(text.split("  redetection:")[0])
    config = (ws / "config.yaml").read_text().replace(f"stack: {LT}\n", "stack: stack.yaml\n")
    (ws / "config.yaml").write_text(config)


def trackers_ini(ws: Path, n_trackers: int) -> None:
    """Registry entries for the synthetic trackers (never run: analysis only)."""
    (ws / "trackers.ini").write_text(
        "".join(
            f"[T{t}]\nlabel = T{t}\nprotocol = traxpython\ncommand = none\n"
            for t in range(n_trackers)
        )
    )


# ---------------------------------------------------------------------------------------------
# timing and figures

_INPROCESS = """
import json, sys, time, warnings
warnings.simplefilter("ignore")
from tosd_track.commands.score import score
try:
    from tosd_track.commands.score import score_stack
except ImportError:  # a checkout from before report version 3
    from tosd_track.evaluation.stack_scoring import score_stack
stack, results, data, out, repeats = sys.argv[1:6]
def run():
    if stack == "vot2018":
        return score("vot", results, data=data)
    return score_stack(stack, results, data)
report = run()
best = float("inf")
for _ in range(int(repeats)):
    t0 = time.perf_counter()
    run()
    best = min(best, time.perf_counter() - t0)
json.dump({"time": best, "report": report}, open(out, "w"))
"""


def _env(repo: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPATH"] = str(repo)
    return env


def in_process(repo: Path, stack: str, results: Path, data: Path, repeats: int, tmp: Path):
    """The minimum time of ``repeats`` in-process calls (after one) and the report."""
    out = tmp / "inprocess.json"
    cmd = [sys.executable, "-c", _INPROCESS, stack, str(results), str(data), str(out), str(repeats)]
    subprocess.run(cmd, check=True, env=_env(repo), cwd=tmp)
    got = json.loads(out.read_text())
    return got["time"], got["report"]


def cold(
    cmd: list[str], repeats: int, env: dict[str, str], before: Callable[[], None], cwd: Path
) -> float:
    """The minimum wall time of ``repeats`` fresh processes (after one untimed), run in
    ``cwd`` (not this checkout, which ``-m`` would put first on the path)."""
    best = float("inf")
    for k in range(repeats + 1):
        before()
        t0 = time.perf_counter()
        run = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=cwd)
        dt = time.perf_counter() - t0
        if run.returncode != 0:
            raise SystemExit(f"{' '.join(cmd)} failed:\n{run.stdout}\n{run.stderr}")
        if k:
            best = min(best, dt)
    return best


def cli_command(stack: str, results: Path, data: Path, out: Path) -> list[str]:
    cmd = [sys.executable, "-m", "tosd_track.commands.cli", "score", "vot"]
    if stack != V18:
        cmd += ["--stack", stack]
    return [*cmd, "--results", str(results), "--data", str(data), "--out", str(out)]


def _pairs(ours: list[float], theirs: list[Any]) -> float:
    a = np.array([np.nan if v is None else v for v in ours], dtype=np.float64)
    b = np.array([np.nan if v is None else v for v in theirs], dtype=np.float64)
    if a.shape != b.shape:
        return np.inf
    both = np.isnan(a) & np.isnan(b)
    return float(np.max(np.where(both, 0.0, np.abs(a - b)), initial=0.0))


def difference(
    stack: str, report: dict[str, Any], analysis: dict[str, Any], names: list[str]
) -> dict[str, float]:
    """The largest absolute difference between our figures and the toolkit's, by group."""
    report = upgrade_report(report)  # an older checkout's report as this version's
    res = analysis["results"]
    worst: dict[str, float] = {}

    def note(group: str, ours: list[Any], theirs: list[Any]) -> None:
        worst[group] = max(worst.get(group, 0.0), _pairs(ours, theirs))

    for i, name in enumerate(names):
        ours = report["trackers"][name]
        if stack == ST:
            for exp in ("baseline", "realtime"):
                eao, curve, ar = res[exp]["results"]
                f = ours[exp]
                note("figures", [f["eao"], f["accuracy"], f["robustness"]], [eao[i][0], *ar[i][:2]])
                note("figures", f["eao_curve"], curve[i][0])
            (acc,) = res["unsupervised"]["results"]
            note("figures", [ours["unsupervised"]["accuracy"]], [acc[i][0]])
        elif stack == LT:
            tpr, pr, fc = res["longterm"]["results"]
            f = ours["longterm"]
            points, thresholds = pr[i]
            note("figures", [f["precision"], f["recall"], f["f"]], tpr[i][:3])
            note("figures", [v for p in f["pr_curve"] for v in p], [v for p in points for v in p])
            note("figures", f["thresholds"], [_finite(v) for v in thresholds])
            note("figures", f["f_curve"], fc[i][0])
        else:
            ours = ours["baseline"]
            ar, eao, curve = res["baseline"]["results"]
            note("figures", [ours["accuracy"], ours["failures_per_sequence"]], ar[i][:2])
            # the toolkit's supervised EAO curve holds float32 values
            note("EAO and its curve (float32 in the toolkit)", [ours["eao"]], [eao[i][0]])
            note("EAO and its curve (float32 in the toolkit)", ours["eao_curve"], curve[i][0])
    return worst


def same(a: Any, b: Any) -> bool:
    """Whether two reports hold the same figures (numbers equal exactly)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    return a == b or (a != a and b != b)


def _finite(v: float) -> float | None:
    """``None`` for the toolkit's infinite thresholds, as our report has them."""
    return v if np.isfinite(v) else None


def toolkit_time(vot: Path, ws: Path, names: list[str], repeats: int) -> tuple[float, Any]:
    """``vot analysis`` cold, its cache deleted before each run; its last JSON."""
    cmd = [str(vot), "analysis", "--workspace", str(ws), *names, "--format", "json"]
    env = {k: v for k, v in os.environ.items() if not k.startswith("VOT_")}
    t = cold(cmd, repeats, env, lambda: shutil.rmtree(ws / "cache", ignore_errors=True), ws)
    latest = sorted(glob.glob(str(ws / "analysis" / "*.json")))[-1]
    return t, json.loads(Path(latest).read_text())


def headline(stack: str, report: dict[str, Any]) -> str:
    """One figure of tracker 0 (seeded, pinned by the smoke test)."""
    t0 = upgrade_report(report)["trackers"]["T0"]
    if stack == ST:
        return f"baseline EAO {t0['baseline']['eao']:.4f}, A {t0['baseline']['accuracy']:.4f}"
    if stack == LT:
        return f"F {t0['longterm']['f']:.4f}"
    return f"EAO {t0['baseline']['eao']:.4f}, A {t0['baseline']['accuracy']:.4f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path, help="a VOT dataset (list.txt and sequence folders)")
    ap.add_argument("--trackers", type=int, default=4, help="synthetic trackers (default 4)")
    ap.add_argument("--copies", type=int, default=1, help="take each sequence N times")
    ap.add_argument("--repetitions", type=int, default=3, help="VOT2018 runs per sequence")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs of each (minimum)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--stacks", nargs="+", default=[ST, LT, V18], choices=[ST, LT, V18])
    ap.add_argument("--vot", type=Path, default=Path("/tmp/vot18env/bin/vot"))
    ap.add_argument("--no-toolkit", action="store_true", help="time ours only")
    ap.add_argument("--no-cold", action="store_true", help="leave out our cold CLI runs")
    ap.add_argument("--baseline", type=Path, help="another tosd-track checkout, timed too")
    ap.add_argument("--workdir", type=Path, help="build in this new folder and keep it")
    args = ap.parse_args()
    if not args.no_toolkit and not args.vot.is_file():
        raise SystemExit(f"{args.vot}: no vot executable (install vot-toolkit or --no-toolkit)")
    names = [f"T{t}" for t in range(args.trackers)]
    repos = {"ours": REPO, **({"baseline": args.baseline.resolve()} if args.baseline else {})}
    rows, notes = [], []
    with tempfile.TemporaryDirectory(prefix="bench-stack-") as t:
        tmp = Path(t)
        if args.workdir:
            args.workdir.mkdir(parents=True)
            tmp = args.workdir.resolve()
        src = copied_source(args.data.resolve(), args.copies, tmp / "src")
        src_seqs = load_vot(src)
        for stack in args.stacks:
            ws = tmp / stack.replace("/", "-")
            if stack == ST:
                make_vot2020_like(src, tmp / "st-data")
                write_workspace(tmp / "st-data", ws, stack=ST)
                seqs = load_vot(ws / "sequences")
                shortterm_results(seqs, ws / "results", args.trackers, args.seed)
            elif stack == LT:
                longterm_source(src_seqs, tmp / "lt-data", args.seed)
                write_workspace(tmp / "lt-data", ws, stack=LT)
                if not args.no_toolkit:
                    longterm_stack(args.vot, ws)
                seqs = load_vot(ws / "sequences")
                longterm_results(seqs, ws / "results", args.trackers, args.seed)
            else:
                write_workspace(src, ws, repetitions=args.repetitions)
                seqs = load_vot(ws / "sequences")
                supervised_results(seqs, ws / "results", args.trackers, args.repetitions, args.seed)
            trackers_ini(ws, args.trackers)
            results, data = ws / "results", ws / "sequences"
            row: dict[str, Any] = {"stack": stack, "frames": sum(len(s) for s in seqs)}
            row["sequences"] = len(seqs)
            for label, repo in repos.items():
                tin, report = in_process(repo, stack, results, data, args.repeats, tmp)
                cmd = cli_command(stack, results, data, tmp / "out" / stack.replace("/", "-"))
                tcold = (
                    np.nan
                    if args.no_cold
                    else cold(cmd, args.repeats, _env(repo), lambda: None, tmp)
                )
                row[label] = (tin, tcold, report)
            if not args.no_toolkit:
                row["toolkit"], analysis = toolkit_time(args.vot, ws, names, args.repeats)
                for label in repos:
                    for group, diff in difference(stack, row[label][2], analysis, names).items():
                        flag = "" if diff <= 1e-9 else " (more than 1e-9)"
                        notes.append(
                            f"{stack}, {label}: {group}: largest difference from the toolkit "
                            f"{diff:.1e}{flag}"
                        )
            if "baseline" in row:
                agree = same(
                    upgrade_report(row["ours"][2])["trackers"],
                    upgrade_report(row["baseline"][2])["trackers"],
                )
                notes.append(f"{stack}: ours and baseline reports {'equal' if agree else 'DIFFER'}")
            notes.append(f"{stack}: tracker T0 {headline(stack, row['ours'][2])}")
            rows.append(row)
    print(
        f"{args.trackers} trackers; minimum of {args.repeats} runs each; "
        f"{'toolkit ' + str(args.vot) if not args.no_toolkit else 'no toolkit'}"
    )
    print()
    head = "| stack | trackers | sequences | frames | toolkit (s) |"
    for label in repos:
        head += f" {label} in-process (s) | {label} cold CLI (s) | toolkit / {label} cold |"
    print(head)
    print("|" + "---|" * (5 + 3 * len(repos)))
    for row in rows:
        tk = row.get("toolkit", np.nan)
        line = f"| {row['stack']} | {args.trackers} | {row['sequences']} | {row['frames']} |"
        line += f" {tk:.3f} |"
        for label in repos:
            tin, tcold, _ = row[label]
            line += f" {tin:.3f} | {tcold:.3f} | {tk / tcold:.1f} |"
        print(line)
    print()
    for n in notes:
        print(f"- {n}")


if __name__ == "__main__":
    main()
