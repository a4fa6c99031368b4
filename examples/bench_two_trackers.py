"""Benchmark two trackers from Python: ``BenchConfig`` + ``run_benchmark``, then the table.

    python examples/bench_two_trackers.py [--data OTB_FOLDER] [--sequences Crossing ...]
        [--trackers tosd:color cv:KCF] [--out out/example-bench] [--demo [--frames N]]

With no ``--data`` it runs on the shared OTB sequence ``Crossing`` (``../shared/data/otb``) when
it is there, otherwise (or with ``--demo``) on a small dataset written from the generated demo scene
(``tosd_track.commands.demo.demo_sequence``) into a temporary folder in the OTB layout.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import cv2

from tosd_track.commands.bench import BenchConfig, run_benchmark
from tosd_track.errors import TosdError
from tosd_track.report.tables import report_table

SHARED_OTB = Path(__file__).resolve().parents[1].parent / "shared/data/otb"


def write_demo_dataset(root: Path, n_frames: int) -> Path:
    """The demo scene as one OTB sequence ``Demo`` (``img/0001.jpg``..., ``groundtruth_rect.txt``)."""
    from tosd_track.commands.demo import demo_sequence

    frames, boxes = demo_sequence(n_frames=n_frames)
    seq = root / "Demo"
    (seq / "img").mkdir(parents=True, exist_ok=True)
    for i, frame in enumerate(frames):
        cv2.imwrite(str(seq / "img" / f"{i + 1:04d}.jpg"), frame)
    (seq / "groundtruth_rect.txt").write_text(
        "".join(",".join(f"{v:g}" for v in b) + "\n" for b in boxes)
    )
    return root


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, help="OTB dataset folder")
    ap.add_argument("--sequences", nargs="+", help="run only these sequences")
    ap.add_argument("--trackers", nargs=2, default=["tosd:color", "cv:KCF"], metavar="NAME")
    ap.add_argument("--out", type=Path, default=Path("out/example-bench"))
    ap.add_argument("--demo", action="store_true", help="run on the generated demo scene")
    ap.add_argument("--frames", type=int, default=40, help="length of the generated sequence")
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        data, sequences = args.data, args.sequences
        if data is None and (SHARED_OTB / "Crossing").is_dir() and not args.demo:
            data, sequences = SHARED_OTB, sequences or ["Crossing"]
        elif data is None:
            data = write_demo_dataset(Path(tmp), args.frames)
        try:
            cfg = BenchConfig(
                kind="otb",
                data=data,
                trackers=tuple(args.trackers),
                out=args.out,
                sequences=tuple(sequences) if sequences else None,
                workers=1,
                force=True,  # run again even if an earlier run left results in --out
            )
            report = run_benchmark(cfg, log=lambda message: None)
        except TosdError as exc:  # an unknown tracker, a missing folder...: one line
            raise SystemExit(f"error: {exc}") from None
    print(report_table(report, per_sequence=True))
    for name, t in report["trackers"].items():
        ope = t["onepass"]  # the one-pass stack's experiment
        print(f"{name}: success AUC {ope['sr']:.3f} over {ope['sequences_scored']} sequence(s)")
    print(f"report: {cfg.out / 'report.json'}")


if __name__ == "__main__":
    main()
