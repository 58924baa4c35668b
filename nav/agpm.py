"""Adaptive Goal Perturbation Method: trap recovery with virtual goals (paper 3.4).

One deterministic state machine, `Agpm`, with three modes (nav.types.AGPM_GOAL / AGPM_AVOID /
AGPM_ESCAPE) and the Check-Trap-Situation test running alongside. Reading of the paper's text
(DESIGN.md section 2), every threshold an `AgpmParams` field:

Avoid-Trap-Mode ("a wall appears ... and the gap between current direction and target direction
    is less than 90 deg: set a virtual goal towards the nearest direction"): in goal mode, when the
    caller reports a wall ahead and |theta_goal - heading| < enter_heading_gap_deg, a virtual goal
    is placed virtual_goal_distance_m from the robot along `free_direction_rad` (the nearest free
    direction, world frame, chosen by the caller from the polar histogram), and the current
    position is saved as the trap point unless one is already saved. The mode is left ("gap more
    than 90 deg: gets out of Avoid-Trap-Mode") when |theta_goal - heading| exceeds the same gap,
    or when the virtual goal is reached (virtual_goal_reached_m); the real goal then returns.
Check-Trap-Situation ("from this time, robot adds the direction error; more than 150 deg and
    the distance to the trap less than epsilon = trap"): from the moment a trap point is saved,
    every step adds wrap(e_t - e_{t-1}), the change of the direction error e = wrap(theta_goal -
    heading) to the REAL goal. With AgpmParams.direction_error_sum = "signed" (default) the sum
    is the net turn away from the goal since the trap point was saved: 0 while the robot drives
    straight at its goal, back near 0 after an avoidance swing that returns to the goal
    direction, and past 150 deg when the robot turns round or circles: the signature of a trap.
    Summing the change rather than e itself makes the test independent of the control rate. The
    "absolute" variant sums |change|; it also counts heading noise and every swing, and was
    measured to flag single obstacles as traps. Trapped = |sum| exceeds
    trap_direction_error_deg while the robot is within trap_epsilon_m of the trap point.
Escape-Trap-Mode ("whenever it checks the trap, trap_count ... the virtual goal is set further
    gradually"): trap_count += 1, the sum restarts from 0, and a virtual goal is placed
    virtual_goal_distance_m + trap_count * virtual_goal_growth_m away along `free_direction_rad`
    (or, when the caller has none, straight away from the real goal: back out of the trap).
    A further trap detection while escaping places it farther again. The robot is out when it is
    escape_clear_distance_m from the trap point or reaches the virtual goal: event "escaped", the
    real goal returns and the sum restarts. trap_count is kept until `reset` (a new goal), so a
    robot that falls into the same trap again escapes with a farther virtual goal; the trap point
    is forgotten once the robot is escape_clear_distance_m away from it outside Escape-Trap-Mode.

Each `update` returns a frozen `AgpmState`; its `events` name every transition of that step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nav.geometry import TWO_PI, wrap_to_pi
from nav.params import AgpmParams
from nav.types import AGPM_AVOID, AGPM_ESCAPE, AGPM_GOAL, Pose2D, frozen_from_dict

EVENT_ENTER_AVOID = "enter avoid-trap"
EVENT_LEAVE_AVOID = "leave avoid-trap"
EVENT_VIRTUAL_REACHED = "virtual goal reached"
EVENT_TRAP = "trap detected"
EVENT_ESCAPED = "escaped"
EVENT_TRAP_CLEARED = "trap point cleared"
EVENT_NEW_GOAL = "new goal"
EVENT_ESCAPE_TIMEOUT = "escape timed out"


class AgpmInputError(ValueError):
    """Bad input to AGPM; the message starts with the offending field."""


def _point(name: str, xy: tuple[float, float]) -> tuple[float, float]:
    try:
        x, y = xy  # (unpacked then converted: cheaper than a generator, same errors)
        x, y = float(x), float(y)
    except (TypeError, ValueError):
        raise AgpmInputError(f"{name}: must be an (x_m, y_m) pair, got {xy!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise AgpmInputError(f"{name}: must be finite, got {xy!r}")
    return x, y


@dataclass(frozen=True)
class AgpmState:
    """AGPM state after one update (what the navigator steers to and the panels show).

    active_goal: the real goal, or the virtual goal in Avoid/Escape-Trap-Mode [m].
    theta_target_rad: world bearing from the robot to active_goal (theta_Tar of (3.1)).
    direction_error_accum_rad: the Check-Trap-Situation sum (see the module docstring).
    escape_count: number of "escaped" events since reset.
    events: transitions of this step, in order (EVENT_* strings).
    """

    mode: str
    goal: tuple[float, float]
    active_goal: tuple[float, float]
    virtual_goal: tuple[float, float] | None
    trap_point: tuple[float, float] | None
    trap_count: int
    escape_count: int
    direction_error_accum_rad: float
    theta_target_rad: float
    events: tuple[str, ...] = ()


class Agpm:
    """Avoid-Trap-Mode / Check-Trap-Situation / Escape-Trap-Mode as one state machine."""

    def __init__(self, params: AgpmParams | None = None) -> None:
        self.params = params if params is not None else AgpmParams()
        self.params.validate()
        self._enter_gap_rad = math.radians(self.params.enter_heading_gap_deg)
        self._trap_error_rad = math.radians(self.params.trap_direction_error_deg)
        self._signed_sum = self.params.direction_error_sum == "signed"
        self.reset((0.0, 0.0))

    def reset(self, goal_xy: tuple[float, float]) -> None:
        """Forget everything and head for goal_xy [m]."""
        self._goal = _point("goal_xy", goal_xy)
        self._mode = AGPM_GOAL
        self._virtual: tuple[float, float] | None = None
        self._trap: tuple[float, float] | None = None
        self._trap_count = 0
        self._escape_count = 0
        self._accum_rad = 0.0
        self._escape_distance_m = 0.0
        self._escape_started_s: float | None = None
        self._flip_side = False
        self._prev_error_rad: float | None = None
        self._state = AgpmState(AGPM_GOAL, self._goal, self._goal, None, None, 0, 0, 0.0, 0.0)

    @property
    def state(self) -> AgpmState:
        """The state returned by the last update (or the reset state)."""
        return self._state

    def update(self, pose: Pose2D, goal_xy: tuple[float, float], wall_ahead: bool,
               free_direction_rad: float | None, time_s: float | None = None) -> AgpmState:
        """One step. pose: current estimate; goal_xy: the real goal (a change resets AGPM);
        wall_ahead: an obstacle blocks the way ahead (e.g. the front wedge bits);
        free_direction_rad: world heading of the nearest free direction, None if there is none."""
        x, y = _point("pose", (pose.x_m, pose.y_m))
        heading = pose.heading_rad
        if not isinstance(heading, (int, float, np.floating)) or not math.isfinite(heading):
            raise AgpmInputError(f"pose.heading_rad: must be finite, got {heading!r}")
        if free_direction_rad is not None and not math.isfinite(free_direction_rad):
            raise AgpmInputError(f"free_direction_rad: must be finite or None, "
                                 f"got {free_direction_rad!r}")
        return self.update_unchecked(x, y, heading, _point("goal_xy", goal_xy),
                                     wall_ahead, free_direction_rad, time_s)

    def update_unchecked(self, x: float, y: float, heading: float, goal: tuple[float, float],
                         wall_ahead: bool, free_direction_rad: float | None,
                         time_s: float | None = None) -> AgpmState:
        """`update` for floats x, y [m], a finite heading [rad], a finite (x_m, y_m) float
        goal and free_direction_rad finite or None, without checks (the navigator's path)."""
        events: list[str] = []
        if goal != self._goal:
            self.reset(goal)
            events.append(EVENT_NEW_GOAL)
        p = self.params
        theta_goal = math.atan2(goal[1] - y, goal[0] - x)
        error = (theta_goal - heading + math.pi) % TWO_PI - math.pi  # wrap_to_pi, inline

        # Check-Trap-Situation: add the change of the direction error since the last step.
        if self._trap is not None and self._prev_error_rad is not None:
            change = (error - self._prev_error_rad + math.pi) % TWO_PI - math.pi  # (wrapped)
            self._accum_rad += change if self._signed_sum else abs(change)
        self._prev_error_rad = error
        trap_distance = (math.hypot(x - self._trap[0], y - self._trap[1])
                         if self._trap is not None else math.inf)

        if self._mode == AGPM_GOAL:
            if self._trap is not None and trap_distance >= p.escape_clear_distance_m:
                self._trap, self._accum_rad, trap_distance = None, 0.0, math.inf
                events.append(EVENT_TRAP_CLEARED)
            if wall_ahead and abs(error) < self._enter_gap_rad and free_direction_rad is not None:
                self._mode = AGPM_AVOID
                self._virtual = self._along(x, y, free_direction_rad, p.virtual_goal_distance_m)
                if self._trap is None:
                    self._trap, self._accum_rad, trap_distance = (x, y), 0.0, 0.0
                events.append(EVENT_ENTER_AVOID)
        elif self._mode == AGPM_AVOID:
            if abs(error) > self._enter_gap_rad:
                self._mode, self._virtual = AGPM_GOAL, None
                events.append(EVENT_LEAVE_AVOID)
            elif self._distance_to_virtual(x, y) <= p.virtual_goal_reached_m:
                self._mode, self._virtual = AGPM_GOAL, None
                events.append(EVENT_VIRTUAL_REACHED)
        elif self._mode == AGPM_ESCAPE:
            cleared = trap_distance >= max(p.escape_clear_distance_m, self._escape_distance_m)
            timed_out = (time_s is not None and self._escape_started_s is not None
                         and time_s - self._escape_started_s > p.escape_timeout_s)
            if timed_out and not cleared:
                # The virtual goal cannot be reached (behind clutter, off the floor): give up,
                # head for the real goal again, and put the next escape goal on the other side.
                self._mode, self._virtual, self._accum_rad = AGPM_GOAL, None, 0.0
                self._flip_side = not self._flip_side
                events.append(EVENT_ESCAPE_TIMEOUT)
            elif cleared or self._distance_to_virtual(x, y) <= p.virtual_goal_reached_m:
                self._mode, self._virtual, self._accum_rad = AGPM_GOAL, None, 0.0
                self._escape_count += 1
                events.append(EVENT_ESCAPED)
                if cleared:
                    self._trap = None

        if (self._trap is not None and abs(self._accum_rad) > self._trap_error_rad
                and trap_distance < p.trap_epsilon_m):
            self._trap_count += 1
            self._mode, self._accum_rad = AGPM_ESCAPE, 0.0
            distance = p.virtual_goal_distance_m + self._trap_count * p.virtual_goal_growth_m
            self._escape_distance_m = distance
            self._escape_started_s = time_s
            if p.escape_direction == "sideways":
                # At right angles to the goal direction, on the side of the free direction
                # (left without one), measured from the trap point.
                side = 1.0
                if free_direction_rad is not None:
                    side = 1.0 if wrap_to_pi(free_direction_rad - theta_goal) >= 0.0 else -1.0
                if self._flip_side:
                    side = -side
                tx, ty = self._trap
                self._virtual = self._along(tx, ty, theta_goal + side * math.pi / 2.0, distance)
            else:
                direction = (free_direction_rad if free_direction_rad is not None
                             else theta_goal + math.pi)
                self._virtual = self._along(x, y, direction, distance)
            events.append(EVENT_TRAP)

        active = self._virtual if self._mode != AGPM_GOAL and self._virtual is not None else goal
        self._state = frozen_from_dict(AgpmState, {
            "mode": self._mode, "goal": goal, "active_goal": active,
            "virtual_goal": self._virtual, "trap_point": self._trap,
            "trap_count": self._trap_count, "escape_count": self._escape_count,
            "direction_error_accum_rad": self._accum_rad,
            "theta_target_rad": math.atan2(active[1] - y, active[0] - x),
            "events": tuple(events) if events else ()})
        return self._state

    @staticmethod
    def _along(x: float, y: float, direction_rad: float, distance_m: float) -> tuple[float, float]:
        return x + distance_m * math.cos(direction_rad), y + distance_m * math.sin(direction_rad)

    def _distance_to_virtual(self, x: float, y: float) -> float:
        if self._virtual is None:
            return math.inf
        return math.hypot(x - self._virtual[0], y - self._virtual[1])
