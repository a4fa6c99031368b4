"""The field's two evaluation protocols as objects.

Each protocol owns everything that differs between one-pass and supervised evaluation: which
dataset layout it reads, how a tracker runs on a sequence, where the results go and how they
are found, when a result is finished, and how results are scored, tabled and plotted. The rest
of the project (``bench``, ``score``, the report) asks the protocol and never branches on its
kind.

* :class:`OnePass` (``kind = "otb"``): OTB's one-pass evaluation; results in the pysot layout
  ``<Tracker>/<Seq>.txt`` with got10k's ``times/<Seq>_time.txt`` (and reads the GOT-10k
  toolkit's and pytracking's layouts, :mod:`tosd_track.results.otb`). It reads any one-pass
  dataset kind of :data:`~tosd_track.datasets.ONE_PASS_DATASETS` (``lasot``, ``uav123``,
  ``got10k``...), named by its ``dataset``.
* :class:`Supervised` (``kind = "vot"``): VOT2018's supervised protocol; results in the VOT
  toolkit's layout ``<Tracker>/baseline/<seq>/<seq>_001.txt``, scored under the ``vot``
  (official toolkit) or ``pysot`` convention.
"""

from __future__ import annotations

import typing
from abc import ABC, abstractmethod
from collections.abc import Mapping
from collections.abc import Sequence as Seq
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Literal

from .datasets import ONE_PASS_DATASETS, Sequence, load_pysot_json, load_vot, read_dataset
from .errors import ConfigError, DatasetError, TosdError
from .metrics.conventions import OPERules, one_pass_rules
from .metrics.vot import Convention
from .results.otb import read_otb_result, read_times, write_otb_result
from .results.vot import read_vot_result, vot_result_path, write_vot_result
from .runner import INIT_RULES, InitRule, SingleTracker, run_ope, run_supervised
from .scoring import (
    OTB_LAYOUT,
    VOT_LAYOUT,
    ResultLayout,
    ScoredSet,
    score_otb_results,
    score_vot_results,
)

__all__ = ["KINDS", "EvalProtocol", "Kind", "OnePass", "Supervised", "protocol_for"]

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


class EvalProtocol(ABC):
    """One evaluation protocol; see the module docstring."""

    kind: ClassVar[Kind]
    #: one line saying what the protocol is, for reports
    description: ClassVar[str]
    #: where result files lie in a tracker folder
    layout: ClassVar[ResultLayout]
    #: runs of each tracker on each sequence
    repetitions: int = 1

    def load(self, data: str | Path | None = None, gt: str | Path | None = None) -> list[Sequence]:
        """Sequences from a pysot JSON (``gt``; frames under ``data`` if given) or a dataset
        folder of this protocol's layout."""
        if gt is not None:
            return load_pysot_json(gt, images=data)
        if data is None:
            raise DatasetError(
                "no dataset given: pass a dataset folder (--data) or a pysot JSON (--gt)"
            )
        return self._load_folder(data)

    @classmethod
    def from_options(cls, **options: Any) -> EvalProtocol:
        """The protocol with the options it takes (None: its default); the others ignored."""
        import dataclasses

        names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        return cls(**{k: v for k, v in options.items() if k in names and v is not None})

    @abstractmethod
    def _load_folder(self, data: str | Path) -> list[Sequence]: ...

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
    def score(
        self,
        results_dir: str | Path,
        sequences: Seq[Sequence],
        trackers: Mapping[str, str] | None = None,
    ) -> ScoredSet:
        """Scores of every tracker folder under ``results_dir`` (or of ``trackers``: folder ->
        name)."""

    @abstractmethod
    def table(self, report: Mapping[str, Any], per_sequence: bool = True) -> str:
        """The report's figures as Markdown tables."""

    @abstractmethod
    def plot(self, report: Mapping[str, Any], out: Path) -> list[Path]:
        """The report's plots, written into ``out``."""

    @abstractmethod
    def figures(self, report: Mapping[str, Any]) -> list[tuple[str, Any]]:
        """The report's plots as (title, figure of :mod:`tosd_track.plots`), for the report page."""


@dataclass(frozen=True)
class OnePass(EvalProtocol):
    """One-pass evaluation on the folders of the one-pass dataset kind ``dataset`` (``"otb"``,
    ``"lasot"``, ``"uav123"``...), scored under ``convention`` (got10k's rules by default; see
    :mod:`tosd_track.metrics.conventions`)."""

    kind: ClassVar[Kind] = "otb"
    description: ClassVar[str] = "one-pass evaluation (OTB)"
    layout: ClassVar[ResultLayout] = OTB_LAYOUT
    dataset: str = "otb"
    convention: str = "got10k"

    def __post_init__(self) -> None:
        rules = self.rules  # an unknown name is a ConfigError
        if len(rules.success_thresholds) != 21 or len(rules.precision_thresholds) != 51:
            raise ConfigError(
                f"the {rules.name} convention's curves ({len(rules.success_thresholds)} IoU, "
                f"{len(rules.precision_thresholds)} distance thresholds) do not fit the report's "
                "(21, 51); compare it with --conventions all"
            )

    @property
    def benchmark(self) -> str:
        """The benchmark whose ``official`` rules and per-dataset branches apply: the dataset."""
        return self.dataset

    @property
    def rules(self) -> OPERules:
        """The scoring rules of :attr:`convention` on :attr:`benchmark`."""
        return one_pass_rules(self.convention, self.benchmark)

    @classmethod
    def from_options(cls, **options: Any) -> EvalProtocol:
        # bench and score pass VOT's default convention ("vot") whatever the kind; it names no
        # one-pass rules, so it means the one-pass default here
        if options.get("convention") == "vot":
            options = {k: v for k, v in options.items() if k != "convention"}
        return super().from_options(**options)

    def _load_folder(self, data: str | Path) -> list[Sequence]:
        return read_dataset(self.dataset, data)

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

    def score(
        self,
        results_dir: str | Path,
        sequences: Seq[Sequence],
        trackers: Mapping[str, str] | None = None,
    ) -> ScoredSet:
        return score_otb_results(results_dir, sequences, trackers, self.rules)

    def table(self, report: Mapping[str, Any], per_sequence: bool = True) -> str:
        from .report import ope_table

        return ope_table(report, per_sequence)

    def plot(self, report: Mapping[str, Any], out: Path) -> list[Path]:
        from .plots import plot_ope

        return plot_ope(report, out)

    def figures(self, report: Mapping[str, Any]) -> list[tuple[str, Any]]:
        from .plots import OPE_PLOTS, ope_figure

        return [(w, ope_figure(report, w)) for w in OPE_PLOTS]

    def boxes(self, tracker_dir: Path, seq: Sequence) -> Any:
        """The tracker's boxes ``(N, 4)`` ``x, y, w, h`` on ``seq`` (None: no result file);
        an unreadable file is a :class:`~tosd_track.errors.ResultFormatError`."""
        from .results.otb import find_one_pass_result

        files = find_one_pass_result(tracker_dir, seq.name)
        return None if files is None else read_otb_result(files.boxes)


@dataclass(frozen=True)
class Supervised(EvalProtocol):
    """VOT2018's supervised protocol (failure at zero overlap, re-initialisation ``skip``
    frames later; burn-in 10 for accuracy), scored under ``convention`` with the EAO over
    ``interval``. ``init`` is how a polygon becomes the box a tracker starts from: ``"vot"``,
    its bounding rectangle, as the official VOT toolkit gives it to a rectangle tracker, or
    ``"pysot"``, pysot's area-preserving box (:data:`~tosd_track.runner.InitRule`)."""

    kind: ClassVar[Kind] = "vot"
    description: ClassVar[str] = "supervised evaluation (VOT)"
    layout: ClassVar[ResultLayout] = VOT_LAYOUT
    convention: Convention = "vot"
    interval: tuple[int, int] = (100, 356)
    skip: int = 5
    repetitions: int = 1
    init: InitRule = "vot"

    def __post_init__(self) -> None:
        if self.convention not in ("vot", "pysot"):
            raise ConfigError(f"convention must be 'vot' or 'pysot', got {self.convention!r}")
        if self.init not in INIT_RULES:
            raise ConfigError(f"init must be 'vot' or 'pysot', got {self.init!r}")

    def _load_folder(self, data: str | Path) -> list[Sequence]:
        return load_vot(data)

    def result_path(self, tracker_dir: Path, seq: Sequence, repetition: int = 1) -> Path:
        return vot_result_path(tracker_dir, seq.name, repetition)

    def run(self, tracker: SingleTracker, seq: Sequence, tracker_dir: Path, repetition: int) -> Run:
        traj, times = run_supervised(tracker, seq, skip=self.skip, init=self.init)
        write_vot_result(tracker_dir, seq.name, traj, times, repetition)
        return Run(len(times), float(times.sum()))

    def _complete(self, path: Path, seq: Sequence) -> bool:
        return len(read_vot_result(path).codes) == len(seq)

    def score(
        self,
        results_dir: str | Path,
        sequences: Seq[Sequence],
        trackers: Mapping[str, str] | None = None,
    ) -> ScoredSet:
        return score_vot_results(results_dir, sequences, self.convention, self.interval, trackers)

    def table(self, report: Mapping[str, Any], per_sequence: bool = True) -> str:
        from .report import vot_table

        return vot_table(report, per_sequence)

    def plot(self, report: Mapping[str, Any], out: Path) -> list[Path]:
        from .plots import plot_eao

        return plot_eao(report, out)

    def figures(self, report: Mapping[str, Any]) -> list[tuple[str, Any]]:
        from .plots import eao_figure

        return [("EAO curve", eao_figure(report))]

    def boxes(self, tracker_dir: Path, seq: Sequence) -> Any:
        """The first run's boxes ``(N, 4)`` on ``seq`` (polygons as their min-max boxes, NaN on
        frames with a code), or None with no result file."""
        from .regions import polygons_to_boxes_minmax
        from .results.vot import find_vot_results

        files = find_vot_results(tracker_dir, seq.name)
        if not files:
            return None
        regions = read_vot_result(files[0]).regions
        return regions if regions.shape[1] == 4 else polygons_to_boxes_minmax(regions)


_PROTOCOLS: dict[str, type[OnePass] | type[Supervised]] = {"otb": OnePass, "vot": Supervised}


def protocol_for(kind: str, **options: Any) -> EvalProtocol:
    """The protocol of ``kind`` (``"vot"``, or a one-pass dataset kind: ``"otb"``,
    ``"lasot"``...); ``options`` are a supervised run's ``convention``, ``interval``, ``skip``,
    ``repetitions`` and ``init`` (one-pass takes only ``convention``)."""
    if kind in ONE_PASS_DATASETS:
        return OnePass.from_options(**options, dataset=kind)
    if kind not in _PROTOCOLS:
        raise ConfigError(f"benchmark kind must be one of {', '.join(KINDS)}, got {kind!r}")
    return _PROTOCOLS[kind].from_options(**options)
