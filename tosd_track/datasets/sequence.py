"""The :class:`Sequence` type shared by every dataset reader."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from collections.abc import Sequence as SequenceABC
from dataclasses import dataclass, field
from pathlib import Path
from typing import overload

import cv2
import numpy as np
from numpy.typing import NDArray

from ..errors import DatasetError, FrameError
from ..files.names import name_key
from ..regions.lists import RegionList

__all__ = [
    "IMAGE_SUFFIXES",
    "FrameList",
    "Sequence",
    "read_image",
    "select_sequences",
]

# image files the readers pick up (lower-case suffixes)
IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".webp")


def read_image(path: Path) -> NDArray[np.uint8]:
    """Read an image as H x W x 3 uint8 BGR (grey images are expanded to 3 channels)."""
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        if not path.exists():
            raise FrameError(f"{path}: image file not found")
        raise FrameError(f"{path}: cannot decode image")
    return np.asarray(img, dtype=np.uint8)


class FrameList(SequenceABC[Path]):
    """Frame paths ``root / name`` made on demand (a 59,000-frame JSON dataset stays cheap)."""

    def __init__(self, root: Path, names: SequenceABC[str]) -> None:
        self.root = root
        self.names = tuple(names)

    def __len__(self) -> int:
        return len(self.names)

    @overload
    def __getitem__(self, index: int) -> Path: ...

    @overload
    def __getitem__(self, index: slice) -> list[Path]: ...

    def __getitem__(self, index: int | slice) -> Path | list[Path]:
        if isinstance(index, slice):
            return [self.root / n for n in self.names[index]]
        return self.root / self.names[index]

    def __eq__(self, other: object) -> bool:
        return list(self) == list(other) if isinstance(other, SequenceABC) else NotImplemented

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True, eq=False)
class Sequence:
    """One annotated video: frame paths (read lazily) and per-frame ground truth.

    Attributes:
        name: sequence name as the toolkits name it (``Jogging-1`` for OTB's second target files).
        frames: one image path per annotated frame, in order.
        boxes: ``(N, 4)`` float64 ground-truth boxes ``x, y, w, h`` (see :mod:`tosd_track.regions.shapes`);
            NaN rows are unknown frames.
        polygons: VOT only: ``(N, 2K)`` original polygons (rectangle lines among them converted
            to 4 corners); None for a sequence annotated with rectangles only.
        tags: per-frame boolean tags (VOT ``*.tag``/``*.label`` files; ``absent`` where a reader
            knows the target is out of view or fully occluded), each of length N.
        values: per-frame numbers (VOT ``*.value`` files such as ``anchor.value``; GOT-10k
            ``cover.label``), each of length N.
        attributes: sequence-level attributes (OTB ``IV``, ``OCC``... where known); the
            one-pass scores are broken down by them.
        size: image ``(width, height)`` in pixels.
        init_box: the box a tracker is initialised with (VOT: pysot's area-preserving box).
        meta: sequence-level facts as text, not scored (LaSOT ``class`` and ``nlp``, GOT-10k
            ``meta_info.ini``, the UAV123 folder and frame range of a sub-sequence).
        toolkit_regions: VOT only: the ground truth as the VOT toolkit reads it (unknown frames,
            rectangles, polygons and masks, :class:`~tosd_track.regions.lists.RegionList`).
    """

    name: str
    frames: SequenceABC[Path]
    boxes: NDArray[np.float64]
    size: tuple[int, int]
    polygons: NDArray[np.float64] | None = None
    tags: Mapping[str, NDArray[np.bool_]] = field(default_factory=dict)
    values: Mapping[str, NDArray[np.float64]] = field(default_factory=dict)
    attributes: tuple[str, ...] = ()
    init_box: tuple[float, float, float, float] | None = None
    meta: Mapping[str, str] = field(default_factory=dict)
    toolkit_regions: RegionList | None = None

    def __post_init__(self) -> None:
        if len(self.frames) != len(self.boxes):
            raise DatasetError(
                f"sequence {self.name}: {len(self.frames)} frames but "
                f"{len(self.boxes)} ground-truth entries"
            )
        for kind, per_frame in (("tag", self.tags), ("value", self.values)):
            for key, arr in per_frame.items():
                if len(arr) != len(self.boxes):
                    raise DatasetError(
                        f"sequence {self.name}: {kind} {key!r} has {len(arr)} entries for "
                        f"{len(self.boxes)} frames"
                    )
        if self.toolkit_regions is not None and len(self.toolkit_regions) != len(self.boxes):
            raise DatasetError(
                f"sequence {self.name}: {len(self.toolkit_regions)} toolkit regions for "
                f"{len(self.boxes)} frames"
            )
        if self.init_box is None and len(self.boxes):
            object.__setattr__(self, "init_box", tuple(float(v) for v in self.boxes[0]))

    def __len__(self) -> int:
        return len(self.frames)

    @property
    def regions(self) -> NDArray[np.float64]:
        """Ground truth as the VOT scorer takes it: polygons if any, else boxes."""
        return self.polygons if self.polygons is not None else self.boxes

    def frame(self, index: int) -> NDArray[np.uint8]:
        """Frame ``index`` (0-based) as H x W x 3 uint8 BGR."""
        return read_image(self.frames[index])

    def iter_frames(self) -> Iterator[NDArray[np.uint8]]:
        """Decode the frames one at a time, in order (memory stays bounded)."""
        for path in self.frames:
            yield read_image(path)

    def __repr__(self) -> str:
        return f"Sequence({self.name!r}, {len(self)} frames, size={self.size})"


def select_sequences(
    sequences: SequenceABC[Sequence], names: SequenceABC[str] | None
) -> list[Sequence]:
    """The sequences named in ``names`` (all when None or empty), in dataset order.

    Names match case- and separator-insensitively (``crossing``, ``Jogging-1``, ``jogging_1``), as
    result files do, except that a name equal to a sequence's but for case means that sequence
    only (UAV123's ``car1_1`` and ``car11`` have one key); a name that matches no sequence is a
    :class:`DatasetError` naming it.
    """
    if not names:
        return list(sequences)
    chosen: set[int] = set()
    unknown = []
    for n in names:
        same = [i for i, s in enumerate(sequences) if s.name.lower() == n.lower()]
        keyed = [i for i, s in enumerate(sequences) if name_key(s.name) == name_key(n)]
        if not (same or keyed):
            unknown.append(n)
        chosen.update(same or keyed)
    if unknown:
        raise DatasetError(f"unknown sequences: {', '.join(sorted(unknown))}")
    return [s for i, s in enumerate(sequences) if i in chosen]
