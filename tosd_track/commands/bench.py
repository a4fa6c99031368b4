"""``tosd-track bench``: run trackers over a dataset on every experiment of a stack, then report.

Every benchmark is a stack (:mod:`tosd_track.evaluation.experiments`): ``bench otb`` (and the other
one-pass kinds) the ``onepass`` stack, ``bench vot`` ``vot2018/shortterm`` (VOT2018's supervised
``baseline``), ``bench vot --stack NAME`` a VOT2020+ one. Each (tracker, experiment, sequence,
repetition) is one task (:mod:`tosd_track.execution.executors`). Results are written atomically in each
experiment's layout under ``<out>/results/<tracker>/`` (one-pass: ``<Seq>.txt`` and
``times/<Seq>_time.txt``; supervised: ``baseline/<seq>/<seq>_001.txt`` and ``_time.value``;
VOT2020+: ``<experiment>/<seq>/...``), so a finished run is never lost: an interrupted bench
(Ctrl-C, SIGTERM) resumes where it stopped and skips what exists unless ``force``. The stack's
experiments are then scored into one report (:func:`tosd_track.commands.score.score_stack`).
"""

from __future__ import annotations

import dataclasses
import os
import signal
import sys
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..datasets import select_sequences
from ..errors import ConfigError
from ..evaluation.experiments import DEFAULT_STACK, Stack
from ..evaluation.protocols import EvalProtocol, Kind
from ..evaluation.runner import INIT_RULES
from ..execution.executors import (
    Executor,
    LocalExecutor,
    RayExecutor,
    Task,
    TaskResult,
    task_name,
    tracker_folder,
)
from ..execution.progress import FRAMES, Progress
from ..files.outputs import output_folder
from ..metrics.speed import frames_per_second
from ..registry import validate_tracker_name
from ..tracker.config import tomllib
from .score import check_out_folder, default_out, score_stack, stack_of

__all__ = [
    "DEFAULT_STACK",
    "BenchConfig",
    "Executor",
    "LocalExecutor",
    "RayExecutor",
    "Task",
    "TaskResult",
    "run_benchmark",
    "tracker_folder",
]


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
        repetitions: VOT2018 runs per sequence (None: 1, for deterministic trackers).
        skip: VOT2018 frames between a failure and the re-initialisation (None: 5).
        convention: scoring convention: VOT2018's ``"vot"`` (its default) or ``"pysot"``; a
            one-pass one's (``"got10k"``, its default, ``"pysot"``...).
        interval: VOT2018 EAO interval (None: ``(100, 356)``).
        compare: folder of published results (pysot layout) added to the report as extra rows,
            every row then restricted to the sequences all rows have.
        init: VOT2018: how a polygon becomes the initial box, ``"vot"`` (its bounding
            rectangle, as the official VOT toolkit initialises a rectangle tracker; the default)
            or ``"pysot"`` (pysot's area-preserving box); see :data:`~tosd_track.evaluation.runner.InitRule`.
        stack: VOT: the stack whose experiments run (None: ``"vot2018/shortterm"``, the
            supervised baseline above; or one of :data:`~tosd_track.evaluation.experiments.STACKS`:
            ``vot2020/shortterm``, ``vot2022/longterm``...).
        models: the folder of the learned OpenCV peers' model files (None: ``$TOSD_TRACK_MODELS``,
            then the user config file; :mod:`tosd_track.peers.learned`); checked before any run.

    An option the stack's experiments do not take (``--init`` on ``vot2020/shortterm``,
    ``--convention vot`` on a one-pass kind...) is a :class:`ConfigError`, never ignored.
    """

    kind: Kind
    data: Path
    trackers: tuple[str, ...]
    out: Path
    gt: Path | None = None
    sequences: tuple[str, ...] | None = None
    workers: int = field(default_factory=lambda: os.cpu_count() or 1)
    force: bool = False
    repetitions: int | None = None
    skip: int | None = None
    convention: str | None = None
    interval: tuple[int, int] | None = None
    compare: Path | None = None
    init: str | None = None
    stack: str | None = None
    models: Path | None = None

    def __post_init__(self) -> None:
        if not self.trackers:
            raise ConfigError("no trackers to run")
        folders: dict[str, str] = {}  # results folder -> the tracker that writes it
        for t in self.trackers:
            validate_tracker_name(t, self.models)
            other = folders.setdefault(tracker_folder(t), t)
            if other == t and self.trackers.count(t) > 1:
                raise ConfigError(f"trackers: {t!r} is given twice; give each tracker once")
            if other != t:
                raise ConfigError(
                    f"trackers: {other!r} and {t!r} would write into one results folder "
                    f"{tracker_folder(t)!r}; give each tracker once"
                )
        for key in ("workers", "repetitions", "skip"):
            v = getattr(self, key)
            if v is not None and v < 1:
                raise ConfigError(f"{key} must be >= 1, got {v!r}")
        if self.init is not None and self.init not in INIT_RULES:
            raise ConfigError(f"init must be 'vot' or 'pysot', got {self.init!r}")
        if self.interval is not None and (
            len(self.interval) != 2 or not 0 <= self.interval[0] < self.interval[1]
        ):
            raise ConfigError(
                f"interval must be [low, high] with 0 <= low < high, got {list(self.interval)}"
            )
        stack = self.stack_run  # a known kind and stack, the options it takes
        if self.compare is not None and (
            len(stack.experiments) > 1 or not isinstance(stack.experiments[0], EvalProtocol)
        ):
            raise ConfigError("--compare takes one-pass or VOT2018 results, not a stack's")

    @property
    def stack_run(self) -> Stack:
        """The stack this benchmark runs, with its options."""
        return stack_of(
            self.kind,
            self.stack,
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
        output folder ``out/bench-<kind>`` (``out/bench-<stack>`` for a named stack).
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
        from ..tracker.config import check_types  # exact types: `force = "no"` must not mean True

        data = check_types(cls, data, str(p))
        missing = [k for k in ("kind", "data") if k not in data]
        if missing:
            raise ConfigError(f"{p}: missing {', '.join(missing)} (in the file or as flags)")
        data.setdefault("trackers", ("tosd:fusion", "cv:CSRT"))
        data.setdefault("out", default_out("bench", data["kind"], data.get("stack")))
        if not Path(data["data"]).is_dir() and data.get("gt") is None:
            raise ConfigError(f"{data['data']}: dataset folder not found")
        try:
            return cls(**data)
        except ConfigError as exc:
            if path is None or str(exc).startswith(str(p)):
                raise
            raise ConfigError(f"{p}: {exc}") from None


def _sigterm_as_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _to_stderr(line: str) -> None:
    print(line, file=sys.stderr)


class _LiveCount:
    """Moves ``bar`` to the frames tracked so far (:data:`~tosd_track.execution.progress.FRAMES`) every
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
    """Run every experiment of the benchmark's stack for every tracker and sequence, then score
    them into ``<out>/report.json`` (and ``report.md``, plots, ``report.html``); return the
    report. An output folder holding another stack's or another dataset's results is refused
    before anything is written."""
    say = log or _to_stderr
    stack = cfg.stack_run
    sequences = select_sequences(stack.load(cfg.data, cfg.gt), cfg.sequences)
    for exp in stack.experiments:  # refused before anything runs
        for seq in sequences:
            exp.check(seq)
    name = cfg.gt.stem if cfg.gt else Path(cfg.data).name
    check_out_folder(cfg.out, stack, name)
    models = None if cfg.models is None else str(Path(cfg.models).expanduser().absolute())
    paths = (os.getcwd(),)  # where a py: tracker's module is found, in every worker and node
    with output_folder(cfg.out):
        tasks = [
            Task(
                t, exp.prepare(s, cfg.out / "cache"), exp, cfg.out, r, exp.task_label, models, paths
            )
            for t in cfg.trackers
            for exp in stack.experiments
            for s in sequences
            for r in range(1, exp.repetitions + 1)
        ]
        failed = _run_locked(cfg, tasks, executor, say)
        return score_stack(
            stack,
            cfg.out / "results",
            cfg.data,
            trackers={tracker_folder(t): t for t in cfg.trackers},
            failed=failed,
            loaded=sequences,  # read once, above
            allow_empty=True,
            gt=cfg.gt,
            compare=cfg.compare,
            locked_out=cfg.out,  # this run holds the folder
        )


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
    lengths = {task_name(t): len(t.sequence) for t in todo}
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
