"""Success/precision plots (OTB) and EAO curves (VOT): PNG files, or SVG for the HTML page.

The ``*_figure`` functions describe a figure (a tuple of :class:`~tosd_track.report.charts.Chart`
panels) and leave drawing to the caller: ``write_report`` writes the PNG files of each
experiment's figures (:func:`tosd_track.report.charts.figure_png`), :func:`figure_svg` gives the SVG that :mod:`tosd_track.report.html`
embeds. They are drawn by :mod:`tosd_track.report.charts`, not matplotlib, so that scoring starts and
ends in well under a second. Each tracker keeps one colour (:func:`tracker_colors`, in the
report's order) on every plot and on the page's thumbnails.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any, Protocol

import numpy as np

from . import charts
from .charts import Chart, Curve

__all__ = [
    "OPE_PLOTS",
    "Figure",
    "ar_figure",
    "attribute_figure",
    "eao_figure",
    "experiment_figures",
    "f_figure",
    "figure_svg",
    "ope_figure",
    "pr_figure",
    "tracker_colors",
]

#: a figure: its panels, side by side
Figure = tuple[Chart, ...]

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

# matplotlib's tab10, then the light half of tab20: the colours the plots always had
_PALETTE = (
    "#1f77b4 #ff7f0e #2ca02c #d62728 #9467bd #8c564b #e377c2 #7f7f7f #bcbd22 #17becf "
    "#aec7e8 #ffbb78 #98df8a #ff9896 #c5b0d5 #c49c94 #f7b6d2 #c7c7c7 #dbdb8d #9edae5"
).split()


def tracker_colors(names: Iterable[str]) -> dict[str, str]:
    """One ``#rrggbb`` colour per tracker, in the given order (matplotlib's tab10, then tab20)."""
    return {n: _PALETTE[i % len(_PALETTE)] for i, n in enumerate(names)}


def _ope_chart(
    entries: Mapping[str, Mapping[str, Any]],
    which: str,
    colors: Mapping[str, str],
    title: str | None = None,
    size: tuple[int, int] = (600, 480),
    font_size: float = 11.0,
) -> Chart:
    key, x, xlabel, metric, ylabel, default_title = OPE_PLOTS[which]
    curves = tuple(
        Curve(
            x,
            np.asarray(entries[name][key], dtype=np.float64),
            f"{name} [{entries[name][metric]:.3f}]",
            colors.get(name, _PALETTE[0]),
        )
        for name in sorted(entries, key=lambda n: -entries[n][metric])
    )
    return Chart(
        curves,
        default_title if title is None else title,
        xlabel,
        ylabel,
        xlim=(float(x[0]), float(x[-1])),
        legend="lower left" if which == "success" else "lower right",
        width=size[0],
        height=size[1],
        font_size=font_size,
    )


def ope_figure(report: Mapping[str, Any], which: str) -> Figure:
    """The ``which`` plot (a key of :data:`OPE_PLOTS`) of a one-pass report, trackers ranked
    by its figure as in OTB plots."""
    tr = report["trackers"]
    return (_ope_chart(tr, which, tracker_colors(tr)),)


def attribute_figure(report: Mapping[str, Any], attribute: str) -> Figure:
    """Success and precision plots side by side of the trackers' frames of one attribute."""
    tr = report["trackers"]
    colors = tracker_colors(tr)
    entries = {n: t["attributes"][attribute] for n, t in tr.items() if attribute in t["attributes"]}
    return tuple(
        _ope_chart(
            entries,
            which,
            colors,
            title=f"{which.capitalize()}: {attribute}",
            size=(400, 320),
            font_size=10.0,
        )
        for which in ("success", "precision")
    )


def eao_figure(report: Mapping[str, Any], title: str = "EAO curve") -> Figure:
    """Expected average overlap against sequence length, the interval shaded."""
    tr = report["trackers"]
    colors = tracker_colors(tr)
    curves, interval, longest = [], None, 1
    for name in sorted(tr, key=lambda n: -(tr[n]["eao"] or 0)):
        curve = np.array([np.nan if v is None else v for v in tr[name]["eao_curve"]], dtype=float)
        curves.append(
            Curve(
                np.arange(len(curve), dtype=np.float64),
                curve,
                f"{name} [{tr[name]['eao'] or 0:.3f}]",
                colors[name],
            )
        )
        interval, longest = tr[name]["interval"], max(longest, len(curve) - 1)
    band = (float(interval[0]), float(interval[1])) if interval else None
    return (
        Chart(
            tuple(curves),
            title,
            "Sequence length (frames)",
            "Expected average overlap",
            xlim=(0.0, float(max(longest, band[1] if band else 0))),
            legend="upper right",
            band=band,
            band_label="EAO interval" if band else "",
        ),
    )


def ar_figure(report: Mapping[str, Any], title: str = "A-R plot") -> Figure:
    """VOT's accuracy-robustness plot: one dot per tracker, robustness across, accuracy up."""
    tr = report["trackers"]
    colors = tracker_colors(tr)
    curves = tuple(
        Curve(
            np.array([float(tr[n]["robustness"])]),
            np.array([float(tr[n]["accuracy"])]),
            f"{n} [A {tr[n]['accuracy']:.3f}, R {tr[n]['robustness']:.3f}]",
            colors[n],
            markers=True,
        )
        for n in sorted(tr, key=lambda n: -(tr[n].get("eao") or 0))
    )
    return (Chart(curves, title, "Robustness", "Accuracy", xlim=(0.0, 1.0), legend="lower left"),)


def pr_figure(report: Mapping[str, Any], title: str = "Precision-recall") -> Figure:
    """VOT-LT's tracking precision against tracking recall over the confidence thresholds, the
    maximum-F point of each tracker in its legend label."""
    tr = report["trackers"]
    colors = tracker_colors(tr)
    curves = []
    for n in sorted(tr, key=lambda n: -tr[n]["f"]):
        pr = np.asarray(tr[n]["pr_curve"], dtype=np.float64).reshape(-1, 2)
        curves.append(Curve(pr[:, 0], pr[:, 1], f"{n} [F {tr[n]['f']:.3f}]", colors[n]))
    return (Chart(tuple(curves), title, "Recall", "Precision", xlim=(0.0, 1.0)),)


def f_figure(report: Mapping[str, Any], title: str = "F-score") -> Figure:
    """VOT-LT's F-score against the confidence threshold (the finite thresholds)."""
    tr = report["trackers"]
    colors = tracker_colors(tr)
    curves, lo, hi = [], math.inf, -math.inf
    for n in sorted(tr, key=lambda n: -tr[n]["f"]):
        t = np.array([np.nan if v is None else v for v in tr[n]["thresholds"]], dtype=float)
        f = np.array([np.nan if v is None else v for v in tr[n]["f_curve"]], dtype=float)
        if np.isfinite(t).any():
            lo, hi = min(lo, float(np.nanmin(t))), max(hi, float(np.nanmax(t)))
        curves.append(Curve(t, f, f"{n} [F {tr[n]['f']:.3f}]", colors[n]))
    xlim = (lo, hi) if lo < hi else (0.0, 1.0)
    return (Chart(tuple(curves), title, "Confidence threshold", "F-score", xlim=xlim),)


def figure_svg(fig: Figure) -> bytes:
    """The figure as a standalone SVG document (text kept as text)."""
    return charts.figure_svg(fig)


class _Experiment(Protocol):
    @property
    def name(self) -> str: ...

    @property
    def type(self) -> str: ...


def experiment_figures(
    experiment: _Experiment, view: Mapping[str, Any]
) -> list[tuple[str, str, Figure]]:
    """The plots of one experiment of a report as (file stem, title, figure), chosen by the
    experiment's type and the figures it has (``view``: ``{"trackers": {NAME: figures}}``, as
    :func:`~tosd_track.report.tables.experiment_view` gives it): one-pass success, precision
    and normalized precision; the supervised EAO curve; a multistart experiment's EAO curve and
    A-R plot; a long-term one's precision-recall and F curves."""
    if not view["trackers"]:
        return []
    if experiment.type == "onepass":
        return [(w, w, ope_figure(view, w)) for w in OPE_PLOTS]
    if experiment.type == "supervised":
        return [("eao", "EAO curve", eao_figure(view))]
    first = next(iter(view["trackers"].values()))
    name = experiment.name
    if "eao_curve" in first:
        t1, t2 = f"EAO curve ({name})", f"A-R plot ({name})"
        return [("eao", t1, eao_figure(view, t1)), ("ar", t2, ar_figure(view, t2))]
    if "pr_curve" in first:
        t1, t2 = f"Precision-recall ({name})", f"F-score ({name})"
        return [("pr", t1, pr_figure(view, t1)), ("f", t2, f_figure(view, t2))]
    return []
