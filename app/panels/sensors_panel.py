"""Sensors panel: the raw SensorFrame of one step, plus the GPS fix the navigator made of it.

Sonar and IR ranges are bars over the 8 sensors (right to left, labelled by mounting angle).
Missing readings are never drawn as 0: "no echo" (math.inf: free up to the maximum range) is a
grey dashed bar to the maximum range, "invalid" (the robot flagged it, or NaN) a red hatched bar
to the maximum range, each with its word above it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QGridLayout, QHBoxLayout, QLabel, QVBoxLayout, QWidget

from app.panels._common import (
    COLOR_INVALID,
    COLOR_NO_ECHO,
    ChangeCache,
    Lamp,
    LiveLabel,
    fmt_float,
    fmt_xy,
    set_text_item,
)
from app.plot_items import (
    BarPath,
    PixelText,
    bounds_caching_axes,
    cache_axes,
    cache_texts,
    paint_only_contents,
)
from nav.params import RobotParams

STATUS_OK = "ok"
STATUS_NO_ECHO = "no echo"
STATUS_INVALID = "invalid"
LAMP_ON_COLORS = ("#d62728", "#ffffff")  # (background, text) of a lit PIR lamp
LAMP_OFF_COLORS = ("#444444", "#bbbbbb")
FIELDS_PER_ROW = 2  # name/value pairs a row under the plots
# A bar's label (PixelText anchors): a value sits on its bar, "no echo" hangs inside its
# empty dashed bar from the top
LABEL_ABOVE_BAR = (0.5, 1.0)
LABEL_INSIDE_BAR_TOP = (0.5, 0.0)


def classify_ranges(ranges_m: Any, valid: Any) -> list[str]:
    """Per-sensor status: "invalid" (flagged or NaN), "no echo" (inf), else "ok"."""
    out = []
    for r, ok in zip(ranges_m, valid, strict=True):
        r = float(r)
        if not ok or math.isnan(r):
            out.append(STATUS_INVALID)
        elif math.isinf(r):
            out.append(STATUS_NO_ECHO)
        else:
            out.append(STATUS_OK)
    return out


class RangeBars(pg.PlotWidget):
    """Bars for 8 ranges [m] with explicit no-echo / invalid markers."""

    def __init__(self, title: str, angles_rad: tuple[float, ...], max_range_m: float,
                 color: tuple[int, int, int], parent: Any = None) -> None:
        super().__init__(parent=parent, title=title, axisItems=bounds_caching_axes())
        self.setMenuEnabled(False)
        self.setMouseEnabled(x=False, y=False)
        self.showGrid(y=True, alpha=0.25)
        cache_axes(self)
        self.setLabel("left", "range [m]")
        self.getAxis("left").enableAutoSIPrefix(False)
        self.setLabel("bottom", "sensor (mounting angle, right → left)")
        cache_texts(self)
        paint_only_contents(self)
        self.status: list[str] = []
        self.ranges_m = np.full(len(angles_rad), np.nan)
        self.x = np.arange(len(angles_rad), dtype=float)
        # Bars and labels drawn by Qt alone (app/plot_items.py): no Python runs per paint.
        self.bars = BarPath(x=self.x, height=np.zeros_like(self.x), width=0.7,
                            brush=pg.mkBrush(*color, 200))
        self.no_echo_bars = BarPath(
            x=self.x, height=np.zeros_like(self.x), width=0.7, brush=pg.mkBrush(None),
            pen=pg.mkPen(COLOR_NO_ECHO, width=1.5, style=Qt.PenStyle.DashLine))
        invalid_brush = pg.mkBrush(COLOR_INVALID)
        invalid_brush.setStyle(Qt.BrushStyle.BDiagPattern)
        self.invalid_bars = BarPath(x=self.x, height=np.zeros_like(self.x), width=0.7,
                                    brush=invalid_brush, pen=pg.mkPen(COLOR_INVALID))
        for item in (self.bars, self.no_echo_bars, self.invalid_bars):
            self.addItem(item)
        # 7 pt: 8 labels must fit above 8 bars in a narrow dock
        self.texts = [PixelText(anchor=LABEL_ABOVE_BAR, color=(220, 220, 220), point_size=7)
                      for _ in self.x]
        for text in self.texts:
            self.addItem(text)
        self.set_layout(angles_rad, max_range_m)

    def set_layout(self, angles_rad: tuple[float, ...], max_range_m: float) -> None:
        self.max_range_m = float(max_range_m)
        self.getAxis("bottom").setTicks([[(i, f"{math.degrees(a):+.0f}°")
                                          for i, a in enumerate(angles_rad)]])
        self.setXRange(-0.6, len(angles_rad) - 0.4, padding=0.0)
        self.setYRange(0.0, self.max_range_m * 1.3, padding=0.0)

    def set_ranges(self, ranges_m: Any, valid: Any) -> None:
        ranges = np.asarray(ranges_m, dtype=float)
        if ranges.shape != self.x.shape or len(valid) != self.x.size:
            raise ValueError(f"ranges: expected {self.x.size} ranges and validity flags, got "
                             f"{ranges.shape} and {len(valid)}")
        self.status = classify_ranges(ranges, valid)
        self.ranges_m = ranges
        status = np.array(self.status)
        full = np.full(self.x.size, self.max_range_m)
        self.bars.setOpts(height=np.where(status == STATUS_OK, ranges, 0.0))
        self.no_echo_bars.setOpts(height=np.where(status == STATUS_NO_ECHO, full, 0.0))
        self.invalid_bars.setOpts(height=np.where(status == STATUS_INVALID, full, 0.0))
        for i, (text, kind) in enumerate(zip(self.texts, self.status, strict=True)):
            if kind == STATUS_OK:
                set_text_item(text, f"{ranges[i]:.2f}", (220, 220, 220))
                text.set_anchor(LABEL_ABOVE_BAR)
                text.setPos(i, min(ranges[i], self.max_range_m * 1.15))
            elif kind == STATUS_INVALID:
                set_text_item(text, "invalid", COLOR_INVALID)
                text.set_anchor(LABEL_ABOVE_BAR)
                text.setPos(i, self.max_range_m)
            else:
                # Two lines hang inside the empty dashed bar: above it they needed more than
                # the view's headroom and the top line ("no") was cut off in a short dock.
                set_text_item(text, "no\necho", COLOR_NO_ECHO)
                text.set_anchor(LABEL_INSIDE_BAR_TOP)
                text.setPos(i, self.max_range_m)

    def heights(self) -> np.ndarray:
        """(8,) height of the solid (valid) bars; 0 where the reading is not a range."""
        return np.asarray(self.bars.opts["height"], dtype=float)

    def clear_ranges(self) -> None:
        self.status = []
        self.ranges_m = np.full(self.x.size, np.nan)
        zeros = np.zeros_like(self.x)
        for item in (self.bars, self.no_echo_bars, self.invalid_bars):
            item.setOpts(height=zeros)
        for text in self.texts:
            text.setText("")


class SensorsPanel(QWidget):
    """Raw readings of one step. Entry points: set_step(record), set_robot(robot), clear()."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._cache = ChangeCache()
        robot = RobotParams()
        self.sonar = RangeBars("Sonar", robot.sonar_angles_rad, robot.sonar_max_range_m,
                               (100, 160, 255))
        self.ir = RangeBars("Infrared", robot.ir_angles_rad, robot.ir_max_range_m,
                            (255, 165, 40))
        # Lamps that only repaint when they light up (a restyled QLabel re-laid out the dock).
        self.pir_right = Lamp("PIR R", *LAMP_OFF_COLORS)
        self.pir_left = Lamp("PIR L", *LAMP_OFF_COLORS)
        for lamp in (self.pir_right, self.pir_left):
            lamp.setToolTip("Motion detector: lit when a human (warm moving body) is seen")
        # Readings rewritten every step: LiveLabels repaint without re-laying out the dock.
        self.compass = LiveLabel("—")
        self.gps_fix = LiveLabel("—")
        self.gps_status = LiveLabel("—")
        self.gps_residual = LiveLabel("—")
        self.encoders = LiveLabel("—")
        self.invalid = LiveLabel("", lines=2)
        self.invalid.setStyleSheet("color: #d62728;")

        plots = QHBoxLayout()
        plots.addWidget(self.sonar)
        plots.addWidget(self.ir)
        grid = QGridLayout()
        rows = (("PIR", None), ("compass", self.compass), ("GPS fix", self.gps_fix),
                ("GPS status", self.gps_status), ("GPS residual", self.gps_residual),
                ("encoders", self.encoders))
        # Two name/value pairs a row: with three, a dock's width left each value ~70 px and
        # the compass, GPS status and encoders were elided even at 1920x1080.
        for row, (name, widget) in enumerate(rows):
            at_row, at_col = row // FIELDS_PER_ROW, 2 * (row % FIELDS_PER_ROW)
            grid.addWidget(QLabel(f"<b>{name}</b>"), at_row, at_col)
            if widget is None:
                lamps = QHBoxLayout()
                lamps.addWidget(self.pir_right)
                lamps.addWidget(self.pir_left)
                lamps.addStretch(1)
                grid.addLayout(lamps, at_row, at_col + 1)
            else:
                grid.addWidget(widget, at_row, at_col + 1)
        for value_col in range(1, 2 * FIELDS_PER_ROW, 2):
            grid.setColumnStretch(value_col, 1)  # the values share the width, not the names
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(plots, 1)
        layout.addLayout(grid)
        layout.addWidget(self.invalid)
        self.clear()

    # ----- public API -------------------------------------------------------------------
    def set_robot(self, robot: RobotParams) -> None:
        """Use this robot's sensor angles and maximum ranges for the bar layout."""
        self.sonar.set_layout(robot.sonar_angles_rad, robot.sonar_max_range_m)
        self.ir.set_layout(robot.ir_angles_rad, robot.ir_max_range_m)
        self._cache.clear()

    def set_scenario(self, scenario: Any) -> None:
        """Lay the bars out for `scenario.nav.robot` (the main window may call it on reset)."""
        self.set_robot(scenario.nav.robot)

    def set_step(self, record: Any) -> None:
        frame = record.frame
        # the bars show the paper suite's 8 + 8; another suite's readings (16 sonars, a laser
        # scan: drawn on the map) leave them empty
        for bars, key, ranges, valid in ((self.sonar, "sonar", frame.sonar_range_m,
                                          frame.sonar_valid),
                                         (self.ir, "ir", frame.ir_range_m, frame.ir_valid)):
            if self._cache.changed(key, (tuple(ranges), tuple(valid))):
                if len(ranges) == bars.x.size and len(valid) == bars.x.size:
                    bars.set_ranges(ranges, valid)
                else:
                    bars.clear_ranges()
        pir = tuple(bool(p) for p in frame.pir_detected)
        for lamp, on in zip((self.pir_right, self.pir_left), pir, strict=True):
            lamp.set_colors(*(LAMP_ON_COLORS if on else LAMP_OFF_COLORS))
        self.pir_states = pir
        heading = frame.compass_heading_rad
        self.compass.setText("no reading" if heading is None else
                             f"{math.degrees(heading):+.1f}°")
        self.encoders.setText(f"L {frame.ticks_left}  R {frame.ticks_right} ticks")
        tel = record.telemetry
        if tel is None:
            self.gps_fix.setText("—")
            self.gps_status.setText("no telemetry")
            self.gps_residual.setText("—")
            self.invalid.setText("")
            return
        fired = frame.gps_counts is not None
        self.gps_fix.setText(fmt_xy(tel.gps_fix))
        self.gps_status.setText(tel.gps_status if (fired or tel.gps_status != "none")
                                else "none (GPS did not fire)")
        self.gps_residual.setText(fmt_float(tel.gps_residual_m, 3, "m"))
        self.invalid.setText("invalid: " + ", ".join(tel.invalid_readings)
                             if tel.invalid_readings else "")

    def clear(self) -> None:
        self._cache.clear()
        self.sonar.clear_ranges()
        self.ir.clear_ranges()
        self.pir_states = (False, False)
        for lamp in (self.pir_right, self.pir_left):
            lamp.set_colors(*LAMP_OFF_COLORS)
        for label in (self.compass, self.gps_fix, self.gps_status, self.gps_residual,
                      self.encoders):
            label.setText("—")
        self.invalid.setText("")

    def cleanup(self) -> None:
        """Nothing to disconnect: the panel only receives calls."""
