"""The selected human's parameters: behaviour, mode, speed, Hall's zones, group.

Bound to the MapEditor: it shows the human the editor has selected (and is disabled for any
other selection) and writes each change through `MapEditor.set_human`, one undoable step that
validates first, so a value the scenario rejects changes nothing and its message is shown.
The editor draws the intimate and personal rings of the selected human on the map.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QFormLayout,
    QLabel,
    QSpinBox,
    QWidget,
)

from sim.scenario import HUMAN_BEHAVIOURS, HUMAN_MODES, MAX_SPEED_M_S

NO_GROUP = -1  # the group box's "none"


class HumanPanel(QWidget):
    """Form for `editor.scenario.humans[i]` while ("humans", i) is selected."""

    def __init__(self, editor: Any, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.editor = editor
        self.index: int | None = None
        form = QFormLayout(self)
        self.title = QLabel("select a human on the map")
        form.addRow(self.title)
        self.behaviour = QComboBox()
        self.behaviour.addItems(HUMAN_BEHAVIOURS)
        self.behaviour.setToolTip("path: walks its waypoints blind; social: a social force "
                                  "pedestrian that steps around people, walls and the robot")
        self.mode = QComboBox()
        self.mode.addItems(HUMAN_MODES)
        self.speed = self._spin(0.0, MAX_SPEED_M_S, " m/s", "walking (desired) speed")
        self.intimate = self._spin(0.01, 10.0, " m", "intimate zone around the body (Hall)")
        self.personal = self._spin(0.01, 10.0, " m", "personal zone around the body (Hall)")
        self.group = QSpinBox()
        self.group.setRange(NO_GROUP, 999)
        self.group.setSpecialValueText("none")
        self.group.setToolTip("humans with the same group number keep together (social)")
        for label, widget in (("behaviour", self.behaviour), ("mode", self.mode),
                              ("speed", self.speed), ("intimate zone", self.intimate),
                              ("personal zone", self.personal), ("group", self.group)):
            form.addRow(label, widget)
        self.message = QLabel("")
        self.message.setWordWrap(True)
        form.addRow(self.message)
        self.behaviour.currentTextChanged.connect(lambda v: self._write(behaviour=v))
        self.mode.currentTextChanged.connect(lambda v: self._write(mode=v))
        self.speed.editingFinished.connect(lambda: self._write(speed_m_s=self.speed.value()))
        self.intimate.editingFinished.connect(
            lambda: self._write(intimate_zone_m=self.intimate.value()))
        self.personal.editingFinished.connect(
            lambda: self._write(personal_zone_m=self.personal.value()))
        self.group.valueChanged.connect(
            lambda v: self._write(group=None if v == NO_GROUP else int(v)))
        editor.sigSelectionChanged.connect(self.show_selection)
        editor.undo_stack.indexChanged.connect(lambda _i: self.show_selection(editor.selection))
        self.show_selection(editor.selection)

    def _spin(self, lo: float, hi: float, suffix: str, tip: str) -> QDoubleSpinBox:
        box = QDoubleSpinBox()
        box.setRange(lo, hi)
        box.setDecimals(2)
        box.setSingleStep(0.05)
        box.setSuffix(suffix)
        box.setToolTip(tip)
        return box

    def _fields(self) -> list[QWidget]:
        return [self.behaviour, self.mode, self.speed, self.intimate, self.personal, self.group]

    def show_selection(self, ref) -> None:
        """Show the selected human's values (signals blocked: showing is not editing)."""
        scenario = self.editor.scenario
        humans = scenario.humans if scenario is not None else []
        if ref is None or ref[0] != "humans" or ref[1] >= len(humans):
            self.index = None
            self.title.setText("select a human on the map")
            for w in self._fields():
                w.setEnabled(False)
            return
        self.index = ref[1]
        h = humans[self.index]
        self.title.setText(f"human {self.index}")
        for w in self._fields():
            w.blockSignals(True)
            w.setEnabled(True)
        self.behaviour.setCurrentText(h.behaviour)
        self.mode.setCurrentText(h.mode)
        self.speed.setValue(h.speed_m_s)
        self.intimate.setValue(h.intimate_zone_m)
        self.personal.setValue(h.personal_zone_m)
        self.group.setValue(NO_GROUP if h.group is None else h.group)
        for w in self._fields():
            w.blockSignals(False)

    def _write(self, **fields) -> None:
        if self.index is None:
            return
        from app.map_editor import EditError

        try:
            self.editor.set_human(self.index, **fields)
            self.message.setText("")
        except EditError as exc:
            self.message.setText(str(exc))
            self.show_selection(self.editor.selection)  # back to what the scenario holds

    def cleanup(self) -> None:
        try:
            self.editor.sigSelectionChanged.disconnect(self.show_selection)
        except (RuntimeError, TypeError):
            pass
