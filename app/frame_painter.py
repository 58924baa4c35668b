"""FramePainter: paint one frame of a window in a single repaint pass (the "max" speed frame).

At "max" the controller steps, emits the newest step, then has the frame painted at once
(app/controller.py). Delivering the posted events in queue order painted the window once per
graphics view: each QGraphicsScene tells its view what changed through a queued call, and
Qt's scene then dispatches the window's pending UpdateRequest at once ("immediately dispatch
all pending update requests on the views", QGraphicsScenePrivate::_q_processDirtyItems), so
ten views meant ten repaint passes of the window and ten backing-store flushes (an X server
copy each on a real display). Here the layouts and the scenes' notices are delivered with
the window's UpdateRequest held back, then one UpdateRequest paints every dirty widget.

Between the frames of a run at "max" the window's repaints are held back too (`hold_between_
frames`): a run's start disabled the edit toolbar and the Run button and the event loop
repainted them in a pass of their own before the first frame (a run at "max" lasts 3-5
frames, so each run paid it); held, they are painted in the next frame's one pass. A held
repaint is let go when the run stops (`release_soon`) or after HOLD_LIMIT_MS without a frame
(a speed changed from "max" while running), so nothing stays stale.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import QCoreApplication, QEvent, QObject, QTimer
from PySide6.QtWidgets import QGraphicsView, QWidget

HOLD_LIMIT_MS = 200  # a repaint held between frames waits no longer (a frame comes every ~40 ms)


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

    def __init__(self, window: QWidget, hold_between_frames: Any = None) -> None:
        super().__init__(window)
        self._window = window
        self._holding = False
        self._held = False
        self._releasing = False
        # callable() -> bool: True while frames come from paint() (a run at "max"), so a
        # repaint the event loop would make between two frames waits for the next one
        self._hold_between_frames = hold_between_frames or (lambda: False)
        self._release_timer = QTimer(self)
        self._release_timer.setSingleShot(True)
        self._release_timer.timeout.connect(self.release)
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

    @property
    def holding_a_repaint(self) -> bool:
        """A repaint of the window is held for the next frame (tests)."""
        return self._held

    def release(self) -> None:
        """Paint a repaint held between frames now (nothing if none is held)."""
        self._release_timer.stop()
        held, self._held = self._held, False
        if held:
            self.passes += 1
            self._releasing = True  # this request is the pass: not held again
            try:
                QCoreApplication.sendEvent(self._window, QEvent(QEvent.Type.UpdateRequest))
            finally:
                self._releasing = False

    def release_soon(self) -> None:
        """Let a held repaint go from the event loop (after the frame being drawn, if any):
        the run stopped, no frame comes to paint it."""
        if self._held:
            self._release_timer.start(0)

    def eventFilter(self, obj: Any, event: Any) -> bool:  # noqa: N802 - Qt override
        if (event.type() != QEvent.Type.UpdateRequest or obj is not self._window
                or self._releasing):
            return False
        if self._holding:
            self._held = True  # the repaint manager keeps the dirty region for the one pass
            return True
        if self._hold_between_frames():
            if not self._held:
                self._release_timer.start(HOLD_LIMIT_MS)
            self._held = True  # painted with the next frame (or at the latest by the timer)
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
        self.release()
        # any other window's (a floating dock): painted now too
        QCoreApplication.sendPostedEvents(None, int(QEvent.Type.UpdateRequest.value))
