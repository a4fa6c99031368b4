"""``report.html``: one self-contained page of a report (no network needed to view it).

The page holds the summary tables, one per experiment of the report's stack, their columns
drawn from the experiments' described measures (sortable by a click on a column header), the
experiments' plots (success, precision and normalized precision for one-pass reports; the EAO curve for
supervised ones), one success/precision figure per attribute where the dataset has attributes,
per-tag figures where the report has them, and one row per sequence with its figures and a
strip of thumbnails: the frames where the trackers overlap the ground truth least, each
tracker's box in its colour and the ground truth in white.

Everything is inline: plots are SVG and thumbnails JPEG ``data:`` URIs, CSS and JS sit in the
page, and a Content-Security-Policy forbids any other source. The HTML comes from the Jinja2
templates in ``tosd_track/report/templates/`` (autoescaped); this module only prepares values.

Thumbnails need the sequences (frames and ground truth), the result folder of each tracker and
an experiment that reads a tracker's boxes (``boxes(tracker_dir, seq)``, as
:class:`~tosd_track.evaluation.protocols.OnePass` and :class:`~tosd_track.evaluation.protocols.Supervised` do; the
sequences, attributes and tags are the stack's first experiment's);
without them, or when the frames are not on disk (a pysot JSON scored without its images),
the page says why it has none.
"""

from __future__ import annotations

import base64
import math
from collections.abc import Mapping
from collections.abc import Sequence as Seq
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from ..datasets import Sequence
from ..errors import TosdError
from ..evaluation.protocols import EvalProtocol
from ..files.atomic import atomic_write_text

if TYPE_CHECKING:
    from ..evaluation.experiments import Stack

__all__ = ["BoxReader", "render_html_report", "worst_frames", "write_html_report"]

#: thumbnails per sequence, their width in pixels and JPEG quality
THUMBS_PER_SEQUENCE = 3
THUMB_WIDTH = 160
JPEG_QUALITY = 80


@runtime_checkable
class BoxReader(Protocol):
    """What reads a tracker's boxes on a sequence (the protocols of :mod:`tosd_track.evaluation.protocols`)."""

    def boxes(self, tracker_dir: Path, seq: Sequence) -> NDArray[np.float64] | None: ...


@dataclass(frozen=True)
class Column:
    """A summary-table column: report key, header, digits (None: an integer or a string)."""

    key: str
    label: str
    digits: int | None = 4


def _columns(description: Mapping[str, Any], per_sequence: bool = False) -> tuple[Column, ...]:
    """The table columns of an experiment's described measures (scalars; per sequence: those
    marked so, 3 digits), then, in the summary, the sequences and frames scored."""
    from .tables import measures

    scalars = [m for m in measures(description) if not m.curve]
    if per_sequence:
        return tuple(
            Column(m.name, m.label, 3 if m.digits is not None else None)
            for m in scalars
            if m.per_sequence
        )
    return (
        *(Column(m.name, m.label, m.digits) for m in scalars),
        Column("sequences_scored", "sequences", None),
        Column("n_frames", "frames", None),
    )


_TAG_COLUMNS = (Column("accuracy", "A", 3), Column("robustness", "R", 3), Column("eao", "EAO", 3))
_IOU = Column("iou", "IoU", 2)


def _cell(entry: Mapping[str, Any] | None, col: Column) -> dict[str, Any]:
    """A table cell: the text shown and the value it sorts by (None sorts last)."""
    v = None if entry is None else entry.get(col.key)
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return {"text": "–", "sort": ""}
    if isinstance(v, str):
        return {"text": v, "sort": v}
    text = f"{v:.{col.digits}f}" if col.digits is not None else f"{v:g}"
    return {"text": text, "sort": repr(float(v))}


def _data_uri(mime: str, data: bytes) -> str:
    return f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"


def _plots(report: Mapping[str, Any], stack: Stack) -> list[dict[str, str]]:
    from . import plots
    from .tables import experiment_view

    out = []
    for exp in stack.experiments:
        view = experiment_view(report, exp.name)
        if view["trackers"]:
            out += [
                {"alt": alt, "src": _data_uri("image/svg+xml", plots.figure_svg(f))}
                for _, alt, f in plots.experiment_figures(exp, view)
            ]
    return out


def _attribute_plots(report: Mapping[str, Any]) -> list[dict[str, str]]:
    from . import plots

    names = sorted({a for t in report["trackers"].values() for a in t.get("attributes", {})})
    return [
        {
            "alt": f"attribute {a}",
            "name": a,
            "src": _data_uri("image/svg+xml", plots.figure_svg(plots.attribute_figure(report, a))),
        }
        for a in names
    ]


def _box_ious(pred: NDArray[np.float64], gt: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per-frame IoU on the frames both have (NaN where either box is missing or empty)."""
    from ..regions.overlap import box_iou

    n = min(len(pred), len(gt))
    p, g = pred[:n], gt[:n]
    ok = np.isfinite(p).all(axis=1) & np.isfinite(g).all(axis=1) & (g[:, 2] > 0) & (g[:, 3] > 0)
    out = np.full(len(gt), np.nan)
    if ok.any():
        out[np.flatnonzero(ok)] = box_iou(p[ok], g[ok])
    return out


def worst_frames(ious: NDArray[np.float64], count: int = THUMBS_PER_SEQUENCE) -> list[int]:
    """Up to ``count`` frames of lowest IoU (``ious``: frames x trackers, NaN where unknown;
    ranked by the mean over trackers), at least 1/20 of the sequence apart; the first frame (the
    initialisation) is never one."""
    if ious.size == 0:
        return []
    known = np.asarray(np.isfinite(ious).any(axis=1), dtype=bool)
    known[0] = False
    if not known.any():
        return []
    with np.errstate(invalid="ignore"):
        mean = np.where(known, np.nanmean(np.where(known[:, None], ious, 0.0), axis=1), np.inf)
    gap = max(1, len(ious) // 20)
    chosen: list[int] = []
    for i in np.argsort(mean, kind="stable"):
        if not np.isfinite(mean[i]):
            break
        if all(abs(int(i) - j) >= gap for j in chosen):
            chosen.append(int(i))
            if len(chosen) == count:
                break
    return sorted(chosen)


@dataclass
class _Strip:
    """The thumbnails of one sequence, or why there are none."""

    thumbs: list[dict[str, Any]] = field(default_factory=list)
    note: str = ""


def _thumbnail(
    seq: Sequence,
    frame: int,
    boxes: Mapping[str, NDArray[np.float64]],
    colors: Mapping[str, str],
) -> bytes:
    import cv2

    img = seq.frame(frame)
    h, w = img.shape[:2]
    scale = THUMB_WIDTH / w
    small = cv2.resize(img, (THUMB_WIDTH, max(1, round(h * scale))), interpolation=cv2.INTER_AREA)

    th, tw = small.shape[:2]

    def draw(box: NDArray[np.float64], bgr: tuple[int, int, int]) -> None:
        if len(box) == 4 and np.isfinite(box).all():
            x, y, bw, bh = (float(v) for v in box)
            with np.errstate(over="ignore", invalid="ignore"):  # 1e308 + 1e308: inf, clipped
                corners = np.array([x, y, x + bw, y + bh]) * scale
            # a huge or far box is drawn clipped to just outside the thumbnail (OpenCV takes
            # 32-bit coordinates); one wholly outside it then draws nothing visible
            x0, y0, x1, y1 = np.clip(corners, -2, [tw + 1, th + 1, tw + 1, th + 1])
            p0, p1 = (round(x0), round(y0)), (round(x1), round(y1))
            cv2.rectangle(small, p0, p1, bgr, 1, cv2.LINE_AA)

    draw(seq.boxes[frame], (255, 255, 255))
    for name, b in boxes.items():
        if frame < len(b):
            c = colors[name].lstrip("#")
            draw(b[frame], (int(c[4:6], 16), int(c[2:4], 16), int(c[0:2], 16)))
    ok, jpg = cv2.imencode(".jpg", small, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
    if not ok:
        raise TosdError(f"{seq.name}: cannot encode a thumbnail of frame {frame + 1}")
    return bytes(jpg.tobytes())


def _strip(
    seq: Sequence,
    reader: BoxReader,
    results: Mapping[str, Path],
    colors: Mapping[str, str],
    count: int,
) -> _Strip:
    boxes: dict[str, NDArray[np.float64]] = {}
    for name, folder in results.items():
        try:
            b = reader.boxes(folder, seq)
        except (TosdError, OSError):
            continue
        if b is not None and len(b):
            boxes[name] = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    if not boxes:
        return _Strip(note="no tracker has a result for this sequence")
    ious = np.stack([_box_ious(b, seq.boxes) for b in boxes.values()], axis=1)
    frames = worst_frames(ious, count)
    if not frames:
        return _Strip(note="no frame with both a ground-truth and a tracker box")
    missing = [i for i in frames if not Path(seq.frames[i]).is_file()]
    if missing:
        return _Strip(note=f"frames not found (e.g. {seq.frames[missing[0]]}): no thumbnails")
    strip = _Strip()
    for i in frames:
        try:
            jpg = _thumbnail(seq, i, boxes, colors)
        except TosdError as exc:  # an unreadable frame: the page goes on without it
            strip.note = str(exc)
            continue
        per = [
            {"name": n, "color": colors[n], "iou": _cell({"iou": ious[i, k]}, _IOU)}
            for k, n in enumerate(boxes)
        ]
        strip.thumbs.append(
            {
                "src": _data_uri("image/jpeg", jpg),
                "frame": i + 1,
                "alt": f"{seq.name} frame {i + 1}",
                "ious": per,
            }
        )
    return strip


def _sequences_section(
    report: Mapping[str, Any],
    sequences: Seq[Sequence] | None,
    reader: BoxReader | None,
    results: Mapping[str, Path] | None,
    colors: Mapping[str, str],
    count: int,
) -> tuple[list[dict[str, Any]], str]:
    tr = report["trackers"]
    cols = _columns(report["experiments"][report["experiment"]], per_sequence=True)
    names = sorted({q for t in tr.values() for q in t["sequences"]})
    by_name = {s.name: s for s in sequences or ()}
    if sequences is None:
        note = "No sequences were given to the page writer: no thumbnails."
    elif reader is None or not results:
        note = "The trackers' result folders were not given to the page writer: no thumbnails."
    else:
        note = ""
    if (
        not note
        and by_name
        and not any(Path(s.frames[0]).is_file() for s in by_name.values() if len(s))
    ):
        note = "The dataset's frames are not on disk (ground truth only): no thumbnails."
    rows = []
    for q in names:
        seq = by_name.get(q)
        strip = _Strip()
        if not note and seq is not None and reader is not None and results:
            strip = _strip(seq, reader, results, colors, count)
        rows.append(
            {
                "name": q,
                "frames": len(seq) if seq is not None else None,
                "attributes": ", ".join(seq.attributes) if seq is not None else "",
                "cells": [[_cell(tr[n]["sequences"].get(q), c) for c in cols] for n in tr]
                if cols
                else [[_cell(None, _IOU)] for _ in tr],
                "strip": strip,
            }
        )
    return rows, note


def _summary_count(figures: Mapping[str, Any]) -> Mapping[str, Any]:
    if "sequences_scored" in figures or not isinstance(figures.get("sequences"), Mapping):
        return figures
    return {**figures, "sequences_scored": len(figures["sequences"])}


def _description(report: Mapping[str, Any], stack: Stack) -> str:
    first = stack.experiments[0]
    if len(stack.experiments) == 1 and isinstance(first, EvalProtocol):
        convention = report["experiments"][first.name].get("convention", "")
        return f"{first.description}, {convention} convention"
    return f"VOT stack {stack.name}: {', '.join(stack.experiment_names)}"


def render_html_report(
    report: Mapping[str, Any],
    stack: Stack | None = None,
    sequences: Seq[Sequence] | None = None,
    results: Mapping[str, str | Path] | None = None,
    thumbs_per_sequence: int = THUMBS_PER_SEQUENCE,
) -> str:
    """The page of the version 3 ``report`` (see the module doc) of ``stack`` (default: the
    report's own stack); ``results`` maps each tracker name of the report to its result folder,
    read through the first experiment's ``boxes``."""
    from jinja2 import Environment, PackageLoader, StrictUndefined

    from ..evaluation.experiments import stack_for
    from ..version import __version__
    from .plots import tracker_colors
    from .tables import experiment_view

    if stack is None:
        stack = stack_for(report["stack"], report["kind"])
    main = stack.experiments[0]
    view = experiment_view(report, main.name)  # the page's sequences, attributes and tags
    tr = view["trackers"]
    colors = tracker_colors(report["trackers"])
    reader = main if isinstance(main, EvalProtocol) else None
    given = results or {}
    folders = {n: Path(given[n]) for n in tr if n in given}  # in the report's order
    rows, thumbs_note = _sequences_section(
        view, sequences, reader, folders, colors, thumbs_per_sequence
    )
    if reader is None:
        thumbs_note = (
            f"No thumbnails of the {main.name} experiment: only one-pass and supervised runs "
            "give the boxes they are drawn from."
        )
    tags = sorted({g for t in tr.values() for g in t.get("tags", {})})
    summaries = []
    for i, exp in enumerate(stack.experiments):
        cols = _columns(report["experiments"][exp.name])
        per = experiment_view(report, exp.name)["trackers"]
        summaries.append(
            {
                "id": "summary-table" if i == 0 else f"summary-table-{exp.name}",
                "title": exp.name,
                "columns": cols,
                "rows": [
                    {
                        "name": n,
                        "color": colors[n],
                        "cells": [_cell(_summary_count(t), c) for c in cols],
                    }
                    for n, t in per.items()
                ],
            }
        )
    env = Environment(
        loader=PackageLoader("tosd_track.report", "templates"),
        autoescape=True,
        undefined=StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    return env.get_template("report.html").render(
        report=view,
        version=__version__,
        description=_description(report, stack),
        colors=colors,
        summaries=summaries,
        plots=_plots(report, stack),
        attribute_plots=_attribute_plots(view),  # none where the report has no attributes
        tag_columns=_TAG_COLUMNS,
        tags=[
            {
                "name": g,
                "cells": [
                    [_cell(t.get("tags", {}).get(g), c) for c in _TAG_COLUMNS] for t in tr.values()
                ],
            }
            for g in tags
        ],
        sequence_columns=_columns(report["experiments"][main.name], per_sequence=True) or (_IOU,),
        sequences=rows,
        thumbs_note=thumbs_note,
        thumbs_per_sequence=thumbs_per_sequence,
    )


def write_html_report(
    report: Mapping[str, Any],
    out_dir: str | Path,
    stack: Stack | None = None,
    sequences: Seq[Sequence] | None = None,
    results: Mapping[str, str | Path] | None = None,
) -> Path:
    """Write ``report.html`` into ``out_dir`` (atomically) and return its path; the arguments
    are :func:`render_html_report`'s."""
    path = Path(out_dir) / "report.html"
    atomic_write_text(path, render_html_report(report, stack, sequences, results))
    return path
