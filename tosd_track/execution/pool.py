"""A pool of worker processes that stop when told, die with their parent, and survive a dead one.

``concurrent.futures.ProcessPoolExecutor`` does none of the three: its workers take Ctrl-C as a
task error and go on with the queue, they outlive a killed parent, and one dead worker breaks
the whole pool. Here each worker has its own pipe (a worker killed mid-message breaks only its
own), ignores SIGINT (the parent decides, and stops everyone), exits on SIGTERM, and exits by
itself when its parent is gone. A worker that dies is reported for the task it held and
replaced, and the other tasks go on.

:func:`ray_map` does the same over a Ray cluster: a task whose node dies is retried by Ray
on another node; one that cannot be (its retries spent) is reported as :class:`TaskLost` and
the others go on; a cluster left with no CPU at all (its nodes died or left) stops the run
with :class:`~tosd_track.errors.ExecutorError` after :data:`NO_CPU_S`, the finished tasks
already yielded.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Generator, Iterator, Sequence
from dataclasses import dataclass
from multiprocessing import get_context
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess
from typing import Any, Generic, TypeVar

from ..errors import ExecutorError

__all__ = ["NO_CPU_ENV", "TaskLost", "WorkerDied", "WorkerPool", "no_cpu_seconds", "ray_map"]

T = TypeVar("T")
R = TypeVar("R")

#: seconds between a worker's checks that its parent is alive
PARENT_POLL_S = 0.2
#: seconds the parent waits for a worker's message before it checks for a signal again
WAKE_S = 0.25
#: seconds a worker gets to exit on SIGTERM before it is killed
STOP_GRACE_S = 1.0
#: seconds a Ray cluster may have no CPU (every node with one died or left) before the run
#: stops; the environment variable overrides it
NO_CPU_S = 60.0
NO_CPU_ENV = "TOSD_TRACK_RAY_NO_CPU_S"
#: seconds between two looks at the Ray cluster's CPUs while no task ends
RAY_POLL_S = 1.0
#: times Ray reruns a task whose worker or node died (Ray's own default)
RAY_RETRIES = 3


@dataclass(frozen=True)
class WorkerDied:
    """The worker running a task died (killed, out of memory, a crash in native code)."""

    exitcode: int | None

    def __str__(self) -> str:
        code = self.exitcode
        if code is not None and code < 0:
            try:
                name = signal.Signals(-code).name
            except ValueError:
                name = f"signal {-code}"
            return f"worker process died ({name})"
        return f"worker process died (exit code {code})"


def _exit_with_parent(parent: int) -> None:
    """End this process as soon as ``parent`` is gone (a ``kill -9`` leaves no orphan)."""
    with contextlib.suppress(Exception):  # Linux: the kernel kills us when the parent dies
        import ctypes

        ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG

    def watch() -> None:
        while True:
            if os.getppid() != parent:
                os._exit(1)
            threading.Event().wait(PARENT_POLL_S)

    threading.Thread(target=watch, name="parent watch", daemon=True).start()


def _stop(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)  # unwinds: temporary files are removed on the way out


def _worker(
    conn: Connection,
    parent: int,
    fn: Callable[[Any], Any],
    initializer: Callable[..., None] | None,
    initargs: tuple[Any, ...],
) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _stop)
    _exit_with_parent(parent)
    try:
        if initializer is not None:
            initializer(*initargs)
        while True:
            try:
                item = conn.recv()
            except (EOFError, OSError):
                return
            if item is None:
                return
            conn.send(fn(item))
    except SystemExit as stop:
        # told to stop, and unwound (temporary files removed): exit now, without the
        # interpreter's teardown (a second or more beside a loaded CPU, with torch imported)
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        os._exit(stop.code if isinstance(stop.code, int) else 1)


@dataclass
class _Slot(Generic[T]):
    process: BaseProcess
    conn: Connection
    item: T | None = None


class WorkerPool(Generic[T, R]):
    """Run ``fn`` over items in ``workers`` spawned processes (``fn`` and items picklable);
    each worker first calls ``initializer(*initargs)``.

    :meth:`map` yields ``(item, result)`` as each finishes, ``result`` a :class:`WorkerDied`
    when the worker died on that item. Leaving the iteration early (a break, an error, Ctrl-C)
    stops every worker: SIGTERM, then SIGKILL after :data:`STOP_GRACE_S`.
    """

    def __init__(
        self,
        fn: Callable[[T], R],
        workers: int,
        initializer: Callable[..., None] | None = None,
        initargs: tuple[Any, ...] = (),
    ) -> None:
        self.fn = fn
        self.workers = workers
        self.initializer, self.initargs = initializer, initargs
        self.context = get_context("spawn")

    def _start(self) -> _Slot[T]:
        here, there = self.context.Pipe()
        p = self.context.Process(
            target=_worker,
            args=(there, os.getpid(), self.fn, self.initializer, self.initargs),
            name="tosd-track worker",
        )
        p.daemon = True
        p.start()
        there.close()
        return _Slot(p, here)

    def map(self, items: Sequence[T]) -> Iterator[tuple[T, R | WorkerDied]]:
        todo: deque[T] = deque(items)
        slots: list[_Slot[T]] = []

        def give(i: int) -> None:
            item = todo.popleft() if todo else None
            slots[i].item = item
            if item is None:
                return
            try:
                slots[i].conn.send(item)
            except OSError:  # it died between two items: a fresh worker takes this one
                self._replace(slots, i)
                slots[i].item = item
                slots[i].conn.send(item)

        try:
            for i in range(min(self.workers, len(todo))):
                slots.append(self._start())
                give(i)
            while any(s.item is not None for s in slots):
                busy = [s for s in slots if s.item is not None]
                # a bounded wait: a Ctrl-C that another thread of this process took (OpenCV's,
                # BLAS's) is acted on within WAKE_S even while every worker hangs in a task
                ready = set(
                    wait([s.conn for s in busy] + [s.process.sentinel for s in busy], WAKE_S)
                )
                for i, s in enumerate(slots):
                    if s.item is None or not (s.conn in ready or s.process.sentinel in ready):
                        continue
                    item = s.item
                    try:
                        result: R | WorkerDied = s.conn.recv()
                    except (EOFError, OSError):  # the worker died holding this item
                        result = WorkerDied(self._replace(slots, i))
                    give(i)
                    yield item, result
        finally:
            self._shutdown(slots)

    def _replace(self, slots: list[_Slot[T]], i: int) -> int | None:
        """Reap the dead worker of slot ``i``, start a fresh one there; the dead one's exit code."""
        old = slots[i]
        old.process.join(STOP_GRACE_S)
        if old.process.is_alive():
            old.process.kill()
            old.process.join()
        old.conn.close()
        slots[i] = self._start()
        return old.process.exitcode

    @staticmethod
    def _shutdown(slots: list[_Slot[T]]) -> None:
        for s in slots:
            if s.process.is_alive():
                s.process.terminate()
        deadline = time.monotonic() + STOP_GRACE_S  # one grace for all, not one each
        for s in slots:
            s.process.join(max(0.0, deadline - time.monotonic()))
            if s.process.is_alive():
                s.process.kill()
                s.process.join()
            s.conn.close()


@dataclass(frozen=True)
class TaskLost:
    """Ray could not finish a task: the node or worker running it died, every retry too."""

    reason: str

    def __str__(self) -> str:
        return f"lost on the Ray cluster: {self.reason}"


def no_cpu_seconds() -> float:
    """:data:`NO_CPU_S`, or the seconds in ``$TOSD_TRACK_RAY_NO_CPU_S``."""
    raw = os.environ.get(NO_CPU_ENV)
    if raw is None:
        return NO_CPU_S
    try:
        value = float(raw)
    except ValueError:
        value = float("nan")
    if not 0 < value < float("inf"):
        raise ExecutorError(f"{NO_CPU_ENV}={raw!r}: expected a number of seconds > 0")
    return value


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return f"{type(exc).__name__}: {text.splitlines()[0] if text else ''}".rstrip(": ")


def ray_map(
    fn: Callable[[T], R], items: Sequence[T], no_cpu_s: float | None = None
) -> Generator[tuple[T, R | TaskLost], None, None]:
    """Run ``fn`` over ``items`` as Ray tasks of one CPU each (Ray initialised by the caller);
    yield ``(item, result)`` as each finishes, ``result`` a :class:`TaskLost` when Ray gave up
    on it. Raises :class:`~tosd_track.errors.ExecutorError` when the cluster has had no CPU
    for ``no_cpu_s`` seconds (default :func:`no_cpu_seconds`), or when the connection to it
    is lost. Leaving the iteration
    early cancels the tasks not finished."""
    import ray
    from ray.exceptions import RayError, RayTaskError

    no_cpu_s = no_cpu_seconds() if no_cpu_s is None else no_cpu_s
    remote = ray.remote(num_cpus=1, max_retries=RAY_RETRIES)(fn)
    pending = {remote.remote(item): item for item in items}
    no_cpu_since: float | None = None
    try:
        while pending:
            try:
                done, _ = ray.wait(list(pending), num_returns=1, timeout=RAY_POLL_S)
                cpus = float(ray.cluster_resources().get("CPU", 0)) if not done else 1.0
            except RayError as exc:
                raise ExecutorError(
                    f"lost the Ray cluster ({_first_line(exc)}): {len(pending)} of "
                    f"{len(items)} runs not done (finished ones are kept; run again to resume)"
                ) from None
            if not done:
                now = time.monotonic()
                no_cpu_since = None if cpus >= 1 else (no_cpu_since or now)
                if no_cpu_since is not None and now - no_cpu_since >= no_cpu_s:
                    raise ExecutorError(
                        f"the Ray cluster has had no CPU for {no_cpu_s:g} s (its nodes died or "
                        f"left): {len(pending)} of {len(items)} runs not done (finished ones "
                        "are kept; run again to resume)"
                    )
                continue
            no_cpu_since = None
            ref = done[0]
            item = pending.pop(ref)
            try:
                result: R | TaskLost = ray.get(ref)
            except RayTaskError:  # fn itself raised: not the cluster's doing
                raise
            except RayError as exc:  # the worker or node died, and every retry
                result = TaskLost(_first_line(exc))
            yield item, result
    finally:
        for ref in pending:
            with contextlib.suppress(Exception):
                ray.cancel(ref, force=True)
