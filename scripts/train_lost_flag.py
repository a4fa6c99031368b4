"""Train the lost flag's logistic model with leave-sequences-out folds, and measure it.

    python scripts/train_lost_flag.py ../shared/data/otb                  # measure (CV) only
    python scripts/train_lost_flag.py ../shared/data/otb --write          # ... and ship it

Runs the default tracker (its boxes do not depend on the flag) once over every sequence of the
folds (``configs/bench/folds.toml``; ``--workers`` processes, one thread each), recording each
frame's signals (:data:`tosd_track.tracker.lost.SIGNALS`), the hysteresis's flag and the IoU
with the truth (cached under ``--out``). The label is "IoU is 0"; frames with an unknown truth
are left out. For each fold a model is fitted on the other folds and applied to the fold: the
pooled held-out precision and recall are the figures that count, printed beside the
hysteresis's alone. The model is an L2-regularised logistic regression; its threshold is the
one with the best F0.5 on the data it is fitted on (a flag a user can trust: precision weighs
twice recall), and its regularisation (:data:`L2_CHOICES`) and whether to leave out the scale
(:data:`OPTIONAL_SIGNALS`), or no model at all (threshold 1: the hysteresis alone), are chosen
by an inner leave-one-fold-out on the training folds only (nested cross-validation, the same
F0.5).
``--augment K`` adds, to the data each model is fitted on, K runs of every training sequence
started from a perturbed first box (:data:`PERTURBATIONS`, OTB's SRE): failures beyond the few
one-pass runs that fail. ``--write`` does the same choice on every fold, fits the model on all
of them and writes
``tosd_track/weights/lost_flag.json`` with the cross-validated figures in its provenance.
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import shlex
import sys
from concurrent.futures import ProcessPoolExecutor
from contextlib import closing
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tosd_track.datasets import Sequence, load_otb
from tosd_track.errors import ConfigError
from tosd_track.evaluation.crossval import Folds, load_folds
from tosd_track.evaluation.runner import (
    SRE_PERTURBATIONS,
    OnePassSchedule,
    prefetch_frames,
    run_frames,
    sre_init_boxes,
)
from tosd_track.execution.threads import single_thread
from tosd_track.files.atomic import atomic_write_bytes, atomic_write_text
from tosd_track.regions.overlap import box_iou
from tosd_track.tracker.config import load_config
from tosd_track.tracker.lost import LOST_WEIGHTS, SIGNALS, LostModel
from tosd_track.tracker.tosd_tracker import Tracker

ROOT = Path(__file__).resolve().parents[1]
#: regularisation strengths tried (on standardised signals); the inner folds choose
L2_CHOICES = (0.1, 1.0, 10.0, 100.0)
#: signals the model may leave out, chosen by the inner folds like the L2: a target may zoom
#: legitimately, so its scale is evidence of a lost target only where the folds say so
OPTIONAL_SIGNALS = ((), ("log_scale",))
BETA = 0.5  # F-beta of the threshold and of the inner choice: precision weighs twice recall


#: the OTB spatial-robustness (SRE) perturbations of the first box (of
#: :data:`~tosd_track.evaluation.runner.SRE_PERTURBATIONS`) used, in this order, to make more
#: training runs: they drift where the one-pass run does not, so every fold has failures to
#: learn from. Only training folds' perturbed runs are fitted on; every figure is on the
#: one-pass runs.
PERTURBATIONS = ("shift down-right", "shift up-left", "shift up-right", "scale 0.8", "scale 1.2")


def perturbed(box: tuple[float, float, float, float], k: int) -> tuple[float, float, float, float]:
    """The first box under perturbation ``k`` of :data:`PERTURBATIONS` (``k = 0``: as given)."""
    if k == 0:
        return box
    names = [p[0] for p in SRE_PERTURBATIONS]
    return sre_init_boxes(box)[names.index(PERTURBATIONS[k - 1])]


def record(seq: Sequence, cache: Path, k: int = 0) -> dict[str, NDArray[np.float64]]:
    """Signals ``(N, S)``, the hysteresis flag ``(N,)`` and the IoU ``(N,)`` of the default
    tracker on ``seq``'s update frames with a known truth, started on the first box under
    perturbation ``k`` (cached as ``<cache>/<seq>.npz``, ``<cache>/<seq>.sre<k>.npz``)."""
    path = cache / (f"{seq.name}.npz" if k == 0 else f"{seq.name}.sre{k}.npz")
    if path.is_file():
        with np.load(path) as data:
            return {k: data[k] for k in data.files}
    cfg = dataclasses.replace(load_config("fusion"), lost_flag="hysteresis")
    tracker = Tracker(cfg)
    assert seq.init_box is not None
    x, held, iou = [], [], []
    start = perturbed(tuple(float(v) for v in seq.init_box), k)  # type: ignore[arg-type]
    with single_thread(), closing(prefetch_frames(seq)) as frames:
        for step in run_frames(tracker, frames, OnePassSchedule(start)):
            gt = seq.boxes[step.index]
            res = step.result
            if res is None or not (np.isfinite(gt).all() and gt[2] > 0 and gt[3] > 0):
                continue
            x.append(res.signals)
            held.append(float(res.lost))
            iou.append(float(box_iou(np.asarray(res.box, float)[None], gt[None])[0]))
    out = {
        "x": np.array(x, float).reshape(-1, len(SIGNALS)),
        "held": np.array(held),
        "iou": np.array(iou),
    }
    buffer = io.BytesIO()
    np.savez(buffer, **out)
    atomic_write_bytes(path, buffer.getvalue())
    return out


def fit(
    x: NDArray[np.float64],
    y: NDArray[np.bool_],
    l2: float,
    without: tuple[str, ...] = (),
    held: NDArray[np.bool_] | None = None,
) -> LostModel:
    """L2 logistic regression on standardised ``x`` (Newton steps), its threshold the one with
    the best F-beta of the reported flag (the model's or ``held``, the hysteresis's) on ``x``
    itself; the signals named in ``without`` get weight 0."""
    held = np.zeros(len(x), bool) if held is None else held
    x = x.copy()
    # a constant column: standardised to zeros, its weight stays at its start, 0
    x[:, [SIGNALS.index(name) for name in without]] = 0.0
    mean, scale = x.mean(axis=0), x.std(axis=0)
    scale = np.where(scale > 1e-9, scale, 1.0)
    z = np.c_[np.ones(len(x)), (x - mean) / scale]
    w = np.zeros(z.shape[1])
    reg = np.full(z.shape[1], l2)
    reg[0] = 0.0  # the bias is not shrunk
    t = y.astype(float)
    for _ in range(100):
        p = 1 / (1 + np.exp(-np.clip(z @ w, -60, 60)))
        grad = z.T @ (p - t) + reg * w
        hess = (z * (p * (1 - p))[:, None]).T @ z + np.diag(reg) + 1e-9 * np.eye(len(w))
        step = np.linalg.solve(hess, grad)
        w -= step
        if np.abs(step).max() < 1e-10:
            break
    model = LostModel(tuple(mean), tuple(scale), tuple(w[1:]), float(w[0]), 0.5)
    prob = model.probability(x)
    best_f, best_thr = -1.0, 0.5
    for thr in np.linspace(0.05, 0.95, 91):
        f = _fbeta((prob > thr) | held, y)
        if f > best_f + 1e-12:
            best_f, best_thr = f, float(thr)
    return dataclasses.replace(model, threshold=round(best_thr, 2))


def _flags(model: LostModel, run: dict[str, NDArray[np.float64]]) -> NDArray[np.bool_]:
    """The reported flag: the hysteresis's, or the model's."""
    return np.asarray((run["held"] > 0) | (model.probability(run["x"]) > model.threshold))


def fit_nested(
    runs: dict[str, dict[str, NDArray[np.float64]]],
    groups: list[tuple[str, ...]],
    extra: dict[str, list[dict[str, NDArray[np.float64]]]] | None = None,
) -> LostModel:
    """A model fitted on ``groups``' sequences (their one-pass ``runs`` and their ``extra``
    perturbed runs), its L2 chosen by leave-one-group-out on them (each inner fold judged on
    all its runs: the one-pass runs of a few folds hold too few failures to choose by);
    switched off (threshold 1: the hysteresis alone) where that scores better there."""
    extra = extra or {}

    def every(names: list[str]) -> list[dict[str, NDArray[np.float64]]]:
        return [runs[n] for n in names] + [r for n in names for r in extra.get(n, [])]

    def fitted(names: list[str], choice: tuple[float, tuple[str, ...]]) -> LostModel:
        train = every(names)
        return fit(
            np.concatenate([r["x"] for r in train]),
            np.concatenate([r["iou"] <= 0 for r in train]),
            *choice,
            held=np.concatenate([r["held"] > 0 for r in train]),
        )

    # every run of each inner fold, fold by fold: the frames each choice is judged on
    judged = [r for part in groups for r in every(list(part))]
    truth = np.concatenate([r["iou"] <= 0 for r in judged])
    # the hysteresis alone is the first choice: the model must beat it to be used
    held = np.concatenate([r["held"] > 0 for r in judged])
    best: tuple[float, tuple[float, tuple[str, ...]] | None] = (_fbeta(held, truth), None)
    for choice in [(l2, w) for w in OPTIONAL_SIGNALS for l2 in L2_CHOICES]:
        flag = []
        for i, part in enumerate(groups):
            m = fitted([n for j, g in enumerate(groups) if j != i for n in g], choice)
            flag += [_flags(m, r) for r in every(list(part))]
        score = _fbeta(np.concatenate(flag), truth)
        if score > best[0] + 1e-12:
            best = (score, choice)
    model = fitted([n for g in groups for n in g], best[1] or (L2_CHOICES[0], ()))
    return model if best[1] is not None else dataclasses.replace(model, threshold=1.0)


def _pr(flag: NDArray[np.bool_], y: NDArray[np.bool_]) -> tuple[float, float]:
    hits = float(np.sum(flag & y))
    return (
        hits / flag.sum() if flag.any() else float("nan"),
        hits / y.sum() if y.any() else float("nan"),
    )


def _fbeta(flag: NDArray[np.bool_], y: NDArray[np.bool_]) -> float:
    p, r = _pr(flag, y)
    b2 = BETA * BETA
    return 0.0 if not (p + r > 0) else (1 + b2) * p * r / (b2 * p + r)


def _table(rows: list[tuple[str, NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_]]]) -> str:
    out = [
        "| frames | IoU-0 frames | hysteresis P / R | flag (held-out model) P / R |",
        "|---|---|---|---|",
    ]
    for label, y, held, flag in rows:
        hp, hr = _pr(held, y)
        fp, fr = _pr(flag, y)
        out.append(
            f"| {label} ({len(y)}) | {int(y.sum())} | {hp:.3f} / {hr:.3f} | {fp:.3f} / {fr:.3f} |"
        )
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path)
    ap.add_argument("--folds", type=Path, default=ROOT / "configs/bench/folds.toml")
    ap.add_argument("--out", type=Path, default=Path("out/lost-flag"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--write", nargs="?", const=LOST_WEIGHTS, type=Path, default=None)
    ap.add_argument(
        "--write-folds",
        type=Path,
        default=None,
        metavar="DIR",
        help="also write each fold's held-out model as DIR/fold<K>.json (for scripts/tune.py)",
    )
    ap.add_argument(
        "--augment",
        type=int,
        default=0,
        choices=range(len(PERTURBATIONS) + 1),
        metavar="K",
        help=f"also fit on K perturbed-start runs of each training sequence (0-{len(PERTURBATIONS)})",
    )
    args = ap.parse_args(argv)
    try:
        return _main(args)
    except (ConfigError, ValueError) as exc:
        print(f"train_lost_flag: {exc}", file=sys.stderr)
        return 2


def _main(args: argparse.Namespace) -> int:
    seqs = load_otb(args.data)
    folds: Folds = load_folds(args.folds, [s.name for s in seqs])
    by_name = {s.name: s for s in seqs}
    todo = [by_name[n] for n in folds.sequences]
    jobs = [(s, k) for k in range(args.augment + 1) for s in todo]
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        done = list(pool.map(record, *zip(*[(s, args.out, k) for s, k in jobs], strict=True)))
    runs = {s.name: r for (s, k), r in zip(jobs, done, strict=True) if k == 0}
    extra: dict[str, list[dict[str, NDArray[np.float64]]]] = {}
    for (s, k), r in zip(jobs, done, strict=True):
        if k > 0:
            extra.setdefault(s.name, []).append(r)
    y = {n: r["iou"] <= 0 for n, r in runs.items()}
    flags: dict[str, NDArray[np.bool_]] = {}
    models = []
    for i, group in enumerate(folds.groups):
        model = fit_nested(runs, [g for j, g in enumerate(folds.groups) if j != i], extra)
        models.append(model)
        for n in group:
            flags[n] = _flags(model, runs[n])
    held = {n: runs[n]["held"] > 0 for n in runs}

    def pooled(
        names: tuple[str, ...],
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_]]:
        """Truth, hysteresis flag and reported flag over ``names``' frames."""
        return tuple(np.concatenate([d[n] for n in names]) for d in (y, held, flags))  # type: ignore[return-value]

    rows = [(f"fold {i + 1}", *pooled(g)) for i, g in enumerate(folds.groups)]
    all_y, _, all_flag = pooled(folds.sequences)
    rows.append(("all, held out", *pooled(folds.sequences)))
    print(_table(rows))
    print("\nper fold, the model's threshold: " + ", ".join(f"{m.threshold:.2f}" for m in models))
    cv_p, cv_r = _pr(all_flag, all_y)
    if args.write_folds is not None:
        for i, m in enumerate(models):
            provenance = {"fold": i + 1, "trained_without": list(folds.groups[i])}
            atomic_write_text(args.write_folds / f"fold{i + 1}.json", m.to_json(provenance))
    if args.write is not None:
        final = fit_nested(runs, list(folds.groups), extra)
        cmd = "python scripts/train_lost_flag.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
        provenance = {
            "command": cmd,
            "folds": args.folds.name,
            "sequences": len(folds.sequences),
            "frames": len(all_y),
            "perturbed_runs_per_sequence": args.augment,
            "cross_validated_precision": round(cv_p, 4),
            "cross_validated_recall": round(cv_r, 4),
        }
        atomic_write_text(args.write, final.to_json(provenance))
        print(f"wrote {args.write} (threshold {final.threshold:.2f})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
