"""The ``tosd-track`` command. It parses arguments and calls one library function per subcommand;
input errors print one line and exit with status 2, never a traceback."""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence
from typing import TypeAlias

from ..errors import TosdError
from ..version import __version__
from .handlers import _bench, _demo, _pack, _score, _score_conventions, _track, _trax, _workspace

__all__ = ["main"]

_DESCRIPTION = """\
Track one object through a video, a folder of frames or a sequence folder with TOSD object
descriptors, and evaluate trackers on OTB (one-pass) and VOT (supervised) datasets.
Input errors print one line and exit with status 2."""

_EPILOG = """\
examples:
  tosd-track track ../shared/data/otb/Crossing --out out/crossing
  tosd-track bench otb ../shared/data/otb --trackers tosd:fusion cv:CSRT --sequences Crossing
  tosd-track score otb --results DIR --gt OTB100.json --out out/score-otb

'tosd-track COMMAND --help' describes each command."""

#: OpenCV peers of the registry (tosd_track.peers.opencv.OPENCV_TRACKERS, which imports cv2 and
#: the tracker: too slow for --help); tests/test_newcomer.py keeps the two equal
_CV_PEERS = ("CSRT", "KCF", "MOSSE", "MedianFlow", "MIL")
#: OpenCV's learned peers (tosd_track.peers.learned.LEARNED_TRACKERS; the same test keeps them)
_CV_LEARNED = ("Nano", "Vit", "DaSiamRPN")

#: --convention of score: VOT's two, then the one-pass conventions that fit the report
#: (tosd_track.metrics.conventions; kept here so that --help imports no numpy)
_SCORE_CONVENTIONS = ("vot", "pysot", "got10k", "pytracking", "official", "official:lasot")

#: the benchmark kinds (tosd_track.evaluation.protocols.KINDS, which imports the dataset readers: too slow
#: for --help); tests/test_more_datasets.py keeps the two equal
_KINDS = tuple(
    "otb vot lasot uav123 uav123_10fps uav20l dtb70 got10k trackingnet nfs nfs240 tc128".split()
)


def _configs() -> str:
    from ..tracker.config import available_configs  # the standard library only

    return ", ".join(available_configs())


def _config_help(what: str = "tracker configuration") -> str:
    return f"{what}: {_configs()}, or a TOML path (default fusion)"


def _trackers_help() -> str:
    from ..tracker.config import available_configs

    tosd = ", ".join(f"tosd:{c}" for c in available_configs())
    cv = ", ".join(f"cv:{n}" for n in _CV_PEERS)
    learned = ", ".join(f"cv:{n}" for n in _CV_LEARNED)
    return (
        f"registry names: {tosd} (or tosd:path/to/config.toml); OpenCV peers {cv}; OpenCV's "
        f"learned {learned} (model files: --models); your own py:package.module:factory"
    )


class _TrackersHelp(argparse.Action):
    """``--trackers``/``--tracker``: its help ends with the installed entry points' names, read
    from the packages' ``entry_points.txt`` (no plugin imported) only when the help is shown."""

    _base = ""
    _names: list[str] | None = None

    @property
    def help(self) -> str:
        if self._names is None:  # argparse reads the help more than once
            from ..registry import listed_entry_point_names

            self._names = listed_entry_point_names()
        names = self._names
        return self._base + (f"; installed: {', '.join(names)}" if names else "")

    @help.setter
    def help(self, text: str) -> None:
        self._base = text

    def __call__(
        self, parser: object, namespace: object, values: object, opt: object = None
    ) -> None:
        setattr(namespace, self.dest, values)


def _models_help() -> str:
    return (
        "folder of the learned OpenCV peers' model files (default: $TOSD_TRACK_MODELS, then "
        'models = "DIR" in $XDG_CONFIG_HOME/tosd-track/config.toml)'
    )


def _bench_definitions() -> str:
    from ..tracker.config import CONFIG_DIR

    # the folder also holds the tuning folds (scripts/tune.py), which are no bench: a bench
    # definition names its dataset kind
    return ", ".join(
        f"configs/bench/{p.name}"
        for p in sorted((CONFIG_DIR / "bench").glob("*.toml"))
        if "\nkind = " in "\n" + p.read_text(encoding="utf-8")
    )


def _at_least_one(text: str) -> int:
    """argparse type: an int >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


Subparsers: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"


def _add_track(sub: Subparsers) -> None:
    tr = sub.add_parser(
        "track",
        help="track one object in a video, a frame folder, a sequence folder, a camera or a stream",
    )
    tr.add_argument(
        "input",
        help="video file, folder of frames, OTB/VOT sequence folder, camera index (0) or stream "
        "URL (http://, https://, rtsp://, file://)",
    )
    tr.add_argument(
        "--box",
        help="initial box x,y,w,h in pixels (default: a sequence's first ground truth; "
        "required for a camera or a stream)",
    )
    tr.add_argument("--config", help=_config_help())
    tr.add_argument(
        "--tracker",
        metavar="NAME",
        action=_TrackersHelp,
        help=f"track with this tracker instead of --config: {_trackers_help()}",
    )
    tr.add_argument("--models", metavar="DIR", help=_models_help())
    tr.add_argument("--out", default="out/track", help="output folder (default out/track)")
    tr.add_argument("--max-frames", type=int, metavar="N", help="stop after N frames (any source)")
    tr.add_argument(
        "--start",
        type=int,
        default=0,
        metavar="N",
        help="start at frame N (0-based; --box is the box there; default 0)",
    )
    tr.add_argument("--no-video", action="store_true", help="do not write the annotated video")
    tr.add_argument(
        "--force",
        action="store_true",
        help="replace files at the output paths (NAME.csv, .txt, .mp4) that tosd-track did not "
        "write; never an input",
    )
    tr.add_argument("--quiet", action="store_true", help="no progress bar")
    tr.set_defaults(func=_track)
    tr.epilog = (
        "Ctrl-C, SIGTERM or SIGHUP ends the run after the current frame and writes the outputs "
        "for the frames tracked (exit 0 for a camera or a stream, 128 + the signal otherwise: "
        "130, 143, 129); a second one aborts. A frame that cannot be read ends the run the same "
        "way (exit 2, the frame's file named)."
    )


def _add_serve(sub: Subparsers) -> None:
    from .handlers import _serve

    sv = sub.add_parser(
        "serve", help="a local web page: draw the box, watch it tracked, correct it, export"
    )
    sv.add_argument(
        "input",
        nargs="?",
        default=".",
        help="a folder whose videos, frame folders and sequences the page may open (nothing "
        "outside it), or one of them (default: the current folder)",
    )
    sv.add_argument("--port", type=int, default=8765, help="port (default 8765; 0: a free one)")
    sv.add_argument(
        "--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1 only)"
    )
    sv.add_argument("--out", default="out/serve", help="export folder (default out/serve)")
    sv.add_argument(
        "--tracker",
        default="tosd:fusion",
        help="the tracker the page proposes: a registry name (default tosd:fusion)",
    )
    sv.add_argument(
        "--max-upload", type=float, default=512, metavar="MB", help="upload limit (default 512)"
    )
    sv.set_defaults(func=_serve)


def _box_values_joined(argv: Sequence[str]) -> list[str]:
    """``--box -5,10,20,20`` as ``--box=-5,10,20,20``: argparse takes a value that starts with
    '-' (a negative x) for an option and refuses it."""
    out: list[str] = []
    it = iter(argv)
    for arg in it:
        if arg == "--":
            out += [arg, *it]
            break
        if arg == "--box":
            value = next(it, None)
            if value is not None and value.startswith("-") and value != "--":
                out.append(f"--box={value}")
                continue
            out += [arg] if value is None else [arg, value]
            continue
        out.append(arg)
    return out


def _add_demo_trax_workspace(sub: Subparsers) -> None:
    de = sub.add_parser("demo", help="track a generated scene (no data needed) and write the video")
    de.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    de.add_argument("--config", default="fusion", help=_config_help())
    de.set_defaults(func=_demo)

    tx = sub.add_parser("trax", help="serve the tracker over TraX (for the official VOT toolkit)")
    tx.add_argument("--config", help=_config_help())
    tx.add_argument(
        "--tracker",
        metavar="NAME",
        action=_TrackersHelp,
        help=f"serve this tracker instead of --config: {_trackers_help()}",
    )
    tx.add_argument("--models", metavar="DIR", help=_models_help())
    tx.add_argument(
        "--timeout", type=float, help="seconds to wait for each client message (default 60)"
    )
    tx.set_defaults(func=_trax)

    vw = sub.add_parser(
        "vot-workspace", help="write a VOT toolkit workspace for local VOT sequences"
    )
    vw.add_argument("data", help="VOT dataset folder (list.txt, sequence folders)")
    vw.add_argument("workspace", help="workspace folder to create")
    vw.add_argument(
        "--config", default="fusion", help=_config_help("tracker configuration the workspace runs")
    )
    vw.add_argument(
        "--force", action="store_true", help="replace a workspace this command wrote before"
    )
    vw.add_argument(
        "--stack",
        default="vot2018/shortterm",
        help="the toolkit's stack the workspace runs (default vot2018/shortterm; also "
        "vot2020/shortterm, vot2021/shortterm, vot2022/shortterm, vot2022/shorttermbox, "
        "vot2018/longterm ... vot2022/longterm)",
    )
    vw.set_defaults(func=_workspace)


def _add_score(sub: Subparsers) -> None:
    sc = sub.add_parser(
        "score", help="score result files made elsewhere (pysot, got10k, VOT layouts)"
    )
    sc.add_argument(
        "kind", choices=_KINDS, help="vot (supervised) or a one-pass dataset layout (otb, lasot...)"
    )
    sc.add_argument("--results", required=True, help="folder with one sub-folder per tracker")
    sc.add_argument("--data", help="dataset folder in KIND's layout, or the images of --gt")
    sc.add_argument(
        "--gt", help="pysot dataset JSON (OTB100.json, VOT2018.json...) as ground truth"
    )
    sc.add_argument(
        "--out",
        help="folder for report.json, report.md, plots and report.html (default out/score-KIND; "
        "with --stack NAME out/score-NAME, '/' as '-')",
    )
    sc.add_argument(
        "--convention",
        choices=_SCORE_CONVENTIONS,
        help="VOT2018: vot (default) or pysot; one-pass: got10k (default), pysot, pytracking, "
        "official (the benchmark's own code) or official:lasot",
    )
    sc.add_argument(
        "--conventions",
        nargs="+",
        metavar="NAME",
        help="one-pass: one table of the results under each convention ('all', or names) and "
        "how much of each difference every rule explains (default out: out/conventions-KIND)",
    )
    sc.add_argument("--summary", action="store_true", help="overall table only")
    sc.add_argument(
        "--stack",
        help="the VOT toolkit stack the results were made with (vot2018/shortterm, the default; "
        "vot2020/shortterm, vot2021/shortterm, vot2022/shortterm, vot2022/shorttermbox: "
        "multistart experiments; vot2018/longterm to vot2022/longterm: the longterm experiment)",
    )
    sc.set_defaults(func=lambda a: _score_conventions(a) if a.conventions else _score(a))


def _add_bench(sub: Subparsers) -> None:
    be = sub.add_parser("bench", help="run trackers on an OTB or VOT dataset and report")
    be.add_argument(
        "kind",
        nargs="?",
        choices=_KINDS,
        help="supervised (vot) or one-pass, by dataset layout (otb, lasot, uav123...)",
    )
    be.add_argument("data", nargs="?", metavar="DATA", help="dataset folder in KIND's layout")
    be.add_argument(
        "--trackers",
        nargs="+",
        metavar="NAME",
        action=_TrackersHelp,
        help=f"{_trackers_help()} (default: tosd:fusion cv:CSRT)",
    )
    be.add_argument("--models", metavar="DIR", help=_models_help())
    be.add_argument(
        "--out",
        help="output folder (results, logs, report); default out/bench-KIND, with --stack NAME "
        "out/bench-NAME ('/' as '-'); one holding another stack's or dataset's results is refused",
    )
    be.add_argument("--gt", help="pysot dataset JSON as ground truth (frames through img_names)")
    be.add_argument("--sequences", nargs="+", help="run only these sequences")
    be.add_argument(
        "--workers", type=_at_least_one, metavar="N", help="worker processes (default: the cores)"
    )
    be.add_argument(
        "--force", action="store_true", help="re-run sequences that already have results"
    )
    be.add_argument(
        "--repetitions", type=_at_least_one, metavar="N", help="VOT runs per sequence (default 1)"
    )
    be.add_argument(
        "--convention",
        choices=_SCORE_CONVENTIONS,
        help="VOT2018: vot (default) or pysot; one-pass: got10k (default), pysot, pytracking...",
    )
    be.add_argument(
        "--init",
        choices=["vot", "pysot"],
        help="VOT: a polygon's initial box: its bounding rectangle as the VOT toolkit gives it "
        "(vot, the default) or pysot's area-preserving box (pysot)",
    )
    be.add_argument("--compare", help="published results (pysot layout) to add as rows")
    be.add_argument(
        "--stack",
        help="VOT: the toolkit's stack to run, every experiment of it (vot2018/shortterm, the "
        "default: the supervised baseline; vot2020/shortterm ... vot2022/shortterm and "
        "vot2022/shorttermbox: baseline, realtime, unsupervised on a dataset with anchor.value; "
        "vot2018/longterm ... vot2022/longterm: longterm and redetection)",
    )
    be.add_argument(
        "--config",
        metavar="FILE",
        help=f"benchmark definition file (TOML, keys as the flags; e.g. {_bench_definitions()})",
    )
    be.add_argument(
        "--executor",
        choices=["local", "ray"],
        default="local",
        help="local worker processes (default) or a Ray cluster (extra 'ray')",
    )
    be.add_argument(
        "--ray-address", help="Ray cluster address (default: start or join a local one)"
    )
    be.add_argument("--summary", action="store_true", help="overall table only")
    be.set_defaults(func=_bench)


def _add_pack(sub: Subparsers) -> None:
    pk = sub.add_parser(
        "pack", help="write (or --check) a submission archive for GOT-10k or TrackingNet"
    )
    pk.add_argument("server", choices=["got10k", "trackingnet"], help="evaluation server")
    pk.add_argument(
        "results", nargs="?", help="a tracker's result folder (<seq>.txt, times/<seq>_time.txt)"
    )
    pk.add_argument("archive", nargs="?", metavar="OUT.zip", help="archive to write")
    pk.add_argument(
        "--data", help="test set folder (GOT-10k list.txt + <seq>/; TrackingNet anno/ + frames/)"
    )
    pk.add_argument(
        "--check", metavar="ARCHIVE.zip", help="validate an existing archive against --data"
    )
    pk.add_argument(
        "--force",
        action="store_true",
        help="replace an existing OUT.zip that tosd-track pack did not write (never an input)",
    )
    pk.set_defaults(func=_pack)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="tosd-track",
        description=_DESCRIPTION,
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--version", action="version", version=f"tosd-track {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    for add in (
        _add_track,
        _add_demo_trax_workspace,
        _add_score,
        _add_bench,
        _add_pack,
        _add_serve,
    ):
        add(sub)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    # FFmpeg would print its own complaint about a bad video beside ours; keep to one line
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
    args = build_parser().parse_args(_box_values_joined(sys.argv[1:] if argv is None else argv))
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
    except OSError as exc:  # a full disk, a folder made read-only while we ran...
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"tosd-track: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
