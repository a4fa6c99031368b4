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
import json
import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Iterator
from collections.abc import Sequence as Seq
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from .config import tomllib
from .datasets import Sequence, select_sequences
from .errors import ConfigError
from .metrics.vot import Convention
from .outputs import output_folder
from .pool import WorkerDied, WorkerPool
from .progress import FRAMES, Progress, attach_frame_counter
from .protocols import EvalProtocol, Kind, protocol_for
from .registry import validate_tracker_name
from .report import build_report, replaced_together, write_report
from .results.otb import atomic_write_text
from .runner import INIT_RULES, InitRule
from .scoring import frames_per_second
from .threads import single_thread

__all__ = [
    "DEFAULT_STACK",
    "BenchConfig",
    "Executor",
    "LocalExecutor",
    "Task",
    "TaskResult",
    "run_benchmark",
    "tracker_folder",
]

#: the stack ``bench vot`` runs without ``--stack``: VOT2018's supervised baseline
DEFAULT_STACK = "vot2018/shortterm"


class Runnable(Protocol):
    """What a task runs: an evaluation protocol or one experiment of a toolkit stack."""

    def run(self, tracker: Any, seq: Sequence, tracker_dir: Path, repetition: int) -> Any: ...

    def is_finished(self, tracker_dir: Path, seq: Sequence, repetition: int = 1) -> bool: ...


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
        init: VOT: how a polygon becomes the initial box, ``"vot"`` (its bounding rectangle,
            as the official VOT toolkit initialises a rectangle tracker) or ``"pysot"`` (pysot's
            area-preserving box); see :data:`~tosd_track.runner.InitRule`.
        stack: VOT: the toolkit's stack whose experiments run: ``"vot2018/shortterm"`` (the
            supervised baseline above) or one of :data:`~tosd_track.experiments.STACKS`
            (``vot2020/shortterm``, ``vot2022/longterm``...), scored by
            :func:`~tosd_track.stack_scoring.score_stack`.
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
    init: InitRule = "vot"
    stack: str = DEFAULT_STACK

    def __post_init__(self) -> None:
        if self.stack != DEFAULT_STACK:
            from .experiments import stack_for

            stack_for(self.stack)  # a known stack
            if self.kind != "vot":
                raise ConfigError(f"--stack {self.stack} runs on a VOT dataset: bench vot DATA")
            if self.compare is not None:
                raise ConfigError("--compare takes one-pass or VOT2018 results, not a stack's")
        protocol_for(self.kind)  # a known kind
        if not self.trackers:
            raise ConfigError("no trackers to run")
        folders: dict[str, str] = {}  # results folder -> the tracker that writes it
        for t in self.trackers:
            validate_tracker_name(t)
            other = folders.setdefault(tracker_folder(t), t)
            if other == t and self.trackers.count(t) > 1:
                raise ConfigError(f"trackers: {t!r} is given twice; give each tracker once")
            if other != t:
                raise ConfigError(
                    f"trackers: {other!r} and {t!r} would write into one results folder "
                    f"{tracker_folder(t)!r}; give each tracker once"
                )
        for key in ("workers", "repetitions", "skip"):
            if getattr(self, key) < 1:
                raise ConfigError(f"{key} must be >= 1, got {getattr(self, key)!r}")
        if self.init not in INIT_RULES:
            raise ConfigError(f"init must be 'vot' or 'pysot', got {self.init!r}")
        if self.convention not in ("vot", "pysot"):
            raise ConfigError(f"convention must be 'vot' or 'pysot', got {self.convention!r}")
        if len(self.interval) != 2 or not 0 <= self.interval[0] < self.interval[1]:
            raise ConfigError(
                f"interval must be [low, high] with 0 <= low < high, got {list(self.interval)}"
            )

    @property
    def protocol(self) -> EvalProtocol:
        """The protocol this benchmark runs, with its options."""
        return protocol_for(
            self.kind,
            convention=self.convention,
            interval=self.interval,
            skip=self.skip,
            repetitions=self.repetitions,
            init=self.init,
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
    """One run: a tracker on a sequence under a protocol, its results under ``out``."""

    tracker: str
    sequence: Sequence
    protocol: Runnable
    out: Path
    repetition: int = 1
    experiment: str = ""  # a stack's experiment, where the task runs one

    @property
    def tracker_dir(self) -> Path:
        return self.out / "results" / tracker_folder(self.tracker)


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


def _log_path(task: Task) -> Path:
    logs = task.out / "logs" / tracker_folder(task.tracker)
    return (logs / task.experiment if task.experiment else logs) / f"{task.sequence.name}.log"


def _failed(task: Task, message: str, details: str) -> TaskResult:
    """Record a failed run: its log (where it can be written) and a failed result."""
    log = _log_path(task)
    try:
        atomic_write_text(log, details)
    except OSError as exc:  # a full disk must not hide the failure itself
        message += f" (log not written: {exc.strerror or exc})"
    else:
        message += f" (log: {log})"
    return TaskResult(task.tracker, _task_name(task), False, message)


def _task_name(task: Task) -> str:
    """The run's name in progress lines and failures: the sequence (``experiment/sequence``)."""
    return f"{task.experiment}/{task.sequence.name}" if task.experiment else task.sequence.name


def run_task(task: Task) -> TaskResult:
    """Run one tracker on one sequence and write its results; never raises for tracker errors."""
    from .registry import make_tracker

    t0 = time.perf_counter()
    try:
        run = task.protocol.run(
            make_tracker(task.tracker), task.sequence, task.tracker_dir, task.repetition
        )
    except Exception as exc:  # a tracker's failure on one sequence must not stop the run
        return _failed(task, f"{type(exc).__name__}: {exc}", traceback.format_exc())
    with contextlib.suppress(OSError):
        _log_path(task).unlink(missing_ok=True)
    return TaskResult(
        task.tracker,
        _task_name(task),
        True,
        frames=run.frames,
        tracker_seconds=run.seconds,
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
        from multiprocessing import get_context

        # the workers count their frames into one shared count, for the progress bar
        shared = FRAMES.share(get_context("spawn"))
        pool = WorkerPool(_run_task_single_thread, self.workers, attach_frame_counter, (shared,))
        for task, res in pool.map(tasks):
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


def _to_stderr(line: str) -> None:
    print(line, file=sys.stderr)


class _LiveCount:
    """Moves ``bar`` to the frames tracked so far (:data:`~tosd_track.progress.FRAMES`) every
    quarter second, from a thread, while results come in."""

    def __init__(self, bar: Progress) -> None:
        self.bar, self.start = bar, FRAMES.value
        self.failed = 0  # frames that failed runs did not track
        self.finished = 0  # frames of finished runs (all the count an executor without a
        # shared count, Ray's, gives)
        self._stop = threading.Event()
        self._thread = None
        if bar.enabled:
            self._thread = threading.Thread(target=self._run, name="bench progress", daemon=True)
            self._thread.start()

    def finish(self, n: int, ok: bool) -> None:
        """A run of ``n`` frames finished (or failed)."""
        self.finished += n
        self.failed += 0 if ok else n

    @property
    def count(self) -> int:
        return max(FRAMES.value - self.start + self.failed, self.finished)

    def _run(self) -> None:
        while not self._stop.wait(0.25):
            self.bar.show_count(self.count)

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        self.bar.show_count(self.count)


def run_benchmark(
    cfg: BenchConfig, executor: Executor | None = None, log: Any = None
) -> dict[str, Any]:
    """Run the benchmark, write ``<out>/report.json`` (and tables, plots); return the report."""
    say = log or _to_stderr
    if cfg.stack != DEFAULT_STACK:
        return _run_stack(cfg, executor, say)
    protocol = cfg.protocol
    sequences = select_sequences(protocol.load(cfg.data, cfg.gt), cfg.sequences)
    tasks = [
        Task(t, s, protocol, cfg.out, r)
        for t in cfg.trackers
        for s in sequences
        for r in range(1, protocol.repetitions + 1)
    ]
    with output_folder(cfg.out):
        failed = _run_locked(cfg, tasks, executor, say)
        return _report(cfg, sequences, failed)


def _run_stack(cfg: BenchConfig, executor: Executor | None, say: Any) -> dict[str, Any]:
    """Every experiment of the stack ``cfg.stack`` for every tracker and sequence, then
    :func:`~tosd_track.stack_scoring.score_stack` over the run's results."""
    import warnings

    from .datasets import load_vot
    from .experiments import stack_for
    from .stack_scoring import score_stack, write_stack_plots

    stack = stack_for(cfg.stack)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sequences = select_sequences(load_vot(cfg.data), cfg.sequences)
    for exp in stack.experiments:  # refused before anything runs
        for seq in sequences:
            exp.check(seq)
    with output_folder(cfg.out):
        tasks = [
            Task(t, exp.prepare(s, cfg.out / "cache"), exp, cfg.out, r, exp.name)
            for t in cfg.trackers
            for exp in stack.experiments
            for s in sequences
            for r in range(1, exp.repetitions + 1)
        ]
        failed = _run_locked(cfg, tasks, executor, say)
        report = score_stack(
            cfg.stack,
            cfg.out / "results",
            cfg.data,
            trackers={tracker_folder(t): t for t in cfg.trackers},
            failed=failed,
            loaded=sequences,  # read once, above
            allow_empty=True,
        )
        with replaced_together(cfg.out) as staged:  # the report and its plots, all or none
            atomic_write_text(staged / "report.json", json.dumps(report, indent=1) + "\n")
            write_stack_plots(report, staged)
        return report


def _run_locked(
    cfg: BenchConfig,
    tasks: list[Task],
    executor: Executor | None,
    say: Any,
) -> dict[str, dict[str, str]]:
    """Run the tasks not finished yet (all with ``force``); the failures, tracker -> run ->
    why, earlier runs' included."""
    # longest sequences first, so that no worker is left alone with a long one at the end
    todo = sorted(
        (
            t
            for t in tasks
            if cfg.force or not t.protocol.is_finished(t.tracker_dir, t.sequence, t.repetition)
        ),
        key=lambda t: -len(t.sequence),
    )
    if len(todo) < len(tasks):
        say(
            f"resuming: {len(tasks) - len(todo)} of {len(tasks)} runs already done (use --force to redo)"
        )
    failed: dict[str, dict[str, str]] = {}
    old = signal.signal(signal.SIGTERM, _sigterm_as_interrupt)
    results = (executor or LocalExecutor(cfg.workers)).run(todo)
    # one bar over the frames of all runs (on a terminal, when printing to stderr), the
    # per-run lines above it
    lengths = {_task_name(t): len(t.sequence) for t in todo}
    bar = Progress(
        sum(len(t.sequence) for t in todo),
        f"bench {cfg.kind} [0/{len(todo)} runs]",
        enabled=None if say is _to_stderr else False,
    )
    live = _LiveCount(bar)  # frames as they are tracked, while long sequences run
    try:
        done = 0
        for res in results:
            done += 1
            n = lengths.get(res.sequence, res.frames)
            if res.ok:
                fps = frames_per_second(res.frames, res.tracker_seconds)
                line = f"[{done}/{len(todo)}] {res.tracker} {res.sequence}: {res.frames} frames, {fps:.0f} fps"
                bar.update(0, seconds=res.tracker_seconds, frames=res.frames)
                live.finish(n, ok=True)
            else:
                failed.setdefault(res.tracker, {})[res.sequence] = res.message
                line = f"[{done}/{len(todo)}] {res.tracker} {res.sequence}: FAILED {res.message}"
                live.finish(n, ok=False)
            bar.set_label(f"bench {cfg.kind} [{done}/{len(todo)} runs]")
            bar.show_count(live.count)
            if bar.enabled:
                bar.write(line)
            else:
                say(line)
    finally:
        live.stop()
        bar.close()
        # stops the workers at once on Ctrl-C / SIGTERM (a generator's own finally would wait
        # for the garbage collector when the interrupt arrives outside it)
        close = getattr(results, "close", None)
        if close is not None:
            close()
        signal.signal(signal.SIGTERM, old)
    # earlier runs' failures (logs left in place) are still failures
    for t in cfg.trackers:
        logs = cfg.out / "logs" / tracker_folder(t)
        for p in sorted(logs.rglob("*.log")) if logs.is_dir() else []:
            run = p.relative_to(logs).with_suffix("").as_posix()
            failed.setdefault(t, {}).setdefault(run, f"failed (log: {p})")
    return failed


def _report(
    cfg: BenchConfig, sequences: list[Sequence], failed: dict[str, dict[str, str]]
) -> dict[str, Any]:
    import warnings

    protocol = cfg.protocol
    folders = {tracker_folder(t): t for t in cfg.trackers}
    dirs = {t: cfg.out / "results" / f for f, t in folders.items()}  # for the page's thumbnails
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scored = protocol.score(cfg.out / "results", sequences, folders)
        if cfg.compare is not None:
            extra = protocol.score(cfg.compare, sequences, None)
            have = [set(scored.scores[n].sequences) for n in scored.scores]
            have += [set(extra.scores[n].sequences) for n in extra.scores]
            common = set.intersection(*have) if have else set()
            subset = [s for s in sequences if s.name in common]
            if not subset:
                raise ConfigError(f"{cfg.compare}: no sequence in common with the run")
            scored = protocol.score(cfg.out / "results", subset, folders)
            extra = protocol.score(cfg.compare, subset, None)
            for n in extra.scores:
                key = n if n not in scored.scores else f"{n} (published)"
                scored.scores[key] = extra.scores[n]
                scored.fps[key] = extra.fps.get(n, {})
                dirs[key] = cfg.compare / n
            scored.warnings.append(
                f"compared with {cfg.compare}: every row restricted to the {len(subset)} sequences all rows have"
            )
    name = cfg.gt.stem if cfg.gt else Path(cfg.data).name
    report = build_report(scored, name, failed, init=getattr(protocol, "init", None))
    write_report(report, cfg.out, protocol, sequences=sequences, results=dirs)
    return report
