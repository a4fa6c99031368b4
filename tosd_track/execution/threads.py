"""Thread settings for one-core workers, set and restored by a context manager."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator

__all__ = ["THREAD_VARIABLES", "single_thread"]

#: environment variables read by OpenMP, MKL and OpenBLAS when they start
THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")


@contextlib.contextmanager
def single_thread() -> Iterator[None]:
    """One thread for OpenCV and torch inside the block (``workers`` processes, ``workers``
    cores); the previous settings come back after it.

    torch is only configured if something already imported it (our tracker does not need it;
    importing it would cost a second per worker); the environment covers later imports.
    """
    import cv2

    saved_env = {v: os.environ.get(v) for v in THREAD_VARIABLES}
    saved_cv = cv2.getNumThreads()
    torch = sys.modules.get("torch")
    saved_torch = torch.get_num_threads() if torch is not None else None
    for v in THREAD_VARIABLES:
        os.environ[v] = "1"
    cv2.setNumThreads(1)
    if torch is not None:
        torch.set_num_threads(1)
    try:
        yield
    finally:
        for v, old in saved_env.items():
            if old is None:
                os.environ.pop(v, None)
            else:
                os.environ[v] = old
        cv2.setNumThreads(saved_cv)
        torch = sys.modules.get("torch")
        if torch is not None:
            # torch imported inside the block started with one thread: give it the default back
            torch.set_num_threads(saved_torch or os.cpu_count() or 1)
