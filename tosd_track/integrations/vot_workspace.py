"""A ready workspace for the official VOT toolkit (vot-toolkit 0.7.4) over local sequences.

``write_workspace(data_dir, workspace)`` writes ``config.yaml``, a local stack ``stack.yaml``
with the VOT2018-style ``baseline`` (supervised) experiment (or, with ``stack=``, the name of
one of the toolkit's own stacks such as ``vot2020/shortterm`` in ``config.yaml``), ``trackers.ini`` naming our tracker
(TraX over ``python -m tosd_track.integrations.trax`` with this interpreter), and
``sequences/`` with ``list.txt`` and, per sequence, its ``sequence`` metadata file,
``groundtruth.txt``, tags, ``*.value`` files (``anchor.value``) and frames (``color/%08d.jpg`` links to the originals). With that,
``vot evaluate`` and ``vot analysis`` need no download.

The workspace also holds ``.tosd-track-workspace``, the list of every file and folder this
function made, with each file's SHA-256. ``force`` removes only those (never the toolkit's
``results/`` or a user's files) and refuses a non-empty folder without that list; a listed file
that was edited since (a ``trackers.ini`` the user changed) is kept: the run says so and stops
before it changes anything. The workspace is built in a hidden temporary
folder and moved into place at the end, ``config.yaml`` last, so a failure midway leaves nothing
the toolkit would take for a finished workspace.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

from ..datasets import load_vot
from ..datasets.sequence import Sequence
from ..errors import ConfigError, DatasetError
from ..evaluation.experiments import DEFAULT_STACK, VOT_STACKS
from ..tracker.config import load_config

__all__ = ["DEFAULT_STACK", "MARKER", "STACK", "STACKS", "write_workspace"]

MARKER = ".tosd-track-workspace"
_HEADER = "# tosd-track vot-workspace made these entries; --force removes only them"
_LAST = "config.yaml"  # the toolkit needs it to open a workspace: written last, removed first

STACK = """\
title: tosd-track local baseline (VOT2018 protocol)
experiments:
  baseline:
    type: supervised
    repetitions: {repetitions}
    skip_initialize: 5
    analyses:
      - type: supervised_average_ar
        sensitivity: 30
      - type: supervised_eao_score
        low: 100
        high: 356
      - type: supervised_eao_curve
"""

#: the toolkit's own stack names a workspace can name (those our scorer knows): the default is
#: written as the local ``stack.yaml`` above (its ``repetitions`` can be set); the others are
#: named in ``config.yaml`` as the toolkit's ``vot/stack/<name>.yaml``
STACKS: tuple[str, ...] = VOT_STACKS

# a manifest: path relative to the workspace -> "f" (file), "l" (symbolic link) or "d" (folder)
_Entries = dict[str, str]
# a file's SHA-256 (hex) where the manifest records it (``f=<sha256> <path>``)
_Hashes = dict[str, str]


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _region_line(row: np.ndarray) -> str:
    if np.isnan(row).any():
        return "0"  # the toolkit's unknown region
    return ",".join(f"{v:.4f}" for v in row)


def _plain(what: str, value: str) -> str:
    """``value``, refused when a control character would break the ini or yaml line."""
    if any(ord(c) < 32 or ord(c) == 127 for c in value):
        raise ConfigError(f"{what} {value!r} contains a control character")
    return value


def _kind(path: Path) -> str | None:
    if path.is_symlink():
        return "l"
    if path.is_dir():
        return "d"
    return "f" if path.exists() else None


def _overlaps(a: Path, b: Path) -> bool:
    return a == b or a.is_relative_to(b) or b.is_relative_to(a)


def _check_inputs(
    data_dir: Path,
    ws: Path,
    sequences: list[Sequence],
    config: str,
    python: str,
    reps: int,
    stack: str = DEFAULT_STACK,
) -> tuple[str, str]:
    """Every refusal that needs no writing; returns the config and python lines' values."""
    if isinstance(reps, bool) or not isinstance(reps, int) or reps < 1:
        raise ConfigError(f"repetitions must be a positive integer, got {reps!r}")
    if stack not in STACKS:
        raise ConfigError(f"unknown stack {stack!r} (expected one of: {', '.join(STACKS)})")
    load_config(_plain("configuration", config))  # ConfigError for an unknown name or file
    if Path(config).suffix:  # a TOML path: the toolkit starts the tracker in another folder
        config = str(Path(config).resolve())
    _plain("configuration", config)
    if shutil.which(_plain("python interpreter", python)) is None:
        raise ConfigError(f"python interpreter {python!r} not found")
    names: set[str] = set()
    for seq in sequences:
        if seq.name in (".", "..") or seq.name in names:
            raise DatasetError(
                f"{data_dir / 'list.txt'}: sequence {seq.name!r} is listed twice or is not a "
                "folder name"
            )
        _plain(f"{data_dir / 'list.txt'}: sequence name", seq.name)
        names.add(seq.name)
    # the dataset, each sequence folder and each frames folder (links are followed)
    inputs = {data_dir, *(data_dir / s.name for s in sequences if (data_dir / s.name).exists())}
    inputs |= {Path(f).resolve().parent for s in sequences for f in s.frames[:1]}
    for inp in sorted(inputs):
        if _overlaps(ws, inp.resolve()):
            raise DatasetError(
                f"{ws}: workspace folder overlaps the input {inp} (it is, holds or lies inside "
                "it); choose another folder"
            )
    if ws.exists() and not ws.is_dir():
        raise DatasetError(f"{ws}: exists and is not a folder")
    return config, python


def _read_manifest(ws: Path) -> tuple[_Entries, _Hashes]:
    """The entries an earlier run made and their files' hashes, each checked to be still ours
    (unedited) and inside ``ws``."""
    path = ws / MARKER
    if not path.is_file() or path.is_symlink():
        raise DatasetError(
            f"{ws}: folder is not empty and was not made by tosd-track vot-workspace (no "
            f"{MARKER}); refusing to delete anything in it"
        )
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    if not lines or lines[0] != _HEADER:
        raise DatasetError(f"{path}: not a tosd-track workspace list; refusing to use it")
    entries: _Entries = {}
    hashes: _Hashes = {}
    for line in lines[1:]:
        kind, _, rel = line.partition(" ")
        kind, _, digest = kind.partition("=")
        p = Path(rel)
        bad_digest = digest and (kind != "f" or len(digest) != 64)
        if kind not in ("f", "l", "d") or bad_digest or not p.parts or p.is_absolute():
            raise DatasetError(f"{path}: malformed entry {line!r}; refusing to use it")
        if ".." in p.parts:
            raise DatasetError(f"{path}: malformed entry {line!r}; refusing to use it")
        # a folder swapped for a link would lead the removal out of the workspace
        if not (ws / p).parent.resolve().is_relative_to(ws):
            raise DatasetError(f"{path}: entry {rel!r} leads outside {ws}; refusing to use it")
        now = _kind(ws / p)
        if now is not None and now != kind:
            raise DatasetError(f"{ws / p}: changed since tosd-track made it; refusing to remove it")
        if digest and now == "f" and _sha256(ws / p) != digest:
            raise DatasetError(
                f"{ws / p}: edited since tosd-track vot-workspace wrote it; kept, and nothing "
                "else changed (move it away to rewrite the workspace)"
            )
        entries[rel] = kind
        if digest:
            hashes[rel] = digest
    return entries, hashes


def _remove(ws: Path, entries: _Entries) -> None:
    """Remove what an earlier run made: ``config.yaml`` first, files, then emptied folders."""
    order = sorted(entries, key=lambda r: (r != _LAST, entries[r] == "d", -len(Path(r).parts)))
    for rel in order:
        p = ws / rel
        if entries[rel] == "d":
            if p.is_dir() and not any(p.iterdir()):
                p.rmdir()  # a folder that holds someone else's files stays
        elif _kind(p) == entries[rel]:
            p.unlink()


def _write_manifest(ws: Path, entries: _Entries, hashes: _Hashes) -> None:
    def kind(rel: str) -> str:
        return f"f={hashes[rel]}" if entries[rel] == "f" and rel in hashes else entries[rel]

    tmp = ws / f"{MARKER}.new"
    tmp.write_text(_HEADER + "\n" + "".join(f"{kind(r)} {r}\n" for r in sorted(entries)))
    os.replace(tmp, ws / MARKER)  # never half a list


def _hashes(root: Path, entries: _Entries) -> _Hashes:
    """The SHA-256 of each file entry under ``root``."""
    return {r: _sha256(root / r) for r, k in entries.items() if k == "f"}


def _build(
    root: Path,
    data_dir: Path,
    sequences: list[Sequence],
    config: str,
    python: str,
    reps: int,
    stack: str = DEFAULT_STACK,
) -> _Entries:
    """Write the workspace's files under ``root``; the entries made, relative to it."""
    made: _Entries = {}

    def mkdir(rel: str) -> Path:
        (root / rel).mkdir()
        made[rel] = "d"
        return root / rel

    def write(rel: str, text: str) -> None:
        (root / rel).write_text(text)
        made[rel] = "f"

    mkdir("sequences")
    for seq in sequences:
        d = f"sequences/{seq.name}"
        mkdir(d)
        mkdir(f"{d}/color")
        for i, frame in enumerate(seq.frames, start=1):
            rel = f"{d}/color/{i:08d}{Path(frame).suffix.lower()}"
            os.symlink(Path(frame).resolve(), root / rel)
            made[rel] = "l"
        suffix = Path(seq.frames[0]).suffix.lower()
        w, h = seq.size
        write(
            f"{d}/sequence",
            f"channels.color=color/%08d{suffix}\nformat=default\nfps=30\nname={seq.name}\n"
            f"width={w}\nheight={h}\nlength={len(seq)}\n",
        )
        src_gt = data_dir / seq.name / "groundtruth.txt"
        if src_gt.is_file():
            shutil.copyfile(src_gt, root / d / "groundtruth.txt")
            made[f"{d}/groundtruth.txt"] = "f"
        else:  # pragma: no cover - load_vot requires it
            write(f"{d}/groundtruth.txt", "".join(_region_line(r) + "\n" for r in seq.regions))
        for tag, values in seq.tags.items():
            write(f"{d}/{tag}.tag", "".join(f"{int(v)}\n" for v in values))
        for name in sorted(seq.values):  # anchor.value and the like, as the source has them
            shutil.copyfile(data_dir / seq.name / f"{name}.value", root / d / f"{name}.value")
            made[f"{d}/{name}.value"] = "f"
    write("sequences/list.txt", "".join(f"{s.name}\n" for s in sequences))
    if stack == DEFAULT_STACK:
        write("stack.yaml", STACK.format(repetitions=reps))
    write(
        "trackers.ini",
        f"[tosd]\nlabel = tosd-track ({config})\nprotocol = traxpython\n"
        f"command = tosd_track.integrations.trax\npython = {python}\n"
        f"env_TOSD_TRACK_CONFIG = {config}\n",
    )
    named = "stack.yaml" if stack == DEFAULT_STACK else stack  # the toolkit's vot/stack/<name>
    write(_LAST, f"registry:\n- ./trackers.ini\nstack: {named}\nsequences: sequences\n")
    return made


def _move_in(src: Path, ws: Path, new: _Entries) -> None:
    """Move the built entries from ``src`` into the existing ``ws``, ``config.yaml`` last."""
    moved: set[str] = set()
    for rel in sorted(new, key=lambda r: (r == _LAST, r)):  # parents sort before children
        if any(rel.startswith(m + "/") for m in moved):
            continue  # came with its folder
        if new[rel] == "d" and (ws / rel).is_dir():
            continue  # kept from before (it holds someone else's files): fill it
        os.rename(src / rel, ws / rel)
        if new[rel] == "d":
            moved.add(rel)


def write_workspace(
    data_dir: str | Path,
    workspace: str | Path,
    config: str = "fusion",
    force: bool = False,
    repetitions: int = 1,
    python: str | None = None,
    stack: str = DEFAULT_STACK,
) -> Path:
    """Write the workspace; refuses a non-empty folder unless ``force``. Returns its path.

    ``stack`` is the toolkit's stack name (one of :data:`STACKS`); ``repetitions`` sets the
    default stack's only (the toolkit's own stacks fix theirs).

    With ``force``, a folder an earlier run made loses only that run's entries; any other
    non-empty folder is refused, as is one that is, holds or lies inside the input.
    """
    data = Path(data_dir)
    ws = Path(workspace).resolve()
    sequences = load_vot(data)  # checks list.txt and every sequence
    config, python = _check_inputs(
        data, ws, sequences, config, python or sys.executable, repetitions, stack
    )
    old: _Entries = {}
    old_hashes: _Hashes = {}
    if ws.is_dir() and any(ws.iterdir()):
        if not force:
            raise DatasetError(
                f"{workspace}: workspace folder exists and is not empty (use --force to overwrite)"
            )
        old, old_hashes = _read_manifest(ws)
    try:
        ws.parent.mkdir(parents=True, exist_ok=True)
        # build beside the final place (same file system, so the moves are renames)
        tmp = Path(tempfile.mkdtemp(prefix=f".{ws.name}.tosd-track-", dir=ws.parent))
    except OSError as exc:
        raise DatasetError(f"{workspace}: cannot create the workspace: {exc.strerror}") from None
    try:
        new = _build(tmp, data, sequences, config, python, repetitions, stack)
        for rel, kind in new.items():
            now = _kind(ws / rel)
            if now is not None and old.get(rel) != kind and not (kind == now == "d"):
                raise DatasetError(
                    f"{ws / rel}: exists and was not made by tosd-track; refusing to replace it"
                )
        hashes = _hashes(tmp, new)
        if not ws.exists():
            _write_manifest(tmp, new, hashes)
            os.rename(tmp, ws)  # the whole workspace appears at once
            return Path(workspace)
        _remove(ws, old)
        kept = {r: k for r, k in old.items() if _kind(ws / r) == k}
        _write_manifest(ws, {**kept, **new}, {**old_hashes, **hashes})
        _move_in(tmp, ws, new)
        kept = {r: k for r, k in old.items() if _kind(ws / r) == k}
        _write_manifest(ws, {**kept, **new}, {**old_hashes, **hashes})
    except OSError as exc:
        raise DatasetError(f"{workspace}: cannot write the workspace: {exc}") from None
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)  # our own scratch folder: links inside are unlinked, not followed
    return Path(workspace)
