"""File work in a thread of its own, so the GUI never stops for a large file.

Reading, parsing and checking a 100,000-obstacle scenario takes over a second, writing it about
one; a long run's CSV table or a large ROS map takes as long. `FileJobs` runs one such job at a
time in its worker thread, shows a busy notice (after a short delay, so a small file does not
flash one) and hands the job's result, or its exception, to the job's own callback in the GUI
thread. Only the job's `work` runs in the worker: it must read nothing the GUI changes meanwhile
(callers hand it a path, a snapshot or a copy), and everything that touches Qt or the session
happens in the callbacks.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

from PySide6.QtCore import QObject, Qt, Signal

BUSY_NOTICE_DELAY_MS = 300  # a job still running after this long shows its busy notice


@dataclass
class FileJob:
    """One job: what it is (for the busy notice and messages), its future and outcome handlers."""

    title: str
    future: Future
    done: Callable[[Any], None]
    failed: Callable[[BaseException], None]
    notice: Any = None  # the Dialogs' busy notice while the job runs
    handled: bool = False


class FileJobs(QObject):
    """At most one file job at a time, run in a worker thread; its outcome handled in the GUI
    thread (`done(result)` or `failed(exception)`), its busy notice closed before."""

    sigBusyChanged = Signal(bool)
    _sigJobEnded = Signal(object)  # a FileJob, emitted in the worker thread

    def __init__(self, dialogs: Any, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.dialogs = dialogs
        self._pool: ThreadPoolExecutor | None = None
        self._job: FileJob | None = None
        # always queued (even when the work ends before start() returns): the outcome is
        # handled by the GUI thread's event loop, or by wait()
        self._sigJobEnded.connect(self._finish, Qt.ConnectionType.QueuedConnection)

    @property
    def busy(self) -> bool:
        return self._job is not None

    @property
    def work_done(self) -> bool:
        """True when no job runs or the running one's work has ended (its outcome not yet
        handled)."""
        return self._job is None or self._job.future.done()

    @property
    def title(self) -> str:
        """What the running job does ("" when idle)."""
        return self._job.title if self._job is not None else ""

    def start(self, title: str, work: Callable[[], Any], done: Callable[[Any], None],
              failed: Callable[[BaseException], None]) -> bool:
        """Run `work()` in the worker thread; False (nothing started) while another job runs."""
        if self._job is not None:
            return False
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="fusionnav-file")
        job = FileJob(title, self._pool.submit(work), done, failed,
                      self.dialogs.busy(title, BUSY_NOTICE_DELAY_MS))
        self._job = job
        self.sigBusyChanged.emit(True)
        job.future.add_done_callback(lambda _future: self._sigJobEnded.emit(job))
        return True

    def wait(self) -> None:
        """Finish the running job now, in this thread: wait for its work, handle its outcome
        (closing the window, and tests, need the file written or read before going on)."""
        job = self._job
        if job is not None:
            job.future.exception()  # waits
            self._finish(job)

    def _finish(self, job: FileJob) -> None:
        if job.handled:  # wait() got there before the queued signal
            return
        job.handled = True
        self._job = None
        if job.notice is not None:
            job.notice.close()
        error = job.future.exception()
        try:
            if error is not None:
                job.failed(error)
            else:
                job.done(job.future.result())
        finally:
            self.sigBusyChanged.emit(False)

    def shutdown(self) -> None:
        self.wait()
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
