"""Success/precision plots (OTB) and EAO curves (VOT): PNG files, or SVG for the HTML page
(matplotlib, no LaTeX).

The ``*_figure`` functions build a figure and leave saving to the caller: :func:`plot_ope` and
:func:`plot_eao` write the PNG files of ``write_report``, :func:`figure_svg` gives the SVG that
:mod:`tosd_track.html_report` embeds. Each tracker keeps one colour (:func:`tracker_colors`, in
the report's order) on every plot and on the page's thumbnails.
"""

from __future__ import annotations

import io
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "OPE_PLOTS",
    "attribute_figure",
    "eao_figure",
    "figure_svg",
    "ope_figure",
    "plot_eao",
    "plot_ope",
    "tracker_colors",
]

# name -> (curve key, thresholds, x label, ranking figure, y label, title)
OPE_PLOTS: dict[str, tuple[str, np.ndarray, str, str, str, str]] = {
    "success": (
        "success_curve",
        np.linspace(0, 1, 21),
        "Overlap threshold",
        "sr",
        "Success rate",
        "Success plots of OPE",
    ),
    "precision": (
        "precision_curve",
        np.arange(51, dtype=np.float64),
        "Location error threshold (px)",
        "pr",
        "Precision",
        "Precision plots of OPE",
    ),
    "norm_precision": (
        "norm_precision_curve",
        np.arange(51, dtype=np.float64) / 100,
        "Normalized location error threshold",
        "norm_pr",
        "Normalized precision",
        "Normalized precision plots of OPE",
    ),
}


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams["text.usetex"] = False
    import matplotlib.pyplot as plt

    return plt


def tracker_colors(names: Iterable[str]) -> dict[str, str]:
    """One ``#rrggbb`` colour per tracker, in the given order (matplotlib's tab10, then tab20)."""
    from matplotlib import colormaps
    from matplotlib.colors import to_hex

    palette = [to_hex(c) for c in colormaps["tab10"].colors]  # type: ignore[attr-defined]
    palette += [to_hex(c) for c in colormaps["tab20"].colors[1::2]]  # type: ignore[attr-defined]
    return {n: palette[i % len(palette)] for i, n in enumerate(names)}


def _ope_axes(
    ax: Any,
    entries: Mapping[str, Mapping[str, Any]],
    which: str,
    colors: Mapping[str, str],
    title: str | None = None,
    fontsize: float = 8,
) -> None:
    key, x, xlabel, metric, ylabel, default_title = OPE_PLOTS[which]
    for name in sorted(entries, key=lambda n: -entries[n][metric]):
        ax.plot(
            x,
            entries[name][key],
            label=f"{name} [{entries[name][metric]:.3f}]",
            color=colors.get(name),
        )
    ax.set(
        xlabel=xlabel,
        ylabel=ylabel,
        ylim=(0, 1.0),
        xlim=(x[0], x[-1]),
        title=default_title if title is None else title,
    )
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left" if which == "success" else "lower right", fontsize=fontsize)


def ope_figure(report: Mapping[str, Any], which: str) -> Any:
    """The ``which`` plot (a key of :data:`OPE_PLOTS`) of a one-pass report, trackers ranked
    by its figure as in OTB plots."""
    plt = _pyplot()
    tr = report["trackers"]
    fig, ax = plt.subplots(figsize=(5, 4), dpi=120)
    _ope_axes(ax, tr, which, tracker_colors(tr))
    fig.tight_layout()
    return fig


def attribute_figure(report: Mapping[str, Any], attribute: str) -> Any:
    """Success and precision plots side by side of the trackers' frames of one attribute."""
    plt = _pyplot()
    tr = report["trackers"]
    colors = tracker_colors(tr)
    entries = {n: t["attributes"][attribute] for n, t in tr.items() if attribute in t["attributes"]}
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.2), dpi=100)
    for ax, which in zip(axes, ("success", "precision"), strict=True):
        _ope_axes(
            ax, entries, which, colors, title=f"{which.capitalize()}: {attribute}", fontsize=7
        )
    fig.tight_layout()
    return fig


def eao_figure(report: Mapping[str, Any]) -> Any:
    """Expected average overlap against sequence length, the interval shaded."""
    plt = _pyplot()
    tr = report["trackers"]
    colors = tracker_colors(tr)
    fig, ax = plt.subplots(figsize=(5, 4), dpi=120)
    interval = None
    for name in sorted(tr, key=lambda n: -(tr[n]["eao"] or 0)):
        curve = np.array([np.nan if v is None else v for v in tr[name]["eao_curve"]], dtype=float)
        ax.plot(
            np.arange(len(curve)),
            curve,
            label=f"{name} [{tr[name]['eao'] or 0:.3f}]",
            color=colors[name],
        )
        interval = tr[name]["interval"]
    if interval:
        ax.axvspan(interval[0], interval[1], color="grey", alpha=0.15, label="EAO interval")
    ax.set(
        xlabel="Sequence length (frames)",
        ylabel="Expected average overlap",
        ylim=(0, 1),
        title="EAO curve",
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _save(fig: Any, path: Path) -> Path:
    fig.savefig(path)
    _pyplot().close(fig)
    return path


def figure_svg(fig: Any) -> bytes:
    """The figure as a standalone SVG document (text kept as text, no date), then closed."""
    import matplotlib

    buf = io.BytesIO()
    with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": "tosd-track"}):
        fig.savefig(buf, format="svg", metadata={"Date": None})
    _pyplot().close(fig)
    return buf.getvalue()


def plot_ope(report: Mapping[str, Any], out: Path) -> list[Path]:
    """``success.png`` and ``precision.png``, trackers ranked by SR and PR as in OTB plots."""
    return [_save(ope_figure(report, w), out / f"{w}.png") for w in ("success", "precision")]


def plot_eao(report: Mapping[str, Any], out: Path) -> list[Path]:
    """``eao.png``: expected average overlap against sequence length, the interval shaded."""
    return [_save(eao_figure(report), out / "eao.png")]
