"""Replay a recorded robot session into the app's timeline.

`load_replay(path)` reads a `hardware.recording` file, re-runs the navigator on the recorded
frames (deterministic, so the telemetry the panels show is rebuilt exactly) and returns the
StepRecords; `ReplayLoader` does the same on a worker thread so a long recording never freezes
the GUI, and reports back with queued signals.
"""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass
from typing import Any

from PySide6.QtCore import QObject, Qt, Signal, Slot

from hardware.recording import Recording, RecordingError, load_recording, replay
from nav.types import Pose2D


@dataclass(frozen=True)
class ReplayData:
    """A recording and the StepRecords rebuilt from it (one per recorded frame)."""

    path: str
    recording: Recording
    records: list[Any]  # sim.engine.StepRecord, true_pose None, indices increasing
    mismatches: list[int]  # frame indices whose replayed command differs from the recorded one

    @property
    def ok(self) -> bool:
        return not self.mismatches

    @property
    def start_pose(self) -> Pose2D:
        return next(e["pose"] for e in self.recording.events if e["kind"] == "reset")

    @property
    def goal_xy(self) -> tuple[float, float]:
        """The goal in force at the end of the recording."""
        goals = [e["goal"] for e in self.recording.events if e["kind"] in ("reset", "goal")]
        return goals[-1]

    def summary(self) -> str:
        name = os.path.basename(self.path)
        check = ("commands match the recording" if self.ok else
                 f"{len(self.mismatches)} commands differ from the recording (different "
                 "weights or code?)")
        return f"replayed {len(self.records)} steps from {name}: {check}"


def load_replay(path: str | os.PathLike, navigator: Any = None) -> ReplayData:
    """Load and replay `path`. Raises RecordingError ("line N: field: why") for a bad file or a
    recording this build cannot replay (unknown method, bad parameters)."""
    recording = load_recording(path)
    try:
        result = replay(recording, navigator=navigator)
    except RecordingError:
        raise
    except ValueError as exc:  # the navigator refuses the recorded configuration
        raise RecordingError(f"{os.fspath(path)}: cannot replay ({exc})") from None
    return ReplayData(os.fspath(path), recording, result.records, result.mismatches)


def fill_timeline(timeline: Any, records: list[Any]) -> int:
    """Replace the contents of a TimelineStore with `records`; returns how many were kept."""
    timeline.clear()
    for record in records:
        timeline.append(record)
    return len(timeline)


class ReplayLoader(QObject):
    """load(path) on a worker thread; sigLoaded(ReplayData) or sigFailed(str) on the GUI thread."""

    sigLoaded = Signal(object)
    sigFailed = Signal(str)
    _qDone = Signal(object, str)

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._thread: threading.Thread | None = None
        self._qDone.connect(self._on_done, Qt.ConnectionType.QueuedConnection)

    @property
    def busy(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def load(self, path: str | os.PathLike) -> bool:
        """Start loading; False (and sigFailed) while another load is still running."""
        if self.busy:
            self.sigFailed.emit("replay: a recording is still loading")
            return False
        self._thread = threading.Thread(target=self._work, args=(os.fspath(path),),
                                        name="ReplayLoader", daemon=True)
        self._thread.start()
        return True

    def _work(self, path: str) -> None:
        try:
            data = load_replay(path)
        except ValueError as exc:
            self._qDone.emit(None, f"replay: {exc}")
            return
        except Exception as exc:  # a bug must become a message, not a dead thread
            self._qDone.emit(None, f"replay: {path}: {type(exc).__name__}: {exc}")
            return
        self._qDone.emit(data, "")

    @Slot(object, str)
    def _on_done(self, data: Any, error: str) -> None:
        if data is None:
            self.sigFailed.emit(error)
        else:
            self.sigLoaded.emit(data)

    def wait(self, timeout_s: float = 5.0) -> None:
        """Join the worker (teardown)."""
        if self._thread is not None:
            self._thread.join(timeout_s)
