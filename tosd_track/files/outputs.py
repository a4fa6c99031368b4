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

Three more keep what the user owns (issue 28):

* an output never replaces an input (:func:`refuse_inputs` compares the files' device and inode,
  so a hard link or a symbolic link to the input is caught too), ``--force`` or not;
* the folder's manifest ``<out>/.tosd-track.json`` (:class:`OutputManifest`) lists every file
  tosd-track wrote there, with its size and modification time: a file at an output path that is
  not listed, or that changed since (the user edited or replaced it), is the user's and is
  refused unless ``force``; ``force`` replaces only the outputs the run names, nothing else;
  a run's own earlier outputs that it no longer writes (the MP4 of a run now made with
  ``--no-video``) are removed when the new ones are renamed into place;
* hidden partial files ``.<name>.partial-<pid><suffix>`` of runs that died (the pid is no
  longer alive) are removed by the next run that takes the folder's lock.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

from ..errors import OutputError

__all__ = [
    "LOCK_NAME",
    "MANIFEST_NAME",
    "OutputManifest",
    "StagedFiles",
    "Written",
    "output_folder",
    "refuse_inputs",
    "remove_dead_partials",
]

LOCK_NAME = ".tosd-track.lock"
MANIFEST_NAME = ".tosd-track.json"
_MANIFEST_SCHEMA = "tosd-track-outputs"
#: a staged file: ``.<stem>.partial-<pid><suffix>`` (StagedFiles) or ``.<name>.partial-<pid>``
_PARTIAL = re.compile(r"^\..+\.partial-(\d+)(\.[A-Za-z0-9]+)?$")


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
        remove_dead_partials(path)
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

    With a ``manifest``, the final files are recorded in it as ``run``'s, and ``run``'s earlier
    outputs that are not staged again (:meth:`OutputManifest.stale`) are removed, once the new
    ones are in place.
    """

    def __init__(self, manifest: OutputManifest | None = None, run: str = "") -> None:
        self._staged: list[tuple[Path, Path]] = []
        self._manifest, self._run = manifest, run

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
                if self._manifest is not None:
                    self._commit(self._manifest)
                return
        for tmp, _ in self._staged:
            tmp.unlink(missing_ok=True)
        if kind is None:
            raise OutputError(f"{missing[0]}: an output was not written")

    def _commit(self, manifest: OutputManifest) -> None:
        finals = [final for _, final in self._staged]
        for old in manifest.stale(self._run, finals):
            old.unlink(missing_ok=True)
        for final in finals:
            manifest.record(final, self._run)
        manifest.save()


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    except OSError:  # pragma: no cover - e.g. a pid out of range
        return False
    return True


def remove_dead_partials(folder: str | Path) -> list[Path]:
    """Remove the partial files (``.<name>.partial-<pid>...``) that runs which are no longer alive
    left in ``folder`` (``kill -9``, a power cut); returns them. Call it holding the lock."""
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for e in entries:
        m = _PARTIAL.match(e.name)
        if m is None or not e.is_file(follow_symlinks=False) or _pid_alive(int(m.group(1))):
            continue
        with contextlib.suppress(OSError):
            os.unlink(e.path)
            removed.append(Path(e.path))
    return removed


def refuse_inputs(outputs: Iterable[Path], inputs: Iterable[Path]) -> None:
    """Raise :class:`OutputError` if an existing output is one of ``inputs`` (the same device
    and inode: the same path, a hard link, or a symbolic link to it). ``inputs`` is read only
    if some output exists."""
    existing: dict[tuple[int, int], Path] = {}
    for out in outputs:
        with contextlib.suppress(OSError):
            st = os.stat(out)
            existing[(st.st_dev, st.st_ino)] = out
    if not existing:
        return
    for inp in inputs:
        try:
            st = os.stat(inp)
        except OSError:
            continue
        hit = existing.get((st.st_dev, st.st_ino))
        if hit is not None:
            raise OutputError(
                f"{hit}: is the input {inp}; an output never replaces an input "
                "(choose another --out)"
            )


@dataclass(frozen=True)
class Written:
    """One file tosd-track wrote: its size (bytes), modification time (ns) and the run (the
    outputs' name, e.g. the video's stem) that wrote it."""

    size: int
    mtime_ns: int
    run: str


class OutputManifest:
    """The files tosd-track wrote into ``folder`` (``<folder>/.tosd-track.json``).

    A file is *ours* when it is listed and its size and modification time are still the
    recorded ones; anything else at an output path is the user's. An unreadable or malformed
    manifest lists nothing (every existing output is then the user's: refused without force).
    """

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.path = self.folder / MANIFEST_NAME
        self.files: dict[str, Written] = {}
        try:
            data = json.loads(self.path.read_text(encoding="utf-8"))
            files = data["files"] if data.get("schema") == _MANIFEST_SCHEMA else {}
            for name, e in files.items():
                if "/" in name or name in ("", ".", ".."):
                    continue
                written = Written(int(e["size"]), int(e["mtime_ns"]), str(e["run"]))
                self.files[str(name)] = written
        except (OSError, ValueError, TypeError, KeyError, AttributeError):
            self.files = {}

    def ours(self, path: Path) -> bool:
        """Whether ``path`` (in the folder) is a file we wrote and nobody changed since."""
        e = self.files.get(path.name)
        try:
            st = os.stat(path, follow_symlinks=False)
        except OSError:
            return False
        return e is not None and (st.st_size, st.st_mtime_ns) == (e.size, e.mtime_ns)

    def refuse_foreign(self, outputs: Iterable[Path], force: bool) -> None:
        """Raise :class:`OutputError` naming the first existing output that is not ours
        (unless ``force``)."""
        foreign = [p for p in outputs if os.path.lexists(p) and not self.ours(p)]
        if foreign and not force:
            more = f" (and {len(foreign) - 1} more)" if len(foreign) > 1 else ""
            raise OutputError(
                f"{foreign[0]}{more}: exists and tosd-track did not write it, or it changed "
                f"since (see {self.path}); pass --force to replace it"
            )

    def stale(self, run: str, keep: Iterable[Path]) -> list[Path]:
        """Our own unchanged files of ``run`` other than ``keep``: an earlier run's outputs that
        this one does not write again."""
        names = {p.name for p in keep}
        return [
            self.folder / n
            for n, e in sorted(self.files.items())
            if e.run == run and n not in names and self.ours(self.folder / n)
        ]

    def record(self, path: Path, run: str) -> None:
        st = os.stat(path, follow_symlinks=False)
        self.files[path.name] = Written(st.st_size, st.st_mtime_ns, run)

    def save(self) -> None:
        """Write the manifest (atomically), leaving out the files that are gone."""
        self.files = {n: e for n, e in self.files.items() if (self.folder / n).exists()}
        files = {
            n: {"size": e.size, "mtime_ns": e.mtime_ns, "run": e.run} for n, e in self.files.items()
        }
        data = {"schema": _MANIFEST_SCHEMA, "version": 1, "files": files}
        tmp = self.path.with_name(f"{MANIFEST_NAME}.partial-{os.getpid()}")
        try:
            tmp.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n", encoding="utf-8")
            os.replace(tmp, self.path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
