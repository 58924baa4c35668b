"""Live, read-only monitoring of a robot session running elsewhere (`fusionnav drive --telemetry`).

`TelemetryMonitor` wraps a `hardware.telemetry.TelemetryClient` and re-emits what it receives on
the GUI thread, with the same signals the controller takes from a RobotBridge, so the map, the
panels and the timeline show a monitored robot exactly as they show one driven from here:

    sigStep(object)         sim.engine.StepRecord, one per step the session navigated
    sigLinkState(str, str)  the session's states, then ("disconnected", why) on detach
    sigAttached(str)        the address, once the stream's header arrived
    sigDetached(str)        why the stream ended (detach, the session ended, a bad stream)
    sigError(str)           a one-line message (nothing listens, not a telemetry stream)

Read-only: `go`, `pause` and `emergency_stop` do nothing here (the controller calls them in
robot mode); the stream has no way back to the robot at all (hardware/telemetry.py).
Attaching connects on a worker thread, so a dead host never freezes the window.

`MonitorBox` is the connection panel's small "Monitor" group: address, Attach, Detach; and
"Serve": this window's own robot session (a RobotBridge's steps and states) published on a
loopback port, so another workbench can attach to it the same way.
"""

from __future__ import annotations

import threading
from typing import Any

from PySide6.QtCore import QObject, Qt, Signal, Slot
from PySide6.QtWidgets import (
    QCheckBox,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from hardware.telemetry import TelemetryClient, TelemetryError, TelemetryServer, parse_address

DEFAULT_ADDRESS = "127.0.0.1:5770"
DEFAULT_SERVE_ADDRESS = "127.0.0.1:5771"
READ_ONLY_NOTE = "read-only: this window cannot command the monitored robot"


class TelemetryMonitor(QObject):
    sigStep = Signal(object)
    sigLinkState = Signal(str, str)
    sigAttached = Signal(str)
    sigDetached = Signal(str)
    sigError = Signal(str)

    # Reader-thread -> GUI-thread hops, tagged with the attach generation (older ones dropped).
    _qStep = Signal(int, object)
    _qState = Signal(int, str, str)
    _qHello = Signal(int, object)
    _qFailed = Signal(int, str)

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._client: TelemetryClient | None = None
        self._generation = 0
        self.address = ""
        self.attached = False
        self.steps_received = 0
        self.last_latency_s: float | None = None
        self.session_info: dict[str, Any] = {}
        for signal, slot in ((self._qStep, self._on_step), (self._qState, self._on_state),
                             (self._qHello, self._on_hello), (self._qFailed, self._on_failed)):
            signal.connect(slot, Qt.ConnectionType.QueuedConnection)

    # ---------------------------------------------------------------- public API

    @property
    def active(self) -> bool:
        return self._client is not None

    def attach(self, address: str) -> bool:
        """Start attaching to HOST:PORT (returns at once; sigAttached or sigError follows)."""
        try:
            parse_address(address)
        except TelemetryError as exc:
            self.sigError.emit(str(exc))
            return False
        self.detach()
        self._generation += 1
        gen = self._generation
        self.address = address
        client = TelemetryClient(
            address, on_hello=lambda info: self._qHello.emit(gen, info),
            on_step=lambda step: self._qStep.emit(gen, step),
            on_state=lambda state, why: self._qState.emit(gen, state, why))
        self._client = client

        def connect() -> None:
            try:
                client.start()
            except TelemetryError as exc:
                self._qFailed.emit(gen, str(exc))

        threading.Thread(target=connect, name="TelemetryAttach", daemon=True).start()
        return True

    def detach(self) -> None:
        """Stop watching (the monitored session goes on, untouched)."""
        client, self._client = self._client, None
        self._generation += 1  # whatever the old client still says is dropped
        if client is not None:
            client.close()
        if self.attached:
            self.attached = False
            self.sigLinkState.emit("disconnected", "monitor detached")
            self.sigDetached.emit("detached by the user")

    # The controller's robot-mode calls: a monitor never commands the robot.
    def go(self, *_args: Any) -> bool:
        return False

    def pause(self) -> None:
        pass

    def emergency_stop(self) -> None:
        pass

    def shutdown(self) -> None:
        self.detach()

    # ---------------------------------------------------------------- GUI-thread slots

    @Slot(int, object)
    def _on_hello(self, gen: int, info: Any) -> None:
        if gen != self._generation:
            return
        self.session_info = dict(info)
        self.attached = True
        self.sigAttached.emit(self.address)

    @Slot(int, object)
    def _on_step(self, gen: int, step: Any) -> None:
        if gen != self._generation:
            return
        self.steps_received += 1
        self.last_latency_s = step.latency_s
        self.sigStep.emit(step.record)

    @Slot(int, str, str)
    def _on_state(self, gen: int, state: str, why: str) -> None:
        if gen != self._generation:
            return
        if state == "detached":  # the stream ended by itself
            self._client = None
            was_attached, self.attached = self.attached, False
            self.sigLinkState.emit("disconnected", why)
            if was_attached:
                self.sigDetached.emit(why)
            else:
                self.sigError.emit(f"telemetry: {why}")
            return
        self.sigLinkState.emit(state, why)

    @Slot(int, str)
    def _on_failed(self, gen: int, message: str) -> None:
        if gen != self._generation:
            return
        self._client = None
        self.sigError.emit(message)


class MonitorBox(QGroupBox):
    """Address field + Attach / Detach for a TelemetryMonitor, and what it is doing."""

    def __init__(self, monitor: TelemetryMonitor | None = None,
                 parent: QWidget | None = None) -> None:
        super().__init__("Monitor a running session (read-only)", parent)
        self.monitor = monitor if monitor is not None else TelemetryMonitor(self)
        layout = QVBoxLayout(self)
        row = QHBoxLayout()
        self.address_edit = QLineEdit(DEFAULT_ADDRESS)
        self.address_edit.setPlaceholderText("127.0.0.1:PORT (fusionnav drive --telemetry)")
        self.attach_button = QPushButton("Attach")
        self.detach_button = QPushButton("Detach")
        row.addWidget(self.address_edit, 1)
        row.addWidget(self.attach_button)
        row.addWidget(self.detach_button)
        layout.addLayout(row)
        self.status_label = QLabel("not attached")
        self.status_label.setWordWrap(True)
        layout.addWidget(self.status_label)
        serve_row = QHBoxLayout()
        self.serve_check = QCheckBox("Serve this window's robot session on")
        self.serve_edit = QLineEdit(DEFAULT_SERVE_ADDRESS)
        serve_row.addWidget(self.serve_check)
        serve_row.addWidget(self.serve_edit, 1)
        layout.addLayout(serve_row)
        self.serve_label = QLabel("")
        self.serve_label.setWordWrap(True)
        layout.addWidget(self.serve_label)
        self.server: TelemetryServer | None = None
        self._source: Any = None
        self.serve_check.toggled.connect(self.set_serving)
        self.attach_button.clicked.connect(self.attach)
        self.detach_button.clicked.connect(self.detach)
        m = self.monitor
        m.sigAttached.connect(self._on_attached)
        m.sigDetached.connect(lambda why: self._show(f"not attached ({why})"))
        m.sigError.connect(lambda text: self._show(text))
        m.sigStep.connect(self._on_step)
        self._update_enabled()

    def attach(self) -> bool:
        ok = self.monitor.attach(self.address_edit.text().strip())
        if ok:
            self._show(f"attaching to {self.address_edit.text().strip()} ...")
        return ok

    def detach(self) -> None:
        self.monitor.detach()
        self._update_enabled()

    # -- serving this window's own robot session ----------------------------------------------
    def set_source(self, bridge: Any) -> None:
        """The RobotBridge whose steps and states "Serve" publishes (GUI thread signals)."""
        self._source = bridge
        bridge.sigStep.connect(self._publish_step)
        bridge.sigLinkState.connect(self._publish_state)

    def set_serving(self, on: bool) -> bool:
        """Start or stop the telemetry server; a bad or busy address is a message."""
        if self.server is not None:
            self.server.close()
            self.server = None
        if on:
            try:
                host, port = parse_address(self.serve_edit.text().strip(), loopback_only=True)
                goal = getattr(self._source, "goal_xy", None) or (0.0, 0.0)
                self.server = TelemetryServer(host, port, goal_xy=goal)
            except (TelemetryError, OSError) as exc:
                self.serve_label.setText(f"cannot serve: {exc}")
                self.serve_check.blockSignals(True)
                self.serve_check.setChecked(False)
                self.serve_check.blockSignals(False)
                return False
            self.serve_label.setText(f"serving on {self.server.address} (read-only for "
                                     f"whoever attaches)")
        else:
            self.serve_label.setText("")
        self.serve_edit.setEnabled(self.server is None)
        return self.server is not None

    def _publish_step(self, record: Any) -> None:
        if self.server is not None:
            goal = getattr(self._source, "goal_xy", None)
            if goal is not None:
                self.server.set_goal(goal)
            self.server.publish_step(record)

    def _publish_state(self, state: str, reason: str) -> None:
        if self.server is not None:
            self.server.publish_state(state, reason)

    def shutdown(self) -> None:
        """Detach, stop serving (call before the window goes away)."""
        self.monitor.shutdown()
        if self.server is not None:
            self.server.close()
            self.server = None

    def _on_attached(self, address: str) -> None:
        info = self.monitor.session_info
        goal = info.get("goal") or ["?", "?"]
        self._show(f"attached to {address}: {info.get('method', '?')} / {info.get('fusion', '?')}"
                   f", goal ({goal[0]}, {goal[1]}); {READ_ONLY_NOTE}")

    def _on_step(self, record: Any) -> None:
        latency = self.monitor.last_latency_s
        if self.monitor.steps_received % 10 == 1 and latency is not None:
            self.status_label.setToolTip(f"{self.monitor.steps_received} steps; stream latency "
                                         f"{latency * 1000:.1f} ms")

    def _show(self, text: str) -> None:
        self.status_label.setText(text)
        self._update_enabled()

    def _update_enabled(self) -> None:
        active = self.monitor.active
        self.attach_button.setEnabled(not active)
        self.address_edit.setEnabled(not active)
        self.detach_button.setEnabled(active)
