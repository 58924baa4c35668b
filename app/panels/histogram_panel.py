"""Polar histogram panel: POD, smoothed POD, threshold, occupied sectors, sector bits, headings.

Two views of the same telemetry:
- a polar view (world frame, 0 deg = +x = right, CCW up): POD and SPOD as closed curves with the
  radius proportional to sqrt(density) (densities span orders of magnitude; the square root keeps
  the threshold circle readable), the threshold circle, occupied sectors shaded, the 8
  robot-relative sector bits as a ring of wedges around the robot's heading, rays for the
  heading, theta_target and theta_steer;
- a chart against world angle (0..360 deg) with the raw values: POD bars, SPOD line, the
  threshold line, occupied sectors shaded, theta_target / theta_steer lines.

Sector k covers world angles [k*alpha, (k+1)*alpha) with alpha = 360 / n_sectors (nav/types.py);
it is drawn at its centre (k + 0.5) * alpha.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtGui import QColor, QPainterPath, QPen, QTransform
from PySide6.QtWidgets import QGraphicsItem, QGraphicsPathItem, QSplitter, QVBoxLayout, QWidget

from app.panels._common import (
    COLOR_BIT_ON,
    COLOR_HEADING,
    COLOR_OCCUPIED,
    COLOR_POD,
    COLOR_SPOD,
    COLOR_STEER,
    COLOR_TARGET,
    COLOR_THRESHOLD,
    ChangeCache,
    deg,
    make_plot,
    nice_ceiling,
)
from app.panels.runs_label import RunsLabel
from app.plot_items import LABEL_Z, MarkLine, PathCurve, PixelText, RectBars, cheap_bounds_pen

N_SECTOR_BITS = 8
CHART_LEFT_AXIS_PX = 54  # room for "20000" and the axis title
SECTOR_BIT_DEG = 22.5  # the network's robot-relative wedges (paper 3.1)
_BIT_RING = (1.04, 1.16)  # sector-bit ring, as fractions of the polar view's outer radius
_RAY_EXTENT = 1.2  # heading rays reach past the bit ring
# Where each ring's label sits [deg, CCW from +x], inner to outer: on one ray the labels of
# the rings at 0.5, 0.71 and 1.0 of the radius overlapped in a small view; fanned out, the
# rings' heights at these angles are a third of the radius apart.
_RING_LABEL_DEG = (150.0, 125.0, 100.0)
LABEL_BACKGROUND = (0, 0, 0, 180)  # behind the plots' labels: the views' black, a little see-through


def sector_centres_deg(n_sectors: int) -> np.ndarray:
    """(n_sectors,) world angle [deg] of each sector's centre."""
    alpha = 360.0 / n_sectors
    return (np.arange(n_sectors) + 0.5) * alpha


def polar_radius(values: np.ndarray) -> np.ndarray:
    """The polar view's radius for densities (any shape): sqrt, negative values clamp to 0."""
    return np.sqrt(np.clip(np.asarray(values, dtype=float), 0.0, None))


SCALE_SHRINK_BELOW = 0.3  # the scale shrinks when the top falls below this share of it
SHRUNK_HEADROOM = 2.0  # a shrunk scale leaves room for the top to double before it grows
# ... and only after the top has stayed below that share for this long (sim time): each run of
# default.json starts with a low peak, so the scale kept from the last run shrank on its first
# frame and grew back twice, and each change lays the chart's axis out again (~3 ms).
SCALE_SHRINK_AFTER_S = 10.0


def scale_for(top: float, current: float | None, may_shrink: bool = True) -> float:
    """The density scale (the chart's top, 1-2-5 steps) for a histogram whose largest value
    is `top`: nice_ceiling(top), except that a `current` scale is kept while top stays
    between SCALE_SHRINK_BELOW of it and it, and shrinks to nice_ceiling(SHRUNK_HEADROOM *
    top) below that (a peak wavering about a step would otherwise move the axes on every
    frame: on default.json one that swings between 1400 and 2100 flipped 2000 <-> 5000).
    `may_shrink` False keeps a larger current scale (the top has not been low for long)."""
    if current is not None and top <= current:
        if top >= SCALE_SHRINK_BELOW * current or not may_shrink:
            return current
        return min(current, nice_ceiling(SHRUNK_HEADROOM * top))
    return nice_ceiling(top)


def _closed_polar(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x, y (n+1,) of a closed polar curve through sector centres at radius polar_radius."""
    angles = np.radians(sector_centres_deg(values.size))
    r = polar_radius(values)
    x, y = r * np.cos(angles), r * np.sin(angles)
    return np.append(x, x[0]), np.append(y, y[0])


def wedges_path(r0: float, r1: float, starts_rad: np.ndarray, ends_rad: np.ndarray,
                n: int = 8) -> QPainterPath:
    """Annular wedges r0..r1 between starts_rad[k] and ends_rad[k] (CCW), each a closed
    subpath of one QPainterPath (all wedges in one numpy pass: they are redrawn every step)."""
    starts = np.asarray(starts_rad, dtype=float).ravel()
    ends = np.asarray(ends_rad, dtype=float).ravel()
    if starts.size == 0:
        return QPainterPath()
    t = np.linspace(0.0, 1.0, n)
    angles = starts[:, None] + (ends - starts)[:, None] * t[None, :]  # (k, n)
    radii = np.concatenate([np.full(n, r1), np.full(n, r0), [r1]])
    around = np.concatenate([angles, angles[:, ::-1], angles[:, :1]], axis=1)  # (k, 2n + 1)
    x = (radii[None, :] * np.cos(around)).ravel()
    y = (radii[None, :] * np.sin(around)).ravel()
    connect = np.tile(np.concatenate([np.ones(2 * n, dtype=np.int32), [0]]).astype(np.int32),
                      starts.size)
    return pg.arrayToQPath(x, y, connect=connect)


def _path_item(fill: tuple[int, ...] | None, outline: tuple[int, ...] | None) -> QGraphicsPathItem:
    item = QGraphicsPathItem()
    item.setBrush(pg.mkBrush(fill) if fill else pg.mkBrush(None))
    item.setPen(cheap_bounds_pen(QPen(QColor(*outline)) if outline else QPen(Qt.PenStyle.NoPen)))
    return item


class HistogramPanel(QWidget):
    """Shows one step's polar histogram. Entry points: set_step(record), clear()."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._cache = ChangeCache()
        self.outer_radius = 1.0  # polar view radius [sqrt(density)], set per step

        self.polar = make_plot("polar POD (r ∝ √density)")
        self.polar.setAspectLocked(True)
        self.polar.hideAxis("left")
        self.polar.hideAxis("bottom")
        self.polar.showGrid(x=False, y=False)
        self.polar.setMouseEnabled(x=False, y=False)
        # Live items are drawn by Qt alone (app/plot_items.py): a frame runs no Python paint.
        self._rings = [PathCurve(pen=pg.mkPen((90, 90, 90), width=1)) for _ in range(3)]
        # The ring values lie over the live POD curves, on a dark box, so that a peak crossing
        # a label (the densest sector is often where the labels are) does not make it unreadable.
        self._ring_labels = [PixelText(color=(170, 170, 170), anchor=(0, 1),
                                       background=LABEL_BACKGROUND) for _ in range(3)]
        for ring, label in zip(self._rings, self._ring_labels, strict=True):
            label.setZValue(LABEL_Z)
            self.polar.addItem(ring)
            self.polar.addItem(label)
        self.occupied_polar = _path_item(COLOR_OCCUPIED, None)
        self.polar.addItem(self.occupied_polar)
        self.bits_on_item = _path_item(COLOR_BIT_ON, (230, 230, 230))
        self.bits_off_item = _path_item(None, (150, 150, 150))
        self.polar.addItem(self.bits_on_item)
        self.polar.addItem(self.bits_off_item)
        # 1-px live curves: a wider line costs the raster engine several times more per frame.
        self.pod_polar = PathCurve(pen=pg.mkPen(COLOR_POD, width=1), name="POD")
        self.spod_polar = PathCurve(pen=pg.mkPen(COLOR_SPOD, width=1), name="SPOD")
        self.threshold_circle = PathCurve(
            pen=pg.mkPen(COLOR_THRESHOLD, width=1.5, style=pg.QtCore.Qt.PenStyle.DashLine),
            name="threshold")
        self.heading_ray = PathCurve(
            pen=pg.mkPen(COLOR_HEADING, width=1, style=pg.QtCore.Qt.PenStyle.DotLine),
            name="heading")
        self.target_ray = PathCurve(pen=pg.mkPen(COLOR_TARGET, width=1), name="θ target")
        self.steer_ray = PathCurve(pen=pg.mkPen(COLOR_STEER, width=1), name="θ steer")
        for item in (self.pod_polar, self.spod_polar, self.threshold_circle, self.heading_ray,
                     self.target_ray, self.steer_ray):
            self.polar.addItem(item)
        # The scale's rings and the (dashed, 1.5 px) threshold circle change only with the
        # scale: kept as pixmaps Qt blits while the live curves over them are redrawn.
        for item in (*self._rings, self.threshold_circle):
            item.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)

        self.chart = make_plot("POD / SPOD by sector", "world angle [deg]", "density")
        # No legend: the line under the plots names POD, SPOD and the threshold in their
        # colours, and a legend in the corner lay under the target / steer marks' labels.
        self.chart.setXRange(0, 360, padding=0.01)
        # Labels every 90 deg, and the 45s between them only where the axis has room for them
        # (pyqtgraph drops a minor level's text that would crowd: "135180" in a narrow dock).
        self.chart.getAxis("bottom").setTicks([[(a, str(a)) for a in range(0, 361, 90)],
                                               [(a, str(a)) for a in range(45, 360, 90)]])
        # A fixed width: the density labels ("500", "5000") would resize the axis, and with it
        # the whole chart, each time the scale moves.
        self.chart.getAxis("left").setWidth(CHART_LEFT_AXIS_PX)
        self.occupied_bars = RectBars(x=[0.0], height=[0.0], width=5.0,
                                     brush=pg.mkBrush(COLOR_OCCUPIED))
        self.chart.addItem(self.occupied_bars)
        # The POD bars: one filled path (a BarGraphItem rebuilt its QPicture on every step).
        self.pod_bars = RectBars(x=[0.0], height=[0.0], width=4.0,
                                brush=pg.mkBrush(*COLOR_POD, 160))
        self.chart.addItem(self.pod_bars)
        # A thin line over the bars outlines the POD series; SPOD is a line alone.
        self.pod_curve = PathCurve(pen=pg.mkPen(COLOR_POD, width=1), name="POD")
        self.spod_curve = PathCurve(pen=pg.mkPen(COLOR_SPOD, width=1), name="SPOD")
        for item in (self.pod_curve, self.spod_curve):
            self.chart.addItem(item)
        # Marks across the fixed ranges (app/plot_items.MarkLine): an InfiniteLine moved its
        # label through Python on every step and repainted the chart twice.
        self.threshold_line = MarkLine(
            self.chart, pg.mkPen(COLOR_THRESHOLD, width=1.5, style=pg.QtCore.Qt.PenStyle.DashLine),
            vertical=False, label="threshold", color=COLOR_THRESHOLD, position=0.02,
            anchor=(0.0, 1.0), background=LABEL_BACKGROUND)
        self.threshold_line.set_span(0.0, 360.0)
        self.threshold_line.line.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)
        self.target_line = MarkLine(self.chart, pg.mkPen(COLOR_TARGET, width=2), vertical=True,
                                    label="target", color=COLOR_TARGET, position=0.9,
                                    anchor=(0.0, 0.5), background=LABEL_BACKGROUND)
        self.steer_line = MarkLine(self.chart, pg.mkPen(COLOR_STEER, width=2), vertical=True,
                                   label="steer", color=COLOR_STEER, position=0.7,
                                   anchor=(0.0, 0.5), background=LABEL_BACKGROUND)

        # Rewritten every step: a LiveLabel repaints itself without re-laying out the dock.
        self.summary = RunsLabel("no step yet", lines=3)
        splitter = QSplitter()
        splitter.addWidget(self.polar)
        splitter.addWidget(self.chart)
        splitter.setSizes([300, 400])
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(splitter, 1)
        layout.addWidget(self.summary)
        self.clear()

    # ----- public API -------------------------------------------------------------------
    def set_step(self, record: Any) -> None:
        """Show `record.telemetry` (a NavTelemetry); a record without telemetry changes nothing."""
        tel = record.telemetry
        if tel is None:
            return
        pod = np.asarray(tel.pod, dtype=float)
        spod = np.asarray(tel.spod, dtype=float)
        binary = np.asarray(tel.pod_binary, dtype=bool)
        threshold = float(tel.pod_threshold)
        if not (pod.shape == spod.shape == binary.shape and pod.ndim == 1 and pod.size > 0):
            raise ValueError(f"telemetry.pod/spod/pod_binary: need equal 1-D shapes, got "
                             f"{pod.shape}, {spod.shape}, {binary.shape}")
        finite = np.concatenate([pod[np.isfinite(pod)], spod[np.isfinite(spod)], [threshold]])
        top = max(float(finite.max()), 1e-9)
        may_shrink = self._low_for_long(top, float(tel.time_s))
        # (with may_shrink: a histogram that stays the same still gets its shrunk scale)
        histogram_changed = self._cache.changed("hist", (pod.tobytes(), spod.tobytes(),
                                                        binary.tobytes(), threshold, may_shrink))
        if histogram_changed:
            self._draw_histogram(pod, spod, binary, threshold, top, may_shrink)
        heading = float(tel.pose.heading_rad)
        bits = np.asarray(tel.sector_bits, dtype=float).ravel()
        if self._cache.changed("bits", (bits.tobytes(), heading, self.outer_radius)):
            self._draw_bits(bits, heading)
        angles = (heading, float(tel.theta_target_rad), float(tel.theta_steer_rad))
        if self._cache.changed("angles", (angles, self.outer_radius)):
            self._draw_angles(*angles)
        if self._cache.changed("marks shown", True):
            for mark in (self.threshold_line, self.target_line, self.steer_line):
                mark.setVisible(True)
        occupied = int(binary.sum())
        # The names in their curves' colours, shaped once; only the numbers are new text.
        self.summary.set_runs((
            (("t =", None), (f"{tel.time_s:.1f}", None), ("s", None)),
            (("POD", COLOR_POD), ("SPOD", COLOR_SPOD)),
            (("threshold", COLOR_THRESHOLD), (f"{threshold:g}", None)),
            (("occupied sectors", None), (f"{occupied}/{binary.size}", None)),
            (("sector bits", None), ("".join(str(int(b)) for b in bits), None),
             ("(right→left)", None)),
            (("θ target", COLOR_TARGET), (f"{deg(tel.theta_target_rad):+.1f}°", None)),
            (("θ steer", COLOR_STEER), (f"{deg(tel.theta_steer_rad):+.1f}°", None))))

    def clear(self) -> None:
        self._cache.clear()
        # The density scale drawn (scale_for) outlives a reset: the next run's first steps
        # keep it while their top is within its band, instead of re-laying out the axis.
        self._scale: float | None = getattr(self, "_scale", None)
        self._low_since_s: float | None = None  # sim time the top fell below the shrink band
        for item in (self.pod_polar, self.spod_polar, self.heading_ray,
                     self.target_ray, self.steer_ray, self.pod_curve, self.spod_curve):
            item.setData([], [])
        # The scale's rings, their labels and the threshold circle are hidden, not emptied: a
        # new run of the same scenario (at "max" every 3-5 frames) mostly draws the same
        # scale again, and its first frame then only shows them (_draw_histogram).
        for item in self._scale_items():
            item.setVisible(False)
        self.occupied_polar.setPath(QPainterPath())
        self.bits_on_item.setPath(QPainterPath())
        self.bits_off_item.setPath(QPainterPath())
        self._bits_drawn: tuple[Any, ...] | None = None  # (bits, r0, r1) of the wedges
        self.pod_bars.setOpts(x=[0.0], height=[0.0])
        self.occupied_bars.setOpts(x=[0.0], height=[0.0])
        self.threshold_line.setValue(0.0)
        # No step, no marks: at 0 the three names lay on top of each other.
        for mark in (self.threshold_line, self.target_line, self.steer_line):
            mark.setVisible(False)
        self.summary.setText("no step yet")

    def cleanup(self) -> None:
        """Nothing to disconnect: the panel only receives calls."""

    # ----- drawing ----------------------------------------------------------------------
    def _low_for_long(self, top: float, time_s: float) -> bool:
        """Has the top stayed below the current scale's shrink band for SCALE_SHRINK_AFTER_S
        of sim time (a scale may shrink)? A step back in time (a scrub, a new run) restarts
        the count."""
        low = self._scale is not None and top < SCALE_SHRINK_BELOW * self._scale
        if not low:
            self._low_since_s = None
            return False
        if self._low_since_s is None or time_s < self._low_since_s:
            self._low_since_s = time_s
        return time_s - self._low_since_s >= SCALE_SHRINK_AFTER_S

    def _draw_histogram(self, pod: np.ndarray, spod: np.ndarray, binary: np.ndarray,
                        threshold: float, top: float, may_shrink: bool = True) -> None:
        n = pod.size
        alpha = 360.0 / n
        centres = sector_centres_deg(n)
        # The scale moves in 1-2-5 steps, so axes and rings stay still from step to step and
        # are redrawn only when the scale really changes (scale_for: it grows at once and
        # shrinks only when the top has stayed well below it for a while).
        scale = scale_for(top, self._scale, may_shrink)
        self._scale = scale
        if self._cache.changed("scale", (scale, threshold, n)):
            if (scale, threshold, n) != getattr(self, "_scale_drawn", None):
                self._draw_scale(scale, threshold)
                self._scale_drawn = (scale, threshold, n)
            else:  # the scale hidden by clear(): shown again as it was drawn
                self.threshold_line.setValue(threshold)
            for item in self._scale_items():
                item.setVisible(True)
        # Chart: raw values.
        self.pod_curve.setData(centres, pod)
        self.spod_curve.setData(centres, spod)
        self.pod_bars.setOpts(x=centres, height=np.nan_to_num(pod), width=alpha * 0.8)
        if self._cache.changed("binary", binary):
            self.occupied_bars.setOpts(x=centres, height=np.where(binary, scale * 1.1, 0.0),
                                       width=alpha)
            occupied = np.flatnonzero(binary)
            self.occupied_polar.setPath(wedges_path(0.0, self.outer_radius,
                                                    np.radians(occupied * alpha),
                                                    np.radians((occupied + 1) * alpha), n=3))
        # Polar view: radius = sqrt(density).
        self.pod_polar.setData(*_closed_polar(pod))
        self.spod_polar.setData(*_closed_polar(spod))

    def _scale_items(self) -> list[Any]:
        """What a density scale draws in the polar view: rings, their labels, the threshold
        circle."""
        return [*self._rings, *self._ring_labels, self.threshold_circle]

    def _draw_scale(self, scale: float, threshold: float) -> None:
        """Rings, threshold marks and view ranges for a density scale (the chart's top)."""
        self._cache.changed("binary", None)  # occupied wedges depend on the outer radius
        self.outer_radius = float(polar_radius(np.array(scale)))
        self.threshold_line.setValue(threshold)
        self.chart.setYRange(0.0, scale * 1.1, padding=0.02)
        for line in (self.target_line, self.steer_line):
            line.set_span(0.0, scale * 1.1)
        circle = np.linspace(0.0, 2.0 * math.pi, 121)
        r_thr = float(polar_radius(np.array(threshold)))
        self.threshold_circle.setData(r_thr * np.cos(circle), r_thr * np.sin(circle))
        for ring, label, fraction, label_deg in zip(self._rings, self._ring_labels,
                                                    (0.25, 0.5, 1.0), _RING_LABEL_DEG, strict=True):
            value = scale * fraction  # ring at sqrt(value): labelled with the density it marks
            r = float(polar_radius(np.array(value)))
            ring.setData(r * np.cos(circle), r * np.sin(circle))
            label.setText(f"{value:g}")
            label.setPos(r * math.cos(math.radians(label_deg)),
                         r * math.sin(math.radians(label_deg)))
        extent = self.outer_radius * (_RAY_EXTENT + 0.05)
        self.polar.setRange(xRange=(-extent, extent), yRange=(-extent, extent), padding=0.0)

    def _draw_bits(self, bits: np.ndarray, heading_rad: float) -> None:
        """The sector-bit wedges, made in the robot's frame (bit 0 from -90 deg) when the bits
        or the scale change, and turned to the heading by the items' transform (the heading
        changes on every step, the bits seldom)."""
        r0, r1 = (f * self.outer_radius for f in _BIT_RING)
        shown = np.asarray(bits[:N_SECTOR_BITS], dtype=float)
        key = (shown.tobytes(), r0, r1)
        if key != self._bits_drawn:
            starts = np.radians(-90.0 + SECTOR_BIT_DEG * np.arange(shown.size))
            ends = starts + math.radians(SECTOR_BIT_DEG)
            lit = shown != 0
            self.bits_on_item.setPath(wedges_path(r0, r1, starts[lit], ends[lit]))
            self.bits_off_item.setPath(wedges_path(r0, r1, starts[~lit], ends[~lit]))
            self._bits_drawn = key
        turn = QTransform()
        turn.rotateRadians(heading_rad)
        self.bits_on_item.setTransform(turn)
        self.bits_off_item.setTransform(turn)

    def _draw_angles(self, heading_rad: float, target_rad: float, steer_rad: float) -> None:
        r = self.outer_radius * _RAY_EXTENT
        for item, angle in ((self.heading_ray, heading_rad), (self.target_ray, target_rad),
                            (self.steer_ray, steer_rad)):
            item.setData([0.0, r * math.cos(angle)], [0.0, r * math.sin(angle)])
        self.target_line.setValue(deg(target_rad) % 360.0)
        self.steer_line.setValue(deg(steer_rad) % 360.0)
