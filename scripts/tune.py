"""Tune the default tracker with leave-sequences-out cross-validation, and ablate its parts.

    python scripts/tune.py ../shared/data/otb                         # run the search, print
    python scripts/tune.py ../shared/data/otb --write out/tuned.toml  # ... and write the choice
    python scripts/tune.py ../shared/data/otb --make-folds 5          # write the fold file once

Every candidate of the search space (``configs/tune/space.toml``: the default, each key
of ``[search]`` at each of its values, each ``[ablations]`` and ``[combined]`` entry: several keys
at once) runs once on every sequence
of the folds (``configs/bench/folds.toml``) through ``tosd-track bench`` (its workers, its
resumable results under ``--out``), beside ``cv:CSRT``; the peers' published results
(``--peers``) are scored with the same scorer. Then
:func:`tosd_track.evaluation.crossval.cross_validate` chooses, for each fold, the candidate
best on the other folds and scores the fold with it: the cross-validated SR. The tables:

* the cross-validated SR beside the all-sequence SR of the candidate best on all (gap over 0.03:
  the choice is fit to the data), CSRT and the peers, overall and per fold;
* each key's effect on the cross-validated figure (the default against the default plus that
  key's values): under 0.005 it is not a tuning key;
* each ablation against the default;
* per sequence: the shipped choice, the default, CSRT and the peers.

``--write FILE`` writes the chosen setting (a variant of ``fusion``, its cross-validated figure
in the header) only after a complete cross-validation; a search with missing runs writes
nothing. ``--no-run`` scores what is already under ``--out``.
"""

from __future__ import annotations

import argparse
import math
import shlex
import statistics
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tosd_track.commands.bench import BenchConfig, run_benchmark, tracker_folder
from tosd_track.datasets import Sequence, load_otb
from tosd_track.errors import ConfigError
from tosd_track.evaluation.crossval import (
    CrossValidation,
    SequenceFacts,
    balanced_folds,
    cross_validate,
    folds_toml,
    load_folds,
    mean_score,
)
from tosd_track.files.atomic import atomic_write_text
from tosd_track.metrics.ope import score_sequence
from tosd_track.results.otb import find_one_pass_result, read_otb_result, read_times
from tosd_track.tracker.config import TrackerConfig, _read_toml

ROOT = Path(__file__).resolve().parents[1]
PEER = "cv:CSRT"
DEFAULT = "default"


@dataclass(frozen=True)
class Scores:
    """One tracker's per-sequence SR, PR@20 and FPS (NaN where it has no result)."""

    sr: dict[str, float]
    pr: dict[str, float]
    fps: dict[str, float]


@dataclass(frozen=True)
class Space:
    """The candidates of one or more search-space files.

    Attributes:
        keys: candidate name -> every key it sets (its file's ``base`` included), the default
            first.
        per_fold: the ``[per_fold]`` candidates (``{fold}`` in a string value: the fold scored).
        effects: ``(base candidate, key, candidates varying it)``, for the key-effect table.
        ablations: the ``[ablations]`` and ``[combined]`` candidates.
    """

    keys: dict[str, dict[str, Any]]
    per_fold: dict[str, dict[str, Any]]
    effects: list[tuple[str, str, list[str]]]
    ablations: list[str]


def _name(keys: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in keys.items()) if keys else DEFAULT


def candidates(space_paths: list[Path]) -> Space:
    """The candidates of search-space files. Each file may set ``base`` (a table of keys: a
    later round, centred on an earlier round's choice); its ``[search]`` keys are then varied
    one at a time around that base, and the base itself is a candidate."""
    space = Space({DEFAULT: {}}, {}, [], [])
    for space_path in space_paths:
        data = _read_toml(space_path)
        unknown = sorted(set(data) - {"base", "search", "ablations", "combined", "per_fold"})
        if unknown:
            raise ConfigError(f"{space_path}: unknown tables: {', '.join(unknown)}")
        base = data.get("base", {})
        if not isinstance(base, dict):
            raise ConfigError(f"{space_path}: base must be a table of keys")
        base_name = _name(base)
        space.keys.setdefault(base_name, dict(base))
        prefix = "" if not base else f"{base_name}, "
        for key, values in data.get("search", {}).items():
            if not isinstance(values, list) or not values:
                raise ConfigError(f"{space_path}: search.{key} must be a list of values")
            names = []
            for v in values:
                names.append(f"{prefix}{key}={v}")
                space.keys[names[-1]] = {**base, key: v}
            space.effects.append((base_name, key, names))
        for table in ("ablations", "combined", "per_fold"):
            for name, keys in data.get(table, {}).items():
                if not isinstance(keys, dict) or not keys:
                    raise ConfigError(f"{space_path}: {table}.{name} must be a table of keys")
                if table in ("ablations", "combined"):
                    space.keys[prefix + name] = {**base, **keys}
                    space.ablations.append(prefix + name)
                else:
                    space.per_fold[prefix + name] = {**base, **keys}
        checked = {**space.keys, **{n: fold_keys(k, 1) for n, k in space.per_fold.items()}}
        for name, keys in checked.items():  # every candidate a valid config, before any run
            TrackerConfig.from_mapping(dict(keys), name, f"{space_path}: {name}")
    return space


def fold_keys(keys: dict[str, Any], fold: int) -> dict[str, Any]:
    """``keys`` with ``{fold}`` in string values replaced by ``fold``; paths made absolute."""
    out = {}
    for k, v in keys.items():
        if isinstance(v, str) and "{fold}" in v:
            v = str(Path(v.replace("{fold}", str(fold))).resolve())
        out[k] = v
    return out


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


def config_text(keys: dict[str, Any], header: str = "") -> str:
    """A ``fusion`` variant changing ``keys``."""
    lines = [f"# {h}".rstrip() for h in header.splitlines()] + ['base = "fusion"']
    lines += [f"{k} = {_toml_value(v)}" for k, v in sorted(keys.items())]
    return "\n".join(lines) + "\n"


def score_folder(folder: Path, seqs: list[Sequence]) -> Scores:
    """SR, PR@20 and FPS of the one-pass results in ``folder`` (the got10k rules)."""
    sr, pr, fps = {}, {}, {}
    for s in seqs:
        found = find_one_pass_result(folder, s.name)
        if found is None:
            continue
        score = score_sequence(read_otb_result(found.boxes), s.boxes)
        sr[s.name], pr[s.name] = score.sr, score.pr
        times_path = found.times()
        times = read_times(times_path) if times_path is not None else None
        if times is not None and np.isfinite(times).all() and times.sum() > 0:
            fps[s.name] = len(times) / float(times.sum())
    return Scores(sr, pr, fps)


def sequence_facts(seqs: list[Sequence]) -> list[SequenceFacts]:
    """Frames, greyscale and first-box size of each sequence (its first frame read once)."""
    facts = []
    for s in seqs:
        img = cv2.imread(str(s.frames[0]), cv2.IMREAD_UNCHANGED)
        grey = img.ndim == 2 or bool(
            np.array_equal(img[..., 0], img[..., 1]) and np.array_equal(img[..., 1], img[..., 2])
        )
        w, h = float(s.boxes[0][2]), float(s.boxes[0][3])
        facts.append(SequenceFacts(s.name, len(s), grey, math.sqrt(w * h)))
    return facts


def _f(v: float) -> str:
    return "-" if not math.isfinite(v) else f"{v:.3f}"


def _median(values: list[float]) -> float:
    return statistics.median(values) if values else math.nan


def report(
    cv: CrossValidation,
    table: dict[str, Scores],
    space: Space,
    folds: Any,
    peers: dict[str, Scores],
) -> str:
    """The Markdown tables (see the module docstring)."""
    names = list(folds.sequences)
    sr = {c: s.sr for c, s in table.items()}
    lines = ["## Cross-validated SR (each sequence scored by the setting chosen without it)", ""]
    lines += ["| | SR | PR@20 | median FPS |", "|---|---|---|---|"]
    cv_pr = mean_score(
        {n: table[cv.chosen[i]].pr[n] for i, g in enumerate(folds.groups) for n in g}, names
    )
    lines.append(f"| tosd, cross-validated | **{cv.score:.3f}** | {cv_pr:.3f} | |")
    best = table[cv.best]
    lines.append(
        f"| tosd, `{cv.best}` on all {len(names)} (chosen on them) | {cv.best_score:.3f} | "
        f"{mean_score(best.pr, names):.3f} | {_median(list(best.fps.values())):.0f} |"
    )
    d = table[DEFAULT]
    lines.append(
        f"| tosd:fusion (default, untuned) | {mean_score(d.sr, names):.3f} | "
        f"{mean_score(d.pr, names):.3f} | {_median(list(d.fps.values())):.0f} |"
    )
    for p, s in peers.items():
        fps = _median(list(s.fps.values()))
        shown = f"{fps:.0f}" if math.isfinite(fps) else "-"
        lines.append(
            f"| {p} | {mean_score(s.sr, names):.3f} | {mean_score(s.pr, names):.3f} | {shown} |"
        )
    lines += ["", f"gap (all-sequence minus cross-validated): {cv.gap:+.3f}", ""]
    lines += [
        "| fold | sequences | chosen on the others | held-out SR | default | "
        + " | ".join(peers)
        + " |",
        "|---|---|---|---|---|" + "---|" * len(peers),
    ]
    for i, g in enumerate(folds.groups):
        cells = [_f(mean_score(s.sr, g)) for s in peers.values()]
        lines.append(
            f"| {i + 1} | {', '.join(g)} | `{cv.chosen[i]}` | {_f(mean_score(cv.held_out, g))} | "
            f"{_f(mean_score(d.sr, g))} | " + " | ".join(cells) + " |"
        )
    lines += ["", "## Each key's effect on the cross-validated SR", ""]
    lines += [
        "| around | key | values | CV SR with them | effect | tuning key? |",
        "|---|---|---|---|---|---|",
    ]
    for base_name, key, cands in space.effects:
        base = cross_validate({base_name: sr[base_name]}, folds).score
        sub = {base_name: sr[base_name], **{c: sr[c] for c in cands}}
        eff = cross_validate(sub, folds).score - base
        vals = ", ".join(c.rsplit("=", 1)[1] for c in cands)
        lines.append(
            f"| `{base_name}` | `{key}` | {vals} | {base + eff:.3f} | {eff:+.3f} | "
            f"{'yes' if abs(eff) >= 0.005 else 'no (< 0.005)'} |"
        )
    lines += [
        "",
        "## Ablations, combined and per-fold candidates (all sequences; a fixed setting's CV SR is its mean)",
        "",
    ]
    lines += [
        "| part switched off, or keys combined | keys | SR | vs default | median FPS |",
        "|---|---|---|---|---|",
    ]
    for c in [*space.ablations, *space.per_fold]:
        s, k = table[c], space.keys.get(c, space.per_fold.get(c, {}))
        lines.append(
            f"| {c} | `{', '.join(f'{a}={_toml_value(b)}' for a, b in k.items())}` | "
            f"{mean_score(s.sr, names):.3f} | {mean_score(s.sr, names) - mean_score(d.sr, names):+.3f} | "
            f"{_median(list(s.fps.values())):.0f} |"
        )
    lines += ["", "## Per sequence: SR (PR@20)", ""]
    cols = {"held-out choice": None, "default": DEFAULT, **{p: p for p in peers}}
    lines += [
        "| sequence | fold | " + " | ".join(cols) + " | default FPS |",
        "|---|---|" + "---|" * (len(cols) + 1),
    ]
    for i, g in enumerate(folds.groups):
        for n in g:
            cells = [f"{cv.held_out[n]:.3f} ({table[cv.chosen[i]].pr[n]:.3f})"]
            cells.append(f"{d.sr[n]:.3f} ({d.pr[n]:.3f})")
            cells += [
                f"{_f(s.sr.get(n, math.nan))} ({_f(s.pr.get(n, math.nan))})" for s in peers.values()
            ]
            lines.append(
                f"| {n} | {i + 1} | " + " | ".join(cells) + f" | {_f(d.fps.get(n, math.nan))} |"
            )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path, help="OTB folder")
    ap.add_argument("--folds", type=Path, default=ROOT / "configs/bench/folds.toml")
    ap.add_argument(
        "--space",
        type=Path,
        action="append",
        help="search-space file (repeat for later rounds; default configs/tune/space.toml)",
    )
    ap.add_argument("--out", type=Path, default=Path("out/tune"))
    ap.add_argument(
        "--peers", type=Path, default=None, help="published results, a folder per tracker"
    )
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--no-run", action="store_true", help="score what is under --out")
    ap.add_argument("--write", type=Path, default=None, help="write the chosen setting here")
    ap.add_argument("--make-folds", type=int, metavar="K", help="write K balanced folds to --folds")
    args = ap.parse_args(argv)
    try:
        return _main(args)
    except (ConfigError, ValueError) as exc:
        print(f"tune: {exc}", file=sys.stderr)
        return 2


def _main(args: argparse.Namespace) -> int:
    seqs = load_otb(args.data)
    if args.make_folds:
        facts = sequence_facts(seqs)
        folds = balanced_folds(facts, args.make_folds, str(args.folds))
        header = (
            f"Fixed folds for leave-sequences-out tuning (scripts/tune.py), written once by\n"
            f"  python scripts/tune.py {args.data} --make-folds {args.make_folds}\n"
            "balanced in grey/colour, target size and length from those facts alone (no score)."
        )
        atomic_write_text(args.folds, folds_toml(folds, {f.name: f for f in facts}, header))
        print(args.folds.read_text(), end="")
        return 0
    folds = load_folds(args.folds, [s.name for s in seqs])  # a missing sequence: refused here
    wanted = set(folds.sequences)
    seqs = [s for s in seqs if s.name in wanted]
    space = candidates(args.space or [ROOT / "configs/tune/space.toml"])
    cfg_dir = (args.out / "configs").resolve()
    names = {}
    for c, keys in space.keys.items():
        path = cfg_dir / f"{c}.toml"
        names[c] = f"tosd:{path}"
        if not args.no_run:
            text = config_text(keys, f"tune.py candidate {c}")
            if not path.is_file() or path.read_text() != text:
                atomic_write_text(path, text)
    bench_out = args.out / "bench"
    if not args.no_run:
        run_benchmark(
            BenchConfig(
                kind="otb",
                data=args.data,
                trackers=(*names.values(), PEER),
                out=bench_out,
                sequences=tuple(s.name for s in seqs),
                workers=args.workers,
            ),
        )
    results = bench_out / "results"
    table = {c: score_folder(results / tracker_folder(n), seqs) for c, n in names.items()}
    for c, keys in space.per_fold.items():  # each fold run with the part trained without it
        table[c] = Scores({}, {}, {})
        for i, group in enumerate(folds.groups):
            path = cfg_dir / f"{c}.fold{i + 1}.toml"
            name = f"tosd:{path}"
            part = [s for s in seqs if s.name in group]
            if not args.no_run:
                atomic_write_text(path, config_text(fold_keys(keys, i + 1), f"{c}, fold {i + 1}"))
                run_benchmark(
                    BenchConfig(
                        kind="otb",
                        data=args.data,
                        trackers=(name,),
                        out=bench_out,
                        sequences=tuple(group),
                        workers=args.workers,
                    )
                )
            got = score_folder(results / tracker_folder(name), part)
            table[c].sr.update(got.sr), table[c].pr.update(got.pr), table[c].fps.update(got.fps)
    peers = {PEER: score_folder(results / tracker_folder(PEER), seqs)}
    if args.peers is not None:
        for d in sorted(p for p in args.peers.iterdir() if p.is_dir()):
            peers[d.name] = score_folder(d, seqs)
    cv = cross_validate({c: s.sr for c, s in table.items()}, folds)  # refuses missing runs
    text = report(cv, table, space, folds, peers)
    print(text, end="")
    atomic_write_text(args.out / "tune.md", text)
    if args.write is not None:
        cmd = "python scripts/tune.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
        header = (
            f"Chosen by scripts/tune.py on the folds of {args.folds.name}: `{cv.best}`.\n"
            f"cross-validated SR {cv.score:.3f}, all-sequence SR {cv.best_score:.3f} "
            f"(gap {cv.gap:+.3f}) over {len(folds.sequences)} sequences\n  {cmd}"
        )
        best = space.keys.get(cv.best, space.per_fold.get(cv.best, {}))
        atomic_write_text(args.write, config_text(best, header))
        print(f"wrote {args.write}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
