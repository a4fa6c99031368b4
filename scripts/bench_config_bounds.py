"""The cost of one frame with each costly config key at the end of its declared range.

    python scripts/bench_config_bounds.py ../shared/data/otb/Deer [--frames 8]

Each row is the default configuration with ``max_upsample = 100`` (the target really measures
``template_px`` working pixels, as the shape and colour presets have it; the default cap only
makes frames cheaper) and one key (or a key and the key it needs: ``search_factor`` with
``max_search_factor``, ``dsst_scales`` with ``scale_model = "dsst"``) at the end of its range
that costs most. Each runs in its own process, one thread: ``init`` and ``--frames`` updates; the
table gives the slowest update's wall time, its CPU time (the process's, every thread: what
other processes on a busy machine do not inflate) and the process's peak resident memory. The
ranges in ``tosd_track/tracker/config.py`` are chosen so that every row stays under the budget of
1 s and 1 GiB a frame (``docs/config.md``). A ``lost`` row forces a lost target (every frame
below the lost bar), so that the full-frame search of ``redetect_tiles`` runs every frame.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tosd_track.tracker.config import TrackerConfig

BASE: dict[str, Any] = {"max_upsample": 100.0}
LOST: dict[str, Any] = {"lost_threshold": 1.0, "update_threshold": 1.0, "redetect_after": 1}


def _hi(key: str) -> Any:
    """The upper end of ``key``'s declared range, in the field's type."""
    f = next(f for f in dataclasses.fields(TrackerConfig) if f.name == key)
    hi = f.metadata["range"].hi
    return (int(hi),) * 3 if isinstance(f.default, tuple) else type(f.default)(hi)


#: each costly key's worst setting, by row name
ROWS: dict[str, dict[str, Any]] = {
    "defaults": {},
    "template_px": {"template_px": _hi("template_px")},
    "search_factor": {
        "search_factor": _hi("search_factor"),
        "max_search_factor": _hi("search_factor"),
    },
    "dcf_padding": {"dcf_padding": _hi("dcf_padding")},
    "dcf_stride = 1": {"dcf_stride": 1},
    "n_candidates": {"n_candidates": _hi("n_candidates")},
    "superpixel_size (min)": {"superpixel_size": 2},
    "superpixel_iterations": {"superpixel_iterations": _hi("superpixel_iterations")},
    "superpixel_algorithm = mslic": {"superpixel_algorithm": "mslic"},
    "color_bins": {"color_bins": _hi("color_bins")},
    "shape_radial_bins": {"shape_radial_bins": _hi("shape_radial_bins")},
    "shape_angular_bins": {"shape_angular_bins": _hi("shape_angular_bins")},
    "shape_points": {"shape_points": _hi("shape_points")},
    "shape_neighbors": {"shape_neighbors": _hi("shape_neighbors")},
    "dsst_scales": {"scale_model": "dsst", "dsst_scales": _hi("dsst_scales")},
    "lost, redetect_tiles": {**LOST, "redetect_tiles": _hi("redetect_tiles")},
    "lost, max_search_factor": {**LOST, "max_search_factor": _hi("max_search_factor")},
}


def _one(sequence: str, frames: int, overrides: dict[str, Any]) -> dict[str, float]:
    from tosd_track.datasets import load_otb_sequence
    from tosd_track.execution.threads import single_thread
    from tosd_track.tracker.tosd_tracker import Tracker

    seq = load_otb_sequence(Path(sequence))[0]
    images = [seq.frame(i) for i in range(frames + 1)]
    cfg = dataclasses.replace(TrackerConfig(), **{**BASE, **overrides})
    wall, cpu = 0.0, 0.0
    with single_thread():
        tracker = Tracker(cfg)
        tracker.init(images[0], seq.init_box)
        for img in images[1:]:
            t0, c0 = time.perf_counter(), time.process_time()
            tracker.update(img)
            wall = max(wall, time.perf_counter() - t0)
            cpu = max(cpu, time.process_time() - c0)
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {"wall_s": wall, "cpu_s": cpu, "peak_mib": peak_mib}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sequence", help="an OTB sequence folder")
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--one", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one is not None:
        print(json.dumps(_one(args.sequence, args.frames, json.loads(args.one))))
        return
    print("| setting | slowest frame, wall s | its CPU s | peak memory MiB |")
    print("|---|---|---|---|")
    for name, overrides in ROWS.items():
        cmd = [sys.executable, __file__, args.sequence, "--frames", str(args.frames)]
        out = subprocess.run([*cmd, "--one", json.dumps(overrides)], capture_output=True, text=True)
        if out.returncode != 0:
            print(f"| {name} | failed: {out.stderr.strip().splitlines()[-1:]} | | |", flush=True)
            continue
        r = json.loads(out.stdout)
        print(
            f"| {name} | {r['wall_s']:.3f} | {r['cpu_s']:.3f} | {r['peak_mib']:.0f} |", flush=True
        )


if __name__ == "__main__":
    main()
