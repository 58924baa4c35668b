"""The error every scenario and map reader raises: one message, "file: field: why"."""

from __future__ import annotations


class ScenarioError(ValueError):
    """A scenario or map file (or object) is invalid. The message is "file: field: why"."""

    def __init__(self, field_path: str, why: str, file: str | None = None):
        self.field = field_path
        self.why = why
        self.file = file
        text = f"{field_path}: {why}" if field_path else why
        super().__init__(f"{file}: {text}" if file else text)

    def in_file(self, file: str) -> ScenarioError:
        """The same error, attributed to `file` (used when a dict came from a file)."""
        return ScenarioError(self.field, self.why, file)
