"""Output folders that a run owns, and files that appear only when complete.

Two rules keep a user's files safe:

* a run holds an exclusive lock on its output folder (``<out>/.tosd-track.lock``, an OS file
  lock, released even if the process is killed), so that two runs into one folder cannot
  interleave their files; a second run fails at once with the first one's pid;
* outputs are written under temporary names in their final folder and renamed over the old
  ones only once all of them are complete (:class:`StagedFiles`): an error or an interrupt
  half-way leaves the previous outputs as they were.

A folder the run created is removed again if the run fails before writing anything into it,
so that a command that refuses to start leaves nothing behind.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from types import TracebackType

from .errors import OutputError

__all__ = ["LOCK_NAME", "StagedFiles", "output_folder"]

LOCK_NAME = ".tosd-track.lock"


def _lock_file(f: int) -> bool:
    """Try to take an exclusive, non-blocking lock on the open file ``f``."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        import msvcrt

        try:
            msvcrt.locking(f, msvcrt.LK_NBLCK, 1)  # type: ignore[attr-defined]
        except OSError:
            return False
        return True
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


def _make_folder(path: Path) -> bool:
    """Make ``path`` (and its parents); True if this call created it."""
    if path.exists() and not path.is_dir():
        raise OutputError(f"{path}: output folder is a file")
    created = not path.exists()
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(
            f"{path}: cannot make the output folder ({exc.strerror or exc})"
        ) from None
    return created


@contextlib.contextmanager
def output_folder(path: str | Path) -> Iterator[Path]:
    """Make ``path`` if needed and hold its lock while the ``with`` block runs.

    Raises :class:`OutputError` (before anything is written) when the folder is a file, cannot
    be made or written, or another run holds it. If the folder was made here and the block
    fails with the folder still empty, it is removed.
    """
    path = Path(path)
    created = _make_folder(path)
    lock = path / LOCK_NAME
    try:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        if created:
            _remove_if_empty(path, lock)
        raise OutputError(
            f"{path}: output folder is not writable ({exc.strerror or exc})"
        ) from None
    try:
        if not _lock_file(fd):
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "?"
            raise OutputError(f"{path}: another tosd-track run (pid {holder}) is writing here")
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        try:
            yield path
        except BaseException:
            if created:
                _remove_if_empty(path, lock)
            raise
    finally:
        os.close(fd)  # releases the lock


def _remove_if_empty(folder: Path, lock: Path) -> None:
    with contextlib.suppress(OSError):
        if all(p == lock for p in folder.iterdir()):
            lock.unlink(missing_ok=True)
            folder.rmdir()


class StagedFiles:
    """Files written under temporary names beside their final ones, renamed when all are done.

    ``with StagedFiles() as staged: tmp = staged.path(final)`` gives a temporary path in the
    final file's folder with the same suffix (video writers choose the container by it). On a
    clean exit every temporary file replaces its final one (``os.replace``, atomic per file);
    on an error or an interrupt the temporary files are deleted and the old files stay.
    """

    def __init__(self) -> None:
        self._staged: list[tuple[Path, Path]] = []

    def path(self, final: str | Path) -> Path:
        final = Path(final)
        tmp = final.with_name(f".{final.stem}.partial-{os.getpid()}{final.suffix}")
        self._staged.append((tmp, final))
        return tmp

    def __enter__(self) -> StagedFiles:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if kind is None:
            missing = [t for t, _ in self._staged if not t.exists()]
            if not missing:
                for tmp, final in self._staged:
                    os.replace(tmp, final)
                return
        for tmp, _ in self._staged:
            tmp.unlink(missing_ok=True)
        if kind is None:
            raise OutputError(f"{missing[0]}: an output was not written")
