"""Shared fixtures: the real benchmark data in ../shared (skipped when absent) and generators of
small sequences written in the OTB and VOT layouts."""

from __future__ import annotations

import contextlib
import functools
import http.server
import subprocess
import sys
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import settings

# Property tests draw the same examples on every run (the suite is deterministic, as CI must be).
settings.register_profile("deterministic", derandomize=True, deadline=None)
settings.load_profile("deterministic")

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "data"


#: the command, as a subprocess runs it
EXE = [sys.executable, "-m", "tosd_track.commands.cli"]


def run_cli(
    *args: str, cwd: Path | None = None, timeout: int = 300
) -> subprocess.CompletedProcess[str]:
    """``tosd-track ARGS`` in a subprocess; by default in a fresh empty folder, so that a
    command's default output folder (``out/...``) never lands in the checkout."""
    where = cwd if cwd is not None else Path(tempfile.mkdtemp(prefix="tosd-cli-"))
    return subprocess.run([*EXE, *args], capture_output=True, text=True, timeout=timeout, cwd=where)


def shared_path(*parts: str) -> Path:
    """A path under ../shared/data, or skip the test with the reason."""
    p = SHARED.joinpath(*parts)
    if not p.exists():
        pytest.skip(
            f"real benchmark data not available: {p} is absent (../shared is not beside the checkout)"
        )
    return p


@pytest.fixture
def otb_root() -> Path:
    return shared_path("otb")


@pytest.fixture
def vot_root() -> Path:
    return shared_path("vot")


@pytest.fixture
def published() -> Path:
    return shared_path("published")


#: the official VOT toolkit as the toolkit tests install it (its own environment: it declares
#: opencv-python, which would remove OpenCV's contrib trackers from ours)
VOT_TOOLKIT = ["vot-toolkit==0.7.4", "attributee==0.1.9"]


@pytest.fixture(scope="session")
def vot_toolkit(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A virtual environment with the VOT toolkit (skipped when it cannot be installed); its
    ``vot`` executable (``python`` beside it)."""
    env = tmp_path_factory.mktemp("votenv")
    subprocess.run([sys.executable, "-m", "venv", str(env)], check=True)
    pip = subprocess.run(
        [str(env / "bin/pip"), "install", "-q", *VOT_TOOLKIT], capture_output=True, text=True
    )
    if pip.returncode != 0:
        pytest.skip(
            f"cannot install {' '.join(VOT_TOOLKIT)}: {pip.stderr.strip().splitlines()[-1:]}"
        )
    return env / "bin/vot"


def write_images(
    folder: Path, numbers: range, digits: int = 4, size: tuple[int, int] = (32, 24)
) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    img = np.zeros((size[1], size[0], 3), np.uint8)
    for n in numbers:
        cv2.imwrite(str(folder / f"{n:0{digits}d}.jpg"), img)


def write_otb_sequence(
    root: Path,
    name: str,
    boxes: np.ndarray,
    first_image: int = 1,
    n_images: int | None = None,
    sep: str = ",",
    newline: str = "\n",
    final_newline: bool = True,
    digits: int = 4,
    gt_name: str = "groundtruth_rect.txt",
) -> Path:
    seq = root / name
    n_images = len(boxes) if n_images is None else n_images
    write_images(seq / "img", range(first_image, first_image + n_images), digits)
    text = newline.join(sep.join(f"{v:g}" for v in b) for b in boxes)
    (seq / gt_name).write_text(text + (newline if final_newline else ""), newline="")
    return seq


@contextlib.contextmanager
def http_server(folder: Path) -> Iterator[str]:
    """``http://127.0.0.1:PORT`` serving ``folder`` (loopback only), for the ``with`` block."""

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args: object) -> None:
            pass

    handler = functools.partial(Quiet, directory=str(folder))
    srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=srv.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{srv.server_address[1]}"
    finally:
        srv.shutdown()
        srv.server_close()
        thread.join()
