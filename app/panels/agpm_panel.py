"""AGPM panel: trap-recovery state of one step and a log of mode transitions (paper 3.4).

Shows the mode (goal / avoid-trap / escape-trap) in its colour, the trap count, the accumulated
direction error against the "trapped" threshold (AgpmParams.trap_direction_error_deg, 150 deg)
as a gauge, the distance from the estimated pose to the virtual goal and the saved trap point.
Transitions are detected from successive records: only a record with an index above the last
one seen is compared with its predecessor (scrubbing back shows old steps without logging).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import pyqtgraph as pg
from PySide6.QtCore import QRectF, Qt
from PySide6.QtGui import QColor, QPen
from PySide6.QtWidgets import (
    QFormLayout,
    QGraphicsRectItem,
    QLabel,
    QPlainTextEdit,
    QVBoxLayout,
    QWidget,
)

from app.panels._common import (
    AGPM_COLORS,
    COLOR_THRESHOLD,
    Lamp,
    LiveLabel,
    fmt_xy,
    method_uses,
)
from app.plot_items import bounds_caching_axes, cache_axes, cache_texts, paint_only_contents
from nav.params import AgpmParams

MAX_LOG_LINES = 500  # the log is a QPlainTextEdit with a block limit: memory stays bounded


@dataclass(frozen=True)
class Transition:
    index: int
    time_s: float
    before: str
    after: str
    trap_count: int

    def text(self) -> str:
        return (f"t = {self.time_s:7.1f} s  step {self.index:6d}:  {self.before} → {self.after}"
                f"  (traps {self.trap_count})")


ERROR_BELOW_RGB = (255, 165, 40)  # the gauge's bar below the "trapped" threshold
ERROR_TRAPPED_RGB = (214, 39, 40)  # and at or above it


class GaugeBar(QGraphicsRectItem):
    """The gauge's bar: from x = 0 to `width` (data units), `height` tall about y = 0, painted
    by Qt alone (a BarGraphItem drew its picture again in Python after each setOpts, once a
    frame). `opts["width"]` and setOpts(width=[w], brush=...) as a BarGraphItem's."""

    def __init__(self, height: float = 0.8, brush: Any = ERROR_BELOW_RGB) -> None:
        super().__init__()
        self.setPen(QPen(Qt.PenStyle.NoPen))
        self._height = float(height)
        self._brush_arg: Any = None
        self.opts: dict[str, Any] = {"width": [0.0]}
        self.setOpts(width=[0.0], brush=brush)

    def setOpts(self, width: Any = None, brush: Any = None) -> None:  # noqa: N802
        if width is not None:
            values = [float(w) for w in width]
            if len(values) != 1 or not math.isfinite(values[0]):
                raise ValueError(f"width: need one finite number, got {width!r}")
            self.opts["width"] = values
            self.setRect(QRectF(0.0, -0.5 * self._height, values[0], self._height))
        if brush is not None and brush != self._brush_arg:
            self._brush_arg = brush
            self.setBrush(pg.mkBrush(brush))

    def color(self) -> QColor:
        return QColor(self.brush().color())


class AgpmPanel(QWidget):
    """Entry points: set_step(record), set_params(agpm), clear()."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.threshold_deg = AgpmParams().trap_direction_error_deg
        self.transitions: list[Transition] = []  # mode changes
        self.trap_events: list[Transition] = []  # trap_count rises without a mode change
        self._last_index: int | None = None
        self._last_mode: str | None = None
        self._last_traps = 0

        # A badge that only repaints when the mode changes (a restyled QLabel re-laid out the
        # dock, and the window its docks).
        self.mode_label = Lamp("—", mode_color(None), "#ffffff", bold=True, widest="escape-trap")
        # Rewritten every step: LiveLabels repaint without re-laying out the dock.
        self.trap_count_label = LiveLabel("—")
        self.virtual_goal_label = LiveLabel("—")
        self.trap_point_label = LiveLabel("—")
        self.error_label = LiveLabel("—")

        self.gauge = pg.PlotWidget(axisItems=bounds_caching_axes())
        self.gauge.setMenuEnabled(False)
        cache_axes(self.gauge)
        self.gauge.setMouseEnabled(x=False, y=False)
        self.gauge.hideAxis("left")
        self.gauge.setLabel("bottom", "accumulated direction error [deg]")
        self.gauge.getAxis("bottom").enableAutoSIPrefix(False)
        self.gauge.setFixedHeight(80)
        self.error_bar = GaugeBar(height=0.8, brush=ERROR_BELOW_RGB)
        self.gauge.addItem(self.error_bar)
        self.threshold_line = pg.InfiniteLine(
            pos=self.threshold_deg, angle=90, pen=pg.mkPen(COLOR_THRESHOLD, width=2),
            label="trapped", labelOpts={"position": 0.75, "color": COLOR_THRESHOLD})
        self.gauge.addItem(self.threshold_line)
        cache_texts(self.gauge)  # the axis label and the threshold's "trapped"
        paint_only_contents(self.gauge)
        self.gauge.setYRange(-0.5, 0.5, padding=0.0)

        self.log = QPlainTextEdit()
        self.log.setReadOnly(True)
        self.log.setMaximumBlockCount(MAX_LOG_LINES)
        self.log.setPlaceholderText("mode transitions appear here")

        form = QFormLayout()
        form.addRow("mode", self.mode_label)
        form.addRow("trap count", self.trap_count_label)
        form.addRow("direction error", self.error_label)
        form.addRow("virtual goal", self.virtual_goal_label)
        form.addRow("trap point", self.trap_point_label)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(form)
        layout.addWidget(self.gauge)
        layout.addWidget(QLabel("<b>transitions</b>"))
        layout.addWidget(self.log, 1)
        self.clear()

    # ----- public API -------------------------------------------------------------------
    def set_params(self, agpm: AgpmParams) -> None:
        self.threshold_deg = float(agpm.trap_direction_error_deg)
        self.threshold_line.setValue(self.threshold_deg)

    def set_scenario(self, scenario: Any) -> None:
        """Use `scenario.nav.agpm`'s threshold (the main window may call it on reset)."""
        self.set_params(scenario.nav.agpm)

    # The binding hands over every step the frames skipped (add_steps), so a mode change
    # between two drawn frames is still logged.
    takes_every_step = True

    def add_steps(self, records: Any) -> None:
        """Steps not drawn (several run between two frames at high speed): log their
        transitions without drawing them."""
        for record in records:
            tel = record.telemetry
            if tel is None:
                continue
            last = self._last_index
            # the common case at "max" (~90 steps a frame): the mode and trap count of the step
            # before, so no transition to log; checked without _track's conversions
            if (last is not None and record.index > last and tel.agpm_mode == self._last_mode
                    and tel.trap_count == self._last_traps):
                self._last_index = record.index
            else:
                self._track(record)

    def _track(self, record: Any) -> None:
        tel = record.telemetry
        mode = str(tel.agpm_mode)
        index = int(record.index)
        if self._last_index is None or index > self._last_index:
            if self._last_mode is not None and mode != self._last_mode:
                self._log(Transition(index, float(record.time_s), self._last_mode, mode,
                                     int(tel.trap_count)))
            elif self._last_mode is not None and tel.trap_count > self._last_traps:
                self._log(Transition(index, float(record.time_s), mode, mode,
                                     int(tel.trap_count)))
            self._last_index, self._last_mode = index, mode
            self._last_traps = int(tel.trap_count)

    def set_step(self, record: Any) -> None:
        tel = record.telemetry
        if tel is None:
            return
        method = str(getattr(tel, "method", ""))
        if not method_uses(method, "uses_agpm"):
            # The navigator fills the AGPM fields with "goal" and zeros for such a method: say
            # that it has no trap recovery instead of showing a mode it does not have.
            self.mode_label.setText(f"not used by {method}")
            self.mode_label.set_colors(mode_color(None))
            for label in (self.trap_count_label, self.error_label, self.virtual_goal_label,
                          self.trap_point_label):
                label.setText("—")
            self.error_deg = 0.0
            self.virtual_goal_distance_m = None
            self.error_bar.setOpts(width=[0.0])
            return
        self._track(record)
        mode = str(tel.agpm_mode)
        self.mode_label.setText(mode)
        self.mode_label.set_colors(mode_color(mode))
        self.trap_count_label.setText(str(int(tel.trap_count)))
        error_deg = abs(math.degrees(float(tel.direction_error_accum_rad)))
        self.error_deg = error_deg
        self.error_label.setText(f"{error_deg:.1f}° of {self.threshold_deg:g}°")
        color = ERROR_TRAPPED_RGB if error_deg >= self.threshold_deg else ERROR_BELOW_RGB
        self.error_bar.setOpts(width=[error_deg], brush=color)
        top = gauge_top_deg(error_deg, self.threshold_deg)
        if self._gauge_top != top:
            self._gauge_top = top
            self.gauge.setXRange(0.0, top, padding=0.0)
        self.virtual_goal_distance_m = None
        if tel.virtual_goal is None:
            self.virtual_goal_label.setText("none (real goal active)")
        else:
            vx, vy = tel.virtual_goal
            self.virtual_goal_distance_m = math.hypot(vx - tel.pose.x_m, vy - tel.pose.y_m)
            self.virtual_goal_label.setText(
                f"{self.virtual_goal_distance_m:.2f} m away at {fmt_xy(tel.virtual_goal)}")
        self.trap_point_label.setText("none" if tel.trap_point is None else
                                      fmt_xy(tel.trap_point))

    def clear(self) -> None:
        self.transitions.clear()
        self.trap_events.clear()
        self._last_index = None
        self._last_mode = None
        self._last_traps = 0
        self._cache_range: float | None = None  # the gauge's x range drawn
        self.error_deg = 0.0
        self.virtual_goal_distance_m = None
        self.log.clear()
        self.mode_label.setText("—")
        self.mode_label.set_colors(mode_color(None))
        for label in (self.trap_count_label, self.error_label, self.virtual_goal_label,
                      self.trap_point_label):
            label.setText("—")
        self.error_bar.setOpts(width=[0.0])
        self._gauge_top = 1.2 * self.threshold_deg  # the gauge's x range drawn
        self.gauge.setXRange(0.0, self._gauge_top, padding=0.0)

    def cleanup(self) -> None:
        """Nothing to disconnect: the panel only receives calls."""

    def _log(self, transition: Transition) -> None:
        events = self.trap_events if transition.before == transition.after else self.transitions
        events.append(transition)
        del events[:-MAX_LOG_LINES]
        text = transition.text()
        if transition.before == transition.after:
            text = (f"t = {transition.time_s:7.1f} s  step {transition.index:6d}:  trap "
                    f"#{transition.trap_count} detected ({transition.after})")
        self.log.appendPlainText(text)


GAUGE_FLOOR = 1.2  # the gauge's range: at least 1.2 x the threshold ...
GAUGE_STEP = 0.5  # ... and beyond, whole halves of the threshold


def gauge_top_deg(error_deg: float, threshold_deg: float) -> float:
    """The gauge's x range top [deg]: 1.2 x the threshold while the error (with 5 % room)
    fits, else the next whole half of the threshold above it. The range moves in big steps
    so its axis is laid out again seldom: each new range regenerates the axis's ticks and
    its pixmap, ~1-2 ms (in tenths of the threshold that was 14 times a default.json run)."""
    floor = GAUGE_FLOOR * threshold_deg
    needed = 1.05 * error_deg
    if needed <= floor:
        return floor
    step = GAUGE_STEP * max(threshold_deg, 1e-9)
    return step * math.ceil(needed / step)


def mode_color(mode: str | None) -> str:
    """The mode badge's background: AGPM_COLORS, grey for none or an unknown mode."""
    return AGPM_COLORS.get(mode or "", "#555555")
