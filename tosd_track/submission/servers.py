"""The evaluation servers' test sets (GOT-10k, TrackingNet): their sequences, frame
counts and first boxes, and the names of an archive's members."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from ..errors import DatasetError, SubmissionError
from .lines import LINE_BYTES

__all__ = ["SERVERS", "Server", "SubmissionSequence", "read_test_sequences"]


Server = Literal["got10k", "trackingnet"]

SERVERS: tuple[Server, ...] = ("got10k", "trackingnet")

#: decimals of the boxes each server's reference packer writes (got10k's ``%.3f``,
#: pytracking's TrackingNet ``%.2f``); a first box is "equal" to the given one to half a unit
_DECIMALS: dict[Server, int] = {"got10k": 3, "trackingnet": 2}

#: what counts as a frame in a sequence folder
_IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png")


@dataclass(frozen=True)
class SubmissionSequence:
    """One test sequence as a server knows it: name, frame count, first box ``x,y,w,h``."""

    name: str
    frames: int
    first_box: tuple[float, float, float, float]


def _server(server: str) -> Server:
    if server not in SERVERS:
        raise SubmissionError(f"unknown server {server!r}: expected one of {', '.join(SERVERS)}")
    return server


def _count_images(folder: Path) -> int:
    try:
        return sum(1 for p in folder.iterdir() if p.suffix.lower() in _IMAGE_SUFFIXES)
    except OSError:
        return 0


def _first_box(path: Path) -> tuple[float, float, float, float]:
    try:
        with path.open(encoding="utf-8-sig") as f:
            line = f.readline(LINE_BYTES).strip()  # the first box only: a bounded read
    except OSError as exc:
        raise DatasetError(f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        x, y, w, h = (float(v) for v in re.split(r"[,\s]+", line))
    except ValueError:
        raise DatasetError(f"{path}:1: expected a first box x,y,w,h, got {line!r}") from None
    return (x, y, w, h)


def _got10k_sequences(root: Path) -> list[SubmissionSequence]:
    listed = root / "list.txt"
    if listed.is_file():
        names = [n.strip() for n in listed.read_text(encoding="utf-8-sig").splitlines()]
        names = [n for n in names if n]
    else:
        names = sorted(p.name for p in root.iterdir() if (p / "groundtruth.txt").is_file())
    out = []
    for name in names:
        gt = root / name / "groundtruth.txt"
        if not gt.is_file():
            raise DatasetError(f"{root}: sequence {name} has no {name}/groundtruth.txt")
        frames = _count_images(root / name)
        if frames == 0:
            raise DatasetError(f"{root / name}: no frames (*.jpg)")
        out.append(SubmissionSequence(name, frames, _first_box(gt)))
    return out


def _trackingnet_sequences(root: Path) -> list[SubmissionSequence]:
    out = []
    for anno in sorted((root / "anno").glob("*.txt")):
        frames = _count_images(root / "frames" / anno.stem)
        if frames == 0:
            raise DatasetError(f"{root}: sequence {anno.stem} has no frames/{anno.stem}/*.jpg")
        out.append(SubmissionSequence(anno.stem, frames, _first_box(anno)))
    return out


def _found(root: Path) -> str:
    try:
        names = sorted(p.name + ("/" if p.is_dir() else "") for p in root.iterdir())
    except OSError:
        return "nothing readable"
    shown = ", ".join(names[:5]) + (f" and {len(names) - 5} more" if len(names) > 5 else "")
    return shown or "an empty folder"


def read_test_sequences(server: str, data: str | Path) -> list[SubmissionSequence]:
    """The test sequences of a dataset folder, in the server's order.

    GOT-10k: the folder of ``list.txt`` (or, without it, the sub-folders holding a
    ``groundtruth.txt``), each ``<seq>/`` with its ``*.jpg`` frames and the first box on the
    first line of ``groundtruth.txt``; a GOT-10k root holding ``test/`` is taken as its ``test/``.
    TrackingNet: the folder of ``anno/<seq>.txt`` (first box on the first line) and
    ``frames/<seq>/*.jpg``. A folder of another layout is a :class:`DatasetError` naming the
    layout expected and what was found.
    """
    server = _server(server)
    root = Path(data)
    if not root.is_dir():
        raise DatasetError(f"{root}: dataset folder not found")
    if server == "got10k":
        if not (root / "list.txt").is_file() and (root / "test").is_dir():
            root = root / "test"  # the dataset's root, as got10k's GOT10k(root, "test") takes
        seqs = _got10k_sequences(root)
        expected = "GOT-10k test layout (list.txt, <seq>/groundtruth.txt, <seq>/*.jpg)"
    else:
        seqs = _trackingnet_sequences(root) if (root / "anno").is_dir() else []
        expected = "TrackingNet layout (anno/<seq>.txt, frames/<seq>/*.jpg)"
    if not seqs:
        raise DatasetError(f"{root}: expected the {expected}, found {_found(root)}")
    return seqs


def _box_member(server: Server, seq: str, repetition: int = 1) -> str:
    return f"{seq}/{seq}_{repetition:03d}.txt" if server == "got10k" else f"{seq}.txt"


def _time_member(server: Server, seq: str) -> str | None:
    return f"{seq}/{seq}_time.txt" if server == "got10k" else None
