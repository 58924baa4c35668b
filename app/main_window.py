"""The FusionNav main window: map in the centre, live panels in docks, run and edit toolbars,
timeline at the bottom, status bar with sim time / real-time factor / step rate / outcome.

The window wires things together and owns no navigation logic: the SessionController runs the
session, the MapEditor edits the scenario, FileActions does file I/O, each panel draws a step.
"""

from __future__ import annotations

import importlib
import math
import time
from typing import Any

from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QAction, QActionGroup, QKeySequence
from PySide6.QtWidgets import QDockWidget, QMainWindow, QToolBar, QVBoxLayout, QWidget

from app.connection_panel import MODE_ROBOT, ConnectionPanel, GoalClickHandler
from app.controller import SessionController
from app.dialogs import Dialogs
from app.dock_layout import (
    arrange_default,
    fit_to_screen,
    give_height_when_shown,
    keep_dock_tab_names_whole,
    make_dock,
    restore_layout,
    save_layout,
)
from app.file_actions import FileActions
from app.frame_painter import FramePainter, deliver_frame
from app.map_editor import TOOL_HINTS, EditError, MapEditor
from app.map_view import MapView
from app.panels._common import ElidedLabel, LiveLabel
from app.run_toolbar import RunToolbar
from app.signals import disconnect_all
from app.timeline_widget import TimelineWidget

# (class name in app.panels, dock title, dock area)
PANEL_SPECS: tuple[tuple[str, str, Qt.DockWidgetArea], ...] = (
    ("HistogramPanel", "Polar histogram", Qt.DockWidgetArea.RightDockWidgetArea),
    ("NetworkPanel", "Network", Qt.DockWidgetArea.RightDockWidgetArea),
    ("SensorsPanel", "Sensors", Qt.DockWidgetArea.RightDockWidgetArea),
    ("MethodPanel", "Method internals", Qt.DockWidgetArea.RightDockWidgetArea),
    ("AgpmPanel", "AGPM", Qt.DockWidgetArea.LeftDockWidgetArea),
    ("LocalizationPanel", "Localisation", Qt.DockWidgetArea.LeftDockWidgetArea),
    ("MetricsPanel", "Metrics", Qt.DockWidgetArea.LeftDockWidgetArea),
    ("TrainingPanel", "Training", Qt.DockWidgetArea.BottomDockWidgetArea),
    ("ParametersPanel", "Parameters", Qt.DockWidgetArea.BottomDockWidgetArea),
)
TOOL_LABELS = (("select", "Select/Move"), ("wall", "Wall"), ("box", "Box"),
               ("polygon", "Polygon"), ("circle", "Circle"), ("human", "Human"),
               ("human_path", "Human path"), ("trap_U", "U trap"), ("trap_box", "Box canyon"),
               ("trap_V", "V trap"), ("gps", "GPS receiver"), ("start", "Start"),
               ("goal", "Goal"))


def load_panel_classes() -> dict[str, type]:
    """The panel classes app.panels offers (a panel that fails to import is left out)."""
    found: dict[str, type] = {}
    try:
        panels = importlib.import_module("app.panels")
    except ImportError:
        return found
    for name, _title, _area in PANEL_SPECS:
        cls = getattr(panels, name, None)
        if cls is not None:
            found[name] = cls
    return found


MESSAGE_TIMEOUT_MS = 12_000  # a status-bar message is cleared after this
ERROR_TIMEOUT_MS = 30_000
PANEL_MIN_INTERVAL_S = 1.0 / 30.0  # while running, a panel redraws at most this often


class PanelBinding:
    """Binds one panel to the controller: sigStep -> set_step, sigReset -> clear,
    sigMetrics -> set_metrics. A panel that raises is reported through sigError, not fatal.

    While the run is running at a set speed, panel redraws are rate-limited to one per
    `min_interval_s` (the newest record wins; a trailing update shows the last one), so the
    map keeps its frame rate however many panels are docked. At "max" the controller paces
    the frames itself (one step emitted per frame), so each frame updates every panel at
    once. Single steps and scrubbing update at once."""

    def __init__(self, name: str, panel: Any, controller: SessionController,
                 min_interval_s: float = PANEL_MIN_INTERVAL_S) -> None:
        self.name, self.panel, self.controller = name, panel, controller
        self.last_index: int | None = None  # index of the last record the panel accepted
        self.updates = 0  # set_step calls made (for the GUI benchmark)
        self.update_cpu_s = 0.0  # this thread's CPU time spent in them (the GUI benchmark)
        self.min_interval_s = float(min_interval_s)
        # The controller's clock (injectable), so the rate limit follows the same time as the
        # stepping budget and tests pace both by hand.
        self._clock = getattr(controller, "_clock", time.perf_counter)
        self._last_update_s = -math.inf
        self._pending: Any = None
        self._hidden_record: Any = None  # the newest step while the panel was hidden
        self._timer = QTimer()
        self._timer.setSingleShot(True)
        self._timer.timeout.connect(self._flush)
        self._connections: list[tuple[Any, Any]] = []
        if callable(getattr(panel, "set_step", None)):
            self._connect(controller.sigStep, self.on_step)
            self._connect(controller.sigRunStateChanged, self._on_state)
        if callable(getattr(panel, "clear", None)):
            self._connect(controller.sigReset, self.on_reset)
        if callable(getattr(panel, "set_metrics", None)):
            self._connect(controller.sigMetrics, self.on_metrics)

    def _connect(self, signal: Any, slot: Any) -> None:
        signal.connect(slot)
        self._connections.append((signal, slot))

    def on_step(self, record: Any) -> None:
        now = self._clock()
        # At "max" the controller emits one step per frame and paints it at once (FramePainter):
        # a panel deferred to its own timer would be painted in a pass of its own, and the
        # frames already come no faster than MAX_SPEED_FRAME_S.
        paced_by_frames = getattr(self.controller, "speed", 0.0) is None
        if (self.controller.running and not paced_by_frames
                and now - self._last_update_s < self.min_interval_s):
            self._pending = record
            if not self._timer.isActive():
                wait_s = self.min_interval_s - (now - self._last_update_s)
                self._timer.start(max(1, int(wait_s * 1000)))
            return
        self._apply(record)

    def _on_state(self, _state: str) -> None:
        if not self.controller.running:
            self._flush()

    def _flush(self) -> None:
        self._timer.stop()
        record, self._pending = self._pending, None
        if record is not None:
            self._apply(record)

    def _hidden(self) -> bool:
        """A panel in a tab behind another, or in a closed dock, of a shown window."""
        panel = self.panel
        # Qt keeps a dock behind another tab "visible", with an empty visible region.
        return (isinstance(panel, QWidget) and panel.window().isVisible()
                and (not panel.isVisible() or panel.visibleRegion().isEmpty()))

    def on_visibility(self, visible: bool) -> None:
        """Its dock was shown or hidden: a panel that skipped steps while hidden catches up."""
        if visible and self._hidden_record is not None:
            record, self._hidden_record = self._hidden_record, None
            self._apply(record)

    def _apply(self, record: Any) -> None:
        self._pending = None
        if self._hidden():  # nobody sees it: draw it when it is shown (on_visibility)
            self._hidden_record = record
            return
        self._hidden_record = None
        self._last_update_s = self._clock()
        self.updates += 1
        started_s = time.thread_time()
        try:
            self._hand_over_skipped(record)
            self.panel.set_step(record)
        except Exception as exc:  # a panel bug must not stop the run or the other panels
            self.controller.sigError.emit(f"{self.name}: {exc}")
            return
        finally:
            self.update_cpu_s += time.thread_time() - started_s
        self.last_index = int(record.index)

    def _hand_over_skipped(self, record: Any) -> None:
        """A panel that keeps a history (takes_every_step: the localisation errors, the AGPM
        transitions) gets the live steps it was not shown since its last drawing (several run
        per frame at high speed, and none is drawn while the panel is hidden)."""
        if not getattr(self.panel, "takes_every_step", False):
            return
        if self.controller.viewing_index is not None:  # a scrub shows history, adds none
            return
        skipped = self.controller.timeline.records_between(self.last_index, int(record.index))
        if skipped:
            self.panel.add_steps(skipped)

    def on_reset(self, _scenario: Any) -> None:
        self._timer.stop()
        self._pending = None
        self._hidden_record = None
        self.last_index = None
        try:
            self.panel.clear()
        except Exception as exc:
            self.controller.sigError.emit(f"{self.name}: {exc}")

    def on_metrics(self, metrics: Any) -> None:
        try:
            self.panel.set_metrics(metrics)
        except Exception as exc:
            self.controller.sigError.emit(f"{self.name}: {exc}")

    def cleanup(self) -> None:
        self._timer.stop()
        disconnect_all(self._connections)
        self._connections.clear()
        cleanup = getattr(self.panel, "cleanup", None)
        if callable(cleanup):
            cleanup()


class MainWindow(QMainWindow):
    """The application window. `dialogs` is injectable (tests pass ScriptedDialogs)."""

    def __init__(self, controller: SessionController | None = None,
                 dialogs: Dialogs | None = None, recovery_file: Any = None,
                 autosave_interval_ms: int = 30_000, panel_classes: dict[str, type] | None = None,
                 settings: Any = None) -> None:
        """`settings`: a QSettings where the dock layout is kept between sessions (None: the
        layout is not saved; app.main passes the user's settings)."""
        super().__init__()
        self.setWindowTitle("FusionNav")
        fit_to_screen(self)
        self.settings = settings
        self.controller = controller if controller is not None else SessionController(self)
        self.dialogs = dialogs if dialogs is not None else Dialogs(self)
        self.map_view = MapView()
        self.map_view.set_timeline(self.controller.timeline)
        self.editor = MapEditor(self.controller, self.map_view, self)
        self.file_actions = FileActions(self.controller, self.editor, self.map_view, self.dialogs,
                                        recovery_file, autosave_interval_ms, self)
        self.run_toolbar = RunToolbar(self.controller, self)
        self.addToolBar(self.run_toolbar)
        self.timeline_widget = TimelineWidget(self.controller)
        central = QWidget()
        layout = QVBoxLayout(central)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.map_view, 1)
        layout.addWidget(self.timeline_widget)
        self.setCentralWidget(central)
        self._build_status_bar()
        self.panels: dict[str, Any] = {}
        self.docks: dict[str, QDockWidget] = {}
        self.bindings: dict[str, PanelBinding] = {}
        self._build_menus_and_tools()
        self._build_panels(panel_classes if panel_classes is not None else load_panel_classes())
        self._build_connection_dock()
        self._build_human_dock()
        self._arrange_docks()
        self._shown_scenario: Any = None
        self.frame_painter = FramePainter(
            self, hold_between_frames=lambda: (self.controller.running
                                               and self.controller.speed is None
                                               and self.controller.robot is None))
        c = self.controller
        c.paint_frame = self.frame_painter.paint
        c.sigReset.connect(self._on_reset)
        c.sigStep.connect(self.map_view.set_step)
        c.sigError.connect(self._on_error)
        c.sigNotice.connect(self.show_message)
        c.sigStats.connect(self._on_stats)
        c.sigRunStateChanged.connect(self._on_state)
        c.sigScenarioEdited.connect(self._update_title)
        c.sigModifiedChanged.connect(lambda _modified: self._update_title())
        self.editor.sigMessage.connect(self.show_message)
        self.file_actions.sigMessage.connect(self.show_message)
        self.file_actions.sigPathChanged.connect(lambda _p: self._update_title())
        self.file_actions.jobs.sigBusyChanged.connect(self._on_file_job)
        self._closing_done = False

    # -- construction ----------------------------------------------------------------------
    def _build_status_bar(self) -> None:
        bar = self.statusBar()
        self._message_timer = QTimer(self)
        self._message_timer.setSingleShot(True)
        self._message_timer.timeout.connect(lambda: self.status_message.setText(""))
        # Rewritten four times a second while running: LiveLabels of a fixed width only
        # repaint (a QLabel whose text changed asked the status bar, and so the whole window,
        # for a new layout).
        self.status_time = LiveLabel("t = 0.0 s")
        self.status_rtf = LiveLabel("RTF -")
        self.status_rate = LiveLabel("- steps/s")
        self.status_outcome = LiveLabel("idle")
        self.status_message = ElidedLabel("")  # a long message is cut, never widens the window
        bar.addWidget(self.status_message, 1)
        for label in (self.status_time, self.status_rtf, self.status_rate, self.status_outcome):
            label.setFixedWidth(110)
            bar.addPermanentWidget(label)

    def _action(self, menu: Any, text: str, slot: Any, shortcut: Any = None) -> QAction:
        action = QAction(text, self)
        if shortcut is not None:
            action.setShortcut(QKeySequence(shortcut))
        action.triggered.connect(lambda _checked=False: slot())
        menu.addAction(action)
        return action

    def _build_menus_and_tools(self) -> None:
        fa = self.file_actions
        file_menu = self.menuBar().addMenu("&File")
        self._action(file_menu, "&New", fa.new_scenario, QKeySequence.StandardKey.New)
        # reading and writing files in the background (app/file_jobs.py): the GUI goes on
        self._action(file_menu, "&Open...", lambda: fa.open_scenario(background=True),
                     QKeySequence.StandardKey.Open)
        self._action(file_menu, "Open &example...", lambda: fa.open_example(background=True))
        self._action(file_menu, "&Save", lambda: fa.save(background=True),
                     QKeySequence.StandardKey.Save)
        self._action(file_menu, "Save &as...", lambda: fa.save_as(background=True),
                     QKeySequence.StandardKey.SaveAs)
        file_menu.addSeparator()
        self._action(file_menu, "Restore recovery copy",
                     lambda: fa.restore_recovery(background=True))
        self._action(file_menu, "Import ROS map...", lambda: fa.import_ros_map(background=True))
        self._action(file_menu, "Export run as CSV...", lambda: fa.export_csv(background=True))
        self._action(file_menu, "Export map as PNG...", fa.export_png)
        file_menu.addSeparator()
        self._action(file_menu, "&Quit", self.close, QKeySequence.StandardKey.Quit)

        edit_menu = self.menuBar().addMenu("&Edit")
        self.action_undo = self._action(edit_menu, "&Undo", self._guarded(self.editor.undo),
                                        QKeySequence.StandardKey.Undo)
        self.action_redo = self._action(edit_menu, "&Redo", self._guarded(self.editor.redo),
                                        QKeySequence.StandardKey.Redo)
        self.editor.undo_stack.canUndoChanged.connect(self.action_undo.setEnabled)
        self.editor.undo_stack.canRedoChanged.connect(self.action_redo.setEnabled)
        self.action_undo.setEnabled(False)
        self.action_redo.setEnabled(False)
        edit_menu.addSeparator()
        self._action(edit_menu, "Delete selection", self._guarded(self.editor.delete),
                     QKeySequence.StandardKey.Delete)
        self._action(edit_menu, "Rotate selection +15°",
                     self._guarded(lambda: self.editor.rotate(angle_deg=15.0)), "Ctrl+]")
        self._action(edit_menu, "Rotate selection -15°",
                     self._guarded(lambda: self.editor.rotate(angle_deg=-15.0)), "Ctrl+[")
        self._action(edit_menu, "Finish polygon", self._guarded(self.editor.finish_polygon),
                     "Return")

        tools = QToolBar("Edit tools", self)
        tools.setObjectName("EditToolbar")
        self.tool_group = QActionGroup(self)
        self.tool_actions: dict[str, QAction] = {}
        for tool, label in TOOL_LABELS:
            action = QAction(label, self)
            action.setCheckable(True)
            action.triggered.connect(lambda _c=False, t=tool: self.editor.set_tool(t))
            self.tool_group.addAction(action)
            tools.addAction(action)
            self.tool_actions[tool] = action
        self.tool_actions["select"].setChecked(True)
        for tool, action in self.tool_actions.items():
            action.setToolTip(f"{action.text()}: {TOOL_HINTS[tool]}")
            action.setStatusTip(TOOL_HINTS[tool])
        self.addToolBarBreak()
        self.addToolBar(tools)
        self.edit_toolbar = tools

        run_menu = self.menuBar().addMenu("&Run")
        for action in (self.run_toolbar.action_step, self.run_toolbar.action_run,
                       self.run_toolbar.action_pause, self.run_toolbar.action_toggle,
                       self.run_toolbar.action_reset, self.run_toolbar.action_stop):
            run_menu.addAction(action)
        self.view_menu = self.menuBar().addMenu("&View")
        self._action(self.view_menu, "Fit map", self.map_view.fit_bounds, "F")
        self.legend_action = self.view_menu.addAction("Map legend")
        self.legend_action.setCheckable(True)
        self.legend_action.setChecked(True)
        self.legend_action.toggled.connect(self.map_view.legend.setVisible)
        self.reference_action = self.view_menu.addAction("Reference map in robot mode")
        self.reference_action.setCheckable(True)
        self.reference_action.setToolTip("In robot mode, lay the edited scenario over the "
                                         "robot's own grid (it is not the robot's world)")
        self.reference_action.toggled.connect(self.map_view.set_reference_visible)
        self.view_menu.addSeparator()

    def _guarded(self, fn: Any) -> Any:
        """An edit action: refused while a file job reads or writes the scenario."""
        def run() -> None:
            jobs = self.file_actions.jobs
            if jobs.busy:
                self.show_message(f"edit: {jobs.title.lower()} is not finished yet")
                return
            try:
                fn()
            except EditError as exc:
                self.show_message(str(exc))
        return run

    def _on_file_job(self, busy: bool) -> None:
        """No edits on the map while a file job reads or writes the scenario (a save writes
        the scenario as it was when asked; an open replaces it)."""
        self.map_view.setEnabled(not busy)
        self.edit_toolbar.setEnabled(not busy and self.controller.state != "running")

    def _build_panels(self, classes: dict[str, type]) -> None:
        for name, title, area in PANEL_SPECS:
            cls = classes.get(name)
            if cls is None:
                continue
            try:
                panel = cls()
            except Exception as exc:  # report, and build the rest
                self.show_message(f"{name}: could not be created: {exc}")
                continue
            dock = self.add_panel_dock(name, title, panel, area)
            self.panels[name] = panel
            self.bindings[name] = binding = PanelBinding(name, panel, self.controller)
            dock.visibilityChanged.connect(binding.on_visibility)
        params = self.panels.get("ParametersPanel")
        if params is not None and hasattr(params, "sigParametersChanged"):
            params.sigParametersChanged.connect(self.controller.set_parameters)
        training = self.panels.get("TrainingPanel")
        if training is not None and hasattr(training, "sigWeightsReady"):
            training.sigWeightsReady.connect(self.controller.load_network)

    def add_panel_dock(self, name: str, title: str, widget: QWidget,
                       area: Qt.DockWidgetArea) -> QDockWidget:
        """The one place a dock is made: `widget` in a scroll area, listed in View; the
        default arrangement (app.dock_layout) then decides its tab group."""
        dock = make_dock(self, name, title, widget)
        self.addDockWidget(area, dock)
        self.view_menu.addAction(dock.toggleViewAction())
        self.docks[name] = dock
        return dock

    def _arrange_docks(self) -> None:
        keep_dock_tab_names_whole(self)
        arrange_default(self, self.docks)
        for dock in self.docks.values():
            give_height_when_shown(self, dock)
        self._default_layout = self.saveState()
        self.view_menu.addSeparator()
        self._action(self.view_menu, "Reset layout", self.reset_layout)
        if self.settings is not None:
            restore_layout(self.settings, self)

    def reset_layout(self) -> None:
        """View > Reset layout: the default dock arrangement for this screen."""
        self.restoreState(self._default_layout)
        self.show_message("layout reset")

    def _build_human_dock(self) -> None:
        """The selected human's parameters (app/human_panel.py), tabbed with the metrics."""
        from app.human_panel import HumanPanel

        self.human_panel = HumanPanel(self.editor)
        self.human_dock = self.add_panel_dock("HumanPanel", "Human", self.human_panel,
                                              Qt.DockWidgetArea.LeftDockWidgetArea)

    def _build_connection_dock(self) -> None:
        """The robot connection dock; Esc stays the window's Stop action (controller.stop())."""
        panel = ConnectionPanel(esc_shortcut=False)
        dock = self.add_panel_dock("ConnectionPanel", "Robot connection", panel,
                                   Qt.DockWidgetArea.LeftDockWidgetArea)
        self.connection_panel, self.connection_dock = panel, dock
        panel.sigModeChanged.connect(self._on_mode)
        panel.sigReplayLoaded.connect(lambda data: self.controller.show_records(data.records))
        panel.sigGoalChanged.connect(lambda x, y: self.map_view.goal_item.setData(pos=[(x, y)]))
        self.controller.sigNetworkChanged.connect(
            lambda _path: panel.set_network(self.controller.network))
        monitor = panel.monitor_box.monitor  # a monitored session shows like a driven one
        monitor.sigAttached.connect(lambda _a: self.controller.enter_robot_mode(monitor))
        monitor.sigDetached.connect(lambda _why: self.controller.leave_robot_mode()
                                    if self.controller.robot is monitor else None)

    def _on_mode(self, mode: str) -> None:
        """Robot mode: the controller shows the robot's steps and a map click sets its goal."""
        self.map_view.set_robot_mode(mode == MODE_ROBOT)
        if mode == MODE_ROBOT:
            self.controller.enter_robot_mode(self.connection_panel.bridge)
            self.map_view.view_box.handler = GoalClickHandler(self.connection_panel)
            self.show_message("robot mode: click the map to set the goal, Esc stops the robot")
        else:
            self.map_view.view_box.handler = self.editor
            self.controller.leave_robot_mode()
            self.show_message("simulation mode")

    # -- scenario ----------------------------------------------------------------------------
    def load_scenario(self, scenario: Any) -> None:
        """Show `scenario` (used at start-up; File > Open goes through FileActions)."""
        self.controller.load_scenario(scenario)
        self.editor.undo_stack.clear()

    def _on_reset(self, scenario: Any) -> None:
        fit = scenario is not self._shown_scenario
        if fit:
            # a view added since (a panel's) joins the frame; not on every reset: looking the
            # views up costs 0.4 ms, and at "max" a reset comes every few frames
            self.frame_painter.forget_views()
        self.map_view.set_scenario(scenario, fit=fit)
        self.map_view.clear_live()
        params = self.panels.get("ParametersPanel")
        if fit and params is not None and hasattr(params, "set_scenario"):
            params.set_scenario(scenario)
        if params is not None and hasattr(params, "set_method"):
            # the method chosen in the toolbar (a reset): its own parameters in the Method tab
            params.set_method(self.controller.method, scenario.method_params)
        if fit:
            localization = self.panels.get("LocalizationPanel")
            if localization is not None and hasattr(localization, "forget_ranges"):
                localization.forget_ranges()  # a reset of the same scenario keeps them
        self._shown_scenario = scenario
        if self.controller.robot is None:  # in robot mode the panel keeps the robot's goal
            self.connection_panel.set_scenario(scenario)
        self._update_title()

    def _update_title(self) -> None:
        mark = "*" if self.controller.modified else ""
        self.setWindowTitle(f"FusionNav - {self.file_actions.display_name}{mark}")

    # -- status ------------------------------------------------------------------------------
    def show_message(self, text: str, timeout_ms: int = MESSAGE_TIMEOUT_MS) -> None:
        """A status-bar message; it is cleared after `timeout_ms` so old news does not linger
        (0 = keep it until the next message)."""
        self.status_message.setText(text)
        self._message_timer.stop()
        if text and timeout_ms > 0:
            self._message_timer.start(int(timeout_ms))

    def _on_error(self, text: str) -> None:
        self.show_message(f"error: {text}", ERROR_TIMEOUT_MS)
        self.dialogs.error("FusionNav", text)

    def _on_stats(self, stats: dict[str, Any]) -> None:
        self.status_time.setText(f"t = {stats['sim_time_s']:.1f} s")
        rtf = stats["real_time_factor"]
        self.status_rtf.setText(f"RTF {rtf:.1f}x" if rtf > 0 else "RTF -")
        rate = stats["step_rate_hz"]
        self.status_rate.setText(f"{rate:.0f} steps/s" if rate > 0 else "- steps/s")
        outcome = stats["outcome"]
        self.status_outcome.setText(stats["state"] if outcome == "running" else outcome)

    def _on_state(self, state: str) -> None:
        last = self.controller.timeline.last
        outcome = last.outcome if last is not None else "running"
        self.status_outcome.setText(state if outcome == "running" else outcome)
        self.edit_toolbar.setEnabled(state != "running" and not self.file_actions.jobs.busy)
        if state != "running":  # no frame comes now to paint a repaint held for it
            self.frame_painter.release_soon()

    # -- closing -----------------------------------------------------------------------------
    def closeEvent(self, event: Any) -> None:  # noqa: N802 - Qt override
        self.controller.pause()
        self.file_actions.jobs.wait()  # a file being read or written: its outcome first
        if not self.file_actions.maybe_discard():
            event.ignore()
            return
        self.file_actions.discard_recovery()  # a clean close: nothing to recover
        if self.settings is not None:
            save_layout(self.settings, self)
        self.cleanup()
        event.accept()

    def cleanup(self) -> None:
        """Disconnect panels and stop timers (idempotent)."""
        if self._closing_done:
            return
        self._closing_done = True
        self.controller.shutdown()
        self.controller.paint_frame = deliver_frame  # the controller may outlive the window
        self.file_actions.jobs.shutdown()
        self.file_actions.stop_autosave()
        self._message_timer.stop()
        for binding in self.bindings.values():
            binding.cleanup()
        self.run_toolbar.cleanup()
        self.connection_panel.cleanup()
        self.human_panel.cleanup()
        self.timeline_widget.cleanup()
        disconnect_all(((self.controller.sigStep, self.map_view.set_step),
                        (self.controller.sigReset, self._on_reset)))
