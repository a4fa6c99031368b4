"""What each subcommand does with its parsed arguments: one library call, whose outcome it
prints; the parser (:mod:`.cli`) names them."""

from __future__ import annotations

import argparse
import os
import sys

from ..errors import ConfigError


def _score(args: argparse.Namespace) -> int:
    from .score import default_out, score

    out = args.out or str(default_out("score", args.kind, args.stack))
    report = score(
        args.kind, args.results, args.data, args.gt, args.convention, out, stack=args.stack
    )
    from ..report.tables import print_outcome

    return print_outcome(report, out, not args.summary)


def _score_conventions(args: argparse.Namespace) -> int:
    from .conventions import compare_conventions

    for flag, value in (("--stack", args.stack), ("--convention", args.convention)):
        if value is not None:
            raise ConfigError(
                f"{flag} does not apply to --conventions, which scores one-pass results under "
                "each convention it names"
            )
    if args.summary:
        raise ConfigError("--summary does not apply to --conventions (its tables are overall)")
    out = args.out or os.path.join("out", f"conventions-{args.kind}")
    comparison = compare_conventions(
        args.kind, args.results, data=args.data, gt=args.gt, conventions=args.conventions, out=out
    )
    print(comparison.markdown())
    for w in comparison.warnings:
        print(f"warning: {w}", file=sys.stderr)
    print(f"tables written to {os.path.join(out, 'conventions.md')}", file=sys.stderr)
    return 0


def _bench(args: argparse.Namespace) -> int:
    from .bench import BenchConfig, run_benchmark

    if args.ray_address is not None and args.executor != "ray":
        raise ConfigError("--ray-address applies to --executor ray only")
    if args.workers is not None and args.executor == "ray":
        raise ConfigError("--workers does not apply to --executor ray (one CPU per run)")
    flags = {
        "kind": args.kind,
        "data": args.data,
        "trackers": args.trackers,
        "out": args.out,
        "gt": args.gt,
        "sequences": args.sequences,
        "workers": args.workers,
        "force": args.force or None,
        "repetitions": args.repetitions,
        "convention": args.convention,
        "compare": args.compare,
        "init": args.init,
        "stack": args.stack,
        "models": args.models,
    }
    if args.config:
        cfg = BenchConfig.from_toml(args.config, **flags)
    else:
        missing = [k.upper() for k in ("kind", "data") if not flags[k]]
        if missing:
            raise ConfigError(
                f"bench needs {' and '.join(missing)}: tosd-track bench otb|vot DATA "
                "[--trackers ...] (or tosd-track bench --config FILE)"
            )
        cfg = BenchConfig.from_toml(None, **flags)
    executor = None
    if args.executor == "ray":
        from .bench import RayExecutor

        executor = RayExecutor(args.ray_address)
    report = run_benchmark(cfg, executor)
    from ..report.tables import print_outcome

    return print_outcome(report, str(cfg.out), not args.summary, bench=True)


def _pack(args: argparse.Namespace) -> int:
    from ..errors import SubmissionError
    from ..submission import check_archive, pack

    if args.check:
        if args.results or args.archive or args.force or not args.data:
            raise ConfigError(
                f"pack {args.server} --check ARCHIVE.zip --data DATASET takes no RESULTS, OUT"
                " or --force and needs --data"
            )
        checked = check_archive(args.server, args.check, args.data)
        for problem in checked.problems:
            print(problem, file=sys.stderr)
        if not checked.ok:
            print(f"tosd-track: error: {len(checked.problems)} problem(s)", file=sys.stderr)
            return 2
        print(f"{args.check}: fit for the {args.server} server ({checked.sequences} sequences)")
        return 0
    if not args.results or not args.archive:
        raise ConfigError(
            f"pack needs RESULTS and OUT.zip: tosd-track pack {args.server} DIR OUT.zip"
        )
    try:
        packed = pack(args.server, args.results, args.archive, data=args.data, force=args.force)
    except SubmissionError as exc:
        if len(exc.problems) == 1:
            raise
        for problem in exc.problems:  # one line each
            print(problem, file=sys.stderr)
        print(
            f"tosd-track: error: {len(exc.problems)} problems, no archive written", file=sys.stderr
        )
        return 2
    against = f", checked against {packed.checked} test sequences" if packed.checked else ""
    print(f"{packed.archive}: {packed.sequences} sequences for {args.server}{against}")
    return 0


def _serve(args: argparse.Namespace) -> int:
    from .serve import serve

    def ready(url: str) -> None:
        print(f"serving {args.input} at {url} (Ctrl-C stops)", flush=True)

    serve(args.input, args.host, args.port, args.out, args.tracker, args.max_upload, ready)
    return 0


def _one_tracker(args: argparse.Namespace) -> tuple[str, str | None]:
    """``--config`` (default fusion) or ``--tracker``, not both: the config, the tracker name."""
    if args.tracker is not None and args.config is not None:
        raise ConfigError(
            "give --config or --tracker, not both (--tracker tosd:NAME is --config NAME)"
        )
    if args.models is not None and args.tracker is None:
        raise ConfigError("--models applies to --tracker cv:Nano, cv:Vit or cv:DaSiamRPN")
    return args.config or "fusion", args.tracker


def _track(args: argparse.Namespace) -> int:
    from .track import parse_box, track

    config, tracker = _one_tracker(args)
    box = parse_box(args.box) if args.box else None
    res = track(
        args.input,
        box,
        config=config,
        tracker=tracker,
        models=args.models,
        out=args.out,
        video=not args.no_video,
        progress=not args.quiet,
        max_frames=args.max_frames,
        force=args.force,
        start=args.start,
    )
    print(f"{res.frames} frames at {res.fps:.0f} fps, lost in {res.lost_frames}")
    if res.sr is not None and res.pr is not None:
        print(f"against the ground truth: SR {res.sr:.3f} (success AUC), PR@20 {res.pr:.3f}")
    print(f"boxes: {res.csv} and {res.otb}")
    if res.video:
        print(f"video: {res.video}")
    if res.interrupted:
        import signal

        signum = res.stop_signal or signal.SIGINT
        print(
            f"tosd-track: interrupted ({signal.Signals(signum).name}); the outputs hold the "
            f"{res.frames} frames tracked",
            file=sys.stderr,
        )
        # Ctrl-C is how a live source ends; a file's outputs cover only part of it (128 + the
        # signal's number: 130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP)
        return 0 if res.live else 128 + int(signum)
    return 0


def _demo(args: argparse.Namespace) -> int:
    from .demo import demo

    res = demo(out=args.out, config=args.config)
    print(
        f"demo: {res.frames} frames, success AUC {res.success_auc:.3f}, lost in {res.lost_frames}"
    )
    print(f"video: {res.video}")
    return 0


def _trax(args: argparse.Namespace) -> int:
    from ..integrations.trax import serve

    config, tracker = _one_tracker(args)
    serve(config, timeout=args.timeout, tracker=tracker, models=args.models)
    return 0


def _workspace(args: argparse.Namespace) -> int:
    from ..integrations.vot_workspace import write_workspace

    ws = write_workspace(
        args.data, args.workspace, config=args.config, force=args.force, stack=args.stack
    )
    print(f"VOT toolkit workspace written to {ws}; run: vot evaluate --workspace {ws} tosd")
    return 0
