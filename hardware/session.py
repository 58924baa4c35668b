"""A robot session: the navigator driven by a serial link, one step per received SENSOR_FRAME.

Thread model (for the app's connection panel): every callback runs on the link's reader
thread; the app marshals them to the GUI thread with queued signals. The public methods
(start, pause, resume, emergency_stop, set_goal, close, stats) are safe to call from any thread
and never block for more than one locked port write.

    on_step(record: sim.engine.StepRecord)   one per navigated frame (true_pose is None)
    on_state(state: str, reason: str)        link states ("open", "connected", "lost", ...)
                                             and session states ("running", "paused", "estop",
                                             "closed") in one stream
    on_status(status: protocol.Status)       the robot's STATUS reports
    on_hello(hello: protocol.Hello)          the robot's description (after it was adopted)

The robot's geometry: a HELLO describes the robot (radius, wheels, encoders, sensor angles and
ranges). Given a `navigator_factory`, the session adopts it: when the description differs from
the navigator's `params.robot`, the navigator is rebuilt with it and restarted at the last pose
estimate (the recorder logs a "robot" event, so a replay rebuilds it too). Without a factory, or
for a description the parameters reject, the navigator keeps its configured geometry and the
reason is logged and reported as `robot_geometry_note`.

Safety: STOP is sent on pause, emergency stop, close and link loss; while paused, a HEARTBEAT
answers the robot's frames (at most every `heartbeat_interval_s` [s, wall clock]) so its
watchdog stays quiet
(default: every frame; 7 bytes against the 12 of a command, and it keeps working when the
robot clock runs faster than the wall clock in the emulator). A lost link pauses the session;
`resume()` continues once frames arrive again.
"""

from __future__ import annotations

import logging
import statistics
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from hardware.link import STATE_LOST, STATE_OPEN, SerialLink
from hardware.protocol import (
    PROTOCOL_VERSION,
    Heartbeat,
    Hello,
    Message,
    ProtocolError,
    SensorFrameMessage,
    Status,
    Stop,
    hello_from_robot_params,
    hello_to_robot_params,
    message_to_sensor_frame,
    motion_command_to_message,
    paper_suite_problem,
)
from nav.types import MotionCommand, Pose2D
from sim.engine import StepRecord

log = logging.getLogger(__name__)

SESSION_IDLE = "idle"
SESSION_RUNNING = "running"
SESSION_PAUSED = "paused"
SESSION_ESTOP = "estop"
SESSION_CLOSED = "closed"


@dataclass(frozen=True)
class SessionStats:
    frames_received: int
    frames_navigated: int
    commands_sent: int
    command_write_failures: int
    stops_sent: int
    heartbeats_sent: int
    step_errors: int
    latency_median_ms: float | None  # frame bytes read -> command written, last 1000 frames
    latency_max_ms: float | None
    last_status: Status | None


class RobotSession:
    """Runs `navigator.step` on each SENSOR_FRAME from `link` and writes the command back.

    link: a SerialLink (not yet started, or started: the session takes over its callbacks).
    navigator: anything with reset(pose, goal_xy) and step(SensorFrame) -> (cmd, telemetry).
    recorder: optional hardware.recording.SessionRecorder (frames + commands to JSON lines).
    navigator_factory: optional callable(NavParams) -> navigator, used to adopt the geometry a
        HELLO describes (the navigator must then expose `params`, as nav.navigator.Navigator).
    """

    def __init__(self, link: SerialLink, navigator, goal_xy: tuple[float, float], *,
                 start_pose: Pose2D | None = None,
                 on_step: Callable[[StepRecord], None] | None = None,
                 on_state: Callable[[str, str], None] | None = None,
                 on_status: Callable[[Status], None] | None = None,
                 on_hello: Callable[[Hello], None] | None = None,
                 recorder=None, heartbeat_interval_s: float = 0.0,
                 navigator_factory: Callable[..., object] | None = None) -> None:
        params = getattr(navigator, "params", None)
        problem = paper_suite_problem(params.robot) if params is not None else ""
        if problem:
            raise ValueError(f"nav.robot.{problem}")
        self.link = link
        self.navigator = navigator
        self.navigator_factory = navigator_factory
        self.robot_geometry_note = ""  # why the last HELLO's geometry was not adopted ("" if it was)
        self.goal_xy = _check_goal(goal_xy)
        self.start_pose = start_pose if start_pose is not None else Pose2D(0.0, 0.0, 0.0)
        self.on_step = on_step
        self.on_state = on_state
        self.on_status = on_status
        self.on_hello = on_hello
        self.recorder = recorder
        self.heartbeat_interval_s = float(heartbeat_interval_s)
        self.robot_description: Hello | None = None
        self._state = SESSION_IDLE
        self._lock = threading.Lock()
        self._pending_goal: tuple[float, float] | None = None
        self._index = 0
        self._last_heartbeat_s = 0.0
        self._last_pose: Pose2D = self.start_pose
        self._latencies_s: deque[float] = deque(maxlen=1000)
        self._counts = dict(frames_received=0, frames_navigated=0, commands_sent=0,
                            command_write_failures=0, stops_sent=0, heartbeats_sent=0,
                            step_errors=0)
        self._last_status: Status | None = None
        self._stop_owed = False  # a STOP failed to go out: send it when the port is open again
        link.on_message = self._on_message
        link.on_state = self._on_link_state

    # ---------------------------------------------------------------- public API

    @property
    def state(self) -> str:
        return self._state

    def start(self, pose: Pose2D | None = None) -> None:
        """Reset the navigator at `pose` (default start_pose) and navigate every frame."""
        with self._lock:
            if pose is not None:
                self.start_pose = pose
            self.navigator.reset(self.start_pose, self.goal_xy)
            self._last_pose = self.start_pose
            self._index = 0
            self._pending_goal = None
            if self.recorder is not None:
                self.recorder.write_reset(self.start_pose, self.goal_xy)
        self._set_state(SESSION_RUNNING, "started")
        if self.link._thread is None:
            self.link.start()

    def pause(self) -> None:
        """Stop navigating and stop the robot; heartbeats keep its watchdog fed."""
        self._set_state(SESSION_PAUSED, "paused by the application")
        self._send_stop()

    def resume(self) -> None:
        if self._state in (SESSION_PAUSED, SESSION_ESTOP):
            self._set_state(SESSION_RUNNING, "resumed")

    def emergency_stop(self) -> None:
        """STOP now, from any thread; the session stays stopped until resume()."""
        self._send_stop()
        self._set_state(SESSION_ESTOP, "emergency stop")

    def set_goal(self, x_m: float, y_m: float) -> None:
        """New goal, applied before the next frame is navigated (on the reader thread)."""
        goal = _check_goal((x_m, y_m))
        with self._lock:
            self._pending_goal = goal

    def close(self) -> None:
        """STOP the robot, close the link (joins its reader thread)."""
        if self._state != SESSION_CLOSED:
            self._send_stop()
        self._set_state(SESSION_CLOSED, "closed")
        self.link.close()
        if self.recorder is not None:
            self.recorder.close()

    def stats(self) -> SessionStats:
        with self._lock:
            lat = list(self._latencies_s)
            counts = dict(self._counts)
        return SessionStats(
            **counts,
            latency_median_ms=statistics.median(lat) * 1000.0 if lat else None,
            latency_max_ms=max(lat) * 1000.0 if lat else None,
            last_status=self._last_status)

    # ---------------------------------------------------------------- reader thread

    def _on_message(self, message: Message) -> None:
        if isinstance(message, SensorFrameMessage):
            self._on_frame(message)
        elif isinstance(message, Status):
            self._last_status = message
            self._emit(self.on_status, message)
        elif isinstance(message, Hello):
            self.robot_description = message
            self._adopt_robot_description(message)
            self._emit(self.on_hello, message)

    def _adopt_robot_description(self, hello: Hello) -> None:
        """Rebuild the navigator for the geometry the robot reports (see the module docstring)."""
        if hello.protocol_version != PROTOCOL_VERSION or not hello.has_limits:
            # Never guess at another version's meaning: keep the configuration, say why.
            self.robot_geometry_note = (
                f"robot speaks protocol version {hello.protocol_version}, this PC version "
                f"{PROTOCOL_VERSION}: its HELLO is ignored and the configured robot kept")
            log.warning("%s", self.robot_geometry_note)
            return
        params = getattr(self.navigator, "params", None)
        if params is None:
            self.robot_geometry_note = "the navigator has no params: its geometry is kept"
            return
        # Same description to the wire's resolution (mm, 0.01 deg): keep the configured values
        # rather than their rounded copies, and do not restart the navigator.
        if hello == hello_from_robot_params(params.robot,
                                            params.localization.gps_counter_clock_hz):
            self.robot_geometry_note = ""
            return
        if self.navigator_factory is None:
            self.robot_geometry_note = "no navigator factory: the configured geometry is kept"
            return
        try:
            robot = hello_to_robot_params(hello, base=params.robot)
        except ProtocolError as exc:
            self.robot_geometry_note = f"HELLO geometry rejected ({exc}); configured one kept"
            log.warning("%s", self.robot_geometry_note)
            return
        localization = replace(params.localization,
                               gps_counter_clock_hz=float(hello.gps_counter_clock_hz))
        try:
            navigator = self.navigator_factory(replace(params, robot=robot,
                                                       localization=localization))
        except (ValueError, TypeError) as exc:  # parameters the navigator refuses
            self.robot_geometry_note = f"HELLO geometry rejected ({exc}); configured one kept"
            log.warning("%s", self.robot_geometry_note)
            return
        with self._lock:
            pose, goal = self._last_pose, self.goal_xy
            navigator.reset(pose, goal)
            self.navigator = navigator
            if self.recorder is not None:
                self.recorder.write_robot(robot, self._index, pose,
                                          localization.gps_counter_clock_hz)
        self.robot_geometry_note = ""

    def _on_frame(self, message: SensorFrameMessage) -> None:
        rx_s = self.link.last_rx_perf_s
        self._bump("frames_received")
        if self._stop_owed:
            self._send_stop()
        if self._state != SESSION_RUNNING:
            now = time.perf_counter()
            if now - self._last_heartbeat_s >= self.heartbeat_interval_s:
                self._last_heartbeat_s = now
                if self.link.write(Heartbeat()):
                    self._bump("heartbeats_sent")
            return
        frame = message_to_sensor_frame(message)
        with self._lock:
            goal, self._pending_goal = self._pending_goal, None
        if goal is not None:
            self._apply_goal(goal)
        try:
            command, telemetry = self.navigator.step(frame)
        except Exception:  # a navigator bug must stop the robot, not the reader thread
            log.exception("navigator.step failed")
            self._bump("step_errors")
            self._send_stop()
            return
        ok = self.link.write(motion_command_to_message(command))
        written_s = time.perf_counter()
        with self._lock:
            self._counts["frames_navigated"] += 1
            self._counts["commands_sent" if ok else "command_write_failures"] += 1
            self._latencies_s.append(written_s - rx_s)
            index = self._index
            self._index += 1
        if self.recorder is not None:
            self.recorder.write_frame(index, frame, command)
        if telemetry is not None:
            self._last_pose = telemetry.pose
        goal_reached = bool(getattr(telemetry, "goal_reached", False))
        record = StepRecord(index=index, time_s=frame.time_s, true_pose=None, frame=frame,
                            command=command, telemetry=telemetry,
                            human_positions=np.zeros((0, 2)), collided=False, collisions=0,
                            outcome="success" if goal_reached else "running", done=goal_reached)
        self._emit(self.on_step, record)

    def _apply_goal(self, goal: tuple[float, float]) -> None:
        self.goal_xy = goal
        setter = getattr(self.navigator, "set_goal", None)
        if callable(setter):
            setter(goal)
        else:  # contract fallback: restart from the current estimate toward the new goal
            self.navigator.reset(self._last_pose, goal)
        if self.recorder is not None:
            self.recorder.write_goal(goal, self._index, reset_pose=None if callable(setter)
                                     else self._last_pose)

    def _on_link_state(self, state: str, reason: str) -> None:
        self._emit(self.on_state, state, reason)
        if state == STATE_OPEN and self._stop_owed and self._state != SESSION_CLOSED:
            self._send_stop()
        if state == STATE_LOST:
            self._send_stop()
            if self._state == SESSION_RUNNING:
                self._set_state(SESSION_PAUSED, f"link lost: {reason}")

    # ---------------------------------------------------------------- helpers

    def _send_stop(self) -> None:
        sent = self.link.write(Stop())
        if sent:
            self._bump("stops_sent")
        # Also send a zero command: a robot that missed STOP still halts on the next one.
        sent = self.link.write(motion_command_to_message(MotionCommand.halt())) and sent
        # A STOP that could not be written (the port is down) is owed: it goes out as soon as
        # the port is open again, before anything else (docs/protocol.md, "Link loss").
        self._stop_owed = not sent

    def _set_state(self, state: str, reason: str) -> None:
        with self._lock:
            if self._state == state or self._state == SESSION_CLOSED:
                return
            self._state = state
        self._emit(self.on_state, state, reason)

    def _bump(self, name: str) -> None:
        with self._lock:
            self._counts[name] += 1

    def _emit(self, callback, *args) -> None:
        if callback is None:
            return
        try:
            callback(*args)
        except Exception:
            log.exception("session callback failed")


def _check_goal(goal) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in goal)
    except (TypeError, ValueError):
        raise ValueError(f"goal: must be two numbers (x_m, y_m), got {goal!r}") from None
    if not (np.isfinite(x) and np.isfinite(y)):
        raise ValueError(f"goal: must be finite, got {goal!r}")
    return (x, y)
