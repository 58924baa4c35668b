"""The questions the workbench asks the user (file paths, unsaved changes, errors) and its
busy notice for file work, behind one object: `Dialogs` opens Qt's dialogs; tests pass a
`ScriptedDialogs`, which answers from queues, collects what it was shown and never blocks.
"""

from __future__ import annotations

from typing import Any

ANSWER_SAVE, ANSWER_DISCARD, ANSWER_CANCEL = "save", "discard", "cancel"


class Dialogs:
    """The real dialogs (QFileDialog / QMessageBox). Replace with ScriptedDialogs in tests."""

    def __init__(self, parent: Any = None) -> None:
        self.parent = parent

    def open_path(self, title: str, file_filter: str, directory: str = "") -> str | None:
        from PySide6.QtWidgets import QFileDialog

        path, _ = QFileDialog.getOpenFileName(self.parent, title, directory, file_filter)
        return path or None

    def save_path(self, title: str, file_filter: str, suggested: str = "") -> str | None:
        from PySide6.QtWidgets import QFileDialog

        path, _ = QFileDialog.getSaveFileName(self.parent, title, suggested, file_filter)
        return path or None

    def unsaved_changes(self, name: str) -> str:
        """"save", "discard" or "cancel"."""
        from PySide6.QtWidgets import QMessageBox

        buttons = (QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Discard
                   | QMessageBox.StandardButton.Cancel)
        answer = QMessageBox.question(self.parent, "Unsaved changes",
                                      f"The scenario '{name}' has unsaved changes. Save them?",
                                      buttons, QMessageBox.StandardButton.Save)
        return {QMessageBox.StandardButton.Save: ANSWER_SAVE,
                QMessageBox.StandardButton.Discard: ANSWER_DISCARD}.get(answer, ANSWER_CANCEL)

    def error(self, title: str, message: str) -> None:
        from PySide6.QtWidgets import QMessageBox

        QMessageBox.warning(self.parent, title, message)

    def busy(self, text: str, delay_ms: int) -> Any:
        """A notice that a file job is running (`.close()` ends it): a window-modal progress
        dialog without a cancel button, shown only if the job lasts `delay_ms`."""
        from PySide6.QtCore import Qt
        from PySide6.QtWidgets import QProgressDialog

        dialog = QProgressDialog(f"{text}...", "", 0, 0, self.parent)
        dialog.setWindowTitle("FusionNav")
        dialog.setCancelButton(None)
        dialog.setWindowModality(Qt.WindowModality.WindowModal)
        dialog.setMinimumDuration(int(delay_ms))
        dialog.setValue(0)  # starts the show timer at delay_ms
        return _BusyDialog(dialog)


class ScriptedDialogs(Dialogs):
    """Non-blocking dialogs for tests: answers come from queues; errors are collected."""

    def __init__(self) -> None:
        super().__init__(None)
        self.paths: list[str | None] = []
        self.answers: list[str] = []
        self.errors: list[str] = []
        self.questions: list[str] = []
        self.asked: list[tuple[str, str]] = []  # (title, start folder or suggested path)
        self.notices: list[_ScriptedNotice] = []  # the busy notices of file jobs, in order

    def open_path(self, title: str, file_filter: str, directory: str = "") -> str | None:
        self.asked.append((title, directory))
        return self.paths.pop(0) if self.paths else None

    def save_path(self, title: str, file_filter: str, suggested: str = "") -> str | None:
        self.asked.append((title, suggested))
        return self.paths.pop(0) if self.paths else None

    def unsaved_changes(self, name: str) -> str:
        self.questions.append(name)
        return self.answers.pop(0) if self.answers else ANSWER_CANCEL

    def error(self, title: str, message: str) -> None:
        self.errors.append(message)

    def busy(self, text: str, delay_ms: int) -> Any:
        notice = _ScriptedNotice(text)
        self.notices.append(notice)
        return notice


class _BusyDialog:
    def __init__(self, dialog: Any) -> None:
        self.dialog = dialog

    def close(self) -> None:
        self.dialog.reset()  # stops the show timer, hides the dialog
        self.dialog.deleteLater()


class _ScriptedNotice:
    """A busy notice in tests: its text, and whether it was closed."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.closed = False

    def close(self) -> None:
        self.closed = True
