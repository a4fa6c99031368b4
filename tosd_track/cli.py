"""The ``tosd-track`` command. It parses arguments and calls one library function per subcommand;
input errors print one line and exit with status 2, never a traceback."""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence

from .errors import TosdError

__all__ = ["main"]


def _score(args: argparse.Namespace) -> int:
    from .datasets import load_otb, load_vot
    from .report import ope_table, vot_table
    from .scoring import score_otb_results, score_vot_results

    if args.kind == "otb":
        res = score_otb_results(args.results, load_otb(args.data))
        print(ope_table(res.scores, per_sequence=not args.summary))  # type: ignore[arg-type]
    else:
        res = score_vot_results(args.results, load_vot(args.data), convention=args.convention)
        print(vot_table(res.scores))  # type: ignore[arg-type]
    for tracker, seqs in res.missing.items():
        print(
            f"warning: {tracker}: no results for {len(seqs)} sequences: {', '.join(seqs)}",
            file=sys.stderr,
        )
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="tosd-track", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    sc = sub.add_parser(
        "score", help="score result files made elsewhere (pysot, got10k, VOT layouts)"
    )
    sc.add_argument("kind", choices=["otb", "vot"])
    sc.add_argument("--results", required=True, help="folder with one sub-folder per tracker")
    sc.add_argument("--data", required=True, help="dataset folder (OTB or VOT layout)")
    sc.add_argument("--convention", choices=["vot", "pysot"], default="vot", help="VOT definitions")
    sc.add_argument("--summary", action="store_true", help="overall table only")
    sc.set_defaults(func=_score)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always")
            warnings.showwarning = lambda m, *a, **k: print(f"warning: {m}", file=sys.stderr)
            return int(args.func(args))
    except TosdError as exc:
        print(f"tosd-track: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("tosd-track: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
