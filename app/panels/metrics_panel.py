"""Metrics panel: the run's RunMetrics as a table, and live values of the shown step.

set_metrics(m) fills the table from `m.to_dict()` (any dataclass works); set_step(record) shows
time, step index, collisions and outcome of that step.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from PySide6.QtWidgets import (
    QAbstractItemView,
    QFormLayout,
    QHeaderView,
    QLabel,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from app.panels._common import Lamp, LiveLabel
from app.panels.param_specs import unit_for_name

_OUTCOME_COLORS = {"running": "#1f77b4", "success": "#2ca02c", "timeout": "#ff7f0e",
                   "collision": "#d62728"}
OUTCOME_BACKGROUND = "transparent"  # the outcome is coloured text, as the other rows


def outcome_color(outcome: str | None) -> str:
    """The outcome's text colour: _OUTCOME_COLORS, grey for none or another outcome."""
    return _OUTCOME_COLORS.get(outcome or "", "#888888")


def format_metric(name: str, value: Any) -> str:
    """Text for one metric: units from the name suffix, NaN as 'n/a', inf as '∞'."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "n/a"
        unit, scale = unit_for_name(name)
        suffix = f" {unit}" if unit else ""
        if math.isinf(value):
            return ("∞" if value > 0 else "-∞") + suffix
        return f"{value * scale:.3f}{suffix}"
    return "—" if value is None else str(value)


class MetricsPanel(QWidget):
    """Entry points: set_metrics(metrics), set_step(record), clear()."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        # Rewritten every step: LiveLabels repaint without re-laying out the dock.
        self.time_label = LiveLabel("—")
        self.step_label = LiveLabel("—")
        self.collisions_label = LiveLabel("—")
        # Coloured by outcome; it only repaints (a restyled QLabel re-laid out the dock).
        self.outcome_label = Lamp("—", OUTCOME_BACKGROUND, outcome_color(None), bold=True,
                                  widest="goal unreachable")
        self.outcome_label.setContentsMargins(0, 0, 0, 0)
        self.table = QTableWidget(0, 2)
        self.table.setHorizontalHeaderLabels(["metric", "value"])
        self.table.verticalHeader().setVisible(False)
        self.table.horizontalHeader().setSectionResizeMode(0, QHeaderView.ResizeMode.Stretch)
        self.table.horizontalHeader().setSectionResizeMode(
            1, QHeaderView.ResizeMode.ResizeToContents)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        form = QFormLayout()
        form.addRow("time", self.time_label)
        form.addRow("step", self.step_label)
        form.addRow("collisions", self.collisions_label)
        form.addRow("outcome", self.outcome_label)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(form)
        layout.addWidget(QLabel("<b>run metrics</b>"))
        layout.addWidget(self.table, 1)
        self.clear()

    def set_metrics(self, metrics: Any) -> None:
        if hasattr(metrics, "to_dict"):
            values = metrics.to_dict()
        elif dataclasses.is_dataclass(metrics):
            values = dataclasses.asdict(metrics)
        elif isinstance(metrics, dict):
            values = dict(metrics)
        else:
            raise TypeError(f"metrics: expected RunMetrics or a dict, got {type(metrics).__name__}")
        self.table.setRowCount(len(values))
        for row, (name, value) in enumerate(values.items()):
            self.table.setItem(row, 0, QTableWidgetItem(name.replace("_", " ")))
            self.table.setItem(row, 1, QTableWidgetItem(format_metric(name, value)))

    def metric_text(self, name: str) -> str:
        """The shown text of a metric by its field name (e.g. 'path_length_m')."""
        label = name.replace("_", " ")
        for row in range(self.table.rowCount()):
            if self.table.item(row, 0).text() == label:
                return self.table.item(row, 1).text()
        raise KeyError(name)

    def set_step(self, record: Any) -> None:
        self.time_label.setText(f"{record.time_s:.1f} s")
        self.step_label.setText(str(record.index))
        self.collisions_label.setText(str(record.collisions))
        outcome = str(record.outcome)
        self.outcome_label.setText(outcome)
        self.outcome_label.set_colors(OUTCOME_BACKGROUND, outcome_color(outcome))

    def clear(self) -> None:
        self.table.setRowCount(0)
        for label in (self.time_label, self.step_label, self.collisions_label,
                      self.outcome_label):
            label.setText("—")
        self.outcome_label.set_colors(OUTCOME_BACKGROUND, outcome_color(None))

    def cleanup(self) -> None:
        """Nothing to disconnect: the panel only receives calls."""
