"""Timeline scrubber: a slider over the kept steps; moving it shows that step everywhere.

The slider's value is a step index; the controller's `scrub(index)` re-emits the kept record
(nearest earlier kept step) through sigStep, so the map and every panel show it. "Live" jumps
back to the newest step.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton, QSlider, QWidget

from app.controller import record_end_time_s
from app.panels._common import LiveLabel
from app.signals import disconnect_all

LABEL_WIDEST = "step 000000 / 000000   t = 00000.0 s  (scrubbed)"


class TimelineWidget(QWidget):
    """Bound to a SessionController; `cleanup()` disconnects."""

    def __init__(self, controller: Any, parent: Any = None) -> None:
        super().__init__(parent)
        self.controller = controller
        # Its own background: the slider moves on every frame, and a see-through strip had
        # Qt repaint what lies under it (the central widget, the main window) first.
        self.setAutoFillBackground(True)
        layout = QHBoxLayout(self)
        layout.setContentsMargins(4, 0, 4, 0)
        layout.addWidget(QLabel("timeline"))
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setRange(0, 0)
        self.slider.setEnabled(False)
        self.slider.setMinimumWidth(120)
        self.slider.valueChanged.connect(self._on_value)
        layout.addWidget(self.slider, 1)
        # Rewritten on every frame: a LiveLabel only repaints (a QLabel asked the window for a
        # new layout each time). A fixed width: the slider never moves under the pointer.
        self.label = LiveLabel("step - / -")
        self.label.setFixedWidth(self.label.fontMetrics().horizontalAdvance(LABEL_WIDEST) + 8)
        layout.addWidget(self.label)
        self.live_button = QPushButton("Live")
        self.live_button.setToolTip("Jump to the newest step")
        self.live_button.clicked.connect(controller.go_live)
        layout.addWidget(self.live_button)
        self._updating = False
        controller.sigStep.connect(self.on_step)
        controller.sigReset.connect(self.on_reset)

    def on_reset(self, _scenario: Any = None) -> None:
        self._set_slider(0, 0, 0)
        self.slider.setEnabled(False)
        self.label.setText("step - / -")

    def on_step(self, record: Any) -> None:
        timeline = self.controller.timeline
        first = timeline.first_index or 0
        last = timeline.last_index or 0
        self._set_slider(first, last, int(record.index))
        self.slider.setEnabled(last > first)
        live = "" if self.controller.viewing_index is None else "  (scrubbed)"
        # Steps counted from 1 and the clock after the step, as the metrics count them: after
        # the first Step this reads "step 1 / 1  t = 0.1 s", not "step 0 / 0".
        self.label.setText(f"step {record.index + 1} / {last + 1}   "
                           f"t = {record_end_time_s(record):.1f} s{live}")

    def _set_slider(self, lo: int, hi: int, value: int) -> None:
        self._updating = True
        self.slider.setRange(lo, hi)
        self.slider.setValue(value)
        self._updating = False

    def _on_value(self, value: int) -> None:
        if not self._updating:
            self.controller.scrub(int(value))

    def scrub_to(self, index: int) -> None:
        """Move the slider as a user would (emits the scrub)."""
        self.slider.setValue(int(index))

    def cleanup(self) -> None:
        disconnect_all(((self.controller.sigStep, self.on_step),
                        (self.controller.sigReset, self.on_reset)))
