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
from PySide6.QtWidgets import QGraphicsView, QWidget


def deliver_frame() -> None:
    """Without a window to batch (a controller on its own): deliver the layouts, the queued
    calls (the scenes' notices among them) and the repaint requests now, in that order."""
    for event_type in (QEvent.Type.LayoutRequest, QEvent.Type.MetaCall, QEvent.Type.MetaCall,
                       QEvent.Type.UpdateRequest):
        QCoreApplication.sendPostedEvents(None, int(event_type.value))


class FramePainter(QObject):
    """Installed on a top-level `window`; `paint()` paints what changed in one pass.

    Only the graphics scenes' queued calls are delivered early (any other queued call, a
    user's single-shot timer, still runs from the event loop after the frame). The scenes
    are those of the window's graphics views, looked up once (findChildren costs 0.4 ms) and
    again after `forget_views()`; a view added later is still painted, in a pass of its own."""

    def __init__(self, window: QWidget) -> None:
        super().__init__(window)
        self._window = window
        self._holding = False
        self._held = False
        self._scenes: list[Any] | None = None
        self.passes = 0  # repaint passes paint() made (tests; one a frame)
        window.installEventFilter(self)

    def forget_views(self) -> None:
        """Look the window's graphics views up again at the next paint."""
        self._scenes = None

    def _window_scenes(self) -> list[Any]:
        if self._scenes is None:
            scenes = []
            for view in self._window.findChildren(QGraphicsView):
                scene = view.scene()
                if scene is not None and not any(scene is s for s in scenes):
                    scenes.append(scene)
            self._scenes = scenes
        return self._scenes

    def eventFilter(self, obj: Any, event: Any) -> bool:  # noqa: N802 - Qt override
        if (self._holding and event.type() == QEvent.Type.UpdateRequest
                and obj is self._window):
            self._held = True  # the repaint manager keeps the dirty region for the one pass
            return True
        return False

    def paint(self) -> None:
        meta_call = int(QEvent.Type.MetaCall.value)
        self._holding = True
        try:
            # Geometry first (a layout change marks regions dirty), then each scene's dirty-
            # item pass and the change notice it queues (hence twice).
            QCoreApplication.sendPostedEvents(None, int(QEvent.Type.LayoutRequest.value))
            # pyqtgraph settles a changed view range (the ViewBox's transform, and the items
            # that follow it) in the scene's prepareForPaint, which its view calls at the start
            # of its paint: an item changed there was painted again in a pass of its own
            # (at "max", one frame in two for the localisation plots). Settled here first, it
            # is part of this frame's one pass.
            for scene in self._window_scenes():
                prepare = getattr(scene, "prepareForPaint", None)
                if prepare is not None:
                    try:
                        prepare()
                    except RuntimeError:  # a view was deleted: look them up next time
                        self._scenes = None
            for _ in range(2):
                for scene in self._window_scenes():
                    try:
                        QCoreApplication.sendPostedEvents(scene, meta_call)
                    except RuntimeError:  # a view was deleted: look them up next time
                        self._scenes = None
        finally:
            self._holding = False
        held, self._held = self._held, False
        if held:
            self.passes += 1
            QCoreApplication.sendEvent(self._window, QEvent(QEvent.Type.UpdateRequest))
        # any other window's (a floating dock): painted now too
        QCoreApplication.sendPostedEvents(None, int(QEvent.Type.UpdateRequest.value))
