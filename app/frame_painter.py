"""FramePainter: paint one frame of a window in a single repaint pass (the "max" speed frame).

At "max" the controller steps, emits the newest step, then has the frame painted at once
(app/controller.py). Delivering the posted events in queue order painted the window once per
graphics view: each QGraphicsScene tells its view what changed through a queued call, and
Qt's scene then dispatches the window's pending UpdateRequest at once ("immediately dispatch
all pending update requests on the views", QGraphicsScenePrivate::_q_processDirtyItems), so
ten views meant ten repaint passes of the window and ten backing-store flushes (an X server
copy each on a real display). Here the layouts and the scenes' notices are delivered with
the window's UpdateRequest held back, then one UpdateRequest paints every dirty widget.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import QCoreApplication, QEvent, QObject
from PySide6.QtWidgets import QWidget

# Delivered before the repaint, in this order: widget and graphics layouts (geometry changes
# mark regions dirty), then the scenes' queued notices, twice (a scene's dirty-item pass
# queues its change notice).
_BEFORE_PAINT = (QEvent.Type.LayoutRequest, QEvent.Type.MetaCall, QEvent.Type.MetaCall)


def _deliver(event_type: QEvent.Type) -> None:
    QCoreApplication.sendPostedEvents(None, int(event_type.value))


def deliver_frame() -> None:
    """Without a window to batch (a controller on its own): deliver the layouts, the scenes'
    notices and the repaint requests now, in that order."""
    for event_type in _BEFORE_PAINT + (QEvent.Type.UpdateRequest,):
        _deliver(event_type)


class FramePainter(QObject):
    """Installed on a top-level `window`; `paint()` paints what changed in one pass."""

    def __init__(self, window: QWidget) -> None:
        super().__init__(window)
        self._window = window
        self._holding = False
        self._held = False
        self.passes = 0  # repaint passes paint() made (tests; one a frame)
        window.installEventFilter(self)

    def eventFilter(self, obj: Any, event: Any) -> bool:  # noqa: N802 - Qt override
        if (self._holding and event.type() == QEvent.Type.UpdateRequest
                and obj is self._window):
            self._held = True  # the repaint manager keeps the dirty region for the one pass
            return True
        return False

    def paint(self) -> None:
        self._holding = True
        try:
            for event_type in _BEFORE_PAINT:
                _deliver(event_type)
        finally:
            self._holding = False
        held, self._held = self._held, False
        if held:
            self.passes += 1
            QCoreApplication.sendEvent(self._window, QEvent(QEvent.Type.UpdateRequest))
        _deliver(QEvent.Type.UpdateRequest)  # any other window's (a floating dock)
