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
NO_VALUE = "—"  # a value not known yet (a run not finished)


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
        # The value column is fitted once after each batch of values (_fit_values): as
        # ResizeToContents it was fitted again at every changed item.
        self.table.horizontalHeader().setSectionResizeMode(
            1, QHeaderView.ResizeMode.Interactive)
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
        labels = [name.replace("_", " ") for name in values]
        texts = [format_metric(name, value) for name, value in values.items()]
        if labels == self._labels():
            # The same metrics as shown (every run's end): only the values change. Rebuilding
            # the rows cost ~1.4 ms a run's end (the value column re-fitted at every item),
            # and the table's scroll bar came and went when clear() had emptied it.
            self._set_values(texts)
            return
        self.table.setRowCount(len(values))
        for row, (label, text) in enumerate(zip(labels, texts, strict=True)):
            self.table.setItem(row, 0, QTableWidgetItem(label))
            self.table.setItem(row, 1, QTableWidgetItem(text))
        self.table.resizeColumnToContents(1)

    def _set_values(self, texts: list[str]) -> None:
        """The value column's texts, row by row (as many as the rows), fitted once."""
        changed = False
        for row, text in enumerate(texts):
            item = self.table.item(row, 1)
            if item.text() != text:
                item.setText(text)
                changed = True
        if changed:
            self.table.resizeColumnToContents(1)

    def _labels(self) -> list[str]:
        return [self.table.item(row, 0).text() for row in range(self.table.rowCount())]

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
        """No run metrics (a new run): the metrics shown keep their rows, with no value."""
        self._set_values([NO_VALUE] * self.table.rowCount())
        for label in (self.time_label, self.step_label, self.collisions_label,
                      self.outcome_label):
            label.setText(NO_VALUE)
        self.outcome_label.set_colors(OUTCOME_BACKGROUND, outcome_color(None))

    def cleanup(self) -> None:
        """Nothing to disconnect: the panel only receives calls."""
