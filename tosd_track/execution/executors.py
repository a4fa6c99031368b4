"""Where ``bench``'s runs run: each (tracker, sequence, repetition) of an experiment is one
:class:`Task`, run by an :class:`Executor` (local worker processes, or a Ray cluster) that
yields their results as they finish. A tracker that raises on a sequence is recorded as failed
there, its traceback in ``<out>/logs/<tracker>/[<experiment>/]<seq>.log``; workers are
single-threaded in OpenCV and torch so that ``workers`` processes use ``workers`` cores."""

from __future__ import annotations

import contextlib
import time
import traceback
from collections.abc import Iterator
from collections.abc import Sequence as Seq
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from ..datasets import Sequence
from ..errors import ConfigError
from ..files.atomic import atomic_write_text
from .pool import TaskLost, WorkerDied, WorkerPool, no_cpu_seconds, ray_map
from .progress import FRAMES, attach_frame_counter
from .threads import single_thread

__all__ = [
    "Executor",
    "LocalExecutor",
    "RayExecutor",
    "Runnable",
    "Task",
    "TaskResult",
    "run_task",
    "task_name",
    "tracker_folder",
]


class Runnable(Protocol):
    """What a task runs: one experiment of a stack."""

    def run(self, tracker: Any, seq: Sequence, tracker_dir: Path, repetition: int) -> Any: ...

    def is_finished(self, tracker_dir: Path, seq: Sequence, repetition: int = 1) -> bool: ...


def tracker_folder(name: str) -> str:
    """Folder name of a tracker's results (``tosd:fusion`` -> ``tosd-fusion``)."""
    return name.replace(":", "-").replace("/", "_")


@dataclass(frozen=True)
class Task:
    """One run: a tracker on a sequence under a protocol, its results under ``out``."""

    tracker: str
    sequence: Sequence
    protocol: Runnable  # the experiment the task runs
    out: Path
    repetition: int = 1
    experiment: str = ""  # a stack's experiment, where the task runs one
    models: str | None = None  # the learned peers' model folder (registry.make_tracker)
    paths: tuple[str, ...] = ()  # folders a py: tracker's module is looked for in first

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
    return TaskResult(task.tracker, task_name(task), False, message)


def task_name(task: Task) -> str:
    """The run's name in progress lines and failures: the sequence (``experiment/sequence``)."""
    return f"{task.experiment}/{task.sequence.name}" if task.experiment else task.sequence.name


def run_task(task: Task) -> TaskResult:
    """Run one tracker on one sequence and write its results; never raises for tracker errors."""
    from ..registry import make_tracker

    t0 = time.perf_counter()
    try:
        run = task.protocol.run(
            make_tracker(task.tracker, task.models, task.paths or None),
            task.sequence,
            task.tracker_dir,
            task.repetition,
        )
    except Exception as exc:  # a tracker's failure on one sequence must not stop the run
        return _failed(task, f"{type(exc).__name__}: {exc}", traceback.format_exc())
    with contextlib.suppress(OSError):
        _log_path(task).unlink(missing_ok=True)
    return TaskResult(
        task.tracker,
        task_name(task),
        True,
        frames=run.frames,
        tracker_seconds=run.seconds,
        wall_seconds=time.perf_counter() - t0,
    )


class LocalExecutor:
    """Local worker processes (:class:`~tosd_track.execution.pool.WorkerPool`); ``workers == 1``: in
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
    dataset and the output folder at the same paths (a shared file system). A node that dies
    mid-run: its tasks are retried on the others (:func:`~tosd_track.execution.pool.ray_map`); a cluster
    left with no CPU stops the run with a one-line error, the finished runs kept.
    """

    def __init__(self, address: str | None = None) -> None:
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ConfigError(
                "the Ray executor needs the ray package: pip install 'tosd-track[ray]'"
            ) from None
        self.address = address
        self.no_cpu_s = no_cpu_seconds()  # a bad $TOSD_TRACK_RAY_NO_CPU_S: refused here

    def run(self, tasks: Seq[Task]) -> Iterator[TaskResult]:
        import ray

        if not ray.is_initialized():
            ray.init(address=self.address, include_dashboard=False, log_to_driver=False)
        # a task whose node dies is retried on another; one Ray gives up on is a failed run
        with contextlib.closing(ray_map(_run_task_single_thread, tasks, self.no_cpu_s)) as results:
            for task, res in results:
                if isinstance(res, TaskLost):
                    yield _failed(task, str(res), f"{res} while running this sequence\n")
                else:
                    yield res
