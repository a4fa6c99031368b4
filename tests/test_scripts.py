"""The measurement scripts in scripts/ run (small settings; the figures go in the README)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _run(*args: str) -> str:
    out = subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_bench_scoring() -> None:
    out = _run(
        str(SCRIPTS / "bench_scoring.py"),
        "--sequences",
        "5",
        "--frames",
        "50",
        "--trackers",
        "2",
        "--repeats",
        "1",
    )
    assert "| 5 seq x 50 frames x 2 trackers |" in out


def test_bench_descriptors(otb_root: Path) -> None:
    out = _run(
        str(SCRIPTS / "bench_descriptors.py"),
        str(otb_root),
        *("--per-sequence", "2", "--warps", "1", "--sequences", "Crossing", "Car4", "David"),
    )
    assert "6 objects, 6 warped queries" in out
    # a figure the script computes (seeded warps): colour separates these three targets
    assert "| color (hand) | 0.852 ± 0.104 | 0.112 ± 0.096 | 0.740 | 1.000 |" in out


def test_bench_published(published: Path) -> None:
    out = _run(str(SCRIPTS / "bench_published.py"), str(published), "--repeats", "1")
    assert "AUC 0.5868, PR@20 0.7716" in out and "EAO 0.3355, A 0.5854, failures 63" in out


def test_bench_salient_points(otb_root: Path) -> None:
    out = _run(
        str(SCRIPTS / "bench_salient_points.py"),
        str(otb_root),
        "--per-sequence",
        "1",
        "--warps",
        "1",
        *("--detectors", "gftt", "harris", "--sequences", "crossing", "car4", "david"),
    )
    assert "3 objects, 1 warps each" in out
    assert "| gftt | 0.771 |" in out and "| harris | 0.854 |" in out  # repeatability


def test_bench_robustness(otb_root: Path) -> None:
    out = _run(
        str(SCRIPTS / "bench_robustness.py"),
        str(otb_root),
        "--trackers",
        "tosd:color",
        "--perturbations",
        "2",
        "--sequences",
        "Crossing",
        "--workers",
        "1",
    )
    assert "1 sequences; OPE and 2 perturbed starts (SRE)" in out and "| tosd:color |" in out
