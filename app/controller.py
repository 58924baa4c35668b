"""SessionController: owns the running session and re-emits each step as typed Qt signals.

The session is a `sim.engine.Simulation` (a robot-link session later, through the same
methods: `step()`, `.done`, `metrics()`). The controller advances it on a QTimer; at high
speeds it runs several steps per timer tick within a time budget so the GUI stays responsive,
keeps every step in a bounded `TimelineStore` and emits only the newest step per tick, so the
views redraw once per frame however fast the simulation runs.

Run states: "idle" (reset, nothing run yet: editing allowed), "running", "paused",
"finished" (the session reported done).
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from PySide6.QtCore import QObject, Qt, QTimer, Signal

from app.frame_painter import deliver_frame
from app.signals import disconnect_all
from app.timeline_store import TimelineStore

STATE_IDLE = "idle"
STATE_RUNNING = "running"
STATE_PAUSED = "paused"
STATE_FINISHED = "finished"

SPEEDS: tuple[float | None, ...] = (0.25, 0.5, 1.0, 2.0, 5.0, 10.0, None)  # None = max
TICK_INTERVAL_MS = 16  # ~60 ticks/s; each tick redraws the views once
TICK_BUDGET_S = 0.012  # time a tick may spend stepping at a set speed, so painting gets the rest
# At "max" the session steps as fast as it can between frames: a tick steps for what is left of
# one frame period after the last frame's drawing, then draws the frame at once (`paint_frame`),
# so views and panels keep >= 25 refreshes/s and the rest of the time goes to stepping
# (benchmarks/bench_gui.py measures both). The timer fires as soon as the event loop is idle
# (MAX_SPEED_TICK_INTERVAL_MS), so no frame waits for a timer: a tick is a whole frame.
MAX_SPEED_FRAME_S = 1.0 / 26.0
MAX_SPEED_TICK_INTERVAL_MS = 0
MIN_MAX_SPEED_BUDGET_S = 0.004  # even a slow frame leaves this much stepping per tick
# Stepping gets at least this much per second of drawing (a sixth of each frame), so on a slow
# or loaded machine the stepping rate does not collapse while the frame rate falls; up to
# MAX_SPEED_FRAME_S / (1 + this) of drawing a frame (32 ms) the frame period holds, and up to
# 33 ms a frame still comes every 40 ms (25/s). (0.6 here cost the frame rate: 28 ms of
# drawing got 17 ms of stepping, a frame every 45 ms, 22/s.)
MIN_STEPPING_SHARE_OF_DRAWING = 0.2
MAX_BACKLOG_STEPS = 50  # a slow machine drops sim-time backlog rather than spiralling
STATS_WINDOW_S = 1.0  # step rate / real-time factor measured over this window


class SessionInputs(NamedTuple):
    """What a session is built from besides its scenario."""

    factory: Any  # None: sim.engine.Simulation
    method: Any
    fusion: Any
    seed: int
    network: Any

    def same_as(self, other: SessionInputs) -> bool:
        """The same factory and network objects, and equal method, fusion and seed."""
        return (self.factory is other.factory and self.network is other.network
                and (self.method, self.fusion, self.seed)
                == (other.method, other.fusion, other.seed))


@dataclass(frozen=True)
class PreparedSession:
    """A session built in another thread for `scenario` from `inputs` (None if it failed)."""

    scenario: Any
    inputs: SessionInputs
    session: Any


class ControllerError(ValueError):
    """A bad request to the controller (bad value, missing scenario)."""


def record_end_time_s(record: Any) -> float:
    """The clock after a step's move (what the run metrics report as time), else its time."""
    end = getattr(record, "end_time_s", None)
    return float(end if end is not None else record.time_s)


def speed_label(speed: float | None) -> str:
    return "max" if speed is None else f"{speed:g}x"


class SessionController(QObject):
    """Owns the session; signals: sigStep(record), sigReset(scenario), sigRunStateChanged(str),
    sigMetrics(RunMetrics), sigError(str), sigScenarioEdited(), sigStats(dict)."""

    sigStep = Signal(object)
    sigReset = Signal(object)
    sigRunStateChanged = Signal(str)
    sigMetrics = Signal(object)
    sigError = Signal(str)
    sigScenarioEdited = Signal()
    sigStats = Signal(object)  # {"sim_time_s", "real_time_factor", "step_rate_hz", "outcome"}
    sigNetworkChanged = Signal(str)  # path of the weights now in use ("" = default)
    sigNotice = Signal(str)  # something the user should know, e.g. "…: the run was reset"
    sigModifiedChanged = Signal(bool)  # the scenario has (True) / has no (False) unsaved changes

    def __init__(self, parent: QObject | None = None, timeline: TimelineStore | None = None,
                 simulation_factory: Any = None, clock: Any = time.perf_counter) -> None:
        super().__init__(parent)
        self._clock = clock  # seconds; injectable so pacing is testable without sleeping
        self.timeline = timeline if timeline is not None else TimelineStore()
        self._factory = simulation_factory  # callable(scenario, method, fusion, seed, network, nav_params)
        self.scenario: Any = None
        self.session: Any = None
        self.network: Any = None
        self.network_path = ""
        self.method: str | None = None
        self.fusion: str | None = None
        self.seed = 0
        self.speed: float | None = 1.0
        self.state = STATE_IDLE
        # Unsaved changes: the editor's undo stack away from its clean (saved) index, or an
        # edit that is not on the stack (parameters, a restored recovery copy).
        self._stack_dirty = False
        self._edits_off_stack = False
        self.viewing_index: int | None = None  # None = live; else the step scrubbed to
        self.last_metrics: Any = None
        self._timer = QTimer(self)
        self._timer.setInterval(TICK_INTERVAL_MS)
        self._timer.setTimerType(Qt.TimerType.PreciseTimer)
        self._timer.timeout.connect(self._on_tick)
        self._last_tick_s: float | None = None
        self._owed_steps = 0.0
        self._rate_samples: deque[tuple[float, int, float]] = deque()  # (wall_s, steps, sim_s)
        self._last_stats_s = 0.0
        self._last_steps_end_s: float | None = None  # when its stepping loop ended
        self.stepping_time_s = 0.0  # wall time spent stepping in ticks (benchmarks/bench_gui.py)
        self._frame_overhead_s = 0.0  # smoothed drawing time between ticks (max speed)
        # Paints a frame at once at "max" (the window sets its FramePainter.paint: one pass).
        self.paint_frame: Any = deliver_frame
        self.robot: Any = None  # a RobotBridge while in robot mode (see enter_robot_mode)
        self.robot_sessions = 0  # robot sessions on the timeline since robot mode began
        self._robot_hello_seen = False
        self._offered_session: PreparedSession | None = None  # offer_session

    # -- unsaved changes ---------------------------------------------------------------------
    @property
    def modified(self) -> bool:
        """True when the scenario has changes that are not saved."""
        return self._stack_dirty or self._edits_off_stack

    @modified.setter
    def modified(self, value: bool) -> None:
        """True: an edit outside the undo stack. False: everything is saved (clean)."""
        before = self.modified
        self._edits_off_stack = bool(value)
        if not value:
            self._stack_dirty = False
        if self.modified != before:
            self.sigModifiedChanged.emit(self.modified)

    def set_undo_stack_clean(self, clean: bool) -> None:
        """The editor's QUndoStack.cleanChanged: at the saved index or away from it."""
        before = self.modified
        self._stack_dirty = not clean
        if self.modified != before:
            self.sigModifiedChanged.emit(self.modified)

    # -- session lifecycle -----------------------------------------------------------------
    def load_scenario(self, scenario: Any) -> None:
        """Make `scenario` the session's scenario (method/fusion from it) and reset."""
        if scenario is None:
            raise ControllerError("scenario: must not be None")
        self.pause_timer()
        self.scenario = scenario
        self.method = getattr(scenario, "method", None)
        self.fusion = getattr(scenario, "fusion", None)
        self.modified = False
        self.reset()

    def _session_inputs(self) -> SessionInputs:
        return SessionInputs(self._factory, self.method, self.fusion, self.seed, self.network)

    @staticmethod
    def _build_session(scenario: Any, inputs: SessionInputs) -> Any:
        """Any thread: the session of `scenario` (its world, robot and navigator built)."""
        factory = inputs.factory
        if factory is None:
            from sim.engine import Simulation as factory  # noqa: N813 - a factory callable
        # nav_params=None: the simulation takes scenario.nav_params() (scenario.nav with the
        # scenario's GPS receivers filled in), so an edited receiver reaches the navigator.
        return factory(scenario, method=inputs.method, fusion=inputs.fusion, seed=inputs.seed,
                       network=inputs.network, nav_params=None)

    def session_builder(self) -> Any:
        """In the GUI thread: a function for another thread (File > Open's) that builds the
        session `load_scenario(scenario)` would build now, as a PreparedSession to pass to
        `offer_session`: a 100,000-obstacle world takes ~0.5 s to build, and the GUI need not
        wait for it. A build that fails gives none: the load builds it and reports why."""
        factory, seed, network = self._factory, self.seed, self.network  # read now

        def build(scenario: Any) -> PreparedSession:
            # load_scenario takes the method and fusion from the scenario
            inputs = SessionInputs(factory, getattr(scenario, "method", None),
                                   getattr(scenario, "fusion", None), seed, network)
            try:
                session = self._build_session(scenario, inputs)
            except Exception:  # noqa: BLE001 - load_scenario builds it again and says why
                session = None
            return PreparedSession(scenario, inputs, session)

        return build

    def offer_session(self, prepared: PreparedSession) -> None:
        """The next session built for `prepared.scenario` from the same inputs is this one."""
        self._offered_session = prepared

    def _make_session(self) -> Any:
        inputs = self._session_inputs()
        offered, self._offered_session = self._offered_session, None
        if (offered is not None and offered.session is not None
                and offered.scenario is self.scenario and offered.inputs.same_as(inputs)):
            return offered.session
        return self._build_session(self.scenario, inputs)

    def reset(self, seed: int | None = None, reason: str = "") -> bool:
        """Rebuild the session from the scenario; clears the timeline. False (and sigError) on
        error. With a `reason` ("method vfh"), a run that had steps is announced as reset
        through sigNotice, so no action clears a run silently."""
        self.pause_timer()
        cleared = len(self.timeline)
        if seed is not None:
            self.set_seed(seed)
        if self.scenario is None:
            self.sigError.emit("reset: no scenario loaded")
            return False
        try:
            session = self._make_session()
        except Exception as exc:  # the session validates the scenario: show why, keep running
            self.sigError.emit(f"reset: {exc}")
            return False
        self.session = session
        self.timeline.clear()
        self.viewing_index = None
        self.last_metrics = None
        self._rate_samples.clear()
        self.sigReset.emit(self.scenario)
        self._set_state(STATE_IDLE)
        self._emit_stats(force=True)
        if reason and cleared:
            self.sigNotice.emit(f"{reason}: the run was reset ({cleared} steps cleared)")
        return True

    # -- settings --------------------------------------------------------------------------
    def set_speed(self, speed: float | None) -> None:
        """Speed factor (sim seconds per real second); None = as fast as possible."""
        if speed is not None and (not isinstance(speed, (int, float)) or not math.isfinite(speed)
                                  or speed <= 0):
            raise ControllerError(f"speed: must be a positive number or None (max), got {speed!r}")
        self.speed = None if speed is None else float(speed)
        self._owed_steps = 0.0
        self._timer.setInterval(self._tick_interval_ms())

    def _tick_interval_ms(self) -> int:
        """At "max" a tick is a whole frame (its stepping budget paces it): the next one
        comes as soon as the event loop has handled what is pending; at a set speed, ~60/s."""
        return MAX_SPEED_TICK_INTERVAL_MS if self.speed is None else TICK_INTERVAL_MS

    def set_seed(self, seed: int) -> None:
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ControllerError(f"seed: must be an integer >= 0, got {seed!r}")
        self.seed = seed

    def set_method(self, method: str) -> None:
        """Choose the navigation method (nav.methods.available_methods()); resets the run."""
        self.method = method
        if self.scenario is not None:
            self.scenario.method = method
        self.reset(reason=f"method {method}")

    def set_fusion(self, fusion: str) -> None:
        """Choose the localisation fusion mode ("odometry", "reset", "ekf"); resets the run."""
        self.fusion = fusion
        if self.scenario is not None:
            self.scenario.fusion = fusion
        self.reset(reason=f"fusion {fusion}")

    def set_parameters(self, nav_params: Any, sim_params: Any,
                       method_params: dict[str, Any] | None = None) -> bool:
        """New navigator/simulator parameter sets and, if given, the methods' own sets
        ({method name: set}, scenario.method_params), saved with the scenario; resets the run."""
        if self.scenario is None:
            self.sigError.emit("parameters: no scenario loaded")
            return False
        from sim.scenario import validate_method_params

        try:
            nav_params.validate()
            sim_params.validate()
            if method_params is not None:
                validate_method_params(method_params)  # ScenarioError: a ValueError
        except ValueError as exc:
            self.sigError.emit(f"parameters: {exc}")
            return False
        old = (self.scenario.nav, self.scenario.sim, self.scenario.method_params)
        self.scenario.nav, self.scenario.sim = nav_params, sim_params
        if method_params is not None:
            self.scenario.method_params = dict(method_params)
        if not self.reset(reason="parameters changed"):
            self.scenario.nav, self.scenario.sim, self.scenario.method_params = old
            self.reset()
            return False
        self.modified = True
        self.sigScenarioEdited.emit()
        return True

    def load_network(self, path: str) -> bool:
        """Use the weights in `path` (.npz) from now on (TrainingPanel.sigWeightsReady)."""
        try:
            from nav.neural import SteeringNetwork

            network = SteeringNetwork.load(path)
        except Exception as exc:  # bad file: say why, keep the old network
            self.sigError.emit(f"weights: {exc}")
            return False
        self.network = network
        self.network_path = str(path)
        self.sigNetworkChanged.emit(self.network_path)
        self.reset(reason=f"network weights {Path(path).name} in use")
        return True

    # -- editing ---------------------------------------------------------------------------
    @property
    def can_edit(self) -> bool:
        """Edits are allowed unless the run is running; an edit resets the run."""
        return self.scenario is not None and self.state != STATE_RUNNING

    def notify_scenario_edited(self, on_undo_stack: bool = False) -> None:
        """`self.scenario` was changed in place: reset the run and tell the views. An edit made
        by an undo-stack command (`on_undo_stack`) leaves the unsaved state to the stack."""
        if not on_undo_stack:
            self.modified = True
        self.reset(reason="map edited")
        self.sigScenarioEdited.emit()

    def mark_saved(self) -> None:
        self.modified = False

    # -- run control -----------------------------------------------------------------------
    def step(self) -> Any | None:
        """Advance exactly one step (pauses a running session first). Returns the record."""
        if self.robot is not None:  # the robot's clock sets the pace; nothing to step
            return None
        if self.state == STATE_RUNNING:
            self.pause()
        if not self._ready():
            return None
        self.viewing_index = None
        record = self._advance_one()
        if record is None:
            return None
        self.sigStep.emit(record)
        if self.state != STATE_FINISHED:
            self._set_state(STATE_PAUSED)
            self._emit_metrics()
        self._emit_stats(force=True)
        return record

    def run(self) -> None:
        if self.robot is not None:  # robot mode: drive the real robot
            self.robot.go()
            return
        if not self._ready():
            return
        if self.state == STATE_RUNNING:
            return
        self.viewing_index = None
        self._last_tick_s = None
        self._last_steps_end_s = None
        # _frame_overhead_s (the drawing a frame takes) is kept from the last run: it is the
        # window's cost, not the run's, and a run at "max" may last only a few frames
        self._owed_steps = 0.0
        self._set_state(STATE_RUNNING)
        self._timer.start(self._tick_interval_ms())

    def pause(self) -> None:
        if self.robot is not None:
            self.robot.pause()
            return
        if self.state != STATE_RUNNING:
            return
        self.pause_timer()
        self._set_state(STATE_PAUSED)
        self._emit_metrics()
        # the status bar's time and outcome: the step shown now, not the last rate-limited
        # figures (at "max" a quarter of a second of them is 50 s of sim time)
        self._emit_stats(force=True)

    def toggle_run(self) -> None:
        if self.state == STATE_RUNNING:
            self.pause()
        else:
            self.run()

    def stop(self) -> None:
        """Esc: pause and halt. With a robot session this sends the emergency stop."""
        if self.robot is not None:
            self.robot.emergency_stop()
            return
        halt = getattr(self.session, "emergency_stop", None)
        if callable(halt):
            try:
                halt()
            except Exception as exc:  # report, but the pause below must still happen
                self.sigError.emit(f"stop: {exc}")
        self.pause()

    def pause_timer(self) -> None:
        self._timer.stop()

    @property
    def running(self) -> bool:
        return self.state == STATE_RUNNING

    def scrub(self, index: int) -> Any | None:
        """Show step `index` (nearest earlier kept step): emits sigStep with that record."""
        if self.state == STATE_RUNNING and self.robot is None:  # a live robot keeps driving
            self.pause()
        try:
            record = self.timeline.record_at(index)
        except IndexError as exc:
            self.sigError.emit(f"timeline: {exc}")
            return None
        last = self.timeline.last_index
        self.viewing_index = None if record.index == last else int(record.index)
        self.sigStep.emit(record)
        return record

    def go_live(self) -> None:
        last = self.timeline.last
        if last is not None:
            self.viewing_index = None
            self.sigStep.emit(last)

    # -- internals -------------------------------------------------------------------------
    def _ready(self) -> bool:
        if self.session is None:
            self.sigError.emit("run: no scenario loaded")
            return False
        if self.state == STATE_FINISHED or self.session.done:
            self._set_state(STATE_FINISHED)
            return False
        return True

    def _advance_one(self, sample_rate: bool = True) -> Any | None:
        """One step of the session, kept on the timeline. `sample_rate` False: the caller
        adds the step to the rate samples itself (a tick adds its steps as one sample)."""
        try:
            record = self.session.step()
        except Exception as exc:  # a failing step must not take the GUI down
            self.pause_timer()
            self._set_state(STATE_PAUSED)
            self.sigError.emit(f"step: {exc}")
            return None
        self.timeline.append(record)
        if sample_rate:
            self._rate_samples.append((self._clock(), 1, self._dt_s()))
        if record.done or self.session.done:
            self.pause_timer()
            self._set_state(STATE_FINISHED)
            self._emit_metrics()
        return record

    def _dt_s(self) -> float:
        try:
            return float(self.scenario.sim.control_dt_s)
        except AttributeError:
            return 0.1

    def _on_tick(self) -> None:
        if self.state != STATE_RUNNING:
            self._timer.stop()
            return
        now = self._clock()
        deadline = now + TICK_BUDGET_S
        if self.speed is None:
            due = math.inf
            deadline = now + self._max_speed_budget_s(now)
        else:
            elapsed = 0.0 if self._last_tick_s is None else now - self._last_tick_s
            if self._last_tick_s is None:
                self._owed_steps = 1.0  # start moving at once
            self._owed_steps = min(self._owed_steps + elapsed * self.speed / self._dt_s(),
                                   MAX_BACKLOG_STEPS)
            due = math.floor(self._owed_steps)
        self._last_tick_s = now
        newest = None
        done = 0
        while done < due and self.state == STATE_RUNNING:
            record = self._advance_one(sample_rate=False)
            if record is None:
                break
            newest = record
            done += 1
            if self._clock() >= deadline:
                break
        if self.speed is not None:
            self._owed_steps = max(0.0, self._owed_steps - done)
        self._last_steps_end_s = self._clock()
        if done:  # the tick's steps as one rate sample (50 a frame at "max": one append)
            self._rate_samples.append((self._last_steps_end_s, done, done * self._dt_s()))
        self.stepping_time_s += self._last_steps_end_s - now
        if newest is not None:
            self.sigStep.emit(newest)
        self._emit_stats(force=self.state != STATE_RUNNING)  # the final time, not a stale one
        if self.speed is None and newest is not None:
            # Paint what this frame changed before the next tick: a tick that overran its
            # period would otherwise be followed by the next before the event loop painted.
            self.paint_frame()
            if self.state != STATE_RUNNING:
                # The run ended in this tick: no next tick measures this frame's drawing. A
                # run at "max" that always ends in its first tick would otherwise never
                # measure it, and its ticks would step for the whole frame period, the
                # drawing on top (46 ms a frame, 22/s, on a machine where a run fills it).
                self._smooth_frame_overhead(self._clock() - self._last_steps_end_s)

    def _max_speed_budget_s(self, now: float) -> float:
        """Stepping time for this tick at "max": one frame period less the drawing the last
        frame took (the time since the previous tick's steps ended, smoothed), so the frame
        rate holds 1 / MAX_SPEED_FRAME_S while stepping gets the rest of each frame."""
        if self._last_steps_end_s is not None:
            self._smooth_frame_overhead(now - self._last_steps_end_s)
        drawing = self._frame_overhead_s
        return max(MIN_MAX_SPEED_BUDGET_S, MAX_SPEED_FRAME_S - drawing,
                   MIN_STEPPING_SHARE_OF_DRAWING * drawing)

    def _smooth_frame_overhead(self, overhead_s: float) -> None:
        self._frame_overhead_s = 0.7 * self._frame_overhead_s + 0.3 * max(0.0, overhead_s)

    def _emit_metrics(self) -> None:
        try:
            metrics = self.session.metrics()
        except Exception as exc:
            self.sigError.emit(f"metrics: {exc}")
            return
        self.last_metrics = metrics
        self.sigMetrics.emit(metrics)

    def stats(self) -> dict[str, Any]:
        """Sim time [s], real-time factor, step rate [Hz] over the last second, outcome."""
        now = self._clock()
        while self._rate_samples and now - self._rate_samples[0][0] > STATS_WINDOW_S:
            self._rate_samples.popleft()
        last = self.timeline.last
        n = len(self._rate_samples)
        if n >= 2:
            # The steps after the first sample (a step, or a tick's steps), over the time
            # since it.
            span = max(now - self._rate_samples[0][0], 1e-6)
            later = list(self._rate_samples)[1:]
            rate = sum(s[1] for s in later) / span
            rtf = sum(s[2] for s in later) / span
        else:
            rate = 0.0
            rtf = 0.0
        if self.state != STATE_RUNNING:
            rate, rtf = 0.0, 0.0
        return {
            "sim_time_s": record_end_time_s(last) if last is not None else 0.0,
            "real_time_factor": rtf,
            "step_rate_hz": rate,
            "outcome": last.outcome if last is not None else "running",
            "state": self.state,
        }

    def _emit_stats(self, force: bool = False) -> None:
        now = self._clock()
        if force or now - self._last_stats_s >= 0.25:
            self._last_stats_s = now
            self.sigStats.emit(self.stats())

    def _set_state(self, state: str) -> None:
        if state != self.state:
            self.state = state
            self.sigRunStateChanged.emit(state)

    # -- robot mode --------------------------------------------------------------------------
    def enter_robot_mode(self, bridge: Any) -> None:
        """Show a robot session: the bridge's StepRecords feed the timeline and sigStep, and
        run / pause / stop drive the robot (RobotBridge.go / pause / emergency_stop)."""
        if self.robot is bridge:
            return
        self.leave_robot_mode(reset=False)
        self.pause_timer()
        self.robot = bridge
        self.robot_sessions = 1
        self._robot_hello_seen = False
        bridge.sigStep.connect(self.add_robot_record)
        bridge.sigLinkState.connect(self._on_robot_state)
        hello = getattr(bridge, "sigHello", None)
        if hello is not None:
            hello.connect(self._on_robot_hello)
        self._clear_for_records()
        self._set_state(STATE_PAUSED)

    def leave_robot_mode(self, reset: bool = True) -> None:
        """Back to the simulation (rebuilt from the scenario when `reset`)."""
        bridge, self.robot = self.robot, None
        if bridge is None:
            return
        disconnect_all(((bridge.sigStep, self.add_robot_record),
                        (bridge.sigLinkState, self._on_robot_state)))
        hello = getattr(bridge, "sigHello", None)
        if hello is not None:
            disconnect_all(((hello, self._on_robot_hello),))
        if reset:
            self.reset()

    def add_robot_record(self, record: Any) -> None:
        """One StepRecord from the robot (true_pose None): kept and shown like a sim step."""
        last = self.timeline.last
        if last is not None and record.index <= last.index:
            self.new_robot_session(f"the robot's step count restarted ({last.index} -> "
                                   f"{record.index})")
        elif last is not None and record.time_s < last.time_s:
            self.new_robot_session(f"the robot's clock went back ({last.time_s:.1f} s -> "
                                   f"{record.time_s:.1f} s)")
        self.timeline.append(record)
        self._rate_samples.append((self._clock(), 1, self._dt_s()))
        if self.viewing_index is None:
            self.sigStep.emit(record)
        self._emit_stats()

    def new_robot_session(self, why: str) -> None:
        """The robot restarted: the timeline starts a new session (the old steps would mix two
        runs of the robot, with time going back)."""
        self.robot_sessions += 1
        self._clear_for_records()
        self.sigNotice.emit(f"{why}: robot session {self.robot_sessions} starts on the timeline")

    def _on_robot_hello(self, _hello: Any) -> None:
        """A second HELLO on one connection means the robot restarted."""
        if self._robot_hello_seen and len(self.timeline):
            self.new_robot_session("the robot said HELLO again (it restarted)")
        self._robot_hello_seen = True

    def show_records(self, records: Any) -> None:
        """Fill the timeline with recorded StepRecords (a replay) and show the last one."""
        self.pause_timer()
        self._clear_for_records()
        for record in records:
            self.timeline.append(record)
        if self.state != STATE_PAUSED:
            self._set_state(STATE_PAUSED)
        last = self.timeline.last
        if last is not None:
            self.sigStep.emit(last)
        self._emit_stats(force=True)

    def _clear_for_records(self) -> None:
        self.timeline.clear()
        self.viewing_index = None
        self._rate_samples.clear()
        if self.scenario is not None:
            self.sigReset.emit(self.scenario)  # views and panels forget the previous run

    def _on_robot_state(self, state: str, _reason: str) -> None:
        if state == "running":
            self._set_state(STATE_RUNNING)
        elif state in ("paused", "estop", "lost", "disconnected", "error"):
            self._set_state(STATE_PAUSED)

    def shutdown(self) -> None:
        """Stop the timer and close a robot session (call before the window goes away)."""
        self._timer.stop()
        close = getattr(self.session, "close", None)
        if callable(close):
            close()
