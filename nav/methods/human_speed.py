"""`paper*`'s human-aware speed rule: near a human its motion detectors report, drive no faster
than the robot can brake to a standstill before the gap to that side closes.

Why (issue 14, crowd_corridor seed 8): a walker crossing in front of the robot from its left
first set the left PIR at a 0.46 m gap, closing at ~1.2 m/s, while the robot drove at 0.5 m/s;
the network's speed law only fell when the walker was inside the collision radius's sector
bits, and with max_accel_m_s2 = 1 m/s^2 the robot still moved at 0.3 m/s when the gap closed:
the robot's share of the closing was the larger one (a robot-caused contact). A stopping
distance that counts only the robot's own motion, v <= sqrt(2 a d), allows 0.9 m/s at that
gap: the walker's own approach is what eats the room, so it has to be in the rule.

The rule (human_stop_speed_cap_m_s): the robot reacts one control period L after a reading
and then brakes at a = max_accel_m_s2, standing after T = L + v / a; meanwhile the nearest
thing on the human's side keeps approaching at h and may speed up toward the robot at b (a
walker that turns toward it). The speed v is safe when the robot is standing before the gap
closes:

    v L + v^2 / (2 a) + h T + b T^2 / 2 <= gap - margin

gap: the robot's measured gap toward the detector's side: the nearest grid cell of at least
the wedges' certainty in that half of the front (the paper's 8 wedges, 3.1), from the robot's
exact position, minus the body radius and a cell's extent. h: how fast that gap shrinks beyond
what the robot's own motion explains (its last command's v times the cosine of the cell's
bearing), averaged over rate_window_s and kept in [0, approach_m_s]; before the rule has a
previous gap on that side, h = approach_m_s (a pedestrian's walking speed). So a wall beside
the robot (h = 0) asks for the stopping distance and the b term, a walker coming at it for
its approach as well (the grid cannot tell the two apart: near walls, with a human about,
the robot slows). Only what the robot senses is used: the two PIR flags (paper 2.3.2), its grid and
its own last command.

A PIR reports only a *moving* warm body in its field: a walker that stops, or steps around the
robot's front close up, drops out of it. So a side counts as holding a human for hold_s after
its detector last fired.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nav.methods.base import CELL_EXTENT_FACTOR, MethodContext, check_finite_numbers
from nav.methods.human_speed_kernels import (
    RULE_ACCEL_M_S2,
    RULE_APPROACH_ACCEL_M_S2,
    RULE_APPROACH_M_S,
    RULE_BODY_M,
    RULE_CELL_M,
    RULE_CONSTANTS,
    RULE_MARGIN_M,
    RULE_WINDOW_S,
    human_speed_cap_kernel,
    side_gaps_kernel,
)
from nav.methods.views import HumanSpeedView
from nav.types import frozen_from_dict

# the entries a side's history has room for at first (0.3 s at 10 Hz keeps 4); it doubles
# when a side fills it
HISTORY_ENTRIES = 8


@dataclass(frozen=True)
class HumanSpeedParams:
    """The human-aware speed cap of `paper*` (see the module docstring)."""

    # False: paper*'s speed is the network's / path follower's alone (the rule never acts)
    enabled: bool = True
    # the fastest [m/s] the nearest thing on a human's side is taken to approach, and its
    # speed before a rate is measured: a pedestrian's usual walking speed (Weidmann 1993:
    # 1.34 m/s mean; the crowd scenarios' social walkers want 0.8-1.1 m/s)
    approach_m_s: float = 1.3
    # how fast [m/s^2] that thing may speed up toward the robot while it brakes: a walker
    # that stands or walks past can turn and step toward it (the social force's pedestrian
    # reaches its ~1 m/s in its 0.5 s relaxation time, Helbing & Molnar 1995: 2 m/s^2).
    # 0: the rate is taken as constant over the robot's stop (the constant-velocity
    # prediction of velocity obstacles / ORCA). Crowds, 4 scenarios x 100 seeds, robot-caused
    # contacts of 400 and corridor success: 2.0 -> 0, 79 %; 1.0 -> 2, 86 %; 0.0 -> 4, 86 %;
    # paper* without the rule: 2, 91 %
    approach_accel_m_s2: float = 2.0
    # the approach rate is the gap's shrinking over this long [s] (a cell is 0.1 m: over one
    # 0.1 s step a one-cell jump would read as 1 m/s)
    rate_window_s: float = 0.3
    # the gap [m] the robot keeps once standing (a contact is a gap <= 2 cm)
    margin_m: float = 0.05
    # a side counts as holding a human this long [s] after its PIR last fired (a PIR misses a
    # walker that stops or is too close)
    hold_s: float = 1.0
    # the grid is searched this far [m] beyond the body (farther cells cannot be nearer than
    # a gap the rule would cap at the robot's top speed with the defaults)
    reach_m: float = 1.4

    def validate(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ValueError(f"human_speed.enabled: must be true or false, got "
                             f"{self.enabled!r}")
        check_finite_numbers(self, ("approach_m_s", "approach_accel_m_s2", "margin_m",
                                    "hold_s"), positive=False,
                             prefix="human_speed.")
        check_finite_numbers(self, ("reach_m", "rate_window_s"), positive=True,
                             prefix="human_speed.")


def human_stop_speed_cap_m_s(gap_m: float, accel_m_s2: float, latency_s: float,
                             approach_m_s: float, approach_accel_m_s2: float = 0.0) -> float:
    """The largest speed v [m/s] >= 0 at which the robot, reacting after latency_s = L and
    then braking at accel_m_s2 = a, stands before a thing approaching it at approach_m_s = h,
    and speeding up toward it at approach_accel_m_s2 = b, has closed gap_m [m]:

        v L + v^2 / (2 a) + h T + b T^2 / 2 <= gap_m,   T = L + v / a (the time to stand)

    With v = a (T - L) the robot's part is a (T^2 - L^2) / 2, so T is the positive root of
    (a + b) T^2 / 2 + h T = gap_m + a L^2 / 2. 0 when even a standing robot has no room
    (h L + b L^2 / 2 >= gap_m); inf for an infinite gap_m."""
    if not accel_m_s2 > 0.0:
        raise ValueError(f"accel_m_s2: must be > 0, got {accel_m_s2!r}")
    if gap_m == math.inf:
        return math.inf
    a, b, h, lat = accel_m_s2, approach_accel_m_s2, approach_m_s, latency_s
    if not gap_m > h * lat + 0.5 * b * lat * lat:
        return 0.0
    k = 0.5 * (a + b)
    stand_s = (math.sqrt(h * h + 4.0 * k * (gap_m + 0.5 * a * lat * lat)) - h) / (2.0 * k)
    return max(a * (stand_s - lat), 0.0)


def side_gaps(grid: np.ndarray, origin_col: int, origin_row: int, cell_m: float, x_m: float,
              y_m: float, heading_rad: float, reach_cells: int, min_certainty: int
              ) -> tuple[tuple[float, float], tuple[float, float]]:
    """((distance [m], bearing [rad]) of the nearest cell on the right, the same on the left):
    the cells of grid (grid[row, col] = world cell (origin_col + col, origin_row + row), its
    centre at ((origin_col + col + 0.5) cell_m, (origin_row + row + 0.5) cell_m)) within
    reach_cells of the robot's cell with certainty >= min_certainty, distance from (x_m, y_m)
    to the cell's centre, bearing from heading_rad; right: bearing in [-pi/2, 0), left:
    [0, pi/2]; (inf, 0) for a side without one. Cells behind the robot do not count."""
    right_m, right_rad, left_m, left_rad = side_gaps_kernel(
        grid, int(origin_col), int(origin_row), float(cell_m), float(x_m), float(y_m),
        float(heading_rad), int(reach_cells), int(min_certainty))
    return (right_m, right_rad), (left_m, left_rad)


class HumanSpeedRule:
    """The rule's state (when each PIR last fired, each side's recent gaps) and its cap.

    A held step is one compiled call (human_speed_kernels.human_speed_cap_kernel: the side
    gaps, each side's approach rate over its history, the cap). Each side's history of
    (time [s], gap [m], the robot's own closing speed on that cell [m/s]) lies oldest first in
    self._history[side, :self._counts[side]] (an array that doubles when a side fills it)."""

    def __init__(self, params: HumanSpeedParams, robot_radius_m: float, cell_m: float,
                 accel_m_s2: float, min_certainty: int) -> None:
        params.validate()
        if not accel_m_s2 > 0.0:  # human_stop_speed_cap_m_s's check, once
            raise ValueError(f"accel_m_s2: must be > 0, got {accel_m_s2!r}")
        self.params = params
        self._body_m = robot_radius_m + CELL_EXTENT_FACTOR * cell_m
        self._reach_cells = int(math.ceil((robot_radius_m + params.reach_m) / cell_m))
        self._min_certainty = int(min_certainty)
        self._hold_s = params.hold_s
        constants = np.empty(RULE_CONSTANTS)
        constants[RULE_CELL_M] = cell_m
        constants[RULE_BODY_M] = self._body_m
        constants[RULE_MARGIN_M] = params.margin_m
        constants[RULE_ACCEL_M_S2] = accel_m_s2
        constants[RULE_APPROACH_ACCEL_M_S2] = params.approach_accel_m_s2
        constants[RULE_APPROACH_M_S] = params.approach_m_s
        constants[RULE_WINDOW_S] = params.rate_window_s
        self._constants = constants
        self.reset()

    def reset(self) -> None:
        self._seen_right_s = -math.inf  # when the right PIR last fired
        self._seen_left_s = -math.inf  # the left one
        self._history = np.zeros((2, HISTORY_ENTRIES, 3))  # per side, see the class
        self._history_entries = HISTORY_ENTRIES  # its room per side
        self._counts = np.zeros(2, dtype=np.int64)
        self._kept = 0  # the most entries a side keeps (0: both histories empty)
        self.cap_m_s = math.inf  # the last step's cap (inf: no human held)
        self.approach_m_s = [math.nan, math.nan]  # the last step's h per side (for tests)
        self.held = (False, False)  # whether the last step's right / left side held a human

    def view(self, measured_m_s: float | None = None,
             braking_straight: bool | None = None) -> HumanSpeedView | None:
        """What the last `cap` call did, for the telemetry (None: no side held a human)."""
        held_right, held_left = held = self.held
        if not (held_right or held_left):
            return None
        h_right, h_left = self.approach_m_s
        # None, not nan, where a side is not held or has no cell: records compare equal
        return frozen_from_dict(HumanSpeedView, {
            "cap_m_s": self.cap_m_s, "held": held,
            "approach_m_s": (h_right if held_right and h_right == h_right else None,
                             h_left if held_left and h_left == h_left else None),
            "measured_m_s": measured_m_s, "braking_straight": braking_straight})

    def history(self, side: int) -> list[tuple[float, float, float]]:
        """One side's (0 right, 1 left) history entries, oldest first (for tests)."""
        return [tuple(float(f) for f in entry)
                for entry in self._history[side, :self._counts[side]]]

    def cap(self, ctx: MethodContext, human_right: bool, human_left: bool) -> float:
        """This step's speed cap [m/s] (inf: no side holds a human). Call once a step."""
        t = ctx.time_s
        if human_right:
            self._seen_right_s = t
        if human_left:
            self._seen_left_s = t
        hold_s = self._hold_s
        held_right = t - self._seen_right_s <= hold_s
        held_left = t - self._seen_left_s <= hold_s
        self.held = (held_right, held_left)
        if not (held_right or held_left):
            if self._kept:
                self._counts.fill(0)
                self._kept = 0
            self.cap_m_s = math.inf
            return math.inf
        pose = ctx.pose
        ox, oy = ctx.grid_origin_cell
        command = ctx.previous_command
        v = 0.0 if command is None else max(float(command.v_m_s), 0.0)
        history = self._history
        cap, h_right, h_left, kept = human_speed_cap_kernel(
            ctx.grid, ox, oy, float(pose.x_m), float(pose.y_m), float(pose.heading_rad),
            self._reach_cells, self._min_certainty, held_right, held_left, float(t), v,
            float(ctx.dt_s), self._constants, history, self._counts)
        if kept == self._history_entries:  # room for the next step's entry
            self._history = np.zeros((2, 2 * kept, 3))
            self._history[:, :kept] = history
            self._history_entries = 2 * kept
        self._kept = kept
        if held_right:
            self.approach_m_s[0] = h_right
        if held_left:
            self.approach_m_s[1] = h_left
        self.cap_m_s = cap
        return cap
