"""The VOT long-term stacks' ``redetection`` experiment: a sequence made from a sequence's first
frame (vot-toolkit 0.7.4, ``vot.experiment.transformer.Redetection``).

The toolkit makes two images from frame 0 (``W x H`` pixels) and its ground-truth region, whose
bounding rectangle ``x, y, w, h`` (0-based pixels, float32 as the toolkit stores regions) has
its centre at ``cx, cy = x + w / 2, y + h / 2``:

* ``initial``: frame 0 at ``(0, 0)`` on a black canvas of ``int(W * scaling) x int(H *
  scaling)`` pixels;
* ``redetect``: the square ``2 * halfsize`` crop of frame 0 around the centre (``halfsize =
  int(max(w, h) * scaling / 2)``; PIL's ``crop`` of ``(cx - halfsize, cy - halfsize, cx +
  halfsize, cy + halfsize)``, corners rounded half to even, black outside the frame) pasted with
  its bottom-right corner on the canvas's (clipped where it does not fit).

The toolkit then writes both as JPEG (``cv2.imwrite``, quality 95) in its cache; we write them as
lossless PNG, pixel for pixel the toolkit's images before that compression.

vot-toolkit 0.7.4 has three bugs here, checked by running its transformer (``tests/
test_toolkits.py``): its frame map is ``[0] * initialization + [1] * (2 - initialization)`` (it
uses the length of the two-frame cache, not ``length``), so with ``initialization >= 2`` the
sequence is ``initialization`` copies of ``initial`` and the target never moves; ``length`` and
``padding`` are never used; and the redetect frame's region is moved by the paste position only,
not by the paste position minus the crop's corner, so it lies off the pasted target. (Besides,
``vot evaluate`` never runs the experiment: the workspace gives its experiments their storage
after the stack made their transformers, so the transformer has no cache and fails with
"Local cache is required for redetection transformer.", votchallenge/toolkit issue 126.)

:func:`make_redetection_sequence` gives, with ``mode="toolkit"``, the toolkit's frames and
regions, bugs included; with ``mode="intended"`` (the default) ``initialization`` frames of
``initial`` then ``length - initialization`` of ``redetect``, whose region is where the pasted
target is.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import cv2
import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError, DatasetError, OutputError
from ..files.atomic import atomic_write_bytes
from ..regions.lists import POLYGON, RegionList
from ..regions.masks import MaskRegion
from .sequence import Sequence

__all__ = [
    "MODES",
    "Redetection",
    "RedetectionFrames",
    "RedetectionMode",
    "make_redetection_sequence",
    "redetection_frames",
    "toolkit_cache_name",
]

#: ``"intended"``: what the transformer means to make; ``"toolkit"``: what 0.7.4 makes
RedetectionMode = Literal["intended", "toolkit"]
MODES: tuple[RedetectionMode, ...] = ("intended", "toolkit")

#: a frame's region as :meth:`RegionList.build` takes it
Region = NDArray[np.float64] | MaskRegion

#: the generated images' file names in the output folder
INITIAL_NAME, REDETECT_NAME = "initial.png", "redetect.png"


def _is_int(v: object) -> bool:
    return isinstance(v, int | np.integer) and not isinstance(v, bool)


@dataclass(frozen=True)
class Redetection:
    """The transformer's settings, as the long-term stacks set them (the toolkit's own defaults
    differ: ``length`` 100, ``scaling`` 1).

    Attributes:
        length: frames of the intended sequence (``initialization`` of them show ``initial``).
        initialization: frames showing the target in place before it moves (>= 1).
        padding: accepted (>= 0) and, as in the toolkit, unused.
        scaling: canvas size and crop size over the frame's and the target's, 0.1 to 10.
    """

    length: int = 200
    initialization: int = 5
    padding: float = 2.0
    scaling: float = 3.0

    def __post_init__(self) -> None:
        for name in ("length", "initialization"):
            v = getattr(self, name)
            if not _is_int(v) or v < 1:
                raise ConfigError(f"redetection {name} must be an integer >= 1, got {v!r}")
        if self.initialization >= self.length:
            raise ConfigError(
                f"redetection initialization ({self.initialization}) must be less than length "
                f"({self.length})"
            )
        for name, low, high in (("padding", 0.0, np.inf), ("scaling", 0.1, 10.0)):
            v = getattr(self, name)
            ok = isinstance(v, int | float | np.number) and not isinstance(v, bool)
            if not ok or not low <= float(v) <= high:
                span = f">= {low:g}" if high == np.inf else f"between {low:g} and {high:g}"
                raise ConfigError(f"redetection {name} must be a number {span}, got {v!r}")
            object.__setattr__(self, name, float(v))
        object.__setattr__(self, "length", int(self.length))
        object.__setattr__(self, "initialization", int(self.initialization))


@dataclass(frozen=True, eq=False)
class RedetectionFrames:
    """The two generated images and where the target is in them (0-based pixels).

    Attributes:
        initial: ``(H', W', 3)`` uint8 BGR, frame 0 on the black canvas.
        redetect: the same size, the crop around the target at the bottom-right corner.
        crop: ``(left, top, right, bottom)`` of the crop in frame 0 (right and bottom
            exclusive; may reach outside the frame, which is black in the crop).
        offset: ``(x, y)`` on the canvas of the crop's top-left pixel (negative where the crop
            is larger than the canvas).
        region: frame 0's region as the toolkit holds it (float32 values; a rectangle, a polygon
            or a mask).
        toolkit_region: the redetect frame's region as vot-toolkit 0.7.4 gives it (``region``
            moved by ``offset``).
        intended_region: where the target is in ``redetect`` (``region`` moved by ``offset``
            minus the crop's corner).
    """

    initial: NDArray[np.uint8]
    redetect: NDArray[np.uint8]
    crop: tuple[int, int, int, int]
    offset: tuple[int, int]
    region: Region
    toolkit_region: Region
    intended_region: Region

    @property
    def size(self) -> tuple[int, int]:
        """The canvas ``(width, height)`` in pixels."""
        return self.initial.shape[1], self.initial.shape[0]


def _first_region(seq: Sequence) -> Region:
    """Frame 0's region as the toolkit reads it: float32 coordinates, or a mask."""
    if seq.toolkit_regions is not None and len(seq.toolkit_regions):
        item = seq.toolkit_regions.item(0)
    elif len(seq.boxes):
        item = seq.boxes[0]
    else:
        raise DatasetError(f"sequence {seq.name}: no frames")
    if isinstance(item, MaskRegion):
        return item
    if isinstance(item, int) or not np.isfinite(item).all():
        raise DatasetError(
            f"sequence {seq.name}: frame 0 has no target (unknown ground truth); the "
            "redetection sequence is made from it"
        )
    return np.asarray(item, dtype=np.float32).astype(np.float64)


def _rectangle(region: Region) -> tuple[float, float, float, float]:
    """The toolkit's ``convert(RegionType.RECTANGLE)`` of a region, in float32."""
    if isinstance(region, MaskRegion):
        left, top, right, bottom = region.bounds if region.mask.any() else (0, 0, 0, 0)
        vals = np.array([left, top, right - left, bottom - top], dtype=np.float32)
    elif len(region) == 4:
        vals = region.astype(np.float32)
    else:
        pts = region.astype(np.float32).reshape(-1, 2)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        vals = np.array([lo[0], lo[1], hi[0] - lo[0], hi[1] - lo[1]], dtype=np.float32)
    x, y, w, h = (float(v) for v in vals)
    return x, y, w, h


def _moved(region: Region, dx: int, dy: int) -> Region:
    """``region`` moved by whole pixels as the toolkit's ``move`` does (float32 sums)."""
    if isinstance(region, MaskRegion):
        return MaskRegion(region.x + dx, region.y + dy, region.mask)
    # a rectangle's x, y move (not its w, h); a polygon's every point
    shift = np.array([dx, dy, 0, 0] if len(region) == 4 else [dx, dy] * (len(region) // 2))
    shift = shift.astype(np.float32)
    return (region.astype(np.float32) + shift).astype(np.float64)


def _paste(canvas: NDArray[np.uint8], image: NDArray[np.uint8], x: int, y: int) -> None:
    """PIL's ``paste`` of ``image`` at ``(x, y)``: the part inside the canvas is copied."""
    ch, cw = canvas.shape[:2]
    ih, iw = image.shape[:2]
    x0, y0, x1, y1 = max(x, 0), max(y, 0), min(x + iw, cw), min(y + ih, ch)
    if x1 > x0 and y1 > y0:
        canvas[y0:y1, x0:x1] = image[y0 - y : y1 - y, x0 - x : x1 - x]


def redetection_frames(seq: Sequence, transformer: Redetection | None = None) -> RedetectionFrames:
    """The toolkit's two images and regions of ``seq``'s first frame (see the module docstring).

    Raises :class:`DatasetError` when frame 0 has no target, or its target or the canvas would
    be empty; a frame that cannot be read raises :class:`~tosd_track.errors.FrameError`.
    """
    t = Redetection() if transformer is None else transformer
    region = _first_region(seq)
    x, y, w, h = _rectangle(region)
    if not (w > 0 and h > 0):
        raise DatasetError(
            f"sequence {seq.name}: frame 0's target is empty ({w:g} x {h:g} px); the "
            "redetection sequence is made from it"
        )
    image = seq.frame(0)
    ih, iw = image.shape[:2]
    size = (int(iw * t.scaling), int(ih * t.scaling))
    halfsize = int(max(w, h) * t.scaling / 2)
    if halfsize < 1 or min(size) < 1:
        raise DatasetError(
            f"sequence {seq.name}: scaling {t.scaling:g} of the {w:g} x {h:g} px target in the "
            f"{iw} x {ih} frame gives an empty crop or canvas"
        )
    cx, cy = x + w / 2, y + h / 2
    # PIL's crop rounds each corner half to even, as Python's round does
    left, top = round(cx - halfsize), round(cy - halfsize)
    right, bottom = round(cx + halfsize), round(cy + halfsize)
    template = np.zeros((bottom - top, right - left, 3), dtype=np.uint8)
    _paste(template, image, -left, -top)
    initial = np.zeros((size[1], size[0], 3), dtype=np.uint8)
    _paste(initial, image, 0, 0)
    redetect = np.zeros_like(initial)
    ox, oy = size[0] - template.shape[1], size[1] - template.shape[0]
    _paste(redetect, template, ox, oy)
    return RedetectionFrames(
        initial=initial,
        redetect=redetect,
        crop=(left, top, right, bottom),
        offset=(ox, oy),
        region=region,
        toolkit_region=_moved(region, ox, oy),
        intended_region=_moved(region, ox - left, oy - top),
    )


def toolkit_cache_name(name: str, transformer: Redetection | None = None) -> str:
    """The name vot-toolkit 0.7.4 gives the generated sequence (its cache folder, and so its
    results folder): ``arg_hash(name, **settings)``, the SHA-1 of ``(name)(initialization:5)
    (length:200)(padding:2.0)(scaling:3.0)``."""
    t = Redetection() if transformer is None else transformer
    sha1 = hashlib.sha1(f"({name})".encode())
    for key in sorted(("length", "initialization", "padding", "scaling")):
        sha1.update(f"({key}:{getattr(t, key)})".encode())
    return sha1.hexdigest()


def _box(region: Region) -> NDArray[np.float64]:
    return np.array(_rectangle(region), dtype=np.float64)


def _write_png(path: Path, image: NDArray[np.uint8]) -> None:
    ok, data = cv2.imencode(".png", image)
    if not ok:
        raise OutputError(f"{path}: cannot encode the image as PNG")
    try:
        atomic_write_bytes(path, data.tobytes())
    except OSError as exc:
        raise OutputError(f"{path}: cannot write the image ({exc.strerror or exc})") from None


def make_redetection_sequence(
    seq: Sequence,
    out_dir: str | Path,
    transformer: Redetection | None = None,
    mode: RedetectionMode = "intended",
) -> Sequence:
    """The redetection sequence of ``seq``: ``initial.png`` and ``redetect.png`` written
    atomically (lossless) into ``out_dir`` (made if missing; files of those names replaced), and
    a :class:`Sequence` whose frames repeat those two paths.

    ``mode="intended"``: ``initialization`` frames of ``initial`` with frame 0's region, then
    ``length - initialization`` of ``redetect`` with the region where the pasted target is.
    ``mode="toolkit"``: vot-toolkit 0.7.4's frames (``[0] * initialization + [1] * (2 -
    initialization)``) and regions (the redetect frame's moved by the paste position only).

    ``toolkit_regions`` holds the regions (float32 values; polygon, rectangle or mask as frame
    0's), ``boxes`` their bounding rectangles ``x, y, w, h`` as the toolkit converts them, which
    is also ``init_box`` (the box the toolkit's TraX client gives a rectangle tracker);
    ``polygons`` is set when frame 0's region is a polygon.
    """
    if mode not in MODES:
        raise ConfigError(f"redetection mode must be 'intended' or 'toolkit', got {mode!r}")
    t = Redetection() if transformer is None else transformer
    made = redetection_frames(seq, t)
    out = Path(out_dir)
    paths = (out / INITIAL_NAME, out / REDETECT_NAME)
    _write_png(paths[0], made.initial)
    _write_png(paths[1], made.redetect)
    if mode == "toolkit":
        mapping = [0] * t.initialization + [1] * (2 - t.initialization)
        moved = made.toolkit_region
    else:
        mapping = [0] * t.initialization + [1] * (t.length - t.initialization)
        moved = made.intended_region
    first = made.region
    if isinstance(first, MaskRegion) and mode == "toolkit":
        # the toolkit reads its cache's masks back cropped to their set pixels
        first = first.optimized()
        assert isinstance(moved, MaskRegion)
        moved = moved.optimized()
    items = [first, moved]
    regions = RegionList.build([items[i] for i in mapping])
    boxes = np.stack([_box(items[i]) for i in mapping])
    polygons = None
    if regions.kinds[0] == POLYGON:
        polygons = regions.params.copy()
    return Sequence(
        name=seq.name,
        frames=[paths[i] for i in mapping],
        boxes=boxes,
        size=made.size,
        polygons=polygons,
        init_box=tuple(float(v) for v in boxes[0]),  # type: ignore[arg-type]
        meta={"redetection": mode, "source": seq.name},
        toolkit_regions=regions,
    )
