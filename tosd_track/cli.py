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
    from .evaluate import score
    from .report import ope_table, vot_table

    report = score(
        args.kind,
        args.results,
        data=args.data,
        gt=args.gt,
        convention=args.convention,
        out=args.out,
    )
    table = ope_table if args.kind == "otb" else vot_table
    print(table(report, per_sequence=not args.summary))
    for w in report["warnings"]:
        print(f"warning: {w}", file=sys.stderr)
    for name, t in report["trackers"].items():
        print(
            f"{name}: {t['sequences_scored']} of {report['dataset']['sequences']} sequences scored",
            file=sys.stderr,
        )
    if args.out:
        print(f"report written to {args.out}/report.json", file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="tosd-track", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    sc = sub.add_parser(
        "score", help="score result files made elsewhere (pysot, got10k, VOT layouts)"
    )
    sc.add_argument("kind", choices=["otb", "vot"])
    sc.add_argument("--results", required=True, help="folder with one sub-folder per tracker")
    sc.add_argument("--data", help="dataset folder (OTB or VOT layout), or the images of --gt")
    sc.add_argument(
        "--gt", help="pysot dataset JSON (OTB100.json, VOT2018.json...) as ground truth"
    )
    sc.add_argument("--out", help="folder for report.json, report.md and plots")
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
