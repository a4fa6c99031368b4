"""The VOT toolkit's experiments, run by our runner and written in the toolkit's layout.

vot-toolkit 0.7.4's stacks (``vot/stack/<year>/<name>.yaml``) as objects, one per experiment
kind, each knowing how a tracker runs on a sequence, where the run goes and when it is
finished (so an interrupted ``bench`` resumes):

* :class:`Multistart`: VOT-ST2020 to 2022 ``baseline`` (a run from each anchor of
  ``anchor.value``: ``<experiment>/<seq>/<seq>_<anchor:08d>.bin``) and, with
  :class:`~tosd_track.realtime.Realtime`, ``realtime``;
* :class:`Unsupervised`: one run from the first frame (``<experiment>/<seq>/<seq>_001.bin``):
  VOT-ST ``unsupervised`` and VOT-LT ``longterm``; with the
  :class:`~tosd_track.datasets.redetection.Redetection` transformer, VOT-LT ``redetection``
  (its sequence as the transformer means it, ``mode="intended"``: vot-toolkit 0.7.4's has only
  the 5 frames before the target moves, and ``vot evaluate`` cannot run it at all).

Every run also writes ``_time.value`` and ``_confidence.value`` beside its trajectory, as the
toolkit does with the properties a TraX tracker reports. A tracker answers with its mask where
it has one when the ground truth is masks (as a mask-capable tracker does over TraX), unless the
stack is a bounding-box one (``vot2022/shorttermbox``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from .datasets import Sequence
from .datasets.redetection import Redetection, make_redetection_sequence
from .errors import ConfigError, DatasetError, TosdError
from .multistart_run import MultistartRun, Output, multistart_starts, run_from, write_run
from .protocols import Run
from .realtime import Realtime
from .region_list import MASK
from .results.multistart import multistart_run_name, read_region_file
from .runner import SingleTracker

__all__ = [
    "STACKS",
    "Experiment",
    "Multistart",
    "Stack",
    "Unsupervised",
    "stack_for",
]


def _output(seq: Sequence, boxes_only: bool) -> Output:
    gt = seq.toolkit_regions
    if boxes_only or gt is None or not (gt.kinds == MASK).any():
        return "rectangle"
    return "mask"


def _finished(path: Path, n: int) -> bool:
    try:
        return path.is_file() and len(read_region_file(path)) == n
    except (TosdError, OSError):
        return False


@dataclass(frozen=True)
class Multistart:
    """A multistart experiment (``realtime`` None: the toolkit's ``baseline``)."""

    name: str = "baseline"
    realtime: Realtime | None = None
    boxes_only: bool = False

    repetitions: ClassVar[int] = 1  # deterministic starts: one run per anchor

    def check(self, seq: Sequence) -> None:
        """Refuse, before anything runs, a sequence this experiment cannot run on."""
        multistart_starts(seq)

    def prepare(self, seq: Sequence, cache: Path) -> Sequence:
        """The sequence the experiment runs on (this one: as it is)."""
        return seq

    def run(self, tracker: SingleTracker, seq: Sequence, tracker_dir: Path, repetition: int) -> Run:
        folder = tracker_dir / self.name / seq.name
        frames, seconds = 0, 0.0
        for anchor, reverse in multistart_starts(seq):
            run = run_from(
                tracker, seq, anchor, reverse, _output(seq, self.boxes_only), self.realtime
            )
            write_run(folder, multistart_run_name(seq.name, anchor), run)
            frames += len(run.seconds)
            seconds += float(run.seconds.sum())
        return Run(frames, seconds)

    def is_finished(self, tracker_dir: Path, seq: Sequence, repetition: int = 1) -> bool:
        folder = tracker_dir / self.name / seq.name
        return all(
            _finished(
                folder / f"{multistart_run_name(seq.name, a)}.bin", a + 1 if rev else len(seq) - a
            )
            for a, rev in multistart_starts(seq)
        )


@dataclass(frozen=True)
class Unsupervised:
    """An unsupervised experiment: one run per repetition from the first frame, on the sequence
    or on what ``transformer`` makes of it (its frames cached under the bench's ``cache/``)."""

    name: str = "unsupervised"
    repetitions: int = 1
    transformer: Redetection | None = None
    boxes_only: bool = False

    def check(self, seq: Sequence) -> None:
        if seq.toolkit_regions is not None and seq.toolkit_regions.kinds[0] == 0:
            raise DatasetError(f"sequence {seq.name}: frame 0 has no target to start from")

    def prepare(self, seq: Sequence, cache: Path) -> Sequence:
        if self.transformer is None:
            return seq
        return make_redetection_sequence(seq, cache / self.name / seq.name, self.transformer)

    def run(self, tracker: SingleTracker, seq: Sequence, tracker_dir: Path, repetition: int) -> Run:
        run: MultistartRun = run_from(tracker, seq, 0, False, _output(seq, self.boxes_only))
        write_run(tracker_dir / self.name / seq.name, f"{seq.name}_{repetition:03d}", run)
        return Run(len(run.seconds), float(run.seconds.sum()))

    def is_finished(self, tracker_dir: Path, seq: Sequence, repetition: int = 1) -> bool:
        path = tracker_dir / self.name / seq.name / f"{seq.name}_{repetition:03d}.bin"
        return _finished(path, len(seq))


Experiment = Multistart | Unsupervised


@dataclass(frozen=True)
class Stack:
    """A toolkit stack: its name and experiments, in the order the toolkit runs them."""

    name: str
    experiments: tuple[Experiment, ...]
    longterm: bool = False


def _shortterm(name: str, boxes_only: bool = False) -> Stack:
    return Stack(
        name,
        (
            Multistart("baseline", None, boxes_only),
            Multistart("realtime", Realtime(grace=3), boxes_only),
            Unsupervised("unsupervised", 1, None, boxes_only),
        ),
    )


def _longterm(name: str) -> Stack:
    redetection = Redetection(length=200, initialization=5, padding=2.0, scaling=3.0)
    return Stack(
        name,
        (Unsupervised("longterm", 1), Unsupervised("redetection", 1, redetection)),
        longterm=True,
    )


def _stacks() -> Mapping[str, Stack]:
    out = {
        s.name: s
        for s in (
            _shortterm("vot2020/shortterm"),
            _shortterm("vot2021/shortterm"),
            _shortterm("vot2022/shortterm"),
            _shortterm("vot2022/shorttermbox", boxes_only=True),
        )
    }
    out.update({f"vot{y}/longterm": _longterm(f"vot{y}/longterm") for y in range(2018, 2023)})
    return out


#: the stacks ``bench vot --stack`` runs with these experiments (``vot2018/shortterm``, the
#: default, is the supervised protocol of :mod:`tosd_track.protocols`)
STACKS: Mapping[str, Stack] = _stacks()


def stack_for(name: str) -> Stack:
    """The stack called ``name``; an unknown one is a :class:`ConfigError` listing the known."""
    if name not in STACKS:
        known = ", ".join(["vot2018/shortterm", *STACKS])
        raise ConfigError(f"unknown stack {name!r}: expected one of {known}")
    return STACKS[name]
