"""The workbench attached, read-only, to a robot session's telemetry stream (hardware/telemetry):
attach, the steps reach the map, the panels and the timeline, detach, attach again."""

from __future__ import annotations

from dataclasses import replace

from hardware.telemetry import TelemetryServer
from sim.engine import Simulation
from tests.app.test_main_window import STEP_PANELS

WAIT_MS = 20_000  # guard only: each wait ends on the signal it waits for


def robot_records(scenario, n: int):
    """n StepRecords as a robot session makes them (true_pose None: no ground truth)."""
    sim = Simulation(scenario)
    return [replace(sim.step(), true_pose=None) for _ in range(n)]


def test_attach_shows_live_steps_then_detach_and_attach_again(main_window, load_bundled, qtbot):
    window = main_window
    scenario = load_bundled("default")
    window.load_scenario(scenario)
    records = robot_records(scenario, 8)
    box = window.connection_panel.monitor_box
    monitor = box.monitor
    with TelemetryServer(goal_xy=scenario.goal, method="paper", fusion="ekf") as server:
        box.address_edit.setText(server.address)
        with qtbot.waitSignal(monitor.sigAttached, timeout=WAIT_MS):
            box.attach_button.click()
        assert window.controller.robot is monitor  # the window shows the monitored robot
        assert "read-only" in box.status_label.text() and "paper / ekf" in box.status_label.text()
        assert not box.attach_button.isEnabled() and box.detach_button.isEnabled()
        qtbot.waitUntil(lambda: server.client_count == 1, timeout=WAIT_MS)
        for record in records[:5]:
            with qtbot.waitSignal(window.controller.sigStep, timeout=WAIT_MS):
                server.publish_step(record)
        last = window.controller.timeline.last
        assert last.index == 4 and last.true_pose is None
        assert last.telemetry.pose == records[4].telemetry.pose
        for name in STEP_PANELS:
            assert window.bindings[name].last_index == 4, name
        assert window.map_view.last_record is last
        # Run / Esc in robot mode go to the monitor, which never commands anything.
        window.controller.run()
        window.controller.stop()
        assert monitor.attached

        with qtbot.waitSignal(monitor.sigDetached, timeout=WAIT_MS):
            box.detach_button.click()
        assert window.controller.robot is None  # back to the simulation
        qtbot.waitUntil(lambda: server.client_count == 0, timeout=WAIT_MS)

        with qtbot.waitSignal(monitor.sigAttached, timeout=WAIT_MS):
            box.attach_button.click()
        qtbot.waitUntil(lambda: server.client_count == 1, timeout=WAIT_MS)
        with qtbot.waitSignal(window.controller.sigStep, timeout=WAIT_MS):
            server.publish_step(records[5])
        assert window.controller.timeline.last.index == 5
    # The session ended its stream: the monitor says so and the window leaves robot mode.
    qtbot.waitUntil(lambda: not monitor.attached, timeout=WAIT_MS)
    assert "the session ended the stream" in box.status_label.text()
    assert window.controller.robot is None


def test_attach_to_nothing_is_a_message_not_a_freeze(main_window, qtbot):
    box = main_window.connection_panel.monitor_box
    box.address_edit.setText("127.0.0.1:9")  # discard port: nothing listens
    with qtbot.waitSignal(box.monitor.sigError, timeout=WAIT_MS) as blocker:
        box.attach_button.click()
    assert "cannot attach to 127.0.0.1:9" in blocker.args[0]
    assert box.status_label.text() == blocker.args[0]
    assert box.attach_button.isEnabled()
    box.address_edit.setText("no port here")
    assert not box.attach()
    assert "expected HOST:PORT" in box.status_label.text()
    assert main_window.controller.robot is None


def test_the_connection_panel_names_the_only_sensor_suite_the_link_carries(main_window):
    from PySide6.QtWidgets import QLabel

    texts = [label.text() for label in main_window.connection_panel.findChildren(QLabel)]
    assert any("8 sonar + 8 IR + 2 PIR" in t for t in texts)


def test_a_workbench_serves_its_own_robot_session_to_another(main_window, load_bundled, qtbot):
    from app.monitor import TelemetryMonitor

    panel = main_window.connection_panel
    box = panel.monitor_box
    box.serve_edit.setText("127.0.0.1:0")  # any free port
    box.serve_check.setChecked(True)
    assert box.server is not None and box.serve_label.text().startswith("serving on 127.0.0.1:")
    other = TelemetryMonitor()  # the other workbench's monitor
    steps = []
    other.sigStep.connect(steps.append)
    with qtbot.waitSignal(other.sigAttached, timeout=WAIT_MS):
        other.attach(box.server.address)
    qtbot.waitUntil(lambda: box.server.client_count == 1, timeout=WAIT_MS)
    record = robot_records(load_bundled("default"), 1)[0]
    with qtbot.waitSignal(other.sigStep, timeout=WAIT_MS):
        panel.bridge.sigStep.emit(record)  # what the bridge emits for each navigated frame
    assert steps[0].index == record.index and steps[0].frame == record.frame
    with qtbot.waitSignal(other.sigLinkState, timeout=WAIT_MS) as state:
        panel.bridge.sigLinkState.emit("paused", "paused by the application")
    assert state.args == ["paused", "paused by the application"]
    other.detach()
    box.serve_check.setChecked(False)
    assert box.server is None and box.serve_edit.isEnabled()
    box.serve_edit.setText("10.1.2.3:5000")
    box.serve_check.setChecked(True)
    assert box.server is None and "not a loopback address" in box.serve_label.text()
    assert not box.serve_check.isChecked()
