"""Live panels: each shows exactly the values of the StepRecord it is given.

Records are built by hand (make_record) so every expected number is known in the test.
"""

from __future__ import annotations

import math
import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import dataclasses  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from nav.types import (  # noqa: E402
    AGPM_AVOID,
    AGPM_ESCAPE,
    AGPM_GOAL,
    MotionCommand,
    NavTelemetry,
    Pose2D,
    SensorFrame,
)
from sim.engine import StepRecord  # noqa: E402

N_SECTORS = 72


def make_telemetry(**changes) -> NavTelemetry:
    """A NavTelemetry with simple, hand-checkable values; override any field by keyword."""
    pod = np.zeros(N_SECTORS)
    pod[10:14] = [200.0, 900.0, 1600.0, 400.0]
    spod = np.zeros(N_SECTORS)
    spod[9:15] = [100.0, 300.0, 700.0, 800.0, 450.0, 120.0]
    values = dict(
        time_s=1.5, method="paper", fusion="ekf",
        pose=Pose2D(1.0, 2.0, math.radians(30.0)),
        pose_covariance=np.diag([0.01, 0.01, 0.001]),
        dead_reckoning_pose=Pose2D(1.3, 2.4, math.radians(35.0)),
        gps_fix=(1.1, 1.9), gps_residual_m=0.04, gps_status="accepted", compass_used=True,
        grid_window=np.zeros((33, 33)), grid_window_origin_m=(-0.6, 0.4), grid_cell_m=0.1,
        pod=pod, spod=spod, pod_threshold=500.0, pod_binary=spod > 500.0,
        sector_bits=np.array([0, 0, 0, 1, 1, 0, 0, 0], dtype=float),
        human_bits=np.array([0.0, 1.0]),
        nn_inputs=np.array([0, 0, 0, 1, 1, 0, 0, 0, 0, 1], dtype=float),
        nn_hidden=np.array([0.1, 0.9, 0.5, 0.0, 1.0]),
        nn_outputs=np.array([0.01, 0.02, 0.05, 0.1, 0.03, 0.1, 0.95, 0.2]),
        nn_choice=6, correction_rad=math.radians(67.5),
        theta_target_rad=math.radians(60.0), theta_steer_rad=math.radians(127.5),
        collision_radius_m=1.2, nearest_obstacle_m=0.7,
        agpm_mode=AGPM_GOAL, goal=(5.0, 5.0), active_goal=(5.0, 5.0), virtual_goal=None,
        trap_point=None, trap_count=0, direction_error_accum_rad=0.0,
        command=MotionCommand(0.2, 0.3, 0.25, 0.33), goal_reached=False,
    )
    values.update(changes)
    return NavTelemetry(**values)


def make_frame(**changes) -> SensorFrame:
    values = dict(
        time_s=1.5, ticks_left=1200, ticks_right=65530,
        sonar_range_m=(0.5, 1.0, math.inf, 2.5, 0.3, 3.0, 1.7, 0.9),
        ir_range_m=(0.2, math.inf, 0.75, math.inf, 0.15, 0.4, math.inf, 0.6),
        sonar_valid=(True, True, True, False, True, True, True, True),
        ir_valid=(True, True, True, True, True, False, True, True),
        pir_detected=(False, True), compass_heading_rad=math.radians(-100.0),
        gps_counts=None)
    values.update(changes)
    return SensorFrame(**values)


_TRUTH = Pose2D(1.0, 1.6, math.radians(20.0))


def make_record(index: int = 15, true_pose: Pose2D | None = _TRUTH,
                frame: SensorFrame | None = None, outcome: str = "running",
                collisions: int = 0, **telemetry_changes) -> StepRecord:
    """A StepRecord around make_telemetry(**telemetry_changes); time_s is the telemetry's."""
    tel = make_telemetry(**telemetry_changes)
    return StepRecord(index=index, time_s=tel.time_s, true_pose=true_pose,
                      frame=frame or make_frame(time_s=tel.time_s), command=tel.command,
                      telemetry=tel, human_positions=np.zeros((0, 2)), collided=False,
                      collisions=collisions, outcome=outcome, done=outcome != "running")


def _n_points(curve) -> int:
    x = curve.getData()[0]
    return 0 if x is None else len(x)


def save_png(widget, name: str) -> None:
    """Render for a human look when FUSIONNAV_PANEL_PNG names a folder (not during CI)."""
    folder = os.environ.get("FUSIONNAV_PANEL_PNG")
    if folder:
        widget.resize(760, 420)
        widget.grab().save(os.path.join(folder, f"{name}.png"))


# ---------------------------------------------------------------------- histogram panel
def test_histogram_curves_equal_telemetry_arrays(qtbot):
    from app.panels import HistogramPanel

    panel = HistogramPanel()
    qtbot.addWidget(panel)
    record = make_record()
    panel.set_step(record)
    tel = record.telemetry
    x, y = panel.pod_curve.getData()
    np.testing.assert_array_equal(y, tel.pod)
    # Sector k is drawn at its centre (k + 0.5) * 5 deg: sector 0 at 2.5, sector 71 at 357.5.
    assert x[0] == pytest.approx(2.5) and x[-1] == pytest.approx(357.5)
    np.testing.assert_array_equal(panel.spod_curve.getData()[1], tel.spod)
    assert panel.threshold_line.value() == pytest.approx(500.0)
    # Occupied sectors are those with spod > 500: sectors 11 and 12 only.
    heights = np.asarray(panel.occupied_bars.opts["height"])
    assert list(np.flatnonzero(heights > 0)) == [11, 12]
    # Polar view: radius = sqrt(density); sector 12 (POD 1600, centre 62.5 deg) -> r = 40.
    px, py = panel.pod_polar.getData()
    assert math.hypot(px[12], py[12]) == pytest.approx(40.0)
    assert math.degrees(math.atan2(py[12], px[12])) == pytest.approx(62.5)
    # Scale: max density 1600 -> 2000; outer ring at sqrt(2000), labelled "2000".
    assert panel.outer_radius == pytest.approx(math.sqrt(2000.0))
    assert panel._ring_labels[-1].toPlainText() == "2000"
    tx, ty = panel.threshold_circle.getData()
    assert np.hypot(tx, ty) == pytest.approx(np.full(tx.size, math.sqrt(500.0)))
    # Heading lines: world degrees in 0..360; steer 127.5 deg, target 60 deg.
    assert panel.target_line.value() == pytest.approx(60.0)
    assert panel.steer_line.value() == pytest.approx(127.5)
    sx, sy = panel.steer_ray.getData()
    assert math.degrees(math.atan2(sy[1], sx[1])) == pytest.approx(127.5)
    assert "00011000" in panel.summary.text() and "+127.5°" in panel.summary.text()
    # the names in their curves' colours (bold), each value a plain run of its own
    from app.panels._common import COLOR_POD, COLOR_SPOD, COLOR_STEER

    groups = panel.summary.groups()
    assert (("POD", COLOR_POD), ("SPOD", COLOR_SPOD)) in groups
    assert (("θ steer", COLOR_STEER), ("+127.5°", None)) in groups
    save_png(panel, "histogram")


def test_histogram_sector_bits_follow_heading_and_clear(qtbot):
    from app.panels import HistogramPanel

    panel = HistogramPanel()
    qtbot.addWidget(panel)
    panel.set_step(make_record(sector_bits=np.array([1, 0, 0, 0, 0, 0, 0, 1.0])))
    # Two bits set -> two filled wedges; six empty outlines.
    assert panel.bits_on_item.path().toSubpathPolygons().__len__() == 2
    assert panel.bits_off_item.path().toSubpathPolygons().__len__() == 6
    # Bit 0 is the rightmost wedge: heading 30 deg - 90 .. -67.5 -> centre -48.75 deg world
    # (the wedges as drawn: their path through the item's transform).
    def bit0_centre_deg() -> float:
        polygon = panel.bits_on_item.path().toSubpathPolygons(
            panel.bits_on_item.transform())[0]
        cx = np.mean([polygon.at(i).x() for i in range(polygon.size())])
        cy = np.mean([polygon.at(i).y() for i in range(polygon.size())])
        return math.degrees(math.atan2(cy, cx))

    assert bit0_centre_deg() == pytest.approx(30.0 - 78.75, abs=1.0)
    # The robot turns to 100 deg, same bits: the wedges turn with it, 100 - 78.75 = 21.25.
    panel.set_step(make_record(sector_bits=np.array([1, 0, 0, 0, 0, 0, 0, 1.0]),
                               pose=Pose2D(1.0, 2.0, math.radians(100.0))))
    assert bit0_centre_deg() == pytest.approx(100.0 - 78.75, abs=1.0)
    panel.clear()
    assert _n_points(panel.pod_curve) == 0
    assert panel.summary.text() == "no step yet"


def test_histogram_scale_steps_1_2_5():
    from app.panels.histogram_panel import nice_ceiling

    assert [nice_ceiling(v) for v in (1600.0, 500.0, 501.0, 0.03, 7.0, 1.0)] == \
        pytest.approx([2000.0, 500.0, 1000.0, 0.05, 10.0, 1.0])


def test_histogram_scale_shrinks_only_after_the_top_stayed_low_for_10_s(qtbot):
    """A peak of 1600 sets the scale to 2000; a top of 100 (below 0.3 x 2000) keeps it for
    10 s of sim time, then it shrinks to nice_ceiling(2 x 100) = 200. A new run (time back
    to 0) whose first steps are low keeps the last run's scale: each run of default.json
    shrank it on its first frame and grew it back twice, laying the chart's axis out again."""
    from app.panels import HistogramPanel
    from app.panels.histogram_panel import SCALE_SHRINK_AFTER_S

    panel = HistogramPanel()
    qtbot.addWidget(panel)

    def show(index: int, time_s: float, peak: float) -> float:
        pod = np.zeros(N_SECTORS)
        pod[10] = peak
        panel.set_step(make_record(index=index, time_s=time_s, pod=pod, spod=pod * 0.5,
                                   pod_threshold=50.0, pod_binary=pod > 50.0))
        return panel._scale

    assert show(0, 0.0, 1600.0) == 2000.0
    assert SCALE_SHRINK_AFTER_S == 10.0
    assert [show(i, t, 100.0) for i, t in ((1, 0.5), (2, 5.0), (3, 10.4))] == [2000.0] * 3
    assert show(4, 10.5, 100.0) == 200.0  # low since 0.5 s: 10 s later it shrinks
    assert panel.chart.getViewBox().viewRange()[1][1] == pytest.approx(200.0 * 1.1, rel=0.05)
    assert show(5, 11.0, 400.0) == 500.0  # it grows at once
    panel.clear()  # a reset: the scale is kept, and a low start does not shrink it
    assert [show(i, t, 60.0) for i, t in ((0, 0.0), (1, 9.9))] == [500.0, 500.0]
    assert show(2, 10.0, 60.0) == 200.0
    # a step back in time (a scrub) restarts the count
    show(3, 0.0, 1600.0)
    assert [show(i, t, 100.0) for i, t in ((4, 12.0), (5, 3.0), (6, 12.5))] == [2000.0] * 3
    assert show(7, 13.0, 100.0) == 200.0


def test_a_reset_hides_the_scale_and_a_new_run_on_the_same_scale_shows_it_undrawn(qtbot):
    """A reset shows the polar view without rings, ring labels or threshold circle; the next
    run's first step on the same scale shows them again as they were drawn (no new paths),
    and a new scale draws them again."""
    from app.panels import HistogramPanel

    panel = HistogramPanel()
    qtbot.addWidget(panel)
    drawn: list[float] = []
    draw_scale = panel._draw_scale
    panel._draw_scale = lambda scale, threshold: (drawn.append(scale),
                                                   draw_scale(scale, threshold))

    def show(peak: float) -> None:
        pod = np.zeros(N_SECTORS)
        pod[10] = peak
        panel.set_step(make_record(index=1, time_s=0.1, pod=pod, spod=pod * 0.5,
                                   pod_threshold=50.0, pod_binary=pod > 50.0))

    scale_items = [*panel._rings, *panel._ring_labels, panel.threshold_circle]
    show(1600.0)
    assert drawn == [2000.0] and all(item.isVisible() for item in scale_items)
    ring_path = panel._rings[-1].path()
    panel.clear()
    assert not any(item.isVisible() for item in scale_items)
    assert panel.threshold_line.value() == 0.0
    show(1500.0)  # the same scale, 2000
    assert drawn == [2000.0] and all(item.isVisible() for item in scale_items)
    assert panel._rings[-1].path() == ring_path
    assert panel._ring_labels[-1].toPlainText() == "2000"
    assert panel.threshold_line.value() == pytest.approx(50.0)
    panel.clear()
    show(4000.0)  # a larger scale: drawn again
    assert drawn == [2000.0, 5000.0] and panel._ring_labels[-1].toPlainText() == "5000"
    assert all(item.isVisible() for item in scale_items)


def test_histogram_rejects_mismatched_arrays(qtbot):
    from app.panels import HistogramPanel

    panel = HistogramPanel()
    qtbot.addWidget(panel)
    with pytest.raises(ValueError, match="telemetry.pod"):
        panel.set_step(make_record(spod=np.zeros(10)))


# ---------------------------------------------------------------------- network panel
def _known_network():
    from nav.neural import SteeringNetwork

    w_hidden = np.zeros((5, 10))
    w_hidden[0, 3] = 4.0  # the strongest weight: full width, positive colour
    w_hidden[1, 0] = -2.0  # half the strength, negative colour
    w_out = np.full((8, 5), 0.4)
    return SteeringNetwork(w_hidden, np.zeros(5), w_out, np.zeros(8))


def test_network_nodes_coloured_by_activation_and_choice_text(qtbot):
    from app.panels import NetworkPanel
    from app.panels.network_panel import IDLE_NODE_RGB, activation_color

    panel = NetworkPanel()
    qtbot.addWidget(panel)
    panel.set_network(_known_network())
    record = make_record()
    panel.set_step(record)
    hidden = record.telemetry.nn_hidden
    colors = panel.node_colors(1)
    for color, value in zip(colors, hidden, strict=True):
        assert color.rgb() == activation_color(value).rgb()
    # Activation 0 and 1 map to different ends of the colour map.
    assert colors[3].rgb() != colors[4].rgb()
    assert [t.toPlainText() for t in panel.activation_texts[2]][6] == "0.95"
    # Output 6 is +45 deg in Table 1; the applied 67.5 deg is the human-weighted correction.
    text = panel.choice_label.text()
    assert "+45 deg" in text and "+67.5 deg" in text
    ring_x, ring_y = panel.choice_ring.getData()
    assert (ring_x[0], ring_y[0]) == (2.0, 3.5 - 6)  # output node 6 of 8, top to bottom
    labels = [t.toPlainText() for t in panel.input_labels]
    assert labels[0] == "S0 -78.8°" and labels[8:] == ["PIR R", "PIR L"]
    save_png(panel, "network")
    # A reset clears every node back to the idle grey (not just the default brush).
    panel.clear()
    for layer in range(3):
        assert {c.getRgb()[:3] for c in panel.node_colors(layer)} == {IDLE_NODE_RGB}
    assert panel.choice_label.text() == "no step yet"


def test_network_edges_follow_weight_sign_and_magnitude(qtbot):
    from app.panels import NetworkPanel

    panel = NetworkPanel()
    qtbot.addWidget(panel)
    panel.set_network(_known_network())
    pens = panel.edge_pens()
    assert len(pens) == 5 * 10 + 8 * 5
    strongest, negative, zero = pens[0 * 10 + 3], pens[1 * 10 + 0], pens[0]
    # Width = 0.5 + 3.5 |w| / max|w|: 4.0 -> 4.0, -2.0 -> 2.25, 0 -> 0.5.
    assert strongest[1] == pytest.approx(4.0)
    assert negative[1] == pytest.approx(2.25)
    assert zero[1] == pytest.approx(0.5)
    assert strongest[0].blue() > strongest[0].red() and negative[0].red() > negative[0].blue()


def test_network_not_consulted_and_bad_shapes(qtbot):
    from app.panels import NetworkPanel

    panel = NetworkPanel()
    qtbot.addWidget(panel)
    panel.set_step(make_record(nn_choice=-1, correction_rad=0.0))
    assert "not consulted" in panel.choice_label.text()
    assert len(panel.choice_ring.getData()[0]) == 0
    # a method that has no network says so, instead of "not consulted"
    for method in ("dwa", "vfh*", "vfh"):
        panel.set_step(make_record(nn_choice=-1, correction_rad=0.0, method=method))
        assert panel.choice_label.text().startswith(f"`{method}` does not use the network")
    panel.set_step(make_record(nn_choice=-1, correction_rad=0.0, method="paper*"))
    assert "not consulted" in panel.choice_label.text()  # paper* steers with it
    with pytest.raises(ValueError, match="nn_hidden"):
        panel.set_step(make_record(nn_hidden=np.zeros(4)))


# ---------------------------------------------------------------------- sensors panel
def test_sensor_bars_equal_ranges_and_mark_missing(qtbot):
    from app.panels import SensorsPanel

    panel = SensorsPanel()
    qtbot.addWidget(panel)
    record = make_record()
    panel.set_step(record)
    # Sonar: 0.5, 1.0, inf (no echo), 2.5 flagged invalid, 0.3, 3.0, 1.7, 0.9.
    np.testing.assert_array_equal(panel.sonar.heights(), [0.5, 1.0, 0, 0, 0.3, 3.0, 1.7, 0.9])
    assert panel.sonar.status[2] == "no echo" and panel.sonar.status[3] == "invalid"
    assert panel.sonar.texts[2].toPlainText() == "no\necho"
    assert panel.sonar.texts[3].toPlainText() == "invalid"
    assert panel.sonar.texts[0].toPlainText() == "0.50"
    # Missing readings are drawn to the maximum range (3 m), never as a 0 m bar.
    assert list(panel.sonar.no_echo_bars.opts["height"]) == [0, 0, 3.0, 0, 0, 0, 0, 0]
    assert list(panel.sonar.invalid_bars.opts["height"]) == [0, 0, 0, 3.0, 0, 0, 0, 0]
    # IR: sensor 5 (0.4 m) is flagged invalid; inf at 1, 3, 6.
    np.testing.assert_array_equal(panel.ir.heights(), [0.2, 0, 0.75, 0, 0.15, 0, 0, 0.6])
    assert [i for i, s in enumerate(panel.ir.status) if s == "no echo"] == [1, 3, 6]
    assert panel.ir.status[5] == "invalid"
    assert panel.pir_states == (False, True)
    assert panel.compass.text() == "-100.0°"
    assert panel.encoders.text() == "L 1200  R 65530 ticks"
    assert panel.gps_fix.text() == "(1.10, 1.90) m"
    assert panel.gps_residual.text() == "0.040 m"
    save_png(panel, "sensors")


def test_a_no_echo_label_is_whole_inside_a_short_plot(qtbot):
    """At 1920x1080 the IR plot's "no\necho" labels stood above their bars and lost their top
    line ("no") to the view's edge: they now hang inside the empty dashed bar, whole."""
    import math
    from dataclasses import replace

    import pyqtgraph as pg
    from PySide6.QtCore import QRectF
    from PySide6.QtWidgets import QApplication

    from app.panels import SensorsPanel

    panel = SensorsPanel()
    qtbot.addWidget(panel)
    panel.resize(560, 300)  # a short dock: each plot about 120 px tall
    panel.show()
    qtbot.waitExposed(panel)
    rec = make_record()
    frame = rec.frame
    inf8 = (math.inf,) * 8
    panel.set_step(replace(rec, frame=replace(frame, ir_range_m=inf8, ir_valid=(True,) * 8)))
    QApplication.processEvents()
    plot = panel.ir
    view = plot.getViewBox()
    box = view.sceneBoundingRect()
    for text in plot.texts:
        assert text.toPlainText() == "no\necho"
        # drawn at a fixed pixel size: its box is the pixmap at the position plus the offset
        at, offset, size = text.scenePos(), text.offset(), text.pixmap().size()
        shown = QRectF(at.x() + offset.x(), at.y() + offset.y(), size.width(), size.height())
        # both lines inside the view's height (its width is the bar spacing's business)
        assert box.top() <= shown.top() and shown.bottom() <= box.bottom(), (shown, box)
        # ... and inside its dashed bar, from the top (the maximum range) down
        top = view.mapViewToScene(pg.Point(0.0, plot.max_range_m)).y()
        assert shown.top() == pytest.approx(top, abs=1.0)
    # a valid range's label still sits on its bar
    panel.set_step(rec)
    QApplication.processEvents()
    ok = [t for t, s in zip(plot.texts, plot.status, strict=True) if s == "ok"]
    assert ok and all(t.anchor == (0.5, 1.0) for t in ok)


def test_sensor_fields_are_not_elided_in_a_docks_width(qtbot):
    """At a side dock's 560 px (a 1920x1080 window's), the values under the plots show whole."""
    from PySide6.QtWidgets import QApplication

    from app.panels import SensorsPanel

    panel = SensorsPanel()
    qtbot.addWidget(panel)
    panel.resize(560, 300)
    panel.show()
    qtbot.waitExposed(panel)
    panel.set_step(make_record())
    QApplication.processEvents()
    for label in (panel.compass, panel.gps_fix, panel.gps_residual, panel.encoders):
        assert label.elided_lines() == [label.text()], (label.text(), label.width())


def test_sensor_nan_is_invalid_and_no_compass(qtbot):
    from app.panels import SensorsPanel

    panel = SensorsPanel()
    qtbot.addWidget(panel)
    frame = make_frame(sonar_range_m=(math.nan,) + (1.0,) * 7, sonar_valid=(True,) * 8,
                       compass_heading_rad=None)
    panel.set_step(make_record(frame=frame, invalid_readings=("sonar[0]: NaN",)))
    assert panel.sonar.status[0] == "invalid"
    assert panel.sonar.heights()[0] == 0.0
    assert panel.compass.text() == "no reading"
    assert "sonar[0]: NaN" in panel.invalid.text()
    panel.clear()
    assert panel.sonar.status == [] and panel.compass.text() == "—"


def test_lamps_and_badges_change_colour_without_a_new_layout(qtbot):
    """The PIR lamps, the AGPM mode badge and the metrics outcome change while a run runs:
    each only repaints (a QLabel restyled by a style sheet asked its dock for a new layout,
    and the main window then laid out all its docks again)."""
    from PySide6.QtCore import QEvent, QObject
    from PySide6.QtWidgets import QApplication, QVBoxLayout, QWidget

    from app.panels import AgpmPanel, MetricsPanel, SensorsPanel
    from app.panels.agpm_panel import mode_color
    from app.panels.sensors_panel import LAMP_OFF_COLORS, LAMP_ON_COLORS
    from nav.types import AGPM_AVOID

    host = QWidget()
    qtbot.addWidget(host)
    layout = QVBoxLayout(host)
    sensors, agpm, metrics = SensorsPanel(), AgpmPanel(), MetricsPanel()
    for panel in (sensors, agpm, metrics):
        layout.addWidget(panel)
    host.show()
    qtbot.waitExposed(host)
    sensors.set_step(make_record(index=1))  # PIR (False, True)
    agpm.set_step(make_record(index=1))
    metrics.set_step(make_record(index=1))
    QApplication.processEvents()
    requests: list[str] = []

    class LayoutRequests(QObject):
        def eventFilter(self, obj, event):  # noqa: N802 - Qt override
            if event.type() == QEvent.Type.LayoutRequest:
                requests.append(type(obj).__name__)
            return False

    watcher = LayoutRequests()
    for widget in (host, sensors, agpm, metrics):
        widget.installEventFilter(watcher)
    for _ in range(20):  # the first show's own layout passes settle first
        requests.clear()
        QApplication.processEvents()
        if not requests:
            break
    assert requests == []
    assert sensors.pir_right.colors() == LAMP_OFF_COLORS
    assert sensors.pir_left.colors() == LAMP_ON_COLORS
    assert agpm.mode_label.colors()[0] == mode_color("goal") == "#2ca02c"
    frame = make_frame(pir_detected=(True, False))
    sensors.set_step(make_record(index=2, frame=frame))
    agpm.set_step(make_record(index=2, agpm_mode=AGPM_AVOID, virtual_goal=(4.0, 6.0),
                              direction_error_accum_rad=math.radians(90)))
    metrics.set_step(dataclasses.replace(make_record(index=2), outcome="collision"))
    QApplication.processEvents()
    assert sensors.pir_right.colors() == LAMP_ON_COLORS
    assert sensors.pir_left.colors() == LAMP_OFF_COLORS
    assert agpm.mode_label.text() == "avoid-trap"
    assert agpm.mode_label.colors()[0] == mode_color("avoid-trap") == "#ff9f1a"
    assert metrics.outcome_label.text() == "collision"
    assert metrics.outcome_label.colors()[1] == "#d62728"
    assert requests == []
    # what is painted is the lamp's colour: a pixel inside its rounded box, left of the text
    image = sensors.pir_right.grab().toImage()
    pixel = image.pixelColor(3, image.height() // 2)
    assert (pixel.red(), pixel.green(), pixel.blue()) == (0xd6, 0x27, 0x28)
    sensors.clear()
    assert sensors.pir_right.colors() == LAMP_OFF_COLORS


# ---------------------------------------------------------------------- AGPM panel
def test_agpm_mode_gauge_and_transition_log(qtbot):
    from app.panels import AgpmPanel

    panel = AgpmPanel()
    qtbot.addWidget(panel)
    panel.set_step(make_record(index=1))
    assert panel.mode_label.text() == "goal" and panel.transitions == []
    # Pose (1, 2); virtual goal (4, 6): 5 m away (3-4-5 triangle).
    panel.set_step(make_record(index=2, agpm_mode=AGPM_AVOID, virtual_goal=(4.0, 6.0),
                               trap_point=(1.5, 2.5), direction_error_accum_rad=math.radians(90)))
    assert panel.mode_label.text() == "avoid-trap"
    assert panel.virtual_goal_distance_m == pytest.approx(5.0)
    assert panel.error_deg == pytest.approx(90.0)
    assert list(panel.error_bar.opts["width"]) == pytest.approx([90.0])
    # the bar (painted by Qt alone) spans 0..90 deg, 0.8 tall about y = 0, orange below 150
    rect = panel.error_bar.rect()
    assert (rect.left(), rect.width(), rect.top(), rect.height()) == pytest.approx(
        (0.0, 90.0, -0.4, 0.8))
    assert panel.error_bar.color().getRgb()[:3] == (255, 165, 40)
    assert panel.threshold_line.value() == pytest.approx(150.0)
    assert panel.trap_point_label.text() == "(1.50, 2.50) m"
    panel.set_step(make_record(index=3, agpm_mode=AGPM_ESCAPE, trap_count=1,
                               virtual_goal=(4.0, 6.0), direction_error_accum_rad=math.radians(160)))
    assert panel.error_label.text() == "160.0° of 150°"
    assert panel.error_bar.rect().width() == pytest.approx(160.0)
    assert panel.error_bar.color().getRgb()[:3] == (214, 39, 40)  # trapped: red
    assert [(t.before, t.after, t.index) for t in panel.transitions] == [
        ("goal", "avoid-trap", 2), ("avoid-trap", "escape-trap", 3)]
    # Scrubbing back to step 1 shows goal mode but logs nothing new.
    panel.set_step(make_record(index=1))
    assert panel.mode_label.text() == "goal" and len(panel.transitions) == 2
    assert "goal → avoid-trap" in panel.log.toPlainText()
    save_png(panel, "agpm")
    panel.clear()
    assert panel.transitions == [] and panel.log.toPlainText() == ""


def test_agpm_gauge_range_grows_in_halves_of_the_threshold(qtbot):
    from app.panels import AgpmPanel
    from app.panels.agpm_panel import gauge_top_deg

    # threshold 150: 1.2 x 150 = 180 while 1.05 x the error fits (up to 171.4 deg), then
    # whole halves (75 deg): 200 -> 210 -> 225, 300 -> 315 -> 375, 345 -> 362.25 -> 375
    assert gauge_top_deg(0.0, 150.0) == 180.0
    assert gauge_top_deg(171.0, 150.0) == 180.0
    assert gauge_top_deg(172.0, 150.0) == 225.0
    assert gauge_top_deg(200.0, 150.0) == 225.0
    assert gauge_top_deg(300.0, 150.0) == 375.0
    assert gauge_top_deg(345.0, 150.0) == 375.0
    panel = AgpmPanel()
    qtbot.addWidget(panel)
    top = panel.gauge.getViewBox().viewRange()[0][1]
    assert top == pytest.approx(180.0)
    panel.set_step(make_record(index=1, direction_error_accum_rad=math.radians(200)))
    assert panel.gauge.getViewBox().viewRange()[0][1] == pytest.approx(225.0)
    panel.set_step(make_record(index=2, direction_error_accum_rad=math.radians(214)))
    assert panel.gauge.getViewBox().viewRange()[0][1] == pytest.approx(225.0)  # 224.7: fits
    panel.set_step(make_record(index=3, direction_error_accum_rad=math.radians(300)))
    assert panel.gauge.getViewBox().viewRange()[0][1] == pytest.approx(375.0)


def test_agpm_panel_says_a_method_without_trap_recovery_does_not_use_it(qtbot):
    from app.panels import AgpmPanel

    panel = AgpmPanel()
    qtbot.addWidget(panel)
    # dwa's steps carry the navigator's filler "goal" mode and zeros: the panel must not show
    # them as a trap-recovery state.
    panel.set_step(make_record(index=1, method="dwa", direction_error_accum_rad=math.radians(40)))
    assert panel.mode_label.text() == "not used by dwa"
    assert panel.trap_count_label.text() == "—" and panel.error_label.text() == "—"
    assert list(panel.error_bar.opts["width"]) == [0.0]
    # The paper's method (and paper*) have AGPM: the fields come back.
    panel.set_step(make_record(index=2, method="paper*", direction_error_accum_rad=math.radians(40)))
    assert panel.mode_label.text() == "goal"
    assert panel.error_label.text() == "40.0° of 150°"


# ---------------------------------------------------------------------- localisation panel
def test_localization_errors_computed_from_poses(qtbot):
    from app.panels import LocalizationPanel

    panel = LocalizationPanel()
    qtbot.addWidget(panel)
    truth = Pose2D(1.0, 1.6, math.radians(20.0))
    # Fused (1, 2) vs truth (1, 1.6): 0.4 m. DR (1.3, 2.4) vs truth: hypot(0.3, 0.8).
    # GPS (1.1, 1.9): hypot(0.1, 0.3). Headings: fused 30 - 20 = +10 deg, DR 35 - 20 = +15 deg.
    panel.set_step(make_record(index=1, true_pose=truth, time_s=0.1))
    panel.set_step(make_record(index=2, true_pose=Pose2D(1.0, 2.0, math.radians(-175.0)),
                               time_s=0.2, gps_fix=None,
                               pose=Pose2D(1.0, 2.0, math.radians(175.0))))
    np.testing.assert_allclose(panel.fused_error.v, [0.4, 0.0])
    np.testing.assert_allclose(panel.dr_error.v[0], math.hypot(0.3, 0.8))
    np.testing.assert_allclose(panel.gps_error.v, [math.hypot(0.1, 0.3)])
    np.testing.assert_allclose(panel.gps_error.t, [0.1])
    # 175 - (-175) wraps to -10 deg, not +350.
    np.testing.assert_allclose(panel.fused_heading_error.v, [10.0, -10.0], atol=1e-9)
    np.testing.assert_allclose(panel.dr_heading_error.v[0], 15.0)
    np.testing.assert_allclose(panel.fused_curve.getData()[1], [0.4, 0.0])
    np.testing.assert_allclose(panel.fused_curve.getData()[0], [0.1, 0.2])
    assert panel.cursor_time_s is None
    # Scrubbing back: no append, the cursor sits at the shown step's time.
    panel.set_step(make_record(index=1, true_pose=truth, time_s=0.1))
    assert panel.fused_error.n == 2 and panel.cursor_time_s == pytest.approx(0.1)
    panel.set_step(make_record(index=3, true_pose=truth, time_s=0.3))
    assert panel.fused_error.n == 3 and panel.cursor_time_s is None
    save_png(panel, "localization")
    panel.clear()
    assert panel.fused_error.n == 0 and _n_points(panel.fused_curve) == 0


def test_localization_axes_start_at_a_floor_and_keep_one_width(qtbot):
    from app.panels import LocalizationPanel
    from app.panels.localization_panel import HEADING_ERROR_TOP_MIN_DEG, POSITION_ERROR_TOP_MIN_M

    panel = LocalizationPanel()
    qtbot.addWidget(panel)
    panel.resize(400, 420)
    panel.show()
    axes = [plot.getAxis("left") for plot in (panel.position_plot, panel.heading_plot)]
    widths = set()
    # Errors of 1 mm and 0.01 deg (a run's first steps): the tops are the floors, not 0.002 m.
    estimate = {"pose": Pose2D(1.0, 2.0, 0.0), "dead_reckoning_pose": Pose2D(1.0, 2.0, 0.0),
                "gps_fix": None}
    truth = Pose2D(1.0, 1.999, math.radians(0.01))
    panel.set_step(make_record(index=1, true_pose=truth, time_s=0.1, **estimate))
    qtbot.wait(1)
    assert panel._ranges[1:] == (POSITION_ERROR_TOP_MIN_M, HEADING_ERROR_TOP_MIN_DEG)
    widths.add(tuple(axis.width() for axis in axes))
    # Errors that grow (0.4 m, then 3 m; 10 then 90 deg): wider labels, the same axis width.
    for index, (dy, heading_deg) in enumerate(((0.4, 10.0), (3.0, 90.0)), start=2):
        panel.set_step(make_record(index=index, time_s=0.1 * index, **estimate,
                                   true_pose=Pose2D(1.0, 2.0 - dy, math.radians(heading_deg))))
        qtbot.wait(1)
        widths.add(tuple(axis.width() for axis in axes))
    assert panel._ranges[1] == 5.0 and panel._ranges[2] == 100.0
    assert len(widths) == 1 and len(set(next(iter(widths)))) == 1  # one width, both plots


def test_localization_takes_a_frames_skipped_steps_at_once_with_the_same_errors(qtbot):
    """At "max" ~50 steps a frame reach the panel through add_steps; they go into the series
    in one numpy pass, with the errors computed here step by step from the poses."""
    from app.panels import LocalizationPanel
    from app.panels.localization_panel import Series
    from app.resources import default_scenario_path
    from nav.geometry import wrap_to_pi
    from sim.engine import Simulation
    from sim.scenario_file import load_scenario

    sim = Simulation(load_scenario(default_scenario_path()), seed=0)
    records = [sim.step() for _ in range(120)]
    panel = LocalizationPanel()
    qtbot.addWidget(panel)
    panel.add_steps(records[:47])
    panel.add_steps(records[30:110])  # overlapping: steps already taken are not added again
    panel.set_step(records[110])
    taken = records[:111]
    assert panel.fused_error.n == panel.dr_heading_error.n == 111
    assert panel.fused_error.t.tolist() == [r.time_s for r in taken]
    assert panel.fused_error.v.tolist() == pytest.approx(
        [math.hypot(r.telemetry.pose.x_m - r.true_pose.x_m, r.telemetry.pose.y_m - r.true_pose.y_m)
         for r in taken], abs=1e-12)
    dr = [r.telemetry.dead_reckoning_pose for r in taken]
    assert panel.dr_error.v.tolist() == pytest.approx(
        [math.hypot(p.x_m - r.true_pose.x_m, p.y_m - r.true_pose.y_m)
         for p, r in zip(dr, taken, strict=True)], abs=1e-12)
    assert panel.dr_heading_error.v.tolist() == pytest.approx(
        [math.degrees(wrap_to_pi(p.heading_rad - r.true_pose.heading_rad))
         for p, r in zip(dr, taken, strict=True)], abs=1e-9)
    fixes = [r for r in taken if r.telemetry.gps_fix is not None]
    assert fixes and panel.gps_error.t.tolist() == [r.time_s for r in fixes]
    assert panel.gps_error.v.tolist() == pytest.approx(
        [math.hypot(r.telemetry.gps_fix[0] - r.true_pose.x_m,
                    r.telemetry.gps_fix[1] - r.true_pose.y_m) for r in fixes], abs=1e-12)
    # Series.extend thins a long series exactly as appending point by point does
    one, many = Series(max_points=50), Series(max_points=50)
    for k in range(120):
        one.append(float(k), 2.0 * k)
    many.extend(np.arange(30.0), 2.0 * np.arange(30.0))
    many.extend(np.arange(30.0, 120.0), 2.0 * np.arange(30.0, 120.0))
    assert many.n == one.n == 48 and many.t.tolist() == one.t.tolist()
    with pytest.raises(ValueError, match="extend: t and v need equal lengths"):
        many.extend(np.zeros(2), np.zeros(3))


def test_localization_without_truth_shows_gps_residual(qtbot):
    from app.panels import LocalizationPanel

    panel = LocalizationPanel()
    qtbot.addWidget(panel)
    # GPS (1.1, 1.9) vs estimate (1, 2): hypot(0.1, 0.1); compass -100 vs estimate 30 deg:
    # wrap(-130 deg) = -130 deg.
    panel.set_step(make_record(index=1, true_pose=None))
    assert "No ground truth" in panel.notice.text() and not panel.notice.isHidden()
    np.testing.assert_allclose(panel.gps_error.v, [math.hypot(0.1, 0.1)])
    np.testing.assert_allclose(panel.fused_heading_error.v, [-130.0])
    assert panel.fused_error.n == 0 and not panel.fused_curve.isVisible()
    # the key above the plots names what is drawn, and only that
    key = panel.key.text()
    assert "GPS fix − estimate" in key and "compass − estimate" in key
    assert "dead reckoning" not in key and not panel.dr_heading_curve.isVisible()
    assert "Heading residual (compass − estimate)" in panel.heading_plot.plotItem.titleLabel.text
    # truth again (the simulator): the three error curves are named
    panel.clear()
    panel.set_step(make_record(index=1, true_pose=Pose2D(1.0, 2.0, 0.0)))
    key = panel.key.text()
    assert all(name in key for name in ("fused", "dead reckoning", "GPS fix"))
    assert "estimate" not in key and panel.dr_heading_curve.isVisible()


def test_localization_series_is_bounded():
    from app.panels.localization_panel import Series

    series = Series(max_points=10)
    for i in range(11):
        series.append(float(i), float(i))
    # 11 > 10: the older half (0..4) is thinned to 0, 2, 4; 5..10 are kept.
    assert list(series.t) == [0, 2, 4, 5, 6, 7, 8, 9, 10]


# ---------------------------------------------------------------------- metrics panel
def test_metrics_table_and_live_values(qtbot):
    from app.panels import MetricsPanel
    from sim.metrics import RunMetrics

    panel = MetricsPanel()
    qtbot.addWidget(panel)
    metrics = RunMetrics(success=True, time_s=12.345, path_length_m=7.5, collisions=2,
                         min_clearance_m=0.125, min_human_clearance_m=math.inf,
                         trap_detections=1, trap_escapes=1, localization_rms_m=math.nan,
                         final_position_error_m=0.05, outcome="success", steps=124)
    panel.set_metrics(metrics)
    assert panel.metric_text("success") == "yes"
    assert panel.metric_text("time_s") == "12.345 s"
    assert panel.metric_text("path_length_m") == "7.500 m"
    assert panel.metric_text("collisions") == "2"
    assert panel.metric_text("min_human_clearance_m") == "∞ m"
    assert panel.metric_text("localization_rms_m") == "n/a"
    assert panel.table.rowCount() == len(dataclasses.fields(RunMetrics))
    # A new run: the rows stay, with no value, and the next metrics fill them in place.
    first_name_item = panel.table.item(0, 0)
    panel.clear()
    assert panel.table.rowCount() == len(dataclasses.fields(RunMetrics))
    assert panel.metric_text("time_s") == panel.metric_text("success") == "—"
    panel.set_metrics(dataclasses.replace(metrics, time_s=3.5, success=False))
    assert (panel.metric_text("time_s"), panel.metric_text("success")) == ("3.500 s", "no")
    assert panel.metric_text("path_length_m") == "7.500 m"
    assert panel.table.item(0, 0) is first_name_item
    # Other metrics (another dataclass) rebuild the rows.
    panel.set_metrics({"steps": 7})
    assert panel.table.rowCount() == 1 and panel.metric_text("steps") == "7"
    panel.set_metrics(metrics)
    assert panel.table.rowCount() == len(dataclasses.fields(RunMetrics))
    panel.set_step(make_record(index=42, collisions=3, outcome="collision"))
    assert (panel.time_label.text(), panel.step_label.text(), panel.collisions_label.text(),
            panel.outcome_label.text()) == ("1.5 s", "42", "3", "collision")
    save_png(panel, "metrics")
    with pytest.raises(TypeError, match="metrics"):
        panel.set_metrics(3)


# ---------------------------------------------------------------------- a real simulation
@pytest.fixture(scope="module")
def trap_run():
    """fig7_trap records from the real engine (1200 steps: the U trap makes AGPM switch modes)."""
    from app.resources import scenario_path
    from sim.engine import Simulation
    from sim.scenario_file import load_scenario

    sim = Simulation(load_scenario(scenario_path("fig7_trap")), seed=1)
    records = []
    while not sim.done:
        records.append(sim.step())
    return records


def test_panels_follow_a_real_simulation(qtbot, trap_run):
    from app.panels import AgpmPanel, HistogramPanel, LocalizationPanel, NetworkPanel, SensorsPanel

    agpm, loc = AgpmPanel(), LocalizationPanel()
    hist, net, sensors = HistogramPanel(), NetworkPanel(), SensorsPanel()
    for widget in (agpm, loc, hist, net, sensors):
        qtbot.addWidget(widget)
    for record in trap_run:
        agpm.set_step(record)
        loc.set_step(record)
    modes = [r.telemetry.agpm_mode for r in trap_run]
    changes = [(trap_run[i].index, modes[i - 1], modes[i]) for i in range(1, len(modes))
               if modes[i] != modes[i - 1]]
    assert changes, "the trap scenario should switch AGPM modes"
    assert [(t.index, t.before, t.after) for t in agpm.transitions] == changes[-500:]
    traps = [r.telemetry.trap_count for r in trap_run]
    rises = [trap_run[i].index for i in range(1, len(traps))
             if traps[i] > traps[i - 1] and modes[i] == modes[i - 1]]
    assert [t.index for t in agpm.trap_events] == rises
    assert agpm.trap_count_label.text() == str(traps[-1])
    last = trap_run[-1]
    true, est = last.true_pose, last.telemetry.pose
    assert loc.fused_error.n == len(trap_run)
    assert loc.fused_error.v[-1] == pytest.approx(math.hypot(est.x_m - true.x_m,
                                                             est.y_m - true.y_m))
    assert loc.gps_error.n == sum(r.telemetry.gps_fix is not None for r in trap_run)
    for record in trap_run[::100]:
        hist.set_step(record)
        net.set_step(record)
        sensors.set_step(record)
        np.testing.assert_array_equal(hist.spod_curve.getData()[1], record.telemetry.spod)
        assert hist.threshold_line.value() == pytest.approx(record.telemetry.pod_threshold)
        finite = [r if v and math.isfinite(r) else 0.0
                  for r, v in zip(record.frame.sonar_range_m, record.frame.sonar_valid,
                                  strict=True)]
        np.testing.assert_allclose(sensors.sonar.heights(), finite)
    # The histogram and network PNGs from a real step, for a look.
    save_png(hist, "histogram_real")
    save_png(net, "network_real")


def test_records_without_telemetry_leave_panels_unchanged(qtbot):
    from app.panels import (
        AgpmPanel,
        HistogramPanel,
        LocalizationPanel,
        MetricsPanel,
        NetworkPanel,
        SensorsPanel,
    )

    record = dataclasses.replace(make_record(index=7), telemetry=None)
    for cls in (HistogramPanel, NetworkPanel, SensorsPanel, AgpmPanel, LocalizationPanel,
                MetricsPanel):
        panel = cls()
        qtbot.addWidget(panel)
        panel.set_step(record)  # must not raise
    # The sensors panel still shows the raw frame; the metrics panel the live values.
    assert panel.step_label.text() == "7"


def test_network_panel_set_scenario_uses_table_1_corrections(qtbot):
    from types import SimpleNamespace

    from app.panels import NetworkPanel
    from nav.params import NavParams

    nav = NavParams().replace_in("network", output_corrections_deg=(-5.0, -15.0, -30.0, -60.0,
                                                                   5.0, 15.0, 30.0, 60.0))
    panel = NetworkPanel()
    qtbot.addWidget(panel)
    panel.set_scenario(SimpleNamespace(nav=nav))
    assert [t.toPlainText() for t in panel.output_labels][6] == "+30 deg"
    panel.set_step(make_record(correction_rad=math.radians(30.0)))
    assert "Output 6 → +30 deg" in panel.choice_label.text()
    assert "applied" not in panel.choice_label.text()  # no human weighting: same angle


def test_agpm_logs_transitions_of_steps_no_frame_drew(qtbot):
    """At high speed several steps run between two frames: the binding hands the skipped
    ones to add_steps, so a mode change that lasted only between two frames is still logged."""
    from app.panels import AgpmPanel

    panel = AgpmPanel()
    qtbot.addWidget(panel)
    panel.set_step(make_record(index=1))
    # steps 2..4 were never drawn: avoid at 2, escape at 3 (a trap), back to goal at 4
    panel.add_steps([make_record(index=2, agpm_mode=AGPM_AVOID),
                     make_record(index=3, agpm_mode=AGPM_ESCAPE, trap_count=1),
                     make_record(index=4)])
    panel.set_step(make_record(index=5))  # the frame draws step 5 (goal mode)
    assert [(t.before, t.after, t.index) for t in panel.transitions] == [
        ("goal", "avoid-trap", 2), ("avoid-trap", "escape-trap", 3), ("escape-trap", "goal", 4)]
    assert panel.mode_label.text() == "goal"
    # handing over a step already seen (after a scrub back) logs nothing twice
    panel.add_steps([make_record(index=3, agpm_mode=AGPM_ESCAPE, trap_count=1)])
    assert len(panel.transitions) == 3


def test_agpm_logs_a_new_trap_in_a_long_run_of_one_mode_handed_over(qtbot):
    """~90 skipped steps a frame at "max", nearly all in the mode of the step before: a
    second trap (trap count 1 -> 2) while staying in escape-trap is logged at its step, and
    the steps handed over again are not."""
    from app.panels import AgpmPanel

    panel = AgpmPanel()
    qtbot.addWidget(panel)
    panel.set_step(make_record(index=1, agpm_mode=AGPM_ESCAPE, trap_count=1))
    skipped = [make_record(index=i, agpm_mode=AGPM_ESCAPE, trap_count=1) for i in range(2, 60)]
    skipped += [make_record(index=i, agpm_mode=AGPM_ESCAPE, trap_count=2) for i in range(60, 92)]
    panel.add_steps(skipped)
    assert panel.transitions == []
    assert [(t.after, t.index, t.trap_count) for t in panel.trap_events] == [
        ("escape-trap", 60, 2)]
    assert "step     60:  trap #2 detected" in panel.log.toPlainText()
    panel.add_steps(skipped[40:])
    panel.set_step(make_record(index=92, agpm_mode=AGPM_ESCAPE, trap_count=2))
    assert len(panel.trap_events) == 1 and panel.transitions == []


def test_localization_series_take_the_skipped_steps_once(qtbot):
    from app.panels import LocalizationPanel

    panel = LocalizationPanel()
    qtbot.addWidget(panel)
    panel.set_step(make_record(index=1))
    panel.add_steps([make_record(index=2), make_record(index=3)])
    panel.add_steps([make_record(index=3)])  # already taken: not added again
    panel.set_step(make_record(index=4))
    assert panel.fused_error.n == 4 and panel.dr_error.n == 4


def test_polar_ring_labels_do_not_overlap_in_a_small_view(qtbot):
    from PySide6.QtCore import QRectF
    from PySide6.QtWidgets import QApplication

    from app.panels import HistogramPanel

    panel = HistogramPanel()
    qtbot.addWidget(panel)
    panel.resize(420, 260)  # a laptop's dock: the polar view about 170 px across
    panel.show()
    qtbot.waitExposed(panel)
    panel.set_step(make_record())
    QApplication.processEvents()  # the view's range reaches its transform
    view = panel.polar.scene().views()[0]
    boxes = []
    for label in panel._ring_labels:
        at = view.mapFromScene(label.scenePos())
        offset, size = label.offset(), label.pixmap().size()
        boxes.append(QRectF(at.x() + offset.x(), at.y() + offset.y(),
                            size.width(), size.height()).adjusted(3, 3, -3, -3))  # text, not margin
    assert [label.toPlainText() for label in panel._ring_labels] == ["500", "1000", "2000"]
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            assert not boxes[i].intersects(boxes[j]), (i, j, boxes[i], boxes[j])


def test_histogram_labels_lie_over_the_live_curves_on_a_dark_box(qtbot):
    """A POD peak crossing a ring value or a mark's name left it unreadable (seen at
    1280x720: "500" and "threshold" drawn through by the curves): the labels are stacked over
    every curve and bar of their view, each on a box of the views' black."""
    from app.panels import HistogramPanel
    from app.panels.histogram_panel import LABEL_BACKGROUND

    panel = HistogramPanel()
    qtbot.addWidget(panel)
    marks = (panel.threshold_line, panel.target_line, panel.steer_line)
    # before a step the marks are hidden (all at 0, their names lay on top of each other)
    assert not any(mark.isVisible() or mark.line.isVisible() for mark in marks)
    panel.set_step(make_record())
    assert all(mark.isVisible() and mark.line.isVisible() for mark in marks)
    panel.clear()  # a reset hides them again
    assert not any(mark.isVisible() for mark in marks)
    panel.set_step(make_record())
    labels = [(panel.polar, label) for label in panel._ring_labels] + [
        (panel.chart, mark.label) for mark in (panel.threshold_line, panel.target_line,
                                               panel.steer_line)]
    for plot, label in labels:
        others = [item for item in plot.getViewBox().addedItems
                  if item not in [lab for _p, lab in labels]]
        assert others and all(label.zValue() > item.zValue() for item in others), label.text()
        corner = label.pixmap().toImage().pixelColor(0, 0)
        assert (corner.getRgb()[:3], corner.alpha()) == (LABEL_BACKGROUND[:3],
                                                         LABEL_BACKGROUND[3]), label.text()
