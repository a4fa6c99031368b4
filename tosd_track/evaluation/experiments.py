"""Stacks as data: each stack lists its experiments and, with each, its analyses (as
vot-toolkit 0.7.4's ``vot/stack/<year>/<name>.yaml`` do), and every stack runs and scores
through the same code (:func:`tosd_track.commands.score.score_stack`, ``bench``, ``score``).

* ``onepass``: OTB's one-pass evaluation (:class:`~tosd_track.evaluation.protocols.OnePass`), on any
  one-pass dataset kind (:func:`one_pass_stack`);
* ``vot2018/shortterm``: VOT2018's supervised ``baseline``
  (:class:`~tosd_track.evaluation.protocols.Supervised`);
* ``vot2020/shortterm`` to ``vot2022/shortterm``, ``vot2022/shorttermbox``: :class:`Multistart`
  ``baseline`` (a run from each anchor of ``anchor.value``:
  ``<experiment>/<seq>/<seq>_<anchor:08d>.bin``) and, with
  :class:`~tosd_track.evaluation.realtime.Realtime`, ``realtime``; :class:`Unsupervised` ``unsupervised``
  (one run from the first frame, ``<experiment>/<seq>/<seq>_001.bin``);
* ``vot2018/longterm`` to ``vot2022/longterm``: :class:`Unsupervised` ``longterm`` and, with the
  :class:`~tosd_track.datasets.redetection.Redetection` transformer, ``redetection`` (its
  sequence as the transformer means it, ``mode="intended"``: vot-toolkit 0.7.4's has only the 5
  frames before the target moves, and ``vot evaluate`` cannot run it at all).

Every run of the VOT2020+ experiments also writes ``_time.value`` and ``_confidence.value``
beside its trajectory, as the toolkit does with the properties a TraX tracker reports. A tracker
answers with its mask where it has one when the ground truth is masks, unless the stack is a
bounding-box one (``vot2022/shorttermbox``). How their results are scored is in
:mod:`tosd_track.evaluation.stack_scoring`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from collections.abc import Sequence as Seq
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from ..datasets import ONE_PASS_DATASETS, Sequence
from ..datasets.redetection import Redetection, make_redetection_sequence
from ..errors import ConfigError, DatasetError, TosdError
from ..metrics.measures import Analysis, analysis_for
from ..regions.lists import MASK
from ..results.multistart import multistart_run_name, read_region_file
from .multistart_run import MultistartRun, Output, multistart_starts, run_from, write_run
from .protocols import EvalProtocol, ExperimentScores, OnePass, Run, Supervised, load_sequences
from .realtime import Realtime
from .runner import SingleTracker

if TYPE_CHECKING:
    pass

__all__ = [
    "DEFAULT_STACK",
    "ONE_PASS_STACK",
    "STACKS",
    "VOT_STACKS",
    "Experiment",
    "Multistart",
    "Stack",
    "Unsupervised",
    "one_pass_stack",
    "stack_for",
]

#: the stack ``bench vot`` and ``score vot`` take without ``--stack``: VOT2018's supervised one
DEFAULT_STACK = "vot2018/shortterm"
#: the stack of ``bench KIND`` and ``score KIND`` for a one-pass dataset kind
ONE_PASS_STACK = "onepass"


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


def _analyses(*names: str) -> tuple[Analysis, ...]:
    return tuple(analysis_for(n) for n in names)


class _Toolkit:
    """What the VOT2020+ experiments share: named runs under ``<tracker>/<name>/``, no options,
    and no boxes for the page's thumbnails."""

    name: str
    analyses: tuple[Analysis, ...]
    type: ClassVar[str]
    options: ClassVar[frozenset[str]] = frozenset()
    plot_files: ClassVar[tuple[str, ...] | None] = None

    @property
    def task_label(self) -> str:
        return self.name

    def score(
        self,
        results_dir: str | Path,
        sequences: Seq[Sequence],
        trackers: Mapping[str, str] | None = None,
        failed: Mapping[str, Mapping[str, str]] | None = None,
        compare: Path | None = None,
    ) -> ExperimentScores:
        """Every tracker folder (or ``trackers``) that has this experiment's folder, scored."""
        from .stack_scoring import score_toolkit_experiment

        return score_toolkit_experiment(self, Path(results_dir), list(sequences), trackers)

    def boxes(self, tracker_dir: Path, seq: Sequence) -> Any:
        return None


@dataclass(frozen=True)
class Multistart(_Toolkit):
    """A multistart experiment (``realtime`` None: the toolkit's ``baseline``)."""

    name: str = "baseline"
    realtime: Realtime | None = None
    boxes_only: bool = False
    analyses: tuple[Analysis, ...] = _analyses(
        "multistart_eao_score", "multistart_eao_curve", "multistart_average_ar"
    )

    type: ClassVar[str] = "multistart"
    repetitions: ClassVar[int] = 1  # deterministic starts: one run per anchor

    def check(self, seq: Sequence) -> None:
        """Refuse, before anything runs, a sequence this experiment cannot run on."""
        multistart_starts(seq)

    def prepare(self, seq: Sequence, cache: Path) -> Sequence:
        """The sequence the experiment runs on (this one: as it is)."""
        return seq

    def describe(self) -> dict[str, Any]:
        d: dict[str, Any] = {"type": self.type, "analyses": [a.describe() for a in self.analyses]}
        if self.realtime is not None:
            d["realtime"] = {"grace": self.realtime.grace}
        return d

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
class Unsupervised(_Toolkit):
    """An unsupervised experiment: one run per repetition from the first frame, on the sequence
    or on what ``transformer`` makes of it (its frames cached under the bench's ``cache/``).
    Its ``analyses`` say how it is scored: ``average_accuracy`` (burn-in ``burnin`` frames),
    the long-term ``average_tpr`` and curves, or, with a transformer, our ``redetection``."""

    name: str = "unsupervised"
    repetitions: int = 1
    transformer: Redetection | None = None
    boxes_only: bool = False
    analyses: tuple[Analysis, ...] = _analyses("average_accuracy")
    burnin: int = 1

    type: ClassVar[str] = "unsupervised"

    def check(self, seq: Sequence) -> None:
        if seq.toolkit_regions is not None and seq.toolkit_regions.kinds[0] == 0:
            raise DatasetError(f"sequence {seq.name}: frame 0 has no target to start from")

    def prepare(self, seq: Sequence, cache: Path) -> Sequence:
        if self.transformer is None:
            return seq
        return make_redetection_sequence(seq, cache / self.name / seq.name, self.transformer)

    def describe(self) -> dict[str, Any]:
        d: dict[str, Any] = {"type": self.type, "analyses": [a.describe() for a in self.analyses]}
        if self.transformer is not None:
            d["transformer"] = {"type": "redetection", **dataclasses.asdict(self.transformer)}
        return d

    def run(self, tracker: SingleTracker, seq: Sequence, tracker_dir: Path, repetition: int) -> Run:
        run: MultistartRun = run_from(tracker, seq, 0, False, _output(seq, self.boxes_only))
        write_run(tracker_dir / self.name / seq.name, f"{seq.name}_{repetition:03d}", run)
        return Run(len(run.seconds), float(run.seconds.sum()))

    def is_finished(self, tracker_dir: Path, seq: Sequence, repetition: int = 1) -> bool:
        path = tracker_dir / self.name / seq.name / f"{seq.name}_{repetition:03d}.bin"
        return _finished(path, len(seq))


Experiment = EvalProtocol | Multistart | Unsupervised

#: the command-line options an experiment may take, with their flags
_FLAGS = {
    "convention": "--convention",
    "interval": "interval",
    "skip": "skip",
    "repetitions": "--repetitions",
    "init": "--init",
}


@dataclass(frozen=True)
class Stack:
    """A stack: its name, the dataset kind it reads (``"vot"`` or a one-pass kind) and its
    experiments, in the order they run; each experiment lists its analyses."""

    name: str
    experiments: tuple[Experiment, ...]
    dataset: str = "vot"
    longterm: bool = False

    def load(self, data: str | Path | None, gt: str | Path | None = None) -> list[Sequence]:
        """The stack's dataset: a pysot JSON (``gt``) or a folder of its dataset kind."""
        return load_sequences(self.dataset, data, gt)

    def experiment(self, name: str) -> Experiment:
        """The experiment called ``name``."""
        return next(e for e in self.experiments if e.name == name)

    def with_options(self, **options: Any) -> Stack:
        """The stack with the options given (None: not given) set on the experiments that take
        them; an option none of them takes is a :class:`ConfigError`, never ignored."""
        given = {k: v for k, v in options.items() if v is not None}
        for key in given:
            if not any(key in e.options for e in self.experiments):
                raise ConfigError(
                    f"{_FLAGS.get(key, key)} does not apply to the stack {self.name} "
                    f"(it is taken by {_takers(key)})"
                )
        experiments = tuple(
            dataclasses.replace(e, **{k: v for k, v in given.items() if k in e.options})  # type: ignore[type-var]
            if any(k in e.options for k in given)
            else e
            for e in self.experiments
        )
        return dataclasses.replace(self, experiments=experiments)

    @property
    def experiment_names(self) -> tuple[str, ...]:
        return tuple(e.name for e in self.experiments)


def _takers(key: str) -> str:
    names = [n for n, s in STACKS.items() if any(key in e.options for e in s.experiments)]
    return " and ".join(names) or "no stack"


def _shortterm(name: str, boxes_only: bool = False) -> Stack:
    return Stack(
        name,
        (
            Multistart("baseline", None, boxes_only),
            Multistart("realtime", Realtime(grace=3), boxes_only),
            Unsupervised("unsupervised", 1, None, boxes_only),
        ),
    )


_LONGTERM_ANALYSES = _analyses("average_tpr", "pr_curve", "f_curve")


def _longterm(name: str) -> Stack:
    # the redetection transformer of every long-term stack (vot/stack/vot20xx/longterm.yaml),
    # written here only: its scoring reads it from the experiment
    redetection = Redetection(length=200, initialization=5, padding=2.0, scaling=3.0)
    return Stack(
        name,
        (
            Unsupervised("longterm", 1, analyses=_LONGTERM_ANALYSES),
            Unsupervised(
                "redetection", 1, redetection, analyses=_analyses("redetection", "average_tpr")
            ),
        ),
        longterm=True,
    )


def _stacks() -> Mapping[str, Stack]:
    out = {
        s.name: s
        for s in (
            Stack(ONE_PASS_STACK, (OnePass(),), dataset="otb"),
            Stack(DEFAULT_STACK, (Supervised(),)),
            _shortterm("vot2020/shortterm"),
            _shortterm("vot2021/shortterm"),
            _shortterm("vot2022/shortterm"),
            _shortterm("vot2022/shorttermbox", boxes_only=True),
        )
    }
    out.update({f"vot{y}/longterm": _longterm(f"vot{y}/longterm") for y in range(2018, 2023)})
    return out


#: every stack by name (``onepass`` on OTB; :func:`one_pass_stack` for the other one-pass kinds)
STACKS: Mapping[str, Stack] = _stacks()

#: the VOT stacks (``bench vot --stack``, ``score vot --stack``, ``vot-workspace --stack``)
VOT_STACKS: tuple[str, ...] = tuple(n for n, s in STACKS.items() if s.dataset == "vot")


def one_pass_stack(kind: str) -> Stack:
    """The one-pass stack on the dataset kind ``kind`` (``"otb"``, ``"lasot"``...)."""
    if kind not in ONE_PASS_DATASETS:
        raise ConfigError(f"{kind!r} is not a one-pass dataset kind")
    return Stack(ONE_PASS_STACK, (OnePass(dataset=kind),), dataset=kind)


def stack_for(name: str, kind: str = "vot") -> Stack:
    """The stack called ``name`` on the dataset kind ``kind``; an unknown one, or one of
    another kind of dataset, is a :class:`ConfigError` listing the known."""
    if name not in STACKS:
        raise ConfigError(f"unknown stack {name!r}: expected one of {', '.join(VOT_STACKS)}")
    if kind != "vot" and name != ONE_PASS_STACK:
        raise ConfigError(f"--stack {name} runs on a VOT dataset: bench vot DATA")
    if kind == "vot" and name == ONE_PASS_STACK:
        raise ConfigError(
            f"the {ONE_PASS_STACK} stack runs on a one-pass dataset (otb, lasot...), not on vot"
        )
    return one_pass_stack(kind) if kind != "vot" else STACKS[name]
