"""Line charts drawn without a plotting library: SVG text for the report page, PNG files
through OpenCV.

The report's plots are a few curves on linear axes (success, precision, EAO); drawing them
here takes milliseconds, where importing matplotlib alone took half a second of a one-second
``tosd-track score``. A :class:`Chart` is one panel; a figure is a tuple of panels laid side
by side. Coordinates are pixels of the output image, y growing downwards.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from html import escape
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

__all__ = ["Chart", "Curve", "figure_png", "figure_svg", "nice_ticks"]

FONT = "DejaVu Sans, Arial, Helvetica, sans-serif"
_MARGIN = (58, 14, 28, 42)  # left, right, top, bottom (px)
_GRID = "#dddddd"


@dataclass(frozen=True)
class Curve:
    """One line: ``x`` and ``y`` (NaN breaks the line), its legend label and ``#rrggbb``;
    ``markers``: a dot at every point and no line (a scatter, e.g. VOT's A-R plot)."""

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    label: str
    color: str
    markers: bool = False


@dataclass(frozen=True)
class Chart:
    """One panel: curves on linear axes, a title, axis labels, a legend in a corner
    (``"lower left"``, ``"lower right"`` or ``"upper right"``) and an optional shaded x
    interval (``band``, labelled ``band_label`` in the legend). ``width`` and ``height`` in px."""

    curves: tuple[Curve, ...]
    title: str
    xlabel: str
    ylabel: str
    xlim: tuple[float, float]
    ylim: tuple[float, float] = (0.0, 1.0)
    legend: str = "lower left"
    band: tuple[float, float] | None = None
    band_label: str = ""
    width: int = 600
    height: int = 480
    font_size: float = 11.0


def nice_ticks(lo: float, hi: float, target: int = 6) -> list[float]:
    """Round tick values covering ``[lo, hi]``, about ``target`` of them (steps 1, 2, 2.5, 5
    times a power of ten)."""
    span = hi - lo
    if not span > 0:
        return [lo]
    raw = span / target
    power = 10.0 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1, 2, 2.5, 5, 10) if m * power >= raw)
    first = math.ceil(lo / step - 1e-9)
    return [round(k * step, 10) for k in range(first, int(math.floor(hi / step + 1e-9)) + 1)]


@dataclass(frozen=True)
class _Frame:
    """Where a chart's plot area lies and how data maps onto it."""

    left: float
    top: float
    right: float
    bottom: float
    chart: Chart

    def x(self, v: NDArray[np.float64] | float) -> NDArray[np.float64]:
        lo, hi = self.chart.xlim
        return self.left + (np.asarray(v, dtype=np.float64) - lo) / (hi - lo) * (
            self.right - self.left
        )

    def y(self, v: NDArray[np.float64] | float) -> NDArray[np.float64]:
        lo, hi = self.chart.ylim
        return self.bottom - (np.asarray(v, dtype=np.float64) - lo) / (hi - lo) * (
            self.bottom - self.top
        )


def _frame(chart: Chart, x0: float) -> _Frame:
    left, right, top, bottom = _MARGIN
    return _Frame(x0 + left, top, x0 + chart.width - right, chart.height - bottom, chart)


def _runs(x: NDArray[np.float64], y: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """The finite stretches of a curve as ``(n, 2)`` points."""
    ok = np.isfinite(x) & np.isfinite(y)
    pts = np.c_[x, y]
    edges = np.flatnonzero(np.diff(np.r_[0, ok.astype(np.int8), 0]))
    return [pts[a:b] for a, b in zip(edges[::2], edges[1::2], strict=True)]


def _legend_entries(chart: Chart) -> list[tuple[str, str, bool]]:
    """(label, colour, is a band) of each legend row, in order."""
    rows = [(c.label, c.color, False) for c in chart.curves]
    if chart.band is not None and chart.band_label:
        rows.append((chart.band_label, "#808080", True))
    return rows


def _legend_box(f: _Frame, rows: int, text_width: float) -> tuple[float, float, float, float]:
    """Legend rectangle (x, y, w, h) in its corner of the plot area."""
    size = f.chart.font_size * 0.9
    w, h = text_width + 34, rows * size * 1.45 + 8
    x = f.left + 6 if "left" in f.chart.legend else f.right - w - 6
    y = f.top + 6 if "upper" in f.chart.legend else f.bottom - h - 6
    return x, y, w, h


# ---------------------------------------------------------------------------------- SVG


def _svg_text(
    x: float, y: float, text: str, size: float, anchor: str = "middle", **attrs: str
) -> str:
    extra = "".join(f' {k.replace("_", "-")}="{v}"' for k, v in attrs.items())
    return (
        f'<text x="{x:.1f}" y="{y:.1f}" font-size="{size:.1f}" text-anchor="{anchor}"'
        f"{extra}>{escape(text)}</text>"
    )


def _svg_axes(f: _Frame) -> list[str]:
    c, size = f.chart, f.chart.font_size
    out = []
    if c.band is not None:
        x0, x1 = (float(v) for v in f.x(np.array(c.band)))
        out.append(
            f'<rect x="{x0:.1f}" y="{f.top:.1f}" width="{x1 - x0:.1f}" '
            f'height="{f.bottom - f.top:.1f}" fill="#808080" fill-opacity="0.15"/>'
        )
    for v in nice_ticks(*c.xlim):
        x = float(f.x(v))
        out.append(
            f'<line x1="{x:.1f}" y1="{f.top:.1f}" x2="{x:.1f}" y2="{f.bottom:.1f}" stroke="{_GRID}"/>'
        )
        out.append(_svg_text(x, f.bottom + size + 3, f"{v:g}", size * 0.9))
    for v in nice_ticks(*c.ylim):
        y = float(f.y(v))
        out.append(
            f'<line x1="{f.left:.1f}" y1="{y:.1f}" x2="{f.right:.1f}" y2="{y:.1f}" stroke="{_GRID}"/>'
        )
        out.append(_svg_text(f.left - 5, y + size * 0.35, f"{v:g}", size * 0.9, anchor="end"))
    out.append(
        f'<rect x="{f.left:.1f}" y="{f.top:.1f}" width="{f.right - f.left:.1f}" '
        f'height="{f.bottom - f.top:.1f}" fill="none" stroke="#000000"/>'
    )
    mid_x, mid_y = (f.left + f.right) / 2, (f.top + f.bottom) / 2
    out.append(_svg_text(mid_x, f.bottom + 2 * size + 8, c.xlabel, size))
    ylabel_x = f.left - 3.2 * size - 6
    out.append(
        _svg_text(
            ylabel_x, mid_y, c.ylabel, size, transform=f"rotate(-90 {ylabel_x:.1f} {mid_y:.1f})"
        )
    )
    out.append(_svg_text(mid_x, f.top - 9, c.title, size * 1.1, font_weight="bold"))
    return out


def _svg_panel(chart: Chart, x0: float) -> list[str]:
    f = _frame(chart, x0)
    out = _svg_axes(f)
    for curve in chart.curves:
        for run in _runs(f.x(curve.x), f.y(curve.y)):
            if curve.markers:
                out += [
                    f'<circle cx="{px:.1f}" cy="{py:.1f}" r="4" fill="{curve.color}"/>'
                    for px, py in run
                ]
                continue
            points = " ".join(f"{px:.1f},{py:.1f}" for px, py in run)
            out.append(
                f'<polyline points="{points}" fill="none" stroke="{curve.color}" stroke-width="1.5"/>'
            )
    rows = _legend_entries(chart)
    if rows:
        size = chart.font_size * 0.9
        width = max(len(r[0]) for r in rows) * size * 0.6
        x, y, w, h = _legend_box(f, len(rows), width)
        out.append(
            f'<rect x="{x:.1f}" y="{y:.1f}" width="{w:.1f}" height="{h:.1f}" fill="#ffffff" '
            'fill-opacity="0.85" stroke="#cccccc"/>'
        )
        for i, (label, color, band) in enumerate(rows):
            ly = y + 4 + (i + 0.5) * size * 1.45
            if band:
                out.append(
                    f'<rect x="{x + 6:.1f}" y="{ly - 4:.1f}" width="20" height="8" fill="{color}" fill-opacity="0.3"/>'
                )
            else:
                out.append(
                    f'<line x1="{x + 6:.1f}" y1="{ly:.1f}" x2="{x + 26:.1f}" y2="{ly:.1f}" stroke="{color}" stroke-width="2"/>'
                )
            out.append(_svg_text(x + 30, ly + size * 0.35, label, size, anchor="start"))
    return out


def figure_svg(panels: Sequence[Chart]) -> bytes:
    """The panels side by side as one standalone SVG document (text kept as text)."""
    width, height = sum(p.width for p in panels), max(p.height for p in panels)
    body, x0 = [], 0.0
    for p in panels:
        body += _svg_panel(p, x0)
        x0 += p.width
    head = (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}" font-family="{FONT}">'
        f'<rect width="{width}" height="{height}" fill="#ffffff"/>'
    )
    return (head + "".join(body) + "</svg>\n").encode("utf-8")


# ---------------------------------------------------------------------------------- PNG

_SCALE = 2  # drawn at twice the size, then averaged down: smooth lines and text


def _bgr(color: str) -> tuple[int, int, int]:
    c = color.lstrip("#")
    return int(c[4:6], 16), int(c[2:4], 16), int(c[0:2], 16)


class _Canvas:
    """An OpenCV image drawn in the chart's pixel coordinates (scaled by ``_SCALE``)."""

    def __init__(self, width: int, height: int) -> None:
        self.img = np.full((height * _SCALE, width * _SCALE, 3), 255, np.uint8)

    @staticmethod
    def _p(x: float, y: float) -> tuple[int, int]:
        return round(x * _SCALE), round(y * _SCALE)

    def line(self, pts: NDArray[np.float64], color: str, width: float = 1.0) -> None:
        import cv2

        poly = np.round(np.asarray(pts) * _SCALE).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(
            self.img, [poly], False, _bgr(color), max(1, round(width * _SCALE)), cv2.LINE_AA
        )

    def dot(self, x: float, y: float, radius: float, color: str) -> None:
        import cv2

        cv2.circle(self.img, self._p(x, y), round(radius * _SCALE), _bgr(color), -1, cv2.LINE_AA)

    def rect(self, x: float, y: float, w: float, h: float, color: str, alpha: float = 1.0) -> None:
        import cv2

        p0, p1 = self._p(x, y), self._p(x + w, y + h)
        if alpha >= 1:
            cv2.rectangle(self.img, p0, p1, _bgr(color), -1)
            return
        region = self.img[p0[1] : p1[1], p0[0] : p1[0]]
        region[:] = (region * (1 - alpha) + np.array(_bgr(color)) * alpha).astype(np.uint8)

    def text(
        self,
        x: float,
        y: float,
        text: str,
        size: float,
        anchor: str = "middle",
        bold: bool = False,
        vertical: bool = False,
    ) -> None:
        """Text with its baseline at ``y``; ``anchor`` as SVG's; ``vertical`` reads upwards."""
        import cv2

        text = text.encode("ascii", "replace").decode("ascii")  # Hershey fonts are ASCII
        scale, thick = size * _SCALE / 30.0, 2 if bold else 1
        (w, h), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, thick)
        patch: NDArray[np.uint8] = np.full((h + base + 2, w + 2, 3), 255, np.uint8)
        cv2.putText(
            patch, text, (1, h + 1), cv2.FONT_HERSHEY_SIMPLEX, scale, (0, 0, 0), thick, cv2.LINE_AA
        )
        if vertical:
            patch = np.ascontiguousarray(np.rot90(patch))  # reads upwards
        ph, pw = patch.shape[:2]
        cx, cy = self._p(x, y)
        if vertical:  # centred on (x, y), reading upwards, its baseline at x
            x0, y0 = cx - pw + base, cy - ph // 2
        else:
            x0 = cx - (pw // 2 if anchor == "middle" else pw if anchor == "end" else 0)
            y0 = cy - h - 1
        H, W = self.img.shape[:2]
        xa, ya, xb, yb = max(x0, 0), max(y0, 0), min(x0 + pw, W), min(y0 + ph, H)
        if xa < xb and ya < yb:
            target = self.img[ya:yb, xa:xb]
            np.minimum(target, patch[ya - y0 : yb - y0, xa - x0 : xb - x0], out=target)

    def encode(self) -> bytes:
        import cv2

        h, w = self.img.shape[:2]
        small = cv2.resize(self.img, (w // _SCALE, h // _SCALE), interpolation=cv2.INTER_AREA)
        ok, png = cv2.imencode(".png", small)
        if not ok:  # pragma: no cover - OpenCV always encodes a uint8 image as PNG
            raise RuntimeError("OpenCV could not encode the chart as PNG")
        return bytes(png.tobytes())


def _png_axes(cv: _Canvas, f: _Frame) -> None:
    c, size = f.chart, f.chart.font_size
    if c.band is not None:
        x0, x1 = (float(v) for v in f.x(np.array(c.band)))
        cv.rect(x0, f.top, x1 - x0, f.bottom - f.top, "#808080", 0.15)
    for v in nice_ticks(*c.xlim):
        x = float(f.x(v))
        cv.line(np.array([[x, f.top], [x, f.bottom]]), _GRID)
        cv.text(x, f.bottom + size + 3, f"{v:g}", size * 0.9)
    for v in nice_ticks(*c.ylim):
        y = float(f.y(v))
        cv.line(np.array([[f.left, y], [f.right, y]]), _GRID)
        cv.text(f.left - 5, y + size * 0.35, f"{v:g}", size * 0.9, anchor="end")
    box = [
        [f.left, f.top],
        [f.right, f.top],
        [f.right, f.bottom],
        [f.left, f.bottom],
        [f.left, f.top],
    ]
    cv.line(np.array(box), "#000000")
    mid_x, mid_y = (f.left + f.right) / 2, (f.top + f.bottom) / 2
    cv.text(mid_x, f.bottom + 2 * size + 8, c.xlabel, size)
    cv.text(f.left - 3.2 * size - 6, mid_y, c.ylabel, size, vertical=True)
    cv.text(mid_x, f.top - 9, c.title, size * 1.1, bold=True)


def _png_panel(cv: _Canvas, chart: Chart, x0: float) -> None:
    f = _frame(chart, x0)
    _png_axes(cv, f)
    for curve in chart.curves:
        for run in _runs(f.x(curve.x), f.y(curve.y)):
            if curve.markers:
                for px, py in run:
                    cv.dot(px, py, 4, curve.color)
            else:
                cv.line(run, curve.color, 1.5)
    rows = _legend_entries(chart)
    if not rows:
        return
    size = chart.font_size * 0.9
    x, y, w, h = _legend_box(f, len(rows), max(len(r[0]) for r in rows) * size * 0.6)
    cv.rect(x, y, w, h, "#ffffff", 0.85)
    cv.line(np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h], [x, y]]), "#cccccc")
    for i, (label, color, band) in enumerate(rows):
        ly = y + 4 + (i + 0.5) * size * 1.45
        if band:
            cv.rect(x + 6, ly - 4, 20, 8, color, 0.3)
        else:
            cv.line(np.array([[x + 6, ly], [x + 26, ly]]), color, 2)
        cv.text(x + 30, ly + size * 0.35, label, size, anchor="start")


def figure_png(panels: Sequence[Chart], path: str | Path) -> Path:
    """Write the panels side by side as a PNG file; returns its path."""
    cv = _Canvas(sum(p.width for p in panels), max(p.height for p in panels))
    x0 = 0.0
    for p in panels:
        _png_panel(cv, p, x0)
        x0 += p.width
    path = Path(path)
    tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    try:
        tmp.write_bytes(cv.encode())
        os.replace(tmp, path)  # a reader never sees half a PNG
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
