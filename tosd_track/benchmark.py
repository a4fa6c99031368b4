"""``tosd-track bench``: run trackers over a dataset in worker processes, then report.

Each (tracker, sequence, repetition) is one task. Results are written atomically in the pysot
layout under ``<out>/results/<tracker>/`` (one-pass: ``<Seq>.txt`` and ``times/<Seq>_time.txt``;
supervised: ``baseline/<seq>/<seq>_001.txt`` and ``_time.value``), so a finished sequence is never
lost: an interrupted run (Ctrl-C, SIGTERM) resumes where it stopped and skips what exists unless
``force``. A tracker that raises on a sequence is recorded as failed there, its traceback in
``<out>/logs/<tracker>/<seq>.log``, and the run goes on. Workers are single-threaded in OpenCV
and torch so that ``workers`` processes use ``workers`` cores; frames are decoded one at a time.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import signal
import sys
import time
import traceback
from collections.abc import Iterator
from collections.abc import Sequence as Seq
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Protocol

from .config import tomllib
from .datasets import Sequence, select_sequences
from .errors import ConfigError, TosdError
from .evaluate import load_dataset
from .metrics.vot import Convention
from .outputs import output_folder
from .pool import WorkerDied, WorkerPool
from .registry import validate_tracker_name
from .report import build_report, write_report
from .results.otb import atomic_write_text, read_otb_result, read_times, write_otb_result
from .results.vot import read_vot_result, vot_result_path, write_vot_result
from .scoring import ScoredSet, score_otb_results, score_vot_results
from .threads import single_thread

__all__ = [
    "BenchConfig",
    "Executor",
    "LocalExecutor",
    "Task",
    "TaskResult",
    "run_benchmark",
    "tracker_folder",
]

Kind = Literal["otb", "vot"]


@dataclass(frozen=True)
class BenchConfig:
    """A benchmark definition (from flags, or a TOML file in ``configs/bench/``).

    Attributes:
        kind: ``"otb"`` (one-pass evaluation) or ``"vot"`` (VOT2018 supervised protocol).
        data: dataset folder (OTB or VOT layout; or the images of ``gt``).
        trackers: registry names (:mod:`tosd_track.registry`).
        out: output folder (results, logs, report).
        gt: optional pysot dataset JSON used as ground truth.
        sequences: optional subset of sequence names.
        workers: worker processes (default: the machine's cores); 1 runs in this process.
        force: re-run sequences whose results exist.
        repetitions: VOT runs per sequence (1 for deterministic trackers).
        skip: VOT frames between a failure and the re-initialisation.
        convention: VOT scoring convention, ``"vot"`` or ``"pysot"``.
        interval: VOT EAO interval.
        compare: folder of published results (pysot layout) added to the report as extra rows,
            every row then restricted to the sequences all rows have.
    """

    kind: Kind
    data: Path
    trackers: tuple[str, ...]
    out: Path
    gt: Path | None = None
    sequences: tuple[str, ...] | None = None
    workers: int = field(default_factory=lambda: os.cpu_count() or 1)
    force: bool = False
    repetitions: int = 1
    skip: int = 5
    convention: Convention = "vot"
    interval: tuple[int, int] = (100, 356)
    compare: Path | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("otb", "vot"):
            raise ConfigError(f"benchmark kind must be 'otb' or 'vot', got {self.kind!r}")
        if not self.trackers:
            raise ConfigError("no trackers to run")
        for t in self.trackers:
            validate_tracker_name(t)
        if self.workers < 1 or self.repetitions < 1 or self.skip < 1:
            raise ConfigError("workers, repetitions and skip must be >= 1")
        if self.convention not in ("vot", "pysot"):
            raise ConfigError(f"convention must be 'vot' or 'pysot', got {self.convention!r}")
        if len(self.interval) != 2 or not 0 <= self.interval[0] < self.interval[1]:
            raise ConfigError(
                f"interval must be [low, high] with 0 <= low < high, got {list(self.interval)}"
            )

    @classmethod
    def from_toml(cls, path: str | Path | None, **overrides: Any) -> BenchConfig:
        """Read a definition file (or none); ``overrides`` (the flags given) win over the file.

        Defaults when neither gives them: the trackers ``tosd:fusion`` and ``cv:CSRT``, and the
        output folder ``out/bench-<kind>``.
        """
        p = Path(path) if path is not None else Path("<flags>")
        data: dict[str, Any] = {}
        if path is not None:
            try:
                data = tomllib.loads(p.read_text(encoding="utf-8"))
            except OSError as exc:
                raise ConfigError(f"{p}: cannot read ({exc.strerror or exc})") from None
            except UnicodeDecodeError:
                raise ConfigError(f"{p}: not a UTF-8 text file") from None
            except tomllib.TOMLDecodeError as exc:
                raise ConfigError(f"{p}: {exc}") from None
            except RecursionError:  # tomllib recurses into nested arrays and tables
                raise ConfigError(f"{p}: values nested too deeply") from None
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ConfigError(f"{p}: unknown keys: {', '.join(unknown)}")
        data.update({k: v for k, v in overrides.items() if v is not None})
        from .config import check_types  # exact types: `force = "no"` must not mean True

        data = check_types(cls, data, str(p))
        missing = [k for k in ("kind", "data") if k not in data]
        if missing:
            raise ConfigError(f"{p}: missing {', '.join(missing)} (in the file or as flags)")
        data.setdefault("trackers", ("tosd:fusion", "cv:CSRT"))
        data.setdefault("out", Path("out") / f"bench-{data['kind']}")
        if not Path(data["data"]).is_dir() and data.get("gt") is None:
            raise ConfigError(f"{data['data']}: dataset folder not found")
        try:
            return cls(**data)
        except ConfigError as exc:
            if path is None or str(exc).startswith(str(p)):
                raise
            raise ConfigError(f"{p}: {exc}") from None


def tracker_folder(name: str) -> str:
    """Folder name of a tracker's results (``tosd:fusion`` -> ``tosd-fusion``)."""
    return name.replace(":", "-").replace("/", "_")


@dataclass(frozen=True)
class Task:
    tracker: str
    sequence: Sequence
    kind: Kind
    out: Path
    repetition: int = 1
    skip: int = 5


@dataclass(frozen=True)
class TaskResult:
    tracker: str
    sequence: str
    ok: bool
    message: str = ""
    frames: int = 0
    tracker_seconds: float = 0.0
    wall_seconds: float = 0.0


class Executor(Protocol):
    """Runs tasks and yields their results as they finish (any order)."""

    def run(self, tasks: Seq[Task]) -> Iterator[TaskResult]: ...


def _result_path(task: Task) -> Path:
    folder = task.out / "results" / tracker_folder(task.tracker)
    if task.kind == "otb":
        return folder / f"{task.sequence.name}.txt"
    return vot_result_path(folder, task.sequence.name, task.repetition)


def _log_path(task: Task) -> Path:
    return task.out / "logs" / tracker_folder(task.tracker) / f"{task.sequence.name}.log"


def _failed(task: Task, message: str, details: str) -> TaskResult:
    """Record a failed run: its log (where it can be written) and a failed result."""
    log = _log_path(task)
    try:
        atomic_write_text(log, details)
    except OSError as exc:  # a full disk must not hide the failure itself
        message += f" (log not written: {exc.strerror or exc})"
    else:
        message += f" (log: {log})"
    return TaskResult(task.tracker, task.sequence.name, False, message)


def _is_finished(task: Task) -> bool:
    """Whether the task's result file is complete: a frame count that fits the sequence.

    Results are written atomically, so an incomplete file was damaged or cut short by
    something else (a full disk, a copy); it is redone, not trusted.
    """
    path = _result_path(task)
    if not path.is_file():
        return False
    try:
        if task.kind == "otb":
            n = len(read_otb_result(path))
            times = read_times(path.parent / "times" / f"{task.sequence.name}_time.txt")
            return n == len(task.sequence) and (times is None or len(times) == n)
        return len(read_vot_result(path).codes) == len(task.sequence)
    except (TosdError, OSError):
        return False


def run_task(task: Task) -> TaskResult:
    """Run one tracker on one sequence and write its results; never raises for tracker errors."""
    from .registry import make_tracker
    from .runner import run_ope, run_supervised

    t0 = time.perf_counter()
    folder = task.out / "results" / tracker_folder(task.tracker)
    log = _log_path(task)
    try:
        tracker = make_tracker(task.tracker)
        if task.kind == "otb":
            boxes, times = run_ope(tracker, task.sequence)
            write_otb_result(folder, task.sequence.name, boxes, times)
        else:
            traj, times = run_supervised(tracker, task.sequence, skip=task.skip)
            write_vot_result(folder, task.sequence.name, traj, times, task.repetition)
    except Exception as exc:  # a tracker's failure on one sequence must not stop the run
        return _failed(task, f"{type(exc).__name__}: {exc}", traceback.format_exc())
    with contextlib.suppress(OSError):
        log.unlink(missing_ok=True)
    return TaskResult(
        task.tracker,
        task.sequence.name,
        True,
        frames=len(times),
        tracker_seconds=float(times.sum()),
        wall_seconds=time.perf_counter() - t0,
    )


class LocalExecutor:
    """Local worker processes (:class:`~tosd_track.pool.WorkerPool`); ``workers == 1``: in
    this process. A worker that dies is recorded as a failed run and the others go on."""

    def __init__(self, workers: int) -> None:
        self.workers = workers

    def run(self, tasks: Seq[Task]) -> Iterator[TaskResult]:
        if self.workers == 1 or len(tasks) <= 1:
            with single_thread():
                for t in tasks:
                    yield run_task(t)
            return
        for task, res in WorkerPool(_run_task_single_thread, self.workers).map(tasks):
            if isinstance(res, WorkerDied):
                yield _failed(task, str(res), f"{res} while running this sequence\n")
            else:
                yield res


def _run_task_single_thread(task: Task) -> TaskResult:
    with single_thread():
        return run_task(task)


class RayExecutor:
    """Tasks on a Ray cluster (the optional ``ray`` extra): one CPU per task.

    ``address`` is a running cluster's address (``"auto"`` to join the local one); with None,
    an already initialised Ray is used, or a local instance is started. Every node must see the
    dataset and the output folder at the same paths (a shared file system).
    """

    def __init__(self, address: str | None = None) -> None:
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ConfigError(
                "the Ray executor needs the ray package: pip install 'tosd-track[ray]'"
            ) from None
        self.address = address

    def run(self, tasks: Seq[Task]) -> Iterator[TaskResult]:
        import ray

        if not ray.is_initialized():
            ray.init(address=self.address, include_dashboard=False, log_to_driver=False)
        remote = ray.remote(num_cpus=1)(_run_task_single_thread)
        pending = [remote.remote(t) for t in tasks]
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                yield ray.get(done[0])
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)


def _sigterm_as_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def run_benchmark(
    cfg: BenchConfig, executor: Executor | None = None, log: Any = None
) -> dict[str, Any]:
    """Run the benchmark, write ``<out>/report.json`` (and tables, plots); return the report."""
    say = log or (lambda m: print(m, file=sys.stderr))
    sequences = load_dataset(cfg.kind, cfg.data, cfg.gt)
    sequences = select_sequences(sequences, cfg.sequences)
    reps = cfg.repetitions if cfg.kind == "vot" else 1
    tasks = [
        Task(t, s, cfg.kind, cfg.out, r, cfg.skip)
        for t in cfg.trackers
        for s in sequences
        for r in range(1, reps + 1)
    ]
    with output_folder(cfg.out):
        return _run_locked(cfg, sequences, tasks, executor, say)


def _run_locked(
    cfg: BenchConfig,
    sequences: list[Sequence],
    tasks: list[Task],
    executor: Executor | None,
    say: Any,
) -> dict[str, Any]:
    # longest sequences first, so that no worker is left alone with a long one at the end
    todo = sorted(
        (t for t in tasks if cfg.force or not _is_finished(t)),
        key=lambda t: -len(t.sequence),
    )
    if len(todo) < len(tasks):
        say(
            f"resuming: {len(tasks) - len(todo)} of {len(tasks)} runs already done (use --force to redo)"
        )
    failed: dict[str, dict[str, str]] = {}
    old = signal.signal(signal.SIGTERM, _sigterm_as_interrupt)
    results = (executor or LocalExecutor(cfg.workers)).run(todo)
    try:
        done = 0
        for res in results:
            done += 1
            if res.ok:
                fps = res.frames / res.tracker_seconds if res.tracker_seconds else float("nan")
                say(
                    f"[{done}/{len(todo)}] {res.tracker} {res.sequence}: {res.frames} frames, {fps:.0f} fps"
                )
            else:
                failed.setdefault(res.tracker, {})[res.sequence] = res.message
                say(f"[{done}/{len(todo)}] {res.tracker} {res.sequence}: FAILED {res.message}")
    finally:
        # stops the workers at once on Ctrl-C / SIGTERM (a generator's own finally would wait
        # for the garbage collector when the interrupt arrives outside it)
        close = getattr(results, "close", None)
        if close is not None:
            close()
        signal.signal(signal.SIGTERM, old)
    # earlier runs' failures (logs left in place) are still failures
    for t in cfg.trackers:
        logs = cfg.out / "logs" / tracker_folder(t)
        for p in sorted(logs.glob("*.log")) if logs.is_dir() else []:
            failed.setdefault(t, {}).setdefault(p.stem, f"failed (log: {p})")
    return _report(cfg, sequences, failed)


def _score(
    cfg: BenchConfig, results: Path, sequences: list[Sequence], folders: dict[str, str] | None
) -> ScoredSet:
    if cfg.kind == "otb":
        return score_otb_results(results, sequences, folders)
    return score_vot_results(results, sequences, cfg.convention, cfg.interval, folders)


def _report(
    cfg: BenchConfig, sequences: list[Sequence], failed: dict[str, dict[str, str]]
) -> dict[str, Any]:
    import warnings

    folders = {tracker_folder(t): t for t in cfg.trackers}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scored = _score(cfg, cfg.out / "results", sequences, folders)
        if cfg.compare is not None:
            extra = _score(cfg, cfg.compare, sequences, None)
            have = [set(scored.scores[n].sequences) for n in scored.scores]
            have += [set(extra.scores[n].sequences) for n in extra.scores]
            common = set.intersection(*have) if have else set()
            subset = [s for s in sequences if s.name in common]
            if not subset:
                raise ConfigError(f"{cfg.compare}: no sequence in common with the run")
            scored = _score(cfg, cfg.out / "results", subset, folders)
            extra = _score(cfg, cfg.compare, subset, None)
            for n in extra.scores:
                key = n if n not in scored.scores else f"{n} (published)"
                scored.scores[key] = extra.scores[n]
                scored.fps[key] = extra.fps.get(n, {})
            scored.warnings.append(
                f"compared with {cfg.compare}: every row restricted to the {len(subset)} sequences all rows have"
            )
    name = cfg.gt.stem if cfg.gt else Path(cfg.data).name
    report = build_report(scored, name)
    for t, seqs in failed.items():
        if t in report["trackers"]:
            report["trackers"][t]["failed"] = seqs
            report["trackers"][t]["missing"] = [
                q for q in report["trackers"][t]["missing"] if q not in seqs
            ]
        else:
            report["warnings"].append(f"{t}: failed on every sequence")
        for q, why in seqs.items():
            report["warnings"].append(f"{t} failed on {q}: {why}")
    write_report(report, cfg.out)
    return report
