"""Waiting on a subprocess in a way that holds on a loaded machine: every wait has a deadline that
fails loudly (naming what was waited for, with the process's stderr), and an interrupt is sent
only while the run is provably under way (the process is paused, checked, signalled, resumed).

Time bounds here are generous on purpose: the real stop time is measured, idle and with both
cores busy, by ``scripts/bench_stop_time.py`` (its table is where the 2 s target is checked).
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Callable

import pytest

#: seconds a test waits for a run to reach the point it interrupts (a cold start of the CLI
#: and its workers takes seconds on an idle machine, many more beside two busy processes)
START_S = 240.0
#: seconds an interrupted bench may take to stop every worker, in a test (the target is 2 s,
#: measured by scripts/bench_stop_time.py; a loaded 2-core machine took up to 2.72 s)
STOP_BOUND_S = 10.0


def _stderr_tail(proc: subprocess.Popen[str]) -> str:
    """The last lines of the process's stderr, once it has ended (killed here if it has not)."""
    if proc.poll() is None:
        _kill(proc)
    try:
        _, err = proc.communicate(timeout=30)
    except (subprocess.TimeoutExpired, ValueError):
        return "(stderr not read)"
    lines = (err or "").strip().splitlines()
    return " | ".join(lines[-5:]) or "(empty stderr)"


def _kill(proc: subprocess.Popen[str]) -> None:
    """SIGKILL the process and, where it leads its own process group, the group."""
    try:
        if os.getpgid(proc.pid) == proc.pid:
            os.killpg(proc.pid, signal.SIGKILL)
        else:
            proc.kill()
    except ProcessLookupError:
        pass


def _state(pid: int) -> str:
    """The process's state letter in /proc (``X`` when it is gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0]
    except OSError:
        return "X"


def wait_for(
    cond: Callable[[], bool],
    what: str,
    timeout: float = START_S,
    proc: subprocess.Popen[str] | None = None,
) -> None:
    """Poll ``cond`` until it holds; ``pytest.fail`` naming ``what`` when ``timeout`` seconds
    pass or ``proc`` ends first (the process is killed, its stderr quoted)."""
    deadline = time.monotonic() + timeout
    while not cond():
        if proc is not None and proc.poll() is not None:
            pytest.fail(
                f"the process ended (exit {proc.returncode}) before {what}: {_stderr_tail(proc)}"
            )
        if time.monotonic() > deadline:
            tail = f": {_stderr_tail(proc)}" if proc is not None else ""
            pytest.fail(f"timed out after {timeout:.0f} s waiting for {what}{tail}")
        time.sleep(0.02)


def interrupt_mid_run(
    proc: subprocess.Popen[str],
    sig: signal.Signals,
    under_way: Callable[[], bool],
    what: str,
    group: bool = False,
    signal_group: bool = False,
) -> float:
    """Pause ``proc`` (its whole process group with ``group``), check with ``under_way`` that
    the run has neither ended nor finished its work, send ``sig`` (to the group with
    ``signal_group``, as a terminal's Ctrl-C; else to ``proc`` alone, as ``kill``) and resume
    it: the signal lands mid-run however loaded the machine is. ``pytest.fail`` naming
    ``what`` when the run is no longer under way. The :func:`time.monotonic` at which the
    process resumed (and so received ``sig``)."""

    def send(s: int, to_group: bool = group) -> None:
        (os.killpg if to_group else os.kill)(proc.pid, s)

    send(signal.SIGSTOP)
    try:
        # kill() returns before the process has stopped: wait until it has (state T)
        wait_for(lambda: _state(proc.pid) in "TtZX", "the paused process to stop", 60, proc)
        if proc.poll() is not None or not under_way():
            pytest.fail(
                f"the run was no longer under way when paused ({what}); "
                f"exit {proc.poll()}: {_stderr_tail(proc)}"
            )
        send(sig, signal_group)
    finally:
        t0 = time.monotonic()
        if proc.poll() is None:
            send(signal.SIGCONT)
    return t0
