"""Run the safety tests (interrupts, dead workers, time bounds) with CPU-burning processes beside
them, as a loaded machine would, and print a pass/fail table per number of busy processes.

    python scripts/run_busy.py                      # the safety tests, with 1 and 2 busy processes
    python scripts/run_busy.py --busy 0 1 2 --repeat 2
    python scripts/run_busy.py --busy 2 -- tests/test_safety.py -k interrupt

Each burner is a Python process spinning on one core (``while True: pass``), started before
pytest and stopped (by its pid) when pytest ends, whatever happens. Exit status 1 when any test
failed or errored under any load, 0 otherwise. Not a step of .ci/run, which runs exactly the
README's two commands: run it by hand (or in a CI of your own) before a release.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: the argument that names a burner process, and the run_busy that started it (its pid)
BURNER = f"tosd-track-burner:{os.getpid()}"

#: the tests with a time bound or a race against a running process (interrupts, a killed
#: parent or worker, a lock held by another run, a timed-out client, reading time bounds)
SAFETY_TESTS = (
    "tests/test_safety.py",
    "tests/test_commands.py::test_bench_sigterm_keeps_finished_sequences",
    "tests/test_commands.py::test_ctrl_c_exit_code",
    "tests/test_video_io.py::test_ctrl_c_keeps_the_frames_tracked_from_a_file",
    "tests/test_video_io.py::test_ctrl_c_ends_a_live_stream_with_complete_outputs",
    "tests/test_integrations_safety.py::test_trax_client_that_keeps_stdin_open_is_timed_out",
    "tests/test_runner.py::test_supervised_protocol",
    "tests/test_fuzz.py::test_one_megabyte_in_linear_time",
)


@dataclass(frozen=True)
class Outcome:
    """One test's result under one load: ``passed``, ``failed``, ``error`` or ``skipped``;
    its duration in seconds; the first line of the failure message (empty when it passed)."""

    status: str
    seconds: float
    message: str = ""


@contextmanager
def burners(n: int) -> Iterator[list[int]]:
    """``n`` processes each keeping one core busy while the block runs; their pids."""
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", "while True: pass", BURNER], stdin=subprocess.DEVNULL
        )
        for _ in range(n)
    ]
    try:
        yield [p.pid for p in procs]
    finally:
        for p in procs:
            p.kill()
        for p in procs:
            p.wait()


def read_junit(path: Path) -> dict[str, Outcome]:
    """Test id (``file::name``) -> outcome, from pytest's ``--junitxml`` report."""
    out: dict[str, Outcome] = {}
    for case in ET.parse(path).getroot().iter("testcase"):
        module = case.get("classname", "").replace(".", "/") + ".py"
        name = f"{module}::{case.get('name')}"
        seconds = float(case.get("time", "0"))
        status, message = "passed", ""
        for tag in ("failure", "error", "skipped"):
            node = case.find(tag)
            if node is not None:
                status = {"failure": "failed"}.get(tag, tag)
                lines = (node.get("message") or "").strip().splitlines()
                message = lines[0][:160] if lines else ""
                break
        out[name] = Outcome(status, seconds, message)
    return out


def run_tests(tests: Sequence[str], busy: int) -> dict[str, Outcome]:
    """Run ``tests`` in pytest with ``busy`` burners beside it; the outcome of each test."""
    with tempfile.TemporaryDirectory() as tmp:
        junit = Path(tmp) / "junit.xml"
        cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"]
        with burners(busy):
            rc = subprocess.run([*cmd, f"--junitxml={junit}", *tests], cwd=REPO).returncode
        if rc not in (0, 1) or not junit.is_file():  # 0: all passed, 1: some failed
            raise SystemExit(
                f"run_busy: pytest exit {rc} with {busy} busy processes (no test run? a bad name?)"
            )
        return read_junit(junit)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--busy", type=int, nargs="+", default=[1, 2], help="burner counts")
    ap.add_argument("--repeat", type=int, default=1, help="runs per burner count")
    ap.add_argument("tests", nargs="*", help="pytest arguments (default: the safety tests)")
    args = ap.parse_args(argv)
    if any(b < 0 for b in args.busy) or args.repeat < 1:
        ap.error("--busy takes counts >= 0 and --repeat a count >= 1")
    tests = args.tests or list(SAFETY_TESTS)
    columns: list[tuple[str, dict[str, Outcome]]] = []
    for busy in args.busy:
        for r in range(1, args.repeat + 1):
            t0 = time.monotonic()
            results = run_tests(tests, busy)
            label = f"{busy} busy" + (f" #{r}" if args.repeat > 1 else "")
            print(f"{label}: {len(results)} tests in {time.monotonic() - t0:.0f} s", flush=True)
            columns.append((label, results))
    names = sorted({n for _, res in columns for n in res})
    print()
    print("| test | " + " | ".join(label for label, _ in columns) + " |")
    print("|---|" + "---|" * len(columns))
    failures = []
    for n in names:
        cells = []
        for label, res in columns:
            o = res.get(n)
            if o is None:
                cells.append("-")
                continue
            cells.append(
                f"{'PASS' if o.status == 'passed' else o.status.upper()} {o.seconds:.1f} s"
            )
            if o.status in ("failed", "error"):
                failures.append(f"{n} ({label}): {o.message}")
        print(f"| {n} | " + " | ".join(cells) + " |")
    for f in failures:
        print(f"FAILED {f}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
