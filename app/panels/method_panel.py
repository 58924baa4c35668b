"""Method panel: the chosen method's own internals (telemetry.method_view, nav/methods/views.py).

- `vfh+`: the primary polar histogram against the two hysteresis thresholds, the masked
  histogram's blocked sectors shaded, the candidate directions and the chosen one;
- `vfh*`: the same for the robot, and the look-ahead tree's size and chosen branch;
- `dwa`: the sampled (v, w) of the dynamic window coloured by score (inadmissible ones grey),
  the chosen one ringed;
- `paper*`: the grid path's length and the waypoint it aims at, and its human-aware speed cap
  while a PIR side holds a human;
- `paper`: its human-aware braking while a PIR side holds a human (the cap, whether it brakes
  straight).
The paper's methods show a note otherwise (no method_view). The map draws the trajectories, tree and
path (app/map_layers.MethodOverlay).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtWidgets import QLabel, QVBoxLayout, QWidget

from app.panels._common import COLOR_OCCUPIED, COLOR_POD, COLOR_STEER, COLOR_TARGET, COLOR_THRESHOLD
from nav.methods.views import DwaView, HumanSpeedView, PlanView, VfhPlusView, VfhStarView

NO_VIEW_TEXT = "this method shows its internals in the histogram, network and AGPM panels"


def score_colours(scores: np.ndarray) -> list[tuple[int, int, int]]:
    """Red (lowest) .. green (highest) for finite scores, grey for nan (inadmissible)."""
    finite = np.isfinite(scores)
    out = []
    if finite.any():
        lo, hi = float(scores[finite].min()), float(scores[finite].max())
    else:
        lo = hi = 0.0
    for s in scores:
        if not math.isfinite(s):
            out.append((150, 150, 150))
            continue
        t = 0.5 if hi <= lo else (s - lo) / (hi - lo)
        out.append((int(230 * (1 - t)), int(200 * t + 30), 60))
    return out


class MethodPanel(QWidget):
    """Entry points: set_step(record), clear()."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.kind = "none"  # what is shown: "none", "vfh+", "vfh*", "dwa", "plan"
        self.title = QLabel("—")
        self.summary = QLabel("")
        self.summary.setWordWrap(True)
        self.plot = pg.PlotWidget()
        self.plot.setMenuEnabled(False)
        self.plot.getAxis("bottom").enableAutoSIPrefix(False)
        self.plot.getAxis("left").enableAutoSIPrefix(False)
        # histogram items
        self.primary_curve = pg.PlotDataItem(pen=pg.mkPen(COLOR_POD, width=2), stepMode="center")
        self.masked_bars = pg.BarGraphItem(x=[], height=[], width=5.0,
                                           brush=pg.mkBrush(*COLOR_OCCUPIED), pen=pg.mkPen(None))
        self.tau_low_line = pg.InfiniteLine(angle=0, pen=pg.mkPen(COLOR_THRESHOLD, width=1))
        self.tau_high_line = pg.InfiniteLine(angle=0, pen=pg.mkPen(COLOR_THRESHOLD, width=2))
        self.candidate_lines: list[pg.InfiniteLine] = []
        self.chosen_line = pg.InfiniteLine(angle=90, pen=pg.mkPen(COLOR_STEER, width=3))
        # dwa items
        self.samples_item = pg.ScatterPlotItem(size=9, pen=pg.mkPen(None))
        self.chosen_item = pg.ScatterPlotItem(size=18, brush=None,
                                              pen=pg.mkPen(COLOR_TARGET, width=3))
        for item in (self.masked_bars, self.primary_curve, self.tau_low_line,
                     self.tau_high_line, self.chosen_line, self.samples_item, self.chosen_item):
            self.plot.addItem(item)
        layout = QVBoxLayout(self)
        layout.addWidget(self.title)
        layout.addWidget(self.summary)
        layout.addWidget(self.plot)
        self.clear()

    # -- entry points ---------------------------------------------------------------------------
    def clear(self) -> None:
        self._show("none")
        self.title.setText("—")
        self.summary.setText("")

    def set_step(self, record: Any) -> None:
        """Show the method_view of record.telemetry; a record without telemetry changes nothing."""
        tel = getattr(record, "telemetry", None)
        if tel is None:
            return
        view = getattr(tel, "method_view", None)
        self.title.setText(f"method: {tel.method}")
        if isinstance(view, VfhStarView):
            self._show_histogram(view.root)
            self.kind = "vfh*"
            depth = int(view.depths.max()) if len(view.depths) else 0
            self.summary.setText(
                f"look-ahead tree: {len(view.nodes_xy)} nodes, depth {depth}; chosen branch "
                f"{len(view.branch) - 1} steps, direction {_deg_text(view.root.chosen_rad)}")
        elif isinstance(view, VfhPlusView):
            self._show_histogram(view)
            self.kind = "vfh+"
            self.summary.setText(
                f"{len(view.candidates_rad)} candidates, chosen {_deg_text(view.chosen_rad)}; "
                f"mask limits right {_deg_text(view.right_limit_rad)}, "
                f"left {_deg_text(view.left_limit_rad)} (from the heading)")
        elif isinstance(view, DwaView):
            self._show_dwa(view)
        elif isinstance(view, PlanView):
            self._show("plan")
            length = float(np.hypot(*np.diff(view.path_xy, axis=0).T).sum()) if len(
                view.path_xy) > 1 else 0.0
            plan = ("no path on the grid: steering to the goal" if view.waypoint_xy is None else
                    f"grid path {length:.2f} m, aiming at ({view.waypoint_xy[0]:.2f}, "
                    f"{view.waypoint_xy[1]:.2f}) m")
            human = "" if view.human_speed is None else "\n" + human_speed_text(view.human_speed)
            self.summary.setText(plan + human)
        elif isinstance(view, HumanSpeedView):
            self._show("human")
            self.summary.setText(human_speed_text(view))
        else:
            self._show("none")
            self.summary.setText(NO_VIEW_TEXT)

    # -- drawing --------------------------------------------------------------------------------
    def _show(self, kind: str) -> None:
        self.kind = kind
        hist = kind in ("vfh+", "vfh*")
        for item in (self.masked_bars, self.primary_curve, self.tau_low_line,
                     self.tau_high_line, self.chosen_line, *self.candidate_lines):
            item.setVisible(hist)
        for item in (self.samples_item, self.chosen_item):
            item.setVisible(kind == "dwa")
        self.plot.setVisible(kind in ("vfh+", "vfh*", "dwa"))

    def _show_histogram(self, view: VfhPlusView) -> None:
        self._show("vfh+")
        n = len(view.primary)
        alpha = 360.0 / n
        edges = np.arange(n + 1) * alpha
        self.primary_curve.setData(edges, np.asarray(view.primary, dtype=float))
        blocked = np.nonzero(np.asarray(view.masked))[0]
        top = max(float(np.max(view.primary)) if n else 0.0, view.tau_high) * 1.1
        self.masked_bars.setOpts(x=(blocked + 0.5) * alpha, height=[top] * len(blocked),
                                 width=alpha)
        self.tau_low_line.setPos(view.tau_low)
        self.tau_high_line.setPos(view.tau_high)
        for line in self.candidate_lines:
            self.plot.removeItem(line)
        self.candidate_lines = []
        for c in np.asarray(view.candidates_rad, dtype=float):
            line = pg.InfiniteLine(pos=math.degrees(c) % 360.0, angle=90,
                                   pen=pg.mkPen(COLOR_TARGET, width=1))
            self.plot.addItem(line)
            self.candidate_lines.append(line)
        chosen = view.chosen_rad
        self.chosen_line.setVisible(math.isfinite(chosen))
        if math.isfinite(chosen):
            self.chosen_line.setPos(math.degrees(chosen) % 360.0)
        self.plot.setLabel("bottom", "world direction [deg]")
        self.plot.setLabel("left", "primary density")
        self.plot.setXRange(0.0, 360.0, padding=0.0)
        self.plot.setYRange(0.0, top, padding=0.0)

    def _show_dwa(self, view: DwaView) -> None:
        self._show("dwa")
        samples = np.asarray(view.samples, dtype=float)
        colours = score_colours(np.asarray(view.scores, dtype=float))
        self.samples_item.setData(pos=samples[:, ::-1] if len(samples) else np.zeros((0, 2)),
                                  brush=[pg.mkBrush(*c) for c in colours])
        if view.chosen >= 0:
            v, w = samples[view.chosen]
            self.chosen_item.setData(pos=[(w, v)])
        else:
            self.chosen_item.setData(pos=np.zeros((0, 2)))
        self.plot.setLabel("bottom", "w [rad/s]")
        self.plot.setLabel("left", "v [m/s]")
        admissible = int(np.count_nonzero(view.admissible))
        if view.chosen >= 0:
            v, w = samples[view.chosen]
            chosen_text = (f"chosen v = {v:.2f} m/s, w = {w:+.2f} rad/s, score "
                           f"{view.scores[view.chosen]:.3f}")
        elif view.recovery is not None:
            # a recovery drives instead of a sample (DwaRecoveryParams: back up, then rotate)
            chosen_text = f"recovery: {RECOVERY_TEXT.get(view.recovery, view.recovery)}"
        else:
            chosen_text = "none admissible: braking"
        self.summary.setText(f"{len(samples)} samples, {admissible} admissible; {chosen_text}")
        if len(samples):
            self.plot.setXRange(float(samples[:, 1].min()) - 0.1, float(samples[:, 1].max()) + 0.1,
                                padding=0.0)
            self.plot.setYRange(float(samples[:, 0].min()) - 0.05,
                                float(samples[:, 0].max()) + 0.05, padding=0.0)


RECOVERY_TEXT = {"backup": "backing up (no progress)", "rotate": "rotating in place, then replan"}

def human_speed_text(view: HumanSpeedView) -> str:
    """The human-aware speed cap of a step, in words (nav/methods/views.HumanSpeedView)."""
    sides = [name for name, held in zip(("right", "left"), view.held, strict=True) if held]
    text = f"PIR holds a human on the {' and '.join(sides)}: "
    if view.cap_m_s == math.inf:
        return text + "nothing on the grid on that side yet, no speed cap"
    rates = [f"{name} {h:.2f} m/s" for name, h in zip(("right", "left"), view.approach_m_s,
                                                      strict=True) if h is not None]
    text += f"speed capped at {view.cap_m_s:.2f} m/s"
    if rates:
        text += f" (approach assumed: {', '.join(rates)})"
    if view.braking_straight is not None:
        text += (f"; braking straight, measured {view.measured_m_s:.2f} m/s"
                 if view.braking_straight else
                 f"; turning as steered, measured {view.measured_m_s:.2f} m/s")
    return text


def _deg_text(angle_rad: float) -> str:
    return "—" if not math.isfinite(angle_rad) else f"{math.degrees(angle_rad):+.1f} deg"
