"""Connection panel: switch from the simulator to a real (or emulated) robot and watch the link.

Port (listed from hardware.ports, refreshable, or any URL typed in), baud (9600 default),
method and fusion, connect / disconnect, live link statistics, a raw frame monitor (last N frames
in hex, pausable), the robot's pose and sensor readings, a goal (typed, or clicked on the map
while "Pick on map" is on) and Go / Pause, and a red EMERGENCY STOP (also Esc while the panel has
focus; docked in the main window, the window's Esc action does it through the controller).
A robot session is recorded by default to the user data folder (QStandardPaths), path shown;
"Replay recording..." loads one for the timeline (sigReplayLoaded).

The panel never blocks: connecting runs on a worker thread inside RobotBridge, replay on
ReplayLoader's thread; errors are shown in the panel's message line.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from PySide6.QtCore import QStandardPaths, Qt, Signal
from PySide6.QtGui import QKeySequence, QShortcut
from PySide6.QtWidgets import (
    QButtonGroup,
    QCheckBox,
    QComboBox,
    QDoubleSpinBox,
    QFileDialog,
    QFormLayout,
    QFrame,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPlainTextEdit,
    QPushButton,
    QRadioButton,
    QScrollArea,
    QSizePolicy,
    QVBoxLayout,
    QWidget,
)

from app.monitor import MonitorBox
from app.replay import ReplayLoader
from app.robot_bridge import STATE_CONNECTING, BridgeStats, RobotBridge
from app.signals import disconnect_all

MODE_SIMULATION = "simulation"
MODE_ROBOT = "robot"
BAUD_RATES = (9600, 19200, 38400, 57600, 115200)
DEFAULT_BAUD = 9600
FUSION_MODES = ("odometry", "reset", "ekf")
MONITOR_LINES = 200  # raw frames kept in the monitor
LINK_STATE_TEXT = {
    "disconnected": "disconnected", "connecting": "connecting...", "error": "error",
    "open": "port open, waiting for frames", "connected": "connected",
    "lost": "link lost: robot stopped, reconnecting...", "closed": "closed",
}


def default_recordings_dir() -> Path:
    """<user data folder>/recordings (QStandardPaths AppDataLocation)."""
    location = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.AppDataLocation)
    base = Path(location) if location else Path.home() / ".local" / "share" / "fusionnav"
    return base / "recordings"


def recording_file_name(now_s: float) -> str:
    """robot-YYYYmmdd-HHMMSS.jsonl for a wall-clock time (local time)."""
    return time.strftime("robot-%Y%m%d-%H%M%S.jsonl", time.localtime(now_s))


def _methods() -> list[str]:
    try:
        from nav.methods import available_methods
    except ImportError:
        return ["vfh", "vfh-nn", "paper"]
    return list(available_methods())


def _ranges_text(ranges_m: Any, valid: Any) -> str:
    parts = []
    for r, ok in zip(ranges_m, valid, strict=False):
        parts.append("x" if not ok else ("-" if math.isinf(r) else f"{r:.2f}"))
    return " ".join(parts) + " m"


class GoalClickHandler:
    """A map-view mouse handler for robot mode: a left click sets the robot's goal.

    Install as `map_view.view_box.handler` while in robot mode (drags fall through to panning).
    """

    def __init__(self, panel: ConnectionPanel) -> None:
        self.panel = panel

    def mouse_click(self, ev: Any, xy: tuple[float, float]) -> bool:
        if ev.button() != Qt.MouseButton.LeftButton:
            return False
        self.panel.set_goal(float(xy[0]), float(xy[1]))
        return True

    def mouse_drag(self, ev: Any, xy: tuple[float, float]) -> bool:
        return False


class ConnectionPanel(QWidget):
    """The robot connection dock. Signals:

    sigModeChanged(str)      "simulation" or "robot" (the radio buttons, or connecting)
    sigGoalChanged(float, float)  a new goal [m] (typed or clicked)
    sigReplayLoaded(object)  app.replay.ReplayData, for the controller's timeline

    bridge: the RobotBridge to drive (default: a new one owned by the panel).
    recordings_dir: where sessions are recorded (default default_recordings_dir()).
    choose_recording: callable() -> path or None for "Replay recording..." (default a file dialog).
    esc_shortcut: bind Esc (panel focus) to the emergency stop.
    """

    sigModeChanged = Signal(str)
    sigGoalChanged = Signal(float, float)
    sigReplayLoaded = Signal(object)

    def __init__(self, bridge: RobotBridge | None = None, parent: QWidget | None = None, *,
                 recordings_dir: str | Path | None = None,
                 choose_recording: Callable[[], str | None] | None = None,
                 monitor_lines: int = MONITOR_LINES, esc_shortcut: bool = True,
                 clock: Callable[[], float] = time.time) -> None:
        super().__init__(parent)
        self.bridge = bridge if bridge is not None else RobotBridge(self)
        self.recordings_dir = Path(recordings_dir) if recordings_dir else default_recordings_dir()
        self._choose_recording = choose_recording
        self._clock = clock
        self.scenario: Any = None
        self.network: Any = None
        self.mode = MODE_SIMULATION
        self.frames_shown = 0  # raw frames appended to the monitor
        self._last_stats: tuple[float, int] | None = None  # (perf_counter s, frames)
        self.replay_loader = ReplayLoader(self)
        self._build()
        self._connections: list[tuple[Any, Any]] = []
        b = self.bridge
        for signal, slot in ((b.sigLinkState, self._on_state), (b.sigStats, self.set_stats),
                             (b.sigRawFrame, self.add_raw_frame), (b.sigHello, self._on_hello),
                             (b.sigError, self.show_error), (b.sigStep, self.set_step),
                             (self.replay_loader.sigLoaded, self._on_replay_loaded),
                             (self.replay_loader.sigFailed, self.show_error)):
            signal.connect(slot)
            self._connections.append((signal, slot))
        if esc_shortcut:
            self.esc = QShortcut(QKeySequence(Qt.Key.Key_Escape), self)
            self.esc.setContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
            self.esc.activated.connect(self.emergency_stop)
        self.refresh_ports()
        self._update_enabled()

    # -- construction ----------------------------------------------------------------------
    def _build(self) -> None:
        # Scrollable, so a tall panel never forces the main window taller than the screen.
        outer = QVBoxLayout(self)
        outer.setContentsMargins(0, 0, 0, 0)
        scroll = QScrollArea()
        scroll.setWidgetResizable(True)
        scroll.setFrameShape(QFrame.Shape.NoFrame)
        content = QWidget()
        scroll.setWidget(content)
        outer.addWidget(scroll)
        root = QVBoxLayout(content)

        mode_row = QHBoxLayout()
        self.radio_sim = QRadioButton("Simulation")
        self.radio_robot = QRadioButton("Robot")
        self.radio_sim.setChecked(True)
        self._mode_group = QButtonGroup(self)
        self._mode_group.addButton(self.radio_sim)
        self._mode_group.addButton(self.radio_robot)
        self.radio_robot.toggled.connect(self._on_mode_toggled)
        mode_row.addWidget(QLabel("Mode:"))
        mode_row.addWidget(self.radio_sim)
        mode_row.addWidget(self.radio_robot)
        mode_row.addStretch(1)
        root.addLayout(mode_row)

        link_box = QGroupBox("Link")
        form = QFormLayout(link_box)
        port_row = QHBoxLayout()
        self.port_combo = QComboBox()
        self.port_combo.setEditable(True)
        self.port_combo.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)
        self.port_combo.lineEdit().setPlaceholderText("/dev/ttyUSB0 or socket://host:port")
        self.refresh_button = QPushButton("Refresh")
        self.refresh_button.clicked.connect(self.refresh_ports)
        port_row.addWidget(self.port_combo, 1)
        port_row.addWidget(self.refresh_button)
        form.addRow("Port / URL", port_row)
        self.baud_combo = QComboBox()
        self.baud_combo.setEditable(True)
        for rate in BAUD_RATES:
            self.baud_combo.addItem(str(rate))
        self.baud_combo.setCurrentText(str(DEFAULT_BAUD))
        form.addRow("Baud", self.baud_combo)
        self.method_combo = QComboBox()
        self.method_combo.addItems(_methods())
        self.method_combo.setCurrentText("paper")
        form.addRow("Method", self.method_combo)
        self.fusion_combo = QComboBox()
        self.fusion_combo.addItems(list(FUSION_MODES))
        self.fusion_combo.setCurrentText("ekf")
        form.addRow("Fusion", self.fusion_combo)
        self.record_check = QCheckBox("Record session")
        self.record_check.setChecked(True)
        self.record_check.toggled.connect(lambda _on: self._show_record_path())
        form.addRow(self.record_check)
        self.record_label = QLabel()
        self.record_label.setWordWrap(True)
        self.record_label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        form.addRow(self.record_label)
        buttons = QHBoxLayout()
        self.connect_button = QPushButton("Connect")
        self.connect_button.clicked.connect(self.connect_robot)
        self.disconnect_button = QPushButton("Disconnect")
        self.disconnect_button.clicked.connect(self.disconnect_robot)
        self.replay_button = QPushButton("Replay recording...")
        self.replay_button.clicked.connect(lambda: self.replay_recording())
        for button in (self.connect_button, self.disconnect_button, self.replay_button):
            buttons.addWidget(button)
        form.addRow(buttons)
        self.state_label = QLabel(LINK_STATE_TEXT["disconnected"])
        form.addRow("State", self.state_label)
        self.message_label = QLabel("")
        self.message_label.setWordWrap(True)
        self.message_label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        form.addRow(self.message_label)
        suite_note = QLabel("The robot link carries the paper's sensor suite only: 8 sonar + "
                            "8 IR + 2 PIR (docs/protocol.md).")
        suite_note.setWordWrap(True)
        form.addRow(suite_note)
        root.addWidget(link_box)
        self.monitor_box = MonitorBox(parent=self)  # read-only view of a `fusionnav drive`
        self.monitor_box.set_source(self.bridge)  # ...and "Serve" this window's own session
        root.addWidget(self.monitor_box)

        drive_box = QGroupBox("Drive")
        drive = QGridLayout(drive_box)
        self.goal_x = QDoubleSpinBox()
        self.goal_y = QDoubleSpinBox()
        for spin in (self.goal_x, self.goal_y):
            spin.setRange(-1000.0, 1000.0)
            spin.setDecimals(2)
            spin.setSuffix(" m")
            spin.setSingleStep(0.1)
        self.pick_goal_check = QCheckBox("Pick on map")
        self.pick_goal_check.setChecked(True)
        self.go_button = QPushButton("Go")
        self.go_button.clicked.connect(self.go)
        self.pause_button = QPushButton("Pause")
        self.pause_button.clicked.connect(self.bridge.pause)
        self.estop_button = QPushButton("EMERGENCY STOP  (Esc)")
        self.estop_button.setObjectName("EmergencyStop")
        self.estop_button.setStyleSheet(
            "QPushButton#EmergencyStop { background: #c62828; color: white; font-weight: bold;"
            " padding: 10px; border-radius: 4px; }"
            "QPushButton#EmergencyStop:pressed { background: #8e0000; }")
        self.estop_button.clicked.connect(self.emergency_stop)
        drive.addWidget(QLabel("Goal x"), 0, 0)
        drive.addWidget(self.goal_x, 0, 1)
        drive.addWidget(QLabel("y"), 0, 2)
        drive.addWidget(self.goal_y, 0, 3)
        drive.addWidget(self.pick_goal_check, 0, 4)
        drive.addWidget(self.go_button, 1, 0, 1, 2)
        drive.addWidget(self.pause_button, 1, 2, 1, 3)
        drive.addWidget(self.estop_button, 2, 0, 1, 5)
        root.addWidget(drive_box)

        stats_box = QGroupBox("Link statistics")
        grid = QGridLayout(stats_box)
        self.stat_labels: dict[str, QLabel] = {}
        names = (("frames", "frames in"), ("rate", "frames/s"), ("crc_errors", "CRC errors"),
                 ("malformed", "malformed"), ("sequence_gaps", "sequence gaps"),
                 ("bytes", "bytes in / out"), ("commands", "commands sent"),
                 ("reconnects", "reconnects"), ("latency", "latency median / max"),
                 ("battery", "robot status"))
        for i, (key, text) in enumerate(names):
            value = QLabel("—")
            value.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
            grid.addWidget(QLabel(text), i // 2, 2 * (i % 2))
            grid.addWidget(value, i // 2, 2 * (i % 2) + 1)
            self.stat_labels[key] = value
        root.addWidget(stats_box)

        robot_box = QGroupBox("Robot")
        rform = QFormLayout(robot_box)
        self.robot_label = QLabel("—")
        self.pose_label = QLabel("—")
        self.sonar_label = QLabel("—")
        self.ir_label = QLabel("—")
        self.other_label = QLabel("—")
        for label in (self.robot_label, self.sonar_label, self.ir_label, self.other_label):
            label.setWordWrap(True)
        rform.addRow("Description", self.robot_label)
        rform.addRow("Estimated pose", self.pose_label)
        rform.addRow("Sonar", self.sonar_label)
        rform.addRow("IR", self.ir_label)
        rform.addRow("PIR / compass / GPS", self.other_label)
        root.addWidget(robot_box)

        monitor_box = QGroupBox("Raw frames")
        mon = QVBoxLayout(monitor_box)
        self.monitor_pause_check = QCheckBox("Pause monitor")
        mon.addWidget(self.monitor_pause_check)
        self.monitor = QPlainTextEdit()
        self.monitor.setReadOnly(True)
        self.monitor.setMaximumBlockCount(MONITOR_LINES)
        self.monitor.setLineWrapMode(QPlainTextEdit.LineWrapMode.NoWrap)
        font = self.monitor.font()
        font.setFamily("monospace")
        font.setStyleHint(font.StyleHint.Monospace)
        self.monitor.setFont(font)
        self.monitor.setMinimumHeight(120)
        mon.addWidget(self.monitor)
        root.addWidget(monitor_box, 1)
        self._show_record_path()

    def set_monitor_lines(self, lines: int) -> None:
        self.monitor.setMaximumBlockCount(int(lines))

    # -- context ---------------------------------------------------------------------------
    def set_scenario(self, scenario: Any) -> None:
        """Defaults from the scenario: start pose, goal, parameters, method, fusion."""
        self.scenario = scenario
        if scenario is None:
            return
        goal = getattr(scenario, "goal", None)
        if goal is not None:
            self.goal_x.setValue(float(goal[0]))
            self.goal_y.setValue(float(goal[1]))
        for combo, value in ((self.method_combo, getattr(scenario, "method", None)),
                             (self.fusion_combo, getattr(scenario, "fusion", None))):
            if value:
                if combo.findText(value) < 0:
                    combo.addItem(value)
                combo.setCurrentText(value)

    def set_network(self, network: Any) -> None:
        """The steering network the robot session should use (None = the default weights)."""
        self.network = network

    # -- ports -----------------------------------------------------------------------------
    def refresh_ports(self) -> None:
        """Re-list the machine's serial ports; keeps what the user typed."""
        from hardware import ports as hw_ports

        typed = self.port_combo.currentText()
        try:
            found = hw_ports.list_ports()
        except Exception as exc:  # a broken udev/registry must not break the panel
            found = []
            self.show_error(f"ports: cannot list serial ports ({exc})")
        self.port_combo.blockSignals(True)
        self.port_combo.clear()
        for info in found:
            self.port_combo.addItem(info.device)
            tip = " ".join(p for p in (info.description, info.vid_pid) if p)
            self.port_combo.setItemData(self.port_combo.count() - 1, tip,
                                        Qt.ItemDataRole.ToolTipRole)
        self.port_combo.setCurrentText(typed if typed else (found[0].device if found else ""))
        self.port_combo.blockSignals(False)

    def port_urls(self) -> list[str]:
        return [self.port_combo.itemText(i) for i in range(self.port_combo.count())]

    # -- mode ------------------------------------------------------------------------------
    def set_mode(self, mode: str) -> None:
        if mode not in (MODE_SIMULATION, MODE_ROBOT):
            raise ValueError(f"mode: must be 'simulation' or 'robot', got {mode!r}")
        (self.radio_robot if mode == MODE_ROBOT else self.radio_sim).setChecked(True)

    def _on_mode_toggled(self, robot: bool) -> None:
        mode = MODE_ROBOT if robot else MODE_SIMULATION
        if mode == self.mode:
            return
        self.mode = mode
        if mode == MODE_SIMULATION and self.bridge.active:
            self.bridge.disconnect_robot()
        self._update_enabled()
        self.sigModeChanged.emit(mode)

    # -- actions ---------------------------------------------------------------------------
    def baudrate(self) -> int:
        text = self.baud_combo.currentText().strip()
        try:
            value = int(text)
        except ValueError:
            raise ValueError(f"baud: must be a whole number, got {text!r}") from None
        if value <= 0:
            raise ValueError(f"baud: must be > 0, got {value}")
        return value

    def connect_robot(self) -> bool:
        """Connect to the chosen port (non-blocking). False with a message on bad input."""
        url = self.port_combo.currentText().strip()
        if not url:
            self.show_error("port: choose a serial port or type a URL")
            return False
        try:
            baud = self.baudrate()
        except ValueError as exc:
            self.show_error(str(exc))
            return False
        self.set_mode(MODE_ROBOT)
        sc = self.scenario
        nav_params = sc.nav_params() if sc is not None and hasattr(sc, "nav_params") else None
        start = getattr(sc, "start", None)
        record_path = None
        if self.record_check.isChecked():
            record_path = self.recordings_dir / recording_file_name(self._clock())
        self.show_message("")
        try:
            self.bridge.connect_robot(url, baud, nav_params=nav_params,
                                      method=self.method_combo.currentText(),
                                      fusion=self.fusion_combo.currentText(),
                                      goal_xy=self.goal_xy(), start_pose=start,
                                      network=self.network, record_path=record_path)
        except ValueError as exc:
            self.show_error(str(exc))
            return False
        self.frames_shown = 0
        self._last_stats = None
        self._show_record_path()
        self._update_enabled()
        return True

    def disconnect_robot(self) -> None:
        self.bridge.disconnect_robot()
        self._update_enabled()

    def goal_xy(self) -> tuple[float, float]:
        return (self.goal_x.value(), self.goal_y.value())

    def set_goal(self, x_m: float, y_m: float) -> None:
        """A new goal (map click or typed): shown, and sent to a connected session."""
        if not (math.isfinite(x_m) and math.isfinite(y_m)):
            self.show_error(f"goal: must be finite, got ({x_m}, {y_m})")
            return
        self.goal_x.setValue(x_m)
        self.goal_y.setValue(y_m)
        if self.bridge.session is not None:
            self.bridge.set_goal(x_m, y_m)
        self.show_message(f"goal ({x_m:.2f}, {y_m:.2f}) m")
        self.sigGoalChanged.emit(float(x_m), float(y_m))

    def go(self) -> bool:
        """Drive to the goal in the spin boxes."""
        if self.bridge.session is None:
            self.show_error("go: connect to a robot first")
            return False
        return self.bridge.go(self.goal_xy())

    def emergency_stop(self) -> None:
        self.bridge.emergency_stop()
        self.show_message("EMERGENCY STOP sent" if self.bridge.session is not None
                          else "emergency stop: not connected")

    def replay_recording(self, path: str | Path | None = None) -> bool:
        """Load a recording for the timeline (path, or ask with the file chooser)."""
        if path is None:
            path = (self._choose_recording() if self._choose_recording is not None
                    else self._ask_recording())
            if not path:
                return False
        self.show_message(f"replaying {Path(path).name}...")
        return self.replay_loader.load(path)

    def _ask_recording(self) -> str | None:
        path, _ = QFileDialog.getOpenFileName(self, "Replay recording", str(self.recordings_dir),
                                              "Robot recordings (*.jsonl);;All files (*)")
        return path or None

    # -- bridge / loader slots -------------------------------------------------------------
    def _on_state(self, state: str, reason: str) -> None:
        link = self.bridge.link_state
        text = LINK_STATE_TEXT.get(link, link)
        session = self.bridge.session_state
        if session:
            text += f" · {session}"
        self.state_label.setText(text)
        colour = {"connected": "#2e7d32", "lost": "#c62828", "error": "#c62828"}.get(link, "")
        self.state_label.setStyleSheet(f"color: {colour}; font-weight: bold;" if colour else "")
        if state == "lost":
            self.show_error(f"link lost ({reason}); the robot was told to stop")
        elif state == "connected":
            self.show_message(f"receiving frames from {self.bridge.url}")
        elif state == "estop":
            self.show_error("EMERGENCY STOP: press Go to drive again")
        self._update_enabled()

    def set_stats(self, stats: BridgeStats) -> None:
        """Fill the statistics labels from one BridgeStats snapshot."""
        link, session = stats.link, stats.session
        if link is None:
            return
        now = time.perf_counter()
        rate = None
        if self._last_stats is not None and now > self._last_stats[0]:
            rate = (link.frames - self._last_stats[1]) / (now - self._last_stats[0])
        self._last_stats = (now, link.frames)
        s = self.stat_labels
        s["frames"].setText(str(link.frames))
        s["rate"].setText("—" if rate is None else f"{rate:.1f}")
        s["crc_errors"].setText(str(link.crc_errors))
        s["malformed"].setText(str(link.malformed))
        s["sequence_gaps"].setText(str(link.sequence_gaps))
        s["bytes"].setText(f"{link.bytes_in} / {link.bytes_out}")
        s["reconnects"].setText(str(link.reconnects))
        if session is not None:
            s["commands"].setText(f"{session.commands_sent} (stops {session.stops_sent})")
            med, mx = session.latency_median_ms, session.latency_max_ms
            s["latency"].setText("—" if med is None else f"{med:.2f} / {mx:.2f} ms")
            status = session.last_status
            if status is not None:
                flags = [name for name, on in (("watchdog", status.watchdog_tripped),
                                               ("motors stopped", status.motors_stopped),
                                               ("LOW BATTERY", status.low_battery)) if on]
                battery = f"{status.battery_mv / 1000:.2f} V" if status.battery_mv else "—"
                s["battery"].setText(f"{battery} {' '.join(flags)}".strip())

    def add_raw_frame(self, text: str) -> None:
        if self.monitor_pause_check.isChecked():
            return
        self.monitor.appendPlainText(text)
        self.frames_shown += 1

    def _on_hello(self, hello: Any) -> None:
        # The session has adopted (or refused) this geometry before the signal arrives.
        note = getattr(self.bridge.session, "robot_geometry_note", "")
        self.robot_label.setText(
            f"protocol v{hello.protocol_version}, radius {hello.robot_radius_mm / 1000:.3f} m, "
            f"wheelbase {hello.wheelbase_mm10 / 10000:.3f} m, wheel radius "
            f"{hello.wheel_radius_mm100 / 100000:.4f} m, {hello.encoder_pulses_per_rev} pulses/rev"
            f" · {note or 'the navigator uses this geometry'}")

    def set_step(self, record: Any) -> None:
        """Show the robot's estimated pose and sensor readings of one StepRecord."""
        tel, frame = record.telemetry, record.frame
        if tel is not None:
            p = tel.pose
            self.pose_label.setText(f"x {p.x_m:.2f} m, y {p.y_m:.2f} m, "
                                    f"heading {math.degrees(p.heading_rad):.1f}°")
        self.sonar_label.setText(_ranges_text(frame.sonar_range_m, frame.sonar_valid))
        self.ir_label.setText(_ranges_text(frame.ir_range_m, frame.ir_valid))
        pir = "".join("1" if d else "0" for d in frame.pir_detected)
        compass = ("—" if frame.compass_heading_rad is None
                   else f"{math.degrees(frame.compass_heading_rad):.1f}°")
        gps = "no fix" if frame.gps_counts is None else "counts " + " ".join(
            "-" if c is None else str(c) for c in frame.gps_counts)
        self.other_label.setText(f"PIR {pir} · compass {compass} · GPS {gps}")

    def _on_replay_loaded(self, data: Any) -> None:
        self.show_message(data.summary())
        self.sigReplayLoaded.emit(data)

    # -- messages --------------------------------------------------------------------------
    def show_message(self, text: str) -> None:
        self.message_label.setStyleSheet("")
        self.message_label.setText(text)

    def show_error(self, text: str) -> None:
        self.message_label.setStyleSheet("color: #c62828;")
        self.message_label.setText(text)

    def _show_record_path(self) -> None:
        if not self.record_check.isChecked():
            self.record_label.setText("not recording")
        elif self.bridge.record_path and self.bridge.active:
            self.record_label.setText(f"recording to {self.bridge.record_path}")
        else:
            self.record_label.setText(f"sessions are recorded to {self.recordings_dir}")

    def _update_enabled(self) -> None:
        active = self.bridge.active
        has_session = self.bridge.session is not None
        self.connect_button.setEnabled(not active)
        self.disconnect_button.setEnabled(active)
        for widget in (self.port_combo, self.baud_combo, self.method_combo, self.fusion_combo,
                       self.record_check, self.refresh_button):
            widget.setEnabled(not active)
        self.go_button.setEnabled(has_session)
        self.pause_button.setEnabled(has_session)
        self._show_record_path()
        if self.bridge.state == STATE_CONNECTING:
            self.state_label.setText(LINK_STATE_TEXT["connecting"])

    # -- teardown --------------------------------------------------------------------------
    def cleanup(self) -> None:
        """Disconnect the robot, join worker threads, disconnect signals (idempotent)."""
        self.monitor_box.shutdown()
        self.bridge.shutdown()
        self.replay_loader.wait()
        disconnect_all(self._connections)
        self._connections.clear()
