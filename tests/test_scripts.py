"""The measurement scripts in scripts/ run (small settings; the figures go in the README), and
each prints one figure it computes, pinned here (they are seeded and deterministic; timing
columns are never pinned)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _run(script: str, *args: str | Path) -> str:
    cmd = [sys.executable, str(SCRIPTS / script), *map(str, args)]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_bench_scoring() -> None:
    sizes = ("--sequences", 5, "--frames", 50, "--trackers", 2, "--repeats", 1)
    out = _run("bench_scoring.py", *sizes)
    assert "| 5 seq x 50 frames x 2 trackers | 500 |" in out  # frames scored
    # the score of the seeded random boxes (the times around it vary)
    assert "(mean SR of tracker 0: 0.4794;" in out


def test_bench_descriptors(otb_root: Path) -> None:
    seqs = ("--sequences", "Crossing", "Car4", "David")
    out = _run("bench_descriptors.py", otb_root, "--per-sequence", 2, "--warps", 1, *seqs)
    assert "6 objects, 6 warped queries" in out
    # a figure the script computes (seeded warps): colour separates these three targets
    assert "| color (hand) | 0.852 ± 0.104 | 0.112 ± 0.096 | 0.740 | 1.000 |" in out


def test_bench_published(published: Path) -> None:
    out = _run("bench_published.py", published, "--repeats", 1)
    assert "AUC 0.5868, PR@20 0.7716" in out and "EAO 0.3355, A 0.5854, failures 63" in out


def test_bench_salient_points(otb_root: Path) -> None:
    seqs = ("--sequences", "crossing", "car4", "david")
    dets = ("--detectors", "gftt", "harris")
    out = _run("bench_salient_points.py", otb_root, "--per-sequence", 1, "--warps", 1, *dets, *seqs)
    assert "3 objects, 1 warps each" in out
    assert "| gftt | 0.771 |" in out and "| harris | 0.854 |" in out  # repeatability


def test_bench_robustness(otb_root: Path) -> None:
    run = ("--trackers", "tosd:color", "--perturbations", 2, "--workers", 1)
    out = _run("bench_robustness.py", otb_root, *run, "--sequences", "Crossing")
    assert "1 sequences; OPE and 2 perturbed starts (SRE)" in out
    # OPE SR / PR@20, SRE means and range over the two perturbed starts
    assert "| tosd:color | 0.617 | 1.000 | 0.619 | 1.000 | 0.606-0.633 |" in out


def test_bench_tracking(otb_root: Path) -> None:
    out = _run(
        "bench_tracking.py",
        otb_root,
        "--trackers",
        "tosd:color",
        "cv:KCF",
        "--sequences",
        "Crossing",
    )
    # SR / PR@20 of each tracker (the FPS beside them vary)
    assert "| tosd:color | 0.617 | 1.000 |" in out and "| cv:KCF | 0.100 | 0.208 |" in out


def test_bench_vot(vot_root: Path) -> None:
    out = _run("bench_vot.py", vot_root, "--trackers", "cv:KCF")
    row = next(line for line in out.splitlines() if line.startswith("| cv:KCF |"))
    _, _, _, failures, robustness, _, per, _ = (cell.strip() for cell in row.split("|"))
    per_sequence = {p.split()[0]: p.split("/")[1] for p in per.split(", ")}
    # KCF (made by the registry) fails 20 times (4.20 per 100 frames); accuracy and EAO hang on
    # the box a polygon initialises (runner's InitRule), so they are not pinned here
    assert (failures, robustness) == ("20", "4.20")
    assert per_sequence == {"bag": "0", "ball1": "9", "book": "11"}


def test_train_descriptors(tmp_path: Path) -> None:
    weights = tmp_path / "w.pt"
    out = _run("train_descriptors.py", "--steps", 1, "--batch", 4, "--out", weights)
    assert out.startswith("166 objects; 113237 parameters;")
    # the losses of the first (seeded) batch
    assert "step    1  object-level 3.817  low-level 0.757 (hull 1-IoU 0.393, KL 0.704" in out
    assert weights.stat().st_size > 100_000


def test_bench_toolkit_scoring(published: Path) -> None:
    gt, results = published / "OTB100.json", published / "results/OTB100/SiamFC"
    out = _run("bench_toolkit_scoring.py", gt, results, "--repeats", 1)  # ours and got10k's
    assert "100 sequences, 59,035 frames, one tracker" in out
    # AUC and P@20 of SiamFC as tosd-track and got10k give them (SOURCES.md: 0.586764, 0.771631)
    assert " 0.586764 | 0.771631 |" in out.split("| tosd-track |")[1].splitlines()[0]
    assert " 0.586764 | 0.771631 |" in out.split("| got10k (ExperimentOTB) |")[1].splitlines()[0]


def test_bench_stack_scoring(vot_root: Path) -> None:
    out = _run("bench_stack_scoring.py", vot_root, "--trackers", 1, "--repeats", 1, "--no-toolkit")
    assert "| vot2020/shortterm | 1 | 3 | 476 |" in out and "| vot2018 | 1 | 3 | 476 |" in out
    # figures of the seeded synthetic tracker T0 (the times beside them vary)
    assert "vot2020/shortterm: tracker T0 baseline EAO 0.1384, A 0.8608" in out
    assert "vot2020/longterm: tracker T0 F 0.7795" in out
    assert "vot2018: tracker T0 EAO 0.3338, A 0.8564" in out


def _burners_running(of: int) -> list[int]:
    """The CPU burners that the run_busy.py of pid ``of`` started, still running."""
    mark = f"tosd-track-burner:{of}".encode()
    return [
        int(p.parent.name)
        for p in Path("/proc").glob("[0-9]*/cmdline")
        if mark in _read(p).split(b"\0")
    ]


def _read(p: Path) -> bytes:
    try:
        return p.read_bytes()
    except OSError:
        return b""


def test_run_busy(tmp_path: Path) -> None:
    """The table of a passing and a failing test under one burner; exit 1 for the failure;
    no burner left behind."""
    (tmp_path / "test_two.py").write_text(
        "def test_passes():\n    assert True\n\n\ndef test_fails():\n    assert 1 == 2, 'one is not two'\n"
    )
    cmd = [sys.executable, str(SCRIPTS / "run_busy.py"), "--busy", "1", "--", str(tmp_path)]
    out = _popen(cmd)
    assert out.returncode == 1, out.stderr
    rows = [line for line in out.stdout.splitlines() if line.startswith("| ")]
    assert rows[0] == "| test | 1 busy |"
    # a test's id is relative to pytest's rootdir, which depends on where the checkout and
    # the temporary folder lie (a checkout under /tmp makes it /tmp): its file name and test
    cells = {r.split(" | ")[0][2:].rsplit("/", 1)[-1]: r.split(" | ")[1] for r in rows[1:]}
    assert cells.keys() == {"test_two.py::test_fails", "test_two.py::test_passes"}, rows
    assert cells["test_two.py::test_passes"].startswith("PASS ")
    assert cells["test_two.py::test_fails"].startswith("FAILED ")
    assert re.search(
        r"FAILED (\S*/)?test_two\.py::test_fails \(1 busy\): AssertionError: one is not two",
        out.stdout,
    ), out.stdout
    assert _burners_running(out.pid) == []


def test_bench_stop_time() -> None:
    args = ("--repeats", 1, "--workers", 1, "--busy", 0, "--signals", "SIGINT")
    out = _run("bench_stop_time.py", *args)
    row = next(line for line in out.splitlines() if line.startswith("| SIGINT |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    # signal, workers, burners, median, worst, exit status, within 2 s (times not pinned)
    assert cells[:3] == ["SIGINT", "1", "0"] and cells[5] == "130"
    assert float(cells[3]) == float(cells[4]) > 0 and cells[6] in ("yes", "NO")


def test_run_busy_with_no_test_fails_loudly(tmp_path: Path) -> None:
    cmd = [
        sys.executable,
        str(SCRIPTS / "run_busy.py"),
        "--busy",
        "1",
        "--",
        str(tmp_path / "x.py"),
    ]
    out = _popen(cmd)
    assert out.returncode == 1
    assert out.stderr.strip().splitlines()[-1].startswith("run_busy: pytest exit 4 with 1 busy")
    assert _burners_running(out.pid) == []


class _Ended(subprocess.CompletedProcess[str]):
    pid: int


def _popen(cmd: list[str]) -> _Ended:
    """Run ``cmd`` to its end; its exit status, output and pid."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    stdout, stderr = proc.communicate(timeout=600)
    out = _Ended(cmd, proc.returncode, stdout, stderr)
    out.pid = proc.pid
    return out
