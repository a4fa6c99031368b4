"""Track one object with the ``Tracker`` class and print its boxes.

    python examples/track_video.py [VIDEO_OR_FRAME_FOLDER [x,y,w,h]] [--frames N] [--demo]

With no argument it tracks the shared OTB sequence ``Crossing`` (``../shared/data/otb``) when it
is there, otherwise (or with ``--demo``) the generated demo scene
(``tosd_track.commands.demo.demo_sequence``). A video file or
a folder of frames needs the initial box ``x,y,w,h`` (pixels in the first frame); an OTB or VOT
sequence folder starts from its first ground-truth box.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterator
from itertools import islice
from pathlib import Path

import numpy as np

from tosd_track import Tracker
from tosd_track.datasets import load_otb_sequence, load_vot_sequence, open_frames
from tosd_track.errors import TosdError

CROSSING = Path(__file__).resolve().parents[1].parent / "shared/data/otb/Crossing"

Box = tuple[float, float, float, float]


def frames_and_box(
    source: str | None, box: str | None, demo: bool = False
) -> tuple[Iterator[np.ndarray], Box, str]:
    """The frames to track, the initial box and a name for them."""
    if source is None:
        if CROSSING.is_dir() and not demo:
            source = str(CROSSING)
        else:
            from tosd_track.commands.demo import demo_sequence

            frames, boxes = demo_sequence(n_frames=60)
            x, y, w, h = (float(v) for v in boxes[0])
            return iter(frames), (x, y, w, h), "demo scene"
    path = Path(source)
    if box is None and path.is_dir():  # a sequence folder gives its own first box
        for load in (load_otb_sequence, load_vot_sequence):
            try:
                seq = load(path)
            except TosdError:
                continue
            seq = seq[0] if isinstance(seq, list) else seq
            assert seq.init_box is not None
            return seq.iter_frames(), seq.init_box, seq.name
    if box is None:
        sys.exit(f"{source}: give the initial box x,y,w,h")
    x, y, w, h = (float(v) for v in box.replace(" ", ",").split(","))
    return iter(open_frames(source)), (x, y, w, h), path.name


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source", nargs="?", help="video file, folder of frames or sequence folder")
    ap.add_argument("box", nargs="?", help="initial box x,y,w,h (pixels)")
    ap.add_argument("--frames", type=int, help="track only the first N frames")
    ap.add_argument("--config", default="fusion", help="tracker configuration")
    ap.add_argument("--demo", action="store_true", help="track the generated demo scene")
    args = ap.parse_args()

    try:
        frames, box, name = frames_and_box(args.source, args.box, args.demo)
        tracker = Tracker(config=args.config)
        n = lost = 0
        for i, frame in enumerate(islice(frames, args.frames)):
            n += 1
            if i == 0:
                tracker.init(frame, box)
                print(f"{name}: frame 0 init at {box}")
                continue
            result = tracker.update(frame)
            lost += result.lost
            x, y, w, h = result.box
            print(
                f"frame {i}: box {x:.1f},{y:.1f},{w:.1f},{h:.1f} score {result.score:.2f}"
                + (" LOST" if result.lost else "")
            )
    except TosdError as exc:  # a missing file, a bad box...: one line, no traceback
        sys.exit(f"error: {exc}")
    print(f"{n} frames, lost in {lost}")


if __name__ == "__main__":
    main()
