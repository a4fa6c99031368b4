"""A ready workspace for the official VOT toolkit (vot-toolkit 0.7.4) over local sequences.

``write_workspace(data_dir, workspace)`` writes ``config.yaml``, a local stack ``stack.yaml``
with the VOT2018-style ``baseline`` (supervised) experiment, ``trackers.ini`` naming our tracker
(TraX over ``python -m tosd_track.integrations.trax`` with this interpreter), and
``sequences/`` with ``list.txt`` and, per sequence, its ``sequence`` metadata file,
``groundtruth.txt``, tags and frames (``color/%08d.jpg`` links to the originals). With that,
``vot evaluate`` and ``vot analysis`` need no download.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import numpy as np

from ..datasets import load_vot
from ..errors import DatasetError

__all__ = ["STACK", "write_workspace"]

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


def _region_line(row: np.ndarray) -> str:
    if np.isnan(row).any():
        return "0"  # the toolkit's unknown region
    return ",".join(f"{v:.4f}" for v in row)


def write_workspace(
    data_dir: str | Path,
    workspace: str | Path,
    config: str = "fusion",
    force: bool = False,
    repetitions: int = 1,
    python: str | None = None,
) -> Path:
    """Write the workspace; refuses a non-empty folder unless ``force``. Returns its path."""
    ws = Path(workspace)
    if ws.exists() and any(ws.iterdir()) and not force:
        raise DatasetError(
            f"{ws}: workspace folder exists and is not empty (use --force to overwrite)"
        )
    sequences = load_vot(data_dir)  # checks list.txt and every sequence
    if ws.exists() and force:
        shutil.rmtree(ws)
    seq_root = ws / "sequences"
    seq_root.mkdir(parents=True)
    (ws / "config.yaml").write_text(
        "registry:\n- ./trackers.ini\nstack: stack.yaml\nsequences: sequences\n"
    )
    (ws / "stack.yaml").write_text(STACK.format(repetitions=repetitions))
    (ws / "trackers.ini").write_text(
        f"[tosd]\nlabel = tosd-track ({config})\nprotocol = traxpython\n"
        f"command = tosd_track.integrations.trax\npython = {python or sys.executable}\n"
        f"env_TOSD_TRACK_CONFIG = {config}\n"
    )
    for seq in sequences:
        d = seq_root / seq.name
        (d / "color").mkdir(parents=True)
        for i, frame in enumerate(seq.frames, start=1):
            os.symlink(Path(frame).resolve(), d / "color" / f"{i:08d}{Path(frame).suffix.lower()}")
        suffix = Path(seq.frames[0]).suffix.lower()
        w, h = seq.size
        (d / "sequence").write_text(
            f"channels.color=color/%08d{suffix}\nformat=default\nfps=30\nname={seq.name}\n"
            f"width={w}\nheight={h}\nlength={len(seq)}\n"
        )
        src_gt = Path(data_dir) / seq.name / "groundtruth.txt"
        if src_gt.is_file():
            shutil.copyfile(src_gt, d / "groundtruth.txt")
        else:  # pragma: no cover - load_vot requires it
            (d / "groundtruth.txt").write_text("".join(_region_line(r) + "\n" for r in seq.regions))
        for tag, values in seq.tags.items():
            (d / f"{tag}.tag").write_text("".join(f"{int(v)}\n" for v in values))
    (seq_root / "list.txt").write_text("".join(f"{s.name}\n" for s in sequences))
    return ws
