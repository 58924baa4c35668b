"""Run-control toolbar: step, run, pause, reset, stop, speed, seed, method, fusion mode,
sensor suite.

Shortcuts: Space run/pause, N step, R reset, Esc stop (pause + halt; the emergency stop of a
robot session). The toolbar only calls the controller and mirrors its run state.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QComboBox, QLabel, QSpinBox, QToolBar

from app.controller import SPEEDS, STATE_RUNNING, speed_label
from app.signals import disconnect_all
from nav.params import SENSOR_SUITES

FUSION_MODES = ("odometry", "reset", "ekf")


def available_methods() -> tuple[str, ...]:
    """nav.methods.available_methods(), or the design's three names if the registry is missing."""
    try:
        from nav.methods import available_methods as registry
    except ImportError:
        return ("vfh", "vfh-nn", "paper")
    return tuple(registry())


class RunToolbar(QToolBar):
    """Toolbar bound to a SessionController (call `cleanup()` before discarding it)."""

    def __init__(self, controller: Any, parent: Any = None) -> None:
        super().__init__("Run", parent)
        self.setObjectName("RunToolbar")
        self.controller = controller
        self.action_step = self._action("Step", "N", controller.step, "Advance one control step (N)")
        self.action_run = self._action("Run", None, controller.run, "Run (Space toggles)")
        self.action_pause = self._action("Pause", None, controller.pause, "Pause (Space toggles)")
        self.action_toggle = QAction("Run/Pause", self)
        self.action_toggle.setShortcut(QKeySequence(Qt.Key.Key_Space))
        self.action_toggle.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
        self.action_toggle.triggered.connect(controller.toggle_run)
        self.addAction(self.action_toggle)  # shortcut only; not shown as a button
        self.widgetForAction(self.action_toggle).setVisible(False)
        self.action_reset = self._action("Reset", "R", lambda: controller.reset(), "Reset the run (R)")
        self.action_stop = self._action("Stop", "Esc", controller.stop,
                                        "Stop: pause and halt the robot (Esc)")
        self.addSeparator()
        self.addWidget(QLabel(" speed "))
        self.speed_combo = QComboBox()
        for speed in SPEEDS:
            self.speed_combo.addItem(speed_label(speed), speed)
        self.speed_combo.setCurrentIndex(SPEEDS.index(1.0))
        self.speed_combo.currentIndexChanged.connect(self._on_speed)
        self.addWidget(self.speed_combo)
        self.addWidget(QLabel(" seed "))
        self.seed_spin = QSpinBox()
        self.seed_spin.setRange(0, 2**31 - 1)
        self.seed_spin.setValue(controller.seed)
        self.seed_spin.valueChanged.connect(self._on_seed)
        self.addWidget(self.seed_spin)
        self.addWidget(QLabel(" method "))
        self.method_combo = QComboBox()
        self.method_combo.addItems(list(available_methods()))
        self.method_combo.currentTextChanged.connect(self._on_method)
        self.addWidget(self.method_combo)
        self.addWidget(QLabel(" fusion "))
        self.fusion_combo = QComboBox()
        self.fusion_combo.addItems(list(FUSION_MODES))
        self.fusion_combo.currentTextChanged.connect(self._on_fusion)
        self.addWidget(self.fusion_combo)
        self.addWidget(QLabel(" sensors "))
        self.sensors_combo = QComboBox()
        self.sensors_combo.addItems(list(SENSOR_SUITES))
        self.sensors_combo.setToolTip(
            "The robot's range sensors, saved with the scenario: paper (8 sonar + 8 IR in "
            "front), sonar-ring (16 sonars all round), lidar (a 270-deg laser scanner). "
            "PIR, compass, GPS and encoders are in every suite. The serial link to a real "
            "robot carries the paper suite only.")
        self.sensors_combo.currentTextChanged.connect(self._on_sensors)
        self.addWidget(self.sensors_combo)
        controller.sigRunStateChanged.connect(self.on_state)
        controller.sigReset.connect(self.on_reset)
        self.on_state(controller.state)

    def _action(self, text: str, shortcut: str | None, slot: Any, tip: str) -> QAction:
        action = QAction(text, self)
        if shortcut:
            action.setShortcut(QKeySequence(shortcut))
            action.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
        action.setToolTip(tip)
        action.triggered.connect(lambda _checked=False: slot())
        self.addAction(action)
        return action

    def _on_speed(self, index: int) -> None:
        self.controller.set_speed(self.speed_combo.itemData(index))

    def set_speed(self, speed: float | None) -> None:
        self.speed_combo.setCurrentIndex(SPEEDS.index(speed))

    def _on_seed(self, value: int) -> None:
        self.controller.set_seed(int(value))
        self.controller.reset(reason=f"seed {int(value)}")

    def _on_method(self, name: str) -> None:
        if name and name != self.controller.method:
            self.controller.set_method(name)

    def _on_fusion(self, name: str) -> None:
        if name and name != self.controller.fusion:
            self.controller.set_fusion(name)

    def _on_sensors(self, name: str) -> None:
        scenario = self.controller.scenario
        if not name or scenario is None or name == scenario.nav.robot.sensor_suite:
            return
        nav = scenario.nav.replace_in("robot", sensor_suite=name)
        if not self.controller.set_parameters(nav, scenario.sim):  # refused: show the old one
            self.on_reset(scenario)

    def on_reset(self, scenario: Any) -> None:
        """Mirror the scenario's method/fusion/sensor suite without re-triggering a reset."""
        suite = scenario.nav.robot.sensor_suite if scenario is not None else None
        for combo, value in ((self.method_combo, self.controller.method),
                             (self.fusion_combo, self.controller.fusion),
                             (self.sensors_combo, suite)):
            if value is None:
                continue
            combo.blockSignals(True)
            if combo.findText(value) < 0:
                combo.addItem(value)
            combo.setCurrentText(value)
            combo.blockSignals(False)

    def on_state(self, state: str) -> None:
        running = state == STATE_RUNNING
        self.action_run.setEnabled(not running and state != "finished")
        self.action_pause.setEnabled(running)
        self.action_step.setEnabled(state != "finished")

    def cleanup(self) -> None:
        disconnect_all(((self.controller.sigRunStateChanged, self.on_state),
                        (self.controller.sigReset, self.on_reset)))
