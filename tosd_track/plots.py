"""Success/precision plots (OTB) and EAO curves (VOT) as PNG files (matplotlib, no LaTeX)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["plot_eao", "plot_ope"]


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams["text.usetex"] = False
    import matplotlib.pyplot as plt

    return plt


def plot_ope(report: Mapping[str, Any], out: Path) -> list[Path]:
    """``success.png`` and ``precision.png``, trackers ranked by SR and PR as in OTB plots."""
    plt = _pyplot()
    tr = report["trackers"]
    paths = []
    specs = [
        (
            "success",
            "success_curve",
            np.linspace(0, 1, 21),
            "Overlap threshold",
            "sr",
            "Success rate",
        ),
        (
            "precision",
            "precision_curve",
            np.arange(51),
            "Location error threshold (px)",
            "pr",
            "Precision",
        ),
    ]
    for fname, key, x, xlabel, metric, ylabel in specs:
        fig, ax = plt.subplots(figsize=(5, 4), dpi=120)
        for name in sorted(tr, key=lambda n: -tr[n][metric]):
            ax.plot(x, tr[name][key], label=f"{name} [{tr[name][metric]:.3f}]")
        ax.set(
            xlabel=xlabel,
            ylabel=ylabel,
            ylim=(0, 1.0),
            xlim=(x[0], x[-1]),
            title=f"{'Success' if fname == 'success' else 'Precision'} plots of OPE",
        )
        ax.grid(alpha=0.3)
        ax.legend(loc="lower left" if fname == "success" else "lower right", fontsize=8)
        fig.tight_layout()
        p = out / f"{fname}.png"
        fig.savefig(p)
        plt.close(fig)
        paths.append(p)
    return paths


def plot_eao(report: Mapping[str, Any], out: Path) -> list[Path]:
    """``eao.png``: expected average overlap against sequence length, the interval shaded."""
    plt = _pyplot()
    tr = report["trackers"]
    fig, ax = plt.subplots(figsize=(5, 4), dpi=120)
    interval = None
    for name in sorted(tr, key=lambda n: -(tr[n]["eao"] or 0)):
        curve = np.array([np.nan if v is None else v for v in tr[name]["eao_curve"]], dtype=float)
        ax.plot(np.arange(len(curve)), curve, label=f"{name} [{tr[name]['eao'] or 0:.3f}]")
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
    p = out / "eao.png"
    fig.savefig(p)
    plt.close(fig)
    return [p]
