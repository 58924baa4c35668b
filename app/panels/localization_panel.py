"""Localisation panel: position and heading error over time.

With ground truth (simulation): |fused estimate - truth|, |dead reckoning - truth| (the error of
the `odometry` fusion mode) and |GPS fix - truth| at the steps that had a fix; heading errors
wrap_to_pi(estimate - truth) for the fused and dead-reckoning headings, in degrees.
Without ground truth (a real robot, true_pose None): |GPS fix - estimate| and
wrap_to_pi(compass - estimate heading) instead, and the panel says so.

A record appends only when its index is above the last one appended; an older record (the
timeline being scrubbed back) moves a cursor to its time instead. Series are bounded: beyond
MAX_POINTS points the older half is thinned by two, so memory stays flat on long runs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtGui import QFontMetrics
from PySide6.QtWidgets import QLabel, QSizePolicy, QVBoxLayout, QWidget

from app.panels._common import COLOR_DR, COLOR_FUSED, COLOR_GPS, LiveLabel, make_plot, nice_ceiling
from app.plot_items import MarkerSeries, PathCurve, peak_decimated
from nav.geometry import wrap_to_pi, wrap_to_pi_array

MAX_POINTS = 20_000  # per series; 33 min at 10 Hz before the first thinning
# The error axes start at these tops (a run's first steps have errors of a few mm and
# hundredths of a degree: zooming in on them laid both plots out again at each 1-2-5 step)
# and grow in 1-2-5 steps from there, so a tick label has 4 characters at most ("0.05",
# "-0.4", "-200": a heading error is at most 180 deg).
POSITION_ERROR_TOP_MIN_M = 0.05
HEADING_ERROR_TOP_MIN_DEG = 0.5
WIDEST_ERROR_TICK_LABEL = "-0.5"
MAX_DRAWN_POINTS = 2_000  # a longer series is drawn peak-decimated (wider than any plot in px)


def _key_entry(color: tuple[int, int, int], mark: str, name: str) -> str:
    r, g, b = color
    return f"<span style='color:rgb({r},{g},{b})'>{mark}</span>&nbsp;{name}"


class Series:
    """Growable (t, value) arrays with an upper bound on their length."""

    def __init__(self, max_points: int = MAX_POINTS) -> None:
        self.max_points = max_points
        self._t = np.empty(256)
        self._v = np.empty(256)
        self.n = 0
        self.version = 0  # bumped on every change, so views redraw only changed series

    def append(self, t: float, v: float) -> None:
        if self.n == self._t.size:
            self._t = np.resize(self._t, 2 * self.n)
            self._v = np.resize(self._v, 2 * self.n)
        self._t[self.n] = t
        self._v[self.n] = v
        self.n += 1
        self.version += 1
        if self.n > self.max_points:
            # Thin the older half by two: recent history keeps full resolution.
            half = self.n // 2
            keep = np.concatenate([np.arange(0, half, 2), np.arange(half, self.n)])
            m = keep.size
            self._t[:m] = self._t[keep]
            self._v[:m] = self._v[keep]
            self.n = m

    def extend(self, t: np.ndarray, v: np.ndarray) -> None:
        """Append many points at once (the steps a frame at "max" did not draw); the same
        series as appending them one by one."""
        t = np.asarray(t, dtype=float).ravel()
        v = np.asarray(v, dtype=float).ravel()
        if t.shape != v.shape:
            raise ValueError(f"extend: t and v need equal lengths, got {t.size} and {v.size}")
        if self.n + t.size > self.max_points:  # thinning on the way: exactly as append does
            for ti, vi in zip(t.tolist(), v.tolist(), strict=True):
                self.append(ti, vi)
            return
        if t.size == 0:
            return
        if self.n + t.size > self._t.size:
            size = max(2 * self._t.size, self.n + t.size)
            self._t = np.resize(self._t, size)
            self._v = np.resize(self._v, size)
        self._t[self.n:self.n + t.size] = t
        self._v[self.n:self.n + t.size] = v
        self.n += t.size
        self.version += 1

    @property
    def t(self) -> np.ndarray:
        return self._t[:self.n]

    @property
    def v(self) -> np.ndarray:
        return self._v[:self.n]

    def clear(self) -> None:
        self.n = 0
        self.version += 1


def _finite_max(values: np.ndarray) -> float:
    """The largest finite value, 0 for none."""
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size else 0.0


class LocalizationPanel(QWidget):
    """Entry points: set_step(record), clear()."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._last_index: int | None = None
        self._drawn: dict[int, int] = {}  # id(curve) -> Series.version last drawn
        self._ranges: tuple[float, float, float] | None = None  # (t, position, heading) tops
        # The tops of the last run: a reset keeps them, so the next run (most often of the
        # same scenario, seconds long at "max") does not lay the axes out again at each 1-2-5
        # step; forget_ranges() (a new scenario) starts from the smallest again.
        self._range_floor: tuple[float, float, float] | None = None
        self.has_truth: bool | None = None
        self.fused_error = Series()  # [m]
        self.dr_error = Series()  # [m]
        self.gps_error = Series()  # [m]; without truth: |GPS fix - estimate|
        self.fused_heading_error = Series()  # [deg]; without truth: compass - estimate
        self.dr_heading_error = Series()  # [deg]

        # 1-px pens: the raster engine draws a wider line several times slower, and these
        # curves are drawn on every frame (2 plots: 4.5 -> 3.1 ms a repaint, offscreen).
        # The error lines are PathCurves (app/plot_items.py): Qt paints them without Python.
        self.position_plot = make_plot("Position error", "time [s]", "error [m]")
        self.fused_curve = PathCurve(pen=pg.mkPen(COLOR_FUSED, width=1), name="fused")
        self.dr_curve = PathCurve(pen=pg.mkPen(COLOR_DR, width=1), name="dead reckoning")
        # The GPS fixes: 4-px dots, one MarkerSeries (a scatter's paint and setData ran
        # Python on every frame: ~1.5 ms of the panel's update and repaint).
        self.gps_curve = MarkerSeries(4, brush=COLOR_GPS)
        self.gps_curve.attach(self.position_plot)
        self.heading_plot = make_plot("Heading error", "time [s]", "error [deg]")
        self.heading_plot.setXLink(self.position_plot)
        # Both value axes reserve the room of the widest label they show: the two time axes
        # line up, and a label that gets wider as the range grows (0.5 -> 0.05) no longer lays
        # both plots out again (their x ranges are linked) and shifts the curves sideways.
        for plot in (self.position_plot, self.heading_plot):
            axis = plot.getAxis("left")
            font = axis.style.get("tickFont") or axis.font()
            axis.setStyle(autoExpandTextSpace=False, tickTextWidth=QFontMetrics(font)
                          .horizontalAdvance(WIDEST_ERROR_TICK_LABEL) + 2)
        self.fused_heading_curve = PathCurve(pen=pg.mkPen(COLOR_FUSED, width=1), name="fused")
        self.dr_heading_curve = PathCurve(pen=pg.mkPen(COLOR_DR, width=1), name="dead reckoning")
        for plot, curves in ((self.position_plot, (self.fused_curve, self.dr_curve)),
                             (self.heading_plot, (self.fused_heading_curve,
                                                  self.dr_heading_curve))):
            for curve in curves:
                plot.addItem(curve)
        self.cursors = [pg.InfiniteLine(angle=90, pen=pg.mkPen((230, 230, 230), width=1,
                                                               style=pg.QtCore.Qt.PenStyle.DashLine))
                        for _ in range(2)]
        self.position_plot.addItem(self.cursors[0])
        self.heading_plot.addItem(self.cursors[1])
        self.notice = QLabel("")
        self.notice.setWordWrap(True)
        # one key for both plots, above them: an in-plot legend covers the curves of a plot
        # ~250 px wide and 100 px high (a laptop's dock). One line that never widens the dock
        # (a wrapped label would make the scroll area ask for its height at a narrow width)
        self.key = QLabel("")
        self.key.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Fixed)
        self.readout = LiveLabel("no step yet")  # rewritten every step
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.notice)
        layout.addWidget(self.key)
        layout.addWidget(self.position_plot, 3)
        layout.addWidget(self.heading_plot, 2)
        layout.addWidget(self.readout)
        self.clear()

    # ----- public API -------------------------------------------------------------------
    @property
    def cursor_time_s(self) -> float | None:
        """Time of the scrub cursor, None while showing the live (latest) step."""
        return self.cursors[0].value() if self.cursors[0].isVisible() else None

    # The binding hands over every step the frames skipped (add_steps): the error curves
    # have a point per step at any speed, not one per drawn frame.
    takes_every_step = True

    def add_steps(self, records: Any) -> None:
        """Steps not drawn (several run between two frames at high speed): add their
        errors to the series; the next set_step draws them. Simulated steps (with truth)
        go in at once, with numpy (~50 of them a frame at "max"); others one by one."""
        last = self._last_index
        new = [r for r in records if r.telemetry is not None and (last is None or r.index > last)]
        if not new:
            return
        if self.has_truth is False or any(r.true_pose is None for r in new):
            for record in new:
                self._append(record)
            return
        self._set_mode(True)
        self._last_index = int(new[-1].index)
        # per step: time, then (x, y, heading) of the fused estimate, the dead reckoning and
        # the truth (one pass over the records: ~90 of them a frame at "max")
        rows = np.array([(r.time_s, e.x_m, e.y_m, e.heading_rad, d.x_m, d.y_m, d.heading_rad,
                          p.x_m, p.y_m, p.heading_rad)
                         for r, e, d, p in ((r, r.telemetry.pose,
                                             r.telemetry.dead_reckoning_pose, r.true_pose)
                                            for r in new)], dtype=float)
        t, est, dr, true = rows[:, 0], rows[:, 1:4], rows[:, 4:7], rows[:, 7:10]
        self.fused_error.extend(t, np.hypot(est[:, 0] - true[:, 0], est[:, 1] - true[:, 1]))
        self.dr_error.extend(t, np.hypot(dr[:, 0] - true[:, 0], dr[:, 1] - true[:, 1]))
        fixes = [(k, r.telemetry.gps_fix) for k, r in enumerate(new)
                 if r.telemetry.gps_fix is not None]
        if fixes:
            rows = np.array([k for k, _ in fixes])
            xy = np.array([fix for _, fix in fixes], dtype=float)
            self.gps_error.extend(t[rows], np.hypot(xy[:, 0] - true[rows, 0],
                                                    xy[:, 1] - true[rows, 1]))
        self.fused_heading_error.extend(
            t, np.degrees(wrap_to_pi_array(est[:, 2] - true[:, 2])))
        self.dr_heading_error.extend(t, np.degrees(wrap_to_pi_array(dr[:, 2] - true[:, 2])))

    def set_step(self, record: Any) -> None:
        tel = record.telemetry
        if tel is None:
            return
        index = int(record.index)
        if self._last_index is not None and index <= self._last_index:
            for cursor in self.cursors:
                cursor.setValue(float(record.time_s))
                cursor.setVisible(index < self._last_index)
            self.readout.setText(self._readout(record) + (
                "  (scrubbed back)" if index < self._last_index else ""))
            return
        self._append(record)
        self._redraw()
        for cursor in self.cursors:
            cursor.setVisible(False)
        self.readout.setText(self._readout(record))

    def _append(self, record: Any) -> None:
        tel = record.telemetry
        truth = record.true_pose is not None
        if self.has_truth is not None and truth != self.has_truth:
            self._clear_series()  # a different session kind: do not mix the two meanings
        self._set_mode(truth)
        self._last_index = int(record.index)
        t = float(record.time_s)
        est = tel.pose
        if truth:
            true = record.true_pose
            self.fused_error.append(t, math.hypot(est.x_m - true.x_m, est.y_m - true.y_m))
            dr = tel.dead_reckoning_pose
            self.dr_error.append(t, math.hypot(dr.x_m - true.x_m, dr.y_m - true.y_m))
            if tel.gps_fix is not None:
                gx, gy = tel.gps_fix
                self.gps_error.append(t, math.hypot(gx - true.x_m, gy - true.y_m))
            self.fused_heading_error.append(
                t, math.degrees(wrap_to_pi(est.heading_rad - true.heading_rad)))
            self.dr_heading_error.append(
                t, math.degrees(wrap_to_pi(dr.heading_rad - true.heading_rad)))
        else:
            if tel.gps_fix is not None:
                gx, gy = tel.gps_fix
                self.gps_error.append(t, math.hypot(gx - est.x_m, gy - est.y_m))
            compass = record.frame.compass_heading_rad
            if compass is not None:
                self.fused_heading_error.append(
                    t, math.degrees(wrap_to_pi(compass - est.heading_rad)))

    def clear(self) -> None:
        self._range_floor = self._ranges
        self._clear_series()
        self.has_truth = None
        self._set_mode(True)
        self.notice.setText("")
        self.notice.setVisible(False)
        for cursor in self.cursors:
            cursor.setVisible(False)
        self.readout.setText("no step yet")

    def forget_ranges(self) -> None:
        """Axis ranges from the data alone again (another scenario: the old extent says
        nothing about the next run)."""
        self._range_floor = None
        self._set_ranges()

    def cleanup(self) -> None:
        """Nothing to disconnect: the panel only receives calls."""

    # ----- internals --------------------------------------------------------------------
    def _clear_series(self) -> None:
        self._last_index = None
        for series in (self.fused_error, self.dr_error, self.gps_error,
                       self.fused_heading_error, self.dr_heading_error):
            series.clear()
        self._redraw()

    def _set_mode(self, truth: bool) -> None:
        if truth == self.has_truth:
            return
        self.has_truth = truth
        self.position_plot.setTitle("Position error (− truth)" if truth else
                                    "Position residual (GPS fix − estimate)", size="9pt")
        self.heading_plot.setTitle("Heading error (− truth)" if truth else
                                   "Heading residual (compass − estimate)", size="9pt")
        for curve in (self.fused_curve, self.dr_curve, self.dr_heading_curve):
            curve.setVisible(truth)  # without truth only the residuals are drawn
        entries = ([_key_entry(COLOR_FUSED, "━", "fused"),
                    _key_entry(COLOR_DR, "━", "dead reckoning"),
                    _key_entry(COLOR_GPS, "●", "GPS fix")] if truth else
                   [_key_entry(COLOR_GPS, "●", "GPS fix − estimate"),
                    _key_entry(COLOR_FUSED, "━", "compass − estimate")])
        self.key.setText("&nbsp;&nbsp; ".join(entries))
        self.notice.setText("" if truth else
                            "<b>No ground truth (real robot)</b>: showing the residual between "
                            "the GPS fix and the estimate, and compass − estimated heading.")
        self.notice.setVisible(not truth)

    def _redraw(self) -> None:
        """setData only for the series that changed since the last redraw."""
        for curve, series in ((self.fused_curve, self.fused_error), (self.dr_curve, self.dr_error),
                              (self.gps_curve, self.gps_error),
                              (self.fused_heading_curve, self.fused_heading_error),
                              (self.dr_heading_curve, self.dr_heading_error)):
            if self._drawn.get(id(curve)) != series.version:
                if isinstance(curve, PathCurve):  # long runs: decimated to the pixel width
                    curve.setData(*peak_decimated(series.t, series.v, MAX_DRAWN_POINTS))
                else:
                    curve.setData(series.t, series.v)
                self._drawn[id(curve)] = series.version
        self._set_ranges()

    def _set_ranges(self) -> None:
        """Axis ranges that grow in 1-2-5 steps (time, |error|) instead of auto-ranging: an
        axis whose range moves on every step is laid out and drawn again on every frame."""
        series = (self.fused_error, self.dr_error, self.gps_error)
        headings = (self.fused_heading_error, self.dr_heading_error)
        t_end = max((s.t[-1] for s in series + headings if s.n), default=0.0)
        t_top = nice_ceiling(max(t_end, 1.0) * 1.05)
        pos_top = max(nice_ceiling(max(_finite_max(s.v) for s in series) * 1.1 or 0.1),
                      POSITION_ERROR_TOP_MIN_M)
        head_top = max(nice_ceiling(max(_finite_max(np.abs(s.v)) for s in headings) * 1.1
                                    or 1.0), HEADING_ERROR_TOP_MIN_DEG)
        ranges = (t_top, pos_top, head_top)
        if self._range_floor is not None:
            ranges = tuple(max(a, b) for a, b in zip(ranges, self._range_floor, strict=True))
        t_top, pos_top, head_top = ranges
        if ranges == self._ranges:
            return
        self._ranges = ranges
        self.position_plot.setRange(xRange=(0.0, t_top), yRange=(0.0, pos_top), padding=0.02)
        self.heading_plot.setRange(yRange=(-head_top, head_top), padding=0.02)

    def _readout(self, record: Any) -> str:
        tel = record.telemetry
        if record.true_pose is None:
            return f"t = {record.time_s:.1f} s  (no ground truth)"
        true = record.true_pose
        fused = math.hypot(tel.pose.x_m - true.x_m, tel.pose.y_m - true.y_m)
        dr = math.hypot(tel.dead_reckoning_pose.x_m - true.x_m,
                        tel.dead_reckoning_pose.y_m - true.y_m)
        return (f"t = {record.time_s:.1f} s   fused error {fused:.3f} m   "
                f"dead-reckoning error {dr:.3f} m")
