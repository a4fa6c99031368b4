"""TraX server: the official VOT toolkit runs our tracker through it.

    python -m tosd_track.integrations.trax        # or: tosd-track trax --config fusion

The configuration comes from ``--config`` or the ``TOSD_TRACK_CONFIG`` environment variable
(default ``fusion``). The server accepts rectangles and polygons (a polygon is converted to its
bounding rectangle, as the VOT toolkit converts regions for rectangle trackers) and image paths;
it answers every frame with a rectangle and the match score as the ``confidence`` property.
A client that sends another region or image type gets a TraX error and the server ends.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

from ..config import TrackerConfig
from ..datasets.sequence import read_image
from ..errors import ConfigError
from ..tracker import Tracker

__all__ = ["serve"]


def _box(region: object) -> tuple[float, float, float, float]:
    import trax

    if region.type == trax.Region.RECTANGLE:  # type: ignore[attr-defined]
        x, y, w, h = region.bounds()  # type: ignore[attr-defined]
        return float(x), float(y), float(w), float(h)
    if region.type == trax.Region.POLYGON:  # type: ignore[attr-defined]
        pts = np.array(list(region), dtype=np.float64)  # type: ignore[call-overload]
        x0, y0 = pts.min(axis=0)
        x1, y1 = pts.max(axis=0)
        return float(x0), float(y0), float(x1 - x0), float(y1 - y0)
    raise ValueError(f"unsupported region type {region.type!r} (expected rectangle or polygon)")  # type: ignore[attr-defined]


def _path(images: dict) -> str:
    import trax

    image = images.get(trax.ImageChannel.COLOR)
    kind = None if image is None else image.type
    kind = kind() if callable(kind) else kind  # a method on vot-trax's FileImage, else a property
    if image is None or kind != trax.Image.PATH:
        raise ValueError(f"unsupported image type {kind!r} (expected a color image path)")
    return str(image.path())


def serve(config: str | TrackerConfig = "fusion") -> None:
    """Serve one TraX session until the client quits."""
    try:
        import trax
    except ImportError:
        raise ConfigError(
            "the TraX server needs the vot-trax package: pip install 'tosd-track[vot]'"
        ) from None
    tracker = Tracker(config)
    with trax.Server(
        [trax.Region.RECTANGLE, trax.Region.POLYGON],
        [trax.Image.PATH],
        ["color"],
        tracker_name="tosd-track",
        tracker_family="TOSD",
    ) as server:
        while True:
            try:
                request = server.wait()
            except trax.TraxException:  # the client went away without a quit message
                return
            if request.type == trax.TraxStatus.QUIT:
                return
            try:
                frame = read_image(Path(_path(request.image)))
                if request.type == trax.TraxStatus.INITIALIZE:
                    box = _box(request.objects[0][0])
                    tracker.init(frame, box)
                    score = 1.0
                else:
                    res = tracker.update(frame)
                    box, score = res.box, res.score
            except (ValueError, IndexError) as exc:  # bad input from the client: a TraX error
                server.quit(reason=str(exc))
                return
            server.status([(trax.Rectangle.create(*box), {"confidence": float(score)})])


def main() -> None:
    config = os.environ.get("TOSD_TRACK_CONFIG", "fusion")
    args = sys.argv[1:]
    if len(args) == 2 and args[0] == "--config":
        config = args[1]
    serve(config)


if __name__ == "__main__":
    main()
