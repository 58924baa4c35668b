"""PNG figures drawn with pyqtgraph offscreen and saved with pyqtgraph.exporters.ImageExporter.

Every function takes plain arrays (no simulation objects) and a path, and returns the path.
Call with QT_QPA_PLATFORM=offscreen on a headless machine; a QApplication is created if none.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

FIG_WIDTH_PX = 1000
# one colour per method (and fusion mode), so a method keeps its colour across figures
PALETTE = {"paper": (220, 50, 47), "vfh-nn": (38, 139, 210), "vfh": (133, 153, 0),
           "vfh+": (181, 137, 0), "vfh*": (108, 113, 196), "dwa": (88, 110, 117),
           "paper*": (211, 54, 130),
           "odometry": (203, 75, 22), "reset": (108, 113, 196), "ekf": (42, 161, 152)}
FALLBACK = ((203, 75, 22), (42, 161, 152), (147, 161, 161), (0, 43, 54))
LEGEND_COLUMNS_MAX = 4  # a bar figure's legend wraps into rows of this many entries


def _pg():
    """pyqtgraph with a QApplication alive (white background for print)."""
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    import pyqtgraph as pg
    import pyqtgraph.exporters  # noqa: F401  (registers ImageExporter)

    pg.mkQApp()
    pg.setConfigOptions(antialias=True, background="w", foreground="k")
    return pg


def color(name: str, i: int = 0) -> tuple[int, int, int]:
    return PALETTE.get(name, FALLBACK[i % len(FALLBACK)])


def _plot(title: str, x_label: str, y_label: str, size=(900, 650)):
    pg = _pg()
    widget = pg.PlotWidget(title=title)
    widget.resize(*size)
    item = widget.getPlotItem()
    item.setLabel("bottom", x_label)
    item.setLabel("left", y_label)
    item.showGrid(x=True, y=True, alpha=0.25)
    for side in ("left", "bottom"):
        item.getAxis(side).enableAutoSIPrefix(False)  # "MSE (x0.001)" misreads on a log axis
    return pg, widget, item


def _export(widget, item, path: str | Path, width_px: int = FIG_WIDTH_PX) -> Path:
    pg = _pg()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    widget.show()  # lay out the scene so the exporter sees the final geometry
    pg.QtWidgets.QApplication.processEvents()
    exporter = pg.exporters.ImageExporter(item)
    exporter.parameters()["width"] = int(width_px)
    exporter.export(str(path))
    widget.close()
    widget.deleteLater()
    pg.QtWidgets.QApplication.processEvents()
    return path


def _circle_xy(circles: np.ndarray, n: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """Outlines of (C, 3) circles [x, y, r] as one polyline with NaN breaks."""
    ang = np.linspace(0.0, 2.0 * math.pi, n + 1)
    xs, ys = [], []
    for x, y, r in np.asarray(circles, float).reshape(-1, 3):
        xs.extend(list(x + r * np.cos(ang)) + [np.nan])
        ys.extend(list(y + r * np.sin(ang)) + [np.nan])
    return np.array(xs), np.array(ys)


def draw_map(item, segments: np.ndarray, circles: np.ndarray,
             bounds_m: Sequence[float]) -> None:
    """Static obstacles: (M, 4) segments [x0, y0, x1, y1] and (C, 3) circles, the floor box."""
    pg = _pg()
    seg = np.asarray(segments, float).reshape(-1, 4)
    if len(seg):
        xs = np.column_stack([seg[:, 0], seg[:, 2]]).ravel()
        ys = np.column_stack([seg[:, 1], seg[:, 3]]).ravel()
        item.addItem(pg.PlotDataItem(xs, ys, connect="pairs", pen=pg.mkPen((40, 40, 40), width=2)))
    cx, cy = _circle_xy(circles)
    if len(cx):
        item.addItem(pg.PlotDataItem(cx, cy, connect="finite",
                                     pen=pg.mkPen((40, 40, 40), width=2)))
    x0, y0, x1, y1 = (float(v) for v in bounds_m)
    item.addItem(pg.PlotDataItem([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0],
                                 pen=pg.mkPen((150, 150, 150), width=1)))
    item.setAspectLocked(True)
    item.setXRange(x0, x1, padding=0.02)
    item.setYRange(y0, y1, padding=0.02)


def trajectories_figure(path: str | Path, title: str, segments: np.ndarray, circles: np.ndarray,
                        bounds_m: Sequence[float], start_xy: Sequence[float],
                        goal_xy: Sequence[float], paths: Mapping[str, Sequence[np.ndarray]],
                        human_paths: Sequence[np.ndarray] = (),
                        goal_tolerance_m: float = 0.3, human_radius_m: float = 0.25) -> Path:
    """Trajectories over the map. paths: label -> list of (T, 2) arrays (one per seed);
    human_paths: (T, 2) arrays drawn dashed, the human's body (a disc) where it starts."""
    pg, widget, item = _plot(title, "x [m]", "y [m]")
    item.addLegend(offset=(10, 10))
    draw_map(item, segments, circles, bounds_m)
    for i, (label, runs) in enumerate(paths.items()):
        r, g, b = color(label, i)
        pen = pg.mkPen((r, g, b, 140), width=1.5)
        for k, xy in enumerate(runs):
            xy = np.asarray(xy, float).reshape(-1, 2)
            item.addItem(pg.PlotDataItem(xy[:, 0], xy[:, 1], pen=pen,
                                         name=f"{label} ({len(runs)} seeds)" if k == 0 else None))
    for k, hp in enumerate(human_paths):
        hp = np.asarray(hp, float).reshape(-1, 2)
        if len(hp) and np.ptp(hp, axis=0).max() < 0.01:
            hp = hp[:1]  # a standing human: its disc only, no zero-length path
        item.addItem(pg.PlotDataItem(hp[:, 0], hp[:, 1],
                                     pen=pg.mkPen((120, 60, 160), width=2, style=pg.QtCore.Qt.DashLine),
                                     name="human path" if k == 0 and len(hp) > 1 else None))
        if len(hp):
            hx, hy = _circle_xy(np.array([[hp[0, 0], hp[0, 1], human_radius_m]]))
            item.addItem(pg.PlotDataItem(hx, hy, connect="finite",
                                         pen=pg.mkPen((120, 60, 160), width=2),
                                         fillLevel=None, name="human" if k == 0 else None))
    item.addItem(pg.ScatterPlotItem([start_xy[0]], [start_xy[1]], symbol="s", size=12,
                                    brush=pg.mkBrush(0, 0, 0), name="start"))
    gx, gy = _circle_xy(np.array([[goal_xy[0], goal_xy[1], goal_tolerance_m]]))
    item.addItem(pg.PlotDataItem(gx, gy, connect="finite", pen=pg.mkPen((0, 150, 0), width=2)))
    item.addItem(pg.ScatterPlotItem([goal_xy[0]], [goal_xy[1]], symbol="star", size=16,
                                    brush=pg.mkBrush(0, 170, 0), name="goal"))
    return _export(widget, item, path)


def curve_figure(path: str | Path, title: str, x: np.ndarray, y: np.ndarray, x_label: str,
                 y_label: str, log_y: bool = False, hline: float | None = None,
                 hline_label: str = "") -> Path:
    """One curve y(x), both (N,), optional horizontal reference line (e.g. the paper's MSE)."""
    pg, widget, item = _plot(title, x_label, y_label)
    item.addLegend(offset=(-10, 10))
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if log_y:
        item.setLogMode(y=True)
        y = np.where(y > 0, y, np.nan)
    item.addItem(pg.PlotDataItem(x, y, pen=pg.mkPen(color("paper"), width=2), name=y_label,
                                 connect="finite"))
    if hline is not None:
        level = math.log10(hline) if log_y else hline
        line = pg.InfiniteLine(pos=level, angle=0,
                               pen=pg.mkPen((0, 0, 0), width=1, style=pg.QtCore.Qt.DashLine))
        item.addItem(line)
        item.addItem(pg.PlotDataItem([], [], pen=pg.mkPen((0, 0, 0), style=pg.QtCore.Qt.DashLine),
                                     name=hline_label))
    return _export(widget, item, path)


def band_figure(path: str | Path, title: str, t_s: np.ndarray,
                series: Mapping[str, np.ndarray], x_label: str = "time [s]",
                y_label: str = "position error [m]", log_y: bool = False) -> Path:
    """Median and 10-90 % band over runs. t_s (T,); series: label -> (R, T) (NaN = no sample).

    log_y: logarithmic y axis (values <= 0 are not drawn), for series of very different size.
    """
    pg, widget, item = _plot(title, x_label, y_label)
    item.addLegend(offset=(10, 10))
    if log_y:
        item.setLogMode(y=True)
    t = np.asarray(t_s, float)
    for i, (label, runs) in enumerate(series.items()):
        runs = np.asarray(runs, float).reshape(-1, len(t))
        keep = np.isfinite(runs).any(axis=0)
        tt = t[keep]
        lo, med, hi = np.nanpercentile(runs[:, keep], [10, 50, 90], axis=0)
        if log_y:
            # a band edge at 0 (the start) has no logarithm: start the drawing where all are > 0
            pos = (lo > 0) & (med > 0) & (hi > 0)
            tt, lo, med, hi = tt[pos], lo[pos], med[pos], hi[pos]
        r, g, b = color(label, i)
        low = pg.PlotDataItem(tt, lo, pen=pg.mkPen((r, g, b, 60)))
        high = pg.PlotDataItem(tt, hi, pen=pg.mkPen((r, g, b, 60)))
        item.addItem(low)
        item.addItem(high)
        item.addItem(pg.FillBetweenItem(low, high, brush=pg.mkBrush(r, g, b, 50)))
        item.addItem(pg.PlotDataItem(tt, med, pen=pg.mkPen((r, g, b), width=2),
                                     name=f"{label} (median, 10-90 %)"))
    return _export(widget, item, path)


def bar_figure(path: str | Path, title: str, categories: Sequence[str],
               values: Mapping[str, Sequence[float]], y_label: str) -> Path:
    """Grouped bars: values label -> one value per category (C,)."""
    # room for each label when the categories are few, for each bar when they are many
    n_cat = len(categories)
    width_px = max(1000, 130 * n_cat if n_cat <= 15 else 9 * n_cat * max(len(values), 1))
    pg, widget, item = _plot(title, "", y_label, size=(width_px, 600))
    n = max(len(values), 1)
    # the legend in rows across the top, above the bars (room made by the y range below)
    legend_rows = math.ceil(n / LEGEND_COLUMNS_MAX)
    item.addLegend(offset=(-10, 10), colCount=min(n, LEGEND_COLUMNS_MAX))
    width = 0.8 / n
    for i, (label, vals) in enumerate(values.items()):
        x = np.arange(len(categories)) - 0.4 + width * (i + 0.5)
        item.addItem(pg.BarGraphItem(x=x, height=np.asarray(vals, float), width=width,
                                     brush=pg.mkBrush(*color(label, i)), name=label))
    axis = item.getAxis("bottom")
    axis.setTicks([[(k, c) for k, c in enumerate(categories)]])
    item.setXRange(-0.6, len(categories) - 0.4, padding=0)
    top = max((float(np.nanmax(np.asarray(v, float))) for v in values.values() if len(v)),
              default=1.0)
    headroom = 1.15 + 0.1 * legend_rows  # room for the legend's rows above the highest bar
    item.setYRange(0.0, headroom * top if top > 0 else headroom, padding=0)
    return _export(widget, item, path, width_px)
