"""The field's two classic experiments: OTB one-pass and VOT2018 supervised.

They are experiments of a stack (:mod:`tosd_track.evaluation.experiments`) as the VOT2020 ones are: each
owns what differs between one-pass and supervised evaluation: how a tracker runs on a sequence,
where the results go and how they are found, when a result is finished, how results are scored
(its analyses, :mod:`tosd_track.metrics.measures`) and plotted. The rest of the project
(``bench``, ``score``, the report) asks the experiment and never branches on its kind.

* :class:`OnePass` (the ``onepass`` stack): OTB's one-pass evaluation; results in the pysot
  layout ``<Tracker>/<Seq>.txt`` with got10k's ``times/<Seq>_time.txt`` (and reads the GOT-10k
  toolkit's and pytracking's layouts, :mod:`tosd_track.results.otb`). It reads any one-pass
  dataset kind of :data:`~tosd_track.datasets.ONE_PASS_DATASETS` (``lasot``, ``uav123``,
  ``got10k``...), named by its ``dataset``.
* :class:`Supervised` (the ``vot2018/shortterm`` stack's ``baseline``): VOT2018's supervised
  protocol; results in the VOT toolkit's layout ``<Tracker>/baseline/<seq>/<seq>_001.txt``,
  scored under the ``vot`` (official toolkit) or ``pysot`` convention.
"""

from __future__ import annotations

import typing
import warnings
from abc import ABC, abstractmethod
from collections.abc import Mapping
from collections.abc import Sequence as Seq
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Literal

from ..datasets import (
    ONE_PASS_DATASETS,
    Sequence,
    load_pysot_json,
    load_vot,
    read_dataset,
)
from ..errors import ConfigError, DatasetError, TosdError
from ..metrics.measures import Analysis, analysis_for
from ..metrics.ope_rules import OPERules, one_pass_rules
from ..metrics.vot import Convention
from ..results.otb import read_otb_result, read_times, write_otb_result
from ..results.vot import read_vot_result, vot_result_path, write_vot_result
from .runner import INIT_RULES, InitRule, SingleTracker, run_ope, run_supervised
from .scoring import (
    OTB_LAYOUT,
    VOT_LAYOUT,
    ResultLayout,
    ScoredSet,
    score_otb_results,
    score_vot_results,
)

if typing.TYPE_CHECKING:
    pass

__all__ = [
    "KINDS",
    "EvalProtocol",
    "ExperimentScores",
    "Kind",
    "OnePass",
    "Run",
    "Supervised",
    "load_sequences",
    "protocol_for",
]

Kind = Literal[
    "otb",
    "vot",
    "lasot",
    "uav123",
    "uav123_10fps",
    "uav20l",
    "dtb70",
    "got10k",
    "trackingnet",
    "nfs",
    "nfs240",
    "tc128",
]
#: every kind: the supervised ``vot`` and the one-pass datasets (tests keep it equal to
#: ``("vot", *ONE_PASS_DATASETS)`` up to order)
KINDS: tuple[Kind, ...] = typing.get_args(Kind)


@dataclass(frozen=True)
class Run:
    """What running a tracker on a sequence took: frames and tracker seconds."""

    frames: int
    seconds: float


@dataclass(frozen=True)
class ExperimentScores:
    """One experiment's scores: tracker -> its figures, tracker -> why it has none, the
    warnings of reading the results, each scored tracker's result folder (for the page's
    thumbnails) and, when no tracker has anything, why."""

    trackers: dict[str, dict[str, Any]] = field(default_factory=dict)
    not_scored: dict[str, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    folders: dict[str, Path] = field(default_factory=dict)
    why_empty: str = ""


def load_sequences(dataset: str, data: str | Path | None, gt: str | Path | None) -> list[Sequence]:
    """Sequences from a pysot JSON (``gt``; frames under ``data`` if given) or a dataset folder
    of the kind ``dataset`` (``"vot"`` or a one-pass kind)."""
    if gt is not None:
        return load_pysot_json(gt, images=data)
    if data is None:
        raise DatasetError(
            "no dataset given: pass a dataset folder (--data) or a pysot JSON (--gt)"
        )
    return load_vot(data) if dataset == "vot" else read_dataset(dataset, data)


def _first_reason(scored: ScoredSet) -> str:
    """Why no tracker has a score: its first unreadable result, or its missing results."""
    reasons = [
        f"{tracker} on {seq}: {why}"
        for tracker, per_seq in scored.skipped.items()
        for seq, why in per_seq.items()
    ]
    if reasons:
        more = f" (and {len(reasons) - 1} more)" if len(reasons) > 1 else ""
        return reasons[0] + more
    return f"no result file for any of the {scored.n_sequences} sequences"


class EvalProtocol(ABC):
    """One classic experiment (one-pass or supervised); see the module docstring."""

    kind: ClassVar[Kind]
    #: the experiment's type in the report (vot-toolkit's experiment types, and ``onepass``)
    type: ClassVar[str]
    #: one line saying what the experiment is, for reports
    description: ClassVar[str]
    #: where result files lie in a tracker folder
    layout: ClassVar[ResultLayout]
    #: the command-line options it takes (``bench``, ``score``); others are refused
    options: ClassVar[frozenset[str]]
    #: the analyses of its results, in the report's order
    analyses: ClassVar[tuple[Analysis, ...]]
    #: runs of each tracker on each sequence
    repetitions: int = 1
    #: its name in the report (a key of ``experiments``)
    name: str = ""

    @property
    def task_label(self) -> str:
        """The prefix of its runs' names in logs and progress lines (none: the classic ones)."""
        return ""

    def load(self, data: str | Path | None = None, gt: str | Path | None = None) -> list[Sequence]:
        """Sequences from a pysot JSON (``gt``; frames under ``data`` if given) or a dataset
        folder of this experiment's layout."""
        return load_sequences(self.kind if self.kind == "vot" else self.dataset_kind, data, gt)

    @property
    def dataset_kind(self) -> str:
        """The dataset kind it reads."""
        return self.kind

    @classmethod
    def from_options(cls, **options: Any) -> EvalProtocol:
        """The experiment with the options it takes (None: its default); the others ignored."""
        import dataclasses

        names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        return cls(**{k: v for k, v in options.items() if k in names and v is not None})

    def check(self, seq: Sequence) -> None:  # noqa: B027 - every sequence will do
        """Refuse, before anything runs, a sequence it cannot run on (any one will do)."""

    def prepare(self, seq: Sequence, cache: Path) -> Sequence:
        """The sequence it runs on (the sequence as it is)."""
        return seq

    @abstractmethod
    def result_path(self, tracker_dir: Path, seq: Sequence, repetition: int = 1) -> Path:
        """Where a run's result file goes."""

    @abstractmethod
    def run(self, tracker: SingleTracker, seq: Sequence, tracker_dir: Path, repetition: int) -> Run:
        """Run ``tracker`` on ``seq`` and write its result (atomically) under ``tracker_dir``."""

    @abstractmethod
    def _complete(self, path: Path, seq: Sequence) -> bool: ...

    def is_finished(self, tracker_dir: Path, seq: Sequence, repetition: int = 1) -> bool:
        """Whether the run's result is there and complete: a frame count that fits the sequence.

        Results are written atomically, so an incomplete file was damaged or cut short by
        something else (a full disk, a copy); it is to be redone, not trusted.
        """
        path = self.result_path(tracker_dir, seq, repetition)
        if not path.is_file():
            return False
        try:
            return self._complete(path, seq)
        except (TosdError, OSError):
            return False

    @abstractmethod
    def scored(
        self,
        results_dir: str | Path,
        sequences: Seq[Sequence],
        trackers: Mapping[str, str] | None = None,
    ) -> ScoredSet:
        """Scores of every tracker folder under ``results_dir`` (or of ``trackers``: folder ->
        name)."""

    @abstractmethod
    def describe(self) -> dict[str, Any]:
        """The report's description of the experiment: type, analyses, parameters."""

    def _describe(self, **params: Any) -> dict[str, Any]:
        return {"type": self.type, "analyses": [a.describe() for a in self.analyses], **params}

    def score(
        self,
        results_dir: str | Path,
        sequences: Seq[Sequence],
        trackers: Mapping[str, str] | None = None,
        failed: Mapping[str, Mapping[str, str]] | None = None,
        compare: Path | None = None,
    ) -> ExperimentScores:
        """The figures of every tracker folder under ``results_dir`` (or of ``trackers``);
        ``failed`` (tracker -> sequence -> why) names the runs that failed in ``bench``;
        ``compare``: a folder of published results added as rows, every row then restricted to
        the sequences all rows have."""
        from .entries import tracker_entries

        results_dir = Path(results_dir)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            got = self.scored(results_dir, sequences, trackers)
            dirs = {n: results_dir / f for f, n in (trackers or {n: n for n in got.scores}).items()}
            if compare is not None:
                got, extra_dirs = self._compared(got, results_dir, compare, sequences, trackers)
                dirs.update(extra_dirs)
        entries = tracker_entries(got, failed or {})
        not_scored = {
            n: f"no result file for any of the {got.n_sequences} sequences"
            for n in (trackers or {}).values()
            if n not in entries
        }
        return ExperimentScores(
            entries,
            not_scored,
            list(got.warnings),
            {n: d for n, d in dirs.items() if n in entries},
            "" if got.scores else _first_reason(got),
        )

    def _compared(
        self,
        scored: ScoredSet,
        results_dir: Path,
        compare: Path,
        sequences: Seq[Sequence],
        trackers: Mapping[str, str] | None,
    ) -> tuple[ScoredSet, dict[str, Path]]:
        extra = self.scored(compare, sequences, None)
        have = [set(scored.scores[n].sequences) for n in scored.scores]
        have += [set(extra.scores[n].sequences) for n in extra.scores]
        common = set.intersection(*have) if have else set()
        subset = [s for s in sequences if s.name in common]
        if not subset:
            raise ConfigError(f"{compare}: no sequence in common with the run")
        scored = self.scored(results_dir, subset, trackers)
        extra = self.scored(compare, subset, None)
        dirs = {}
        for n in extra.scores:
            key = n if n not in scored.scores else f"{n} (published)"
            scored.scores[key] = extra.scores[n]
            scored.fps[key] = extra.fps.get(n, {})
            dirs[key] = compare / n
        scored.warnings.append(
            f"compared with {compare}: every row restricted to the {len(subset)} sequences "
            "all rows have"
        )
        return scored, dirs

    #: the stems of its plots (:func:`tosd_track.report.plots.experiment_figures`) written as
    #: PNG files beside the report (None: all)
    plot_files: ClassVar[tuple[str, ...] | None] = None

    @abstractmethod
    def boxes(self, tracker_dir: Path, seq: Sequence) -> Any:
        """A tracker's boxes ``(N, 4)`` on ``seq`` for the page's thumbnails (None: none)."""


_ONE_PASS_ANALYSES = tuple(
    analysis_for(n) for n in ("success", "precision", "normalized_precision", "speed")
)
_SUPERVISED_ANALYSES = tuple(analysis_for(n) for n in ("supervised_eao", "supervised_ar", "speed"))


@dataclass(frozen=True)
class OnePass(EvalProtocol):
    """One-pass evaluation on the folders of the one-pass dataset kind ``dataset`` (``"otb"``,
    ``"lasot"``, ``"uav123"``...), scored under ``convention`` (got10k's rules by default; see
    :mod:`tosd_track.metrics.conventions`)."""

    kind: ClassVar[Kind] = "otb"
    type: ClassVar[str] = "onepass"
    description: ClassVar[str] = "one-pass evaluation (OTB)"
    layout: ClassVar[ResultLayout] = OTB_LAYOUT
    options: ClassVar[frozenset[str]] = frozenset({"convention"})
    analyses: ClassVar[tuple[Analysis, ...]] = _ONE_PASS_ANALYSES
    dataset: str = "otb"
    convention: str = "got10k"
    name: str = "onepass"

    def __post_init__(self) -> None:
        if self.convention == "vot":
            raise ConfigError(
                "--convention vot is VOT's supervised convention; a one-pass benchmark takes "
                "got10k (the default), pysot, pytracking, official or official:lasot"
            )
        rules = self.rules  # an unknown name is a ConfigError
        if len(rules.success_thresholds) != 21 or len(rules.precision_thresholds) != 51:
            raise ConfigError(
                f"the {rules.name} convention's curves ({len(rules.success_thresholds)} IoU, "
                f"{len(rules.precision_thresholds)} distance thresholds) do not fit the report's "
                "(21, 51); compare it with --conventions all"
            )

    @property
    def dataset_kind(self) -> str:
        return self.dataset

    @property
    def benchmark(self) -> str:
        """The benchmark whose ``official`` rules and per-dataset branches apply: the dataset."""
        return self.dataset

    @property
    def rules(self) -> OPERules:
        """The scoring rules of :attr:`convention` on :attr:`benchmark`."""
        return one_pass_rules(self.convention, self.benchmark)

    def describe(self) -> dict[str, Any]:
        return self._describe(convention=self.rules.name)

    def result_path(self, tracker_dir: Path, seq: Sequence, repetition: int = 1) -> Path:
        return tracker_dir / f"{seq.name}.txt"

    def run(self, tracker: SingleTracker, seq: Sequence, tracker_dir: Path, repetition: int) -> Run:
        boxes, times = run_ope(tracker, seq)
        write_otb_result(tracker_dir, seq.name, boxes, times)
        return Run(len(times), float(times.sum()))

    def _complete(self, path: Path, seq: Sequence) -> bool:
        n = len(read_otb_result(path))
        times = read_times(path.parent / "times" / f"{seq.name}_time.txt")
        return n == len(seq) and (times is None or len(times) == n)

    def scored(
        self,
        results_dir: str | Path,
        sequences: Seq[Sequence],
        trackers: Mapping[str, str] | None = None,
    ) -> ScoredSet:
        return score_otb_results(results_dir, sequences, trackers, self.rules)

    plot_files: ClassVar[tuple[str, ...] | None] = ("success", "precision")

    def boxes(self, tracker_dir: Path, seq: Sequence) -> Any:
        """The tracker's boxes ``(N, 4)`` ``x, y, w, h`` on ``seq`` (None: no result file);
        an unreadable file is a :class:`~tosd_track.errors.ResultFormatError`."""
        from ..results.otb import find_one_pass_result

        files = find_one_pass_result(tracker_dir, seq.name)
        return None if files is None else read_otb_result(files.boxes)


@dataclass(frozen=True)
class Supervised(EvalProtocol):
    """VOT2018's supervised protocol (failure at zero overlap, re-initialisation ``skip``
    frames later; burn-in 10 for accuracy), scored under ``convention`` with the EAO over
    ``interval``. ``init`` is how a polygon becomes the box a tracker starts from: ``"vot"``,
    its bounding rectangle, as the official VOT toolkit gives it to a rectangle tracker, or
    ``"pysot"``, pysot's area-preserving box (:data:`~tosd_track.evaluation.runner.InitRule`)."""

    kind: ClassVar[Kind] = "vot"
    type: ClassVar[str] = "supervised"
    description: ClassVar[str] = "supervised evaluation (VOT)"
    layout: ClassVar[ResultLayout] = VOT_LAYOUT
    options: ClassVar[frozenset[str]] = frozenset(
        {"convention", "interval", "skip", "repetitions", "init"}
    )
    analyses: ClassVar[tuple[Analysis, ...]] = _SUPERVISED_ANALYSES
    convention: Convention = "vot"
    interval: tuple[int, int] = (100, 356)
    skip: int = 5
    repetitions: int = 1
    init: InitRule = "vot"
    name: str = "baseline"

    def __post_init__(self) -> None:
        if self.convention not in ("vot", "pysot"):
            raise ConfigError(f"convention must be 'vot' or 'pysot', got {self.convention!r}")
        if self.init not in INIT_RULES:
            raise ConfigError(f"init must be 'vot' or 'pysot', got {self.init!r}")

    def describe(self) -> dict[str, Any]:
        return self._describe(
            convention=self.convention,
            interval=list(self.interval),
            skip=self.skip,
            repetitions=self.repetitions,
            init=self.init,
        )

    def result_path(self, tracker_dir: Path, seq: Sequence, repetition: int = 1) -> Path:
        return vot_result_path(tracker_dir, seq.name, repetition)

    def run(self, tracker: SingleTracker, seq: Sequence, tracker_dir: Path, repetition: int) -> Run:
        traj, times = run_supervised(tracker, seq, skip=self.skip, init=self.init)
        write_vot_result(tracker_dir, seq.name, traj, times, repetition)
        return Run(len(times), float(times.sum()))

    def _complete(self, path: Path, seq: Sequence) -> bool:
        return len(read_vot_result(path).codes) == len(seq)

    def scored(
        self,
        results_dir: str | Path,
        sequences: Seq[Sequence],
        trackers: Mapping[str, str] | None = None,
    ) -> ScoredSet:
        return score_vot_results(results_dir, sequences, self.convention, self.interval, trackers)

    def boxes(self, tracker_dir: Path, seq: Sequence) -> Any:
        """The first run's boxes ``(N, 4)`` on ``seq`` (polygons as their min-max boxes, NaN on
        frames with a code), or None with no result file."""
        from ..regions.shapes import polygons_to_boxes_minmax
        from ..results.vot import find_vot_results

        files = find_vot_results(tracker_dir, seq.name)
        if not files:
            return None
        regions = read_vot_result(files[0]).regions
        return regions if regions.shape[1] == 4 else polygons_to_boxes_minmax(regions)


def protocol_for(kind: str, **options: Any) -> EvalProtocol:
    """The classic experiment of ``kind`` (``"vot"``: supervised; a one-pass dataset kind:
    ``"otb"``, ``"lasot"``...: one-pass); ``options`` are a supervised run's ``convention``,
    ``interval``, ``skip``, ``repetitions`` and ``init`` (one-pass takes only ``convention``)."""
    if kind in ONE_PASS_DATASETS:
        return OnePass.from_options(**options, dataset=kind)
    if kind != "vot":
        raise ConfigError(f"benchmark kind must be one of {', '.join(KINDS)}, got {kind!r}")
    return Supervised.from_options(**options)
