"""Editable table model over a steering-network training set (nav.teacher.TrainingSet).

Columns: the 10 input bits (s0..s7 right to left, h_right, h_left; read-only), the target class
0..7 (editable), its Table 1 correction (read-only), the split "train"/"heldout" (editable).
Rows whose target differs from the teacher rule are tinted so edits stay visible.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from PySide6.QtCore import QAbstractTableModel, QModelIndex, QPersistentModelIndex, Qt, Signal
from PySide6.QtGui import QBrush, QColor

from app.panels._common import signed_deg_text
from nav.params import NetworkParams
from nav.teacher import CSV_COLUMNS, N_INPUTS, N_OUTPUTS, TrainingSet, one_hot, teacher_rule

COLUMNS = (*CSV_COLUMNS[:N_INPUTS], "target", "correction", "split")
TARGET_COLUMN = N_INPUTS
CORRECTION_COLUMN = N_INPUTS + 1
SPLIT_COLUMN = N_INPUTS + 2
_EDITED_RGB = (255, 236, 179)  # row whose target differs from the teacher rule
_HELDOUT_RGB = (225, 235, 250)  # held-back row

_Index = QModelIndex | QPersistentModelIndex


class TrainingSetModel(QAbstractTableModel):
    """Table over inputs (N, 10), labels (N,) and heldout (N,); edits change labels/heldout.

    Signals: sigEditRejected(str) with a "row r, column c: why" message when an edit is refused.
    """

    sigEditRejected = Signal(str)

    def __init__(self, training_set: TrainingSet, corrections_deg: tuple[float, ...] | None = None,
                 parent: Any = None) -> None:
        super().__init__(parent)
        self._corrections = tuple(corrections_deg or NetworkParams().output_corrections_deg)
        self.set_training_set(training_set)

    # ----- data access --------------------------------------------------------------------
    def set_training_set(self, training_set: TrainingSet) -> None:
        self.beginResetModel()
        self.inputs = np.array(training_set.inputs, dtype=float)
        self.labels = np.array(training_set.labels, dtype=np.int64)
        self.heldout = np.array(training_set.heldout, dtype=bool)
        self.teacher_labels = np.array([teacher_rule(row) for row in self.inputs.astype(int)],
                                       dtype=np.int64)
        self.endResetModel()

    def training_set(self) -> TrainingSet:
        """The (possibly edited) set as a new TrainingSet (copies)."""
        return TrainingSet(self.inputs.copy(), one_hot(self.labels), self.labels.copy(),
                           self.heldout.copy())

    def edited_rows(self) -> np.ndarray:
        """(K,) indices of rows whose target differs from the teacher rule."""
        return np.flatnonzero(self.labels != self.teacher_labels)

    # ----- Qt model API -----------------------------------------------------------------
    def rowCount(self, parent: _Index = QModelIndex()) -> int:  # noqa: B008 (Qt signature)
        return 0 if parent.isValid() else int(self.labels.size)

    def columnCount(self, parent: _Index = QModelIndex()) -> int:  # noqa: B008
        return 0 if parent.isValid() else len(COLUMNS)

    def headerData(self, section: int, orientation: Qt.Orientation,
                   role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if role != Qt.ItemDataRole.DisplayRole:
            return None
        if orientation == Qt.Orientation.Horizontal:
            return COLUMNS[section]
        return str(section)

    def flags(self, index: _Index) -> Qt.ItemFlag:
        base = Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable
        if index.column() in (TARGET_COLUMN, SPLIT_COLUMN):
            return base | Qt.ItemFlag.ItemIsEditable
        return base

    def data(self, index: _Index, role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if not index.isValid():
            return None
        row, column = index.row(), index.column()
        if role in (Qt.ItemDataRole.DisplayRole, Qt.ItemDataRole.EditRole):
            if column < N_INPUTS:
                return str(int(self.inputs[row, column]))
            if column == TARGET_COLUMN:
                return str(int(self.labels[row]))
            if column == CORRECTION_COLUMN:
                return signed_deg_text(self._corrections[int(self.labels[row])])
            return "heldout" if self.heldout[row] else "train"
        if role == Qt.ItemDataRole.BackgroundRole:
            if self.labels[row] != self.teacher_labels[row]:
                return QBrush(QColor(*_EDITED_RGB))
            if self.heldout[row]:
                return QBrush(QColor(*_HELDOUT_RGB))
            return None
        if role == Qt.ItemDataRole.ToolTipRole and column == TARGET_COLUMN:
            teacher = int(self.teacher_labels[row])
            return (f"teacher rule: {teacher} "
                    f"({signed_deg_text(self._corrections[teacher])}); edit 0..7")
        return None

    def setData(self, index: _Index, value: Any, role: int = Qt.ItemDataRole.EditRole) -> bool:
        if role != Qt.ItemDataRole.EditRole or not index.isValid():
            return False
        row, column = index.row(), index.column()
        text = str(value).strip()
        if column == TARGET_COLUMN:
            if not (text.isdigit() and 0 <= int(text) < N_OUTPUTS):
                self.sigEditRejected.emit(f"row {row}, column target: must be an integer "
                                          f"0..{N_OUTPUTS - 1}, got {text!r}")
                return False
            self.labels[row] = int(text)
            first, last = self.index(row, 0), self.index(row, len(COLUMNS) - 1)
        elif column == SPLIT_COLUMN:
            if text not in ("train", "heldout"):
                self.sigEditRejected.emit(f"row {row}, column split: must be 'train' or "
                                          f"'heldout', got {text!r}")
                return False
            if text == "heldout" and int((~self.heldout).sum()) == 1 and not self.heldout[row]:
                self.sigEditRejected.emit(f"row {row}, column split: the last training row "
                                          f"cannot be held out")
                return False
            self.heldout[row] = text == "heldout"
            first, last = self.index(row, 0), self.index(row, len(COLUMNS) - 1)
        else:
            return False
        self.dataChanged.emit(first, last)
        return True
