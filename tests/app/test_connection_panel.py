"""ConnectionPanel offscreen, against the real emulator on a loopback socket.

Port listing is made deterministic by monkeypatching hardware.ports.list_ports. Waits are
qtbot.waitSignal / waitUntil / emulator Condition waits; panels are cleaned up at teardown.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from app.connection_panel import (
    DEFAULT_BAUD,
    MODE_ROBOT,
    MODE_SIMULATION,
    ConnectionPanel,
    GoalClickHandler,
    recording_file_name,
)
from app.dock_layout import dock_content
from app.robot_bridge import RobotBridge
from hardware import ports as hw_ports
from hardware.emulator import RobotEmulator, TcpTransport
from hardware.ports import PortInfo
from tests.app.test_robot_bridge import BAUD, LINK_OPTIONS, METHOD, SPEED

FAKE_PORTS = [PortInfo("/dev/ttyACM0", "Arduino Uno", "2341:0043"),
              PortInfo("/dev/ttyUSB0", "FT232R USB UART", "0403:6001")]
FIXED_CLOCK_S = 1_700_000_000.0  # the recording file name comes from this injected clock
# Upper bound for "until this happens" waits: they return as soon as it does, and a loaded
# 2-core CI machine can hold the GUI thread or the emulator for seconds.
WAIT_MS = 20_000


@pytest.fixture
def emulator(load_bundled):
    sc = load_bundled("fig11_obstacle")
    emu = RobotEmulator(sc, TcpTransport("127.0.0.1", 0), baudrate=BAUD, time_scale=SPEED, seed=2,
                        lockstep=True)
    emu.start()
    yield emu, sc
    emu.stop()


@pytest.fixture
def panel(qtbot, monkeypatch, tmp_path, load_bundled):
    monkeypatch.setattr(hw_ports, "list_ports", lambda: list(FAKE_PORTS))
    bridge = RobotBridge(link_options=LINK_OPTIONS, stats_interval_ms=50)
    widget = ConnectionPanel(bridge, recordings_dir=tmp_path / "recordings",
                             clock=lambda: FIXED_CLOCK_S)
    qtbot.addWidget(widget)
    sc = load_bundled("fig11_obstacle")
    sc.method = METHOD
    widget.set_scenario(sc)
    yield widget
    widget.cleanup()


def connect(qtbot, panel, emu, baud=BAUD):
    panel.port_combo.setCurrentText(emu.address)
    panel.baud_combo.setCurrentText(str(baud))
    with qtbot.waitSignal(panel.bridge.sigLinkState, timeout=WAIT_MS,
                          check_params_cb=lambda s, _r: s == "connected"):
        assert panel.connect_robot()
    qtbot.waitUntil(lambda: panel.bridge.session_state == "paused", timeout=WAIT_MS)


def test_ports_are_listed_refreshable_and_typed_urls_kept(qtbot, panel, monkeypatch):
    assert panel.port_urls() == ["/dev/ttyACM0", "/dev/ttyUSB0"]
    assert panel.port_combo.currentText() == "/dev/ttyACM0"
    assert panel.port_combo.itemData(1, 3) == "FT232R USB UART 0403:6001"  # 3 = ToolTipRole
    assert panel.baudrate() == DEFAULT_BAUD == 9600
    monkeypatch.setattr(hw_ports, "list_ports",
                        lambda: [PortInfo("/dev/ttyUSB1", "CP2102", "10C4:EA60")])
    panel.port_combo.setCurrentText("socket://127.0.0.1:5760")
    panel.refresh_button.click()
    assert panel.port_urls() == ["/dev/ttyUSB1"]
    assert panel.port_combo.currentText() == "socket://127.0.0.1:5760"


def test_a_failing_port_list_is_a_message(qtbot, panel, monkeypatch):
    def broken():
        raise OSError("udev is gone")

    monkeypatch.setattr(hw_ports, "list_ports", broken)
    panel.refresh_ports()
    assert "cannot list serial ports" in panel.message_label.text()


def test_recording_path_is_shown_and_in_the_user_folder(panel, tmp_path):
    assert panel.record_check.isChecked()
    assert str(tmp_path / "recordings") in panel.record_label.text()
    assert recording_file_name(FIXED_CLOCK_S).startswith("robot-2023111")
    panel.record_check.setChecked(False)
    assert panel.record_label.text() == "not recording"


def test_connect_steps_stats_monitor_and_pose(qtbot, panel, emulator, tmp_path):
    emu, sc = emulator
    modes = []
    panel.sigModeChanged.connect(modes.append)
    connect(qtbot, panel, emu)
    assert modes == [MODE_ROBOT] and panel.radio_robot.isChecked()
    assert not panel.connect_button.isEnabled() and panel.disconnect_button.isEnabled()
    assert panel.state_label.text() == "connected · paused"
    expected = tmp_path / "recordings" / recording_file_name(FIXED_CLOCK_S)
    assert panel.record_label.text() == f"recording to {expected}"
    qtbot.waitUntil(lambda: panel.stat_labels["frames"].text() not in ("—", "0"), timeout=WAIT_MS)
    qtbot.waitUntil(lambda: panel.robot_label.text().startswith("protocol v2"), timeout=WAIT_MS)
    assert panel.robot_label.text().endswith("the navigator uses this geometry")
    assert panel.pose_label.text() == "—"  # no navigated step yet
    with qtbot.waitSignal(panel.bridge.sigStep, timeout=WAIT_MS):
        panel.go()
    x0, y0 = sc.start.x_m, sc.start.y_m
    assert panel.pose_label.text().startswith("x ")
    frames_before = int(panel.stat_labels["frames"].text())
    qtbot.waitUntil(lambda: int(panel.stat_labels["frames"].text()) > frames_before + 5,
                    timeout=WAIT_MS)
    assert panel.stat_labels["crc_errors"].text() == "0"
    assert panel.stat_labels["commands"].text().split()[0] != "0"
    assert panel.sonar_label.text().endswith(" m") and len(panel.sonar_label.text().split()) == 9
    # The raw monitor shows sensor frames in hex; pausing it freezes the text.
    qtbot.waitUntil(lambda: "rx a5 5a 27 02" in panel.monitor.toPlainText(), timeout=WAIT_MS)
    panel.monitor_pause_check.setChecked(True)
    frozen = panel.monitor.toPlainText()
    shown = panel.frames_shown
    qtbot.waitUntil(lambda: int(panel.stat_labels["frames"].text()) > frames_before + 15,
                    timeout=WAIT_MS)
    assert panel.monitor.toPlainText() == frozen and panel.frames_shown == shown
    # The robot moved from its start (the pose label shows the estimate) within 100 more
    # commands (10 s of navigation), however slowly a loaded machine runs either side: robot
    # time alone does not bound it, since a starved PC side lets the emulator's watchdog stop
    # the motors while its clock runs on (the wall-clock guard only stops a hang).
    def moved(e) -> bool:
        return abs(e.robot.true_pose.x_m - x0) + abs(e.robot.true_pose.y_m - y0) > 0.2

    commands_limit = emu.stats.commands_received + 100
    emu.wait_for(lambda e: moved(e) or e.stats.commands_received > commands_limit, 120.0)
    assert moved(emu), emu.stats
    panel.disconnect_robot()
    assert panel.connect_button.isEnabled()


def test_monitor_keeps_only_the_last_n_frames(qtbot, panel):
    panel.set_monitor_lines(5)
    for i in range(12):
        panel.add_raw_frame(f"rx {i:02x}")
    assert panel.monitor.toPlainText().splitlines() == [f"rx {i:02x}" for i in range(7, 12)]


def motors_running(emu) -> bool:
    """Either wheel turning (forward, or backward while the navigator turns on the spot)."""
    return max(abs(v) for v in emu.robot.wheel_speeds_m_s) > 0.05


def test_emergency_stop_button_and_esc_stop_the_motors(qtbot, panel, emulator):
    # The waits are upper bounds for a loaded 2-core CI machine (they return at once when
    # met); the stop latency itself is measured by benchmarks/bench_link.py.
    emu, _sc = emulator
    connect(qtbot, panel, emu)
    panel.go()
    assert emu.wait_for(motors_running, 4.0)
    assert "background: #c62828" in panel.estop_button.styleSheet()  # red
    stops = emu.stats.stops_received
    panel.estop_button.click()
    assert emu.wait_for(lambda e: e.stats.stops_received > stops and e.motors_stopped, 5.0)
    assert emu.wait_for(lambda e: e.robot.wheel_speeds_m_s == (0.0, 0.0), 5.0)
    qtbot.waitUntil(lambda: "EMERGENCY STOP" in panel.message_label.text(), timeout=WAIT_MS)
    # Go again, then Esc (the panel's shortcut) stops again.
    panel.go()
    assert emu.wait_for(lambda e: not e.motors_stopped and motors_running(e), 4.0)
    stops = emu.stats.stops_received
    panel.esc.activated.emit()
    assert emu.wait_for(lambda e: e.stats.stops_received > stops and e.motors_stopped, 5.0)


def test_unplug_shows_lost_within_1_5_s_and_replug_reconnects(qtbot, panel, emulator):
    emu, _sc = emulator
    connect(qtbot, panel, emu)
    with qtbot.waitSignal(panel.bridge.sigLinkState, timeout=1500,
                          check_params_cb=lambda s, _r: s == "lost"):
        emu.unplug()
    assert panel.state_label.text().startswith("link lost")
    assert "link lost" in panel.message_label.text()
    panel.refresh_ports()
    with qtbot.waitSignal(panel.bridge.sigLinkState, timeout=WAIT_MS,
                          check_params_cb=lambda s, _r: s == "connected"):
        emu.replug()
    assert panel.state_label.text().startswith("connected")
    qtbot.waitUntil(lambda: panel.stat_labels["reconnects"].text() == "1", timeout=WAIT_MS)


@pytest.mark.parametrize("url, expected", [("bogus://robot", "not a port URL"),
                                           ("socket://127.0.0.1:1", "connection refused"),
                                           ("/dev/ttyFUSIONNAV_NOPE", "no such port")])
def test_bad_url_shows_a_message_and_nothing_crashes(qtbot, panel, url, expected):
    panel.port_combo.setCurrentText(url)
    with qtbot.waitSignal(panel.bridge.sigError, timeout=WAIT_MS):
        assert panel.connect_robot()
    assert expected in panel.message_label.text()
    assert panel.state_label.text() == "error"
    assert panel.connect_button.isEnabled() and not panel.go_button.isEnabled()
    assert panel.go() is False and "connect to a robot first" in panel.message_label.text()


def test_bad_baud_is_refused_before_connecting(panel):
    panel.baud_combo.setCurrentText("fast")
    assert panel.connect_robot() is False
    assert panel.message_label.text() == "baud: must be a whole number, got 'fast'"
    assert panel.bridge.state == "disconnected"


def test_map_click_sets_the_goal_of_the_running_session(qtbot, panel, emulator):
    emu, _sc = emulator
    connect(qtbot, panel, emu)
    handler = GoalClickHandler(panel)

    class Click:  # the two methods the map's ViewBox handler protocol uses
        def button(self):
            from PySide6.QtCore import Qt

            return Qt.MouseButton.LeftButton

    goals = []
    panel.sigGoalChanged.connect(lambda x, y: goals.append((x, y)))
    assert handler.mouse_click(Click(), (3.5, 1.25))
    assert goals == [(3.5, 1.25)] and panel.goal_xy() == (3.5, 1.25)
    with qtbot.waitSignal(panel.bridge.sigStep, timeout=WAIT_MS) as blocker:
        panel.go()
    assert blocker.args[0].telemetry.goal == (3.5, 1.25)


def test_switching_to_simulation_disconnects(qtbot, panel, emulator):
    emu, _sc = emulator
    connect(qtbot, panel, emu)
    modes = []
    panel.sigModeChanged.connect(modes.append)
    panel.set_mode(MODE_SIMULATION)
    assert modes == [MODE_SIMULATION]
    assert panel.bridge.session is None and panel.bridge.state == "disconnected"
    assert emu.wait_for(lambda e: e.stats.stops_received >= 1, 2.0)  # close sends STOP


def test_replay_fills_the_timeline_through_the_loader(qtbot, panel, emulator, tmp_path):
    emu, _sc = emulator
    connect(qtbot, panel, emu)
    steps = []
    panel.bridge.sigStep.connect(steps.append)
    panel.go()
    qtbot.waitUntil(lambda: len(steps) >= 8, timeout=WAIT_MS)
    panel.disconnect_robot()
    path = tmp_path / "recordings" / recording_file_name(FIXED_CLOCK_S)
    panel._choose_recording = lambda: str(path)
    with qtbot.waitSignal(panel.sigReplayLoaded, timeout=10000) as blocker:
        assert panel.replay_button.isEnabled()
        panel.replay_button.click()
    data = blocker.args[0]
    assert data.ok and len(data.records) >= 8
    assert [r.index for r in data.records] == list(range(len(data.records)))
    assert panel.message_label.text() == (f"replayed {len(data.records)} steps from "
                                          f"{path.name}: commands match the recording")


def test_replay_of_a_bad_file_is_a_message(qtbot, panel, tmp_path):
    bad = tmp_path / "bad.jsonl"
    bad.write_text("not json\n")
    with qtbot.waitSignal(panel.replay_loader.sigFailed, timeout=WAIT_MS):
        panel.replay_recording(bad)
    assert panel.message_label.text().startswith("replay: line 1: not valid JSON")


def test_render_panel_to_png(qtbot, panel, emulator, tmp_path):
    emu, _sc = emulator
    connect(qtbot, panel, emu)
    with qtbot.waitSignal(panel.bridge.sigStep, timeout=WAIT_MS):
        panel.go()
    qtbot.waitUntil(lambda: panel.monitor.blockCount() > 10, timeout=WAIT_MS)
    panel.resize(520, 980)
    out = tmp_path / "connection_panel.png"
    if os.environ.get("FUSIONNAV_SHOT_DIR"):  # keep a copy to look at
        out = Path(os.environ["FUSIONNAV_SHOT_DIR"]) / "connection_panel.png"
    assert panel.grab().save(str(out))
    assert out.stat().st_size > 10_000


def test_main_window_robot_mode_feeds_timeline_map_and_goal(qtbot, main_window, emulator,
                                                            monkeypatch, tmp_path, load_bundled):
    emu, sc = emulator
    window = main_window
    sc_app = load_bundled("fig11_obstacle")
    sc_app.method = METHOD
    window.load_scenario(sc_app)
    panel = window.connection_panel
    assert dock_content(window.connection_dock) is panel
    panel.recordings_dir = tmp_path / "recordings"
    panel.port_combo.setCurrentText(emu.address)
    panel.baud_combo.setCurrentText(str(BAUD))
    with qtbot.waitSignal(panel.bridge.sigLinkState, timeout=WAIT_MS,
                          check_params_cb=lambda s, _r: s == "connected"):
        assert panel.connect_robot()
    controller = window.controller
    assert controller.robot is panel.bridge
    assert isinstance(window.map_view.view_box.handler, GoalClickHandler)
    # A map click sets the goal; Run (Space) drives the robot through the controller.
    window.map_view.view_box.handler.panel.set_goal(4.0, 2.5)
    with qtbot.waitSignal(controller.sigStep, timeout=WAIT_MS) as blocker:
        controller.run()
    record = blocker.args[0]
    assert record.true_pose is None and record.telemetry.goal == (4.0, 2.5)
    qtbot.waitUntil(lambda: len(controller.timeline) >= 5, timeout=WAIT_MS)
    qtbot.waitUntil(lambda: controller.state == "running", timeout=WAIT_MS)
    assert window.map_view.last_record.true_pose is None
    xs, _ys = window.map_view.robot_est_item.getData()
    assert xs is not None and len(xs) > 0  # the estimated pose is drawn
    # Esc (the window's Stop action) is the emergency stop in robot mode.
    stops = emu.stats.stops_received
    window.run_toolbar.action_stop.trigger()
    assert emu.wait_for(lambda e: e.stats.stops_received > stops and e.motors_stopped, 2.0)
    qtbot.waitUntil(lambda: controller.state == "paused", timeout=WAIT_MS)
    n_live = len(controller.timeline)
    # Replay the recording into the timeline, back in simulation mode.
    panel.disconnect_robot()
    panel.set_mode(MODE_SIMULATION)
    assert controller.robot is None and window.map_view.view_box.handler is window.editor
    path = next((tmp_path / "recordings").glob("robot-*.jsonl"))
    with qtbot.waitSignal(panel.sigReplayLoaded, timeout=10000) as loaded:
        panel.replay_recording(path)
    data = loaded.args[0]
    assert len(controller.timeline) == len(data.records) >= n_live
    assert controller.timeline.last is data.records[-1]
    assert controller.scrub(2).index == 2
