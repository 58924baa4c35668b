"""The seam between "a robot" and "the navigator".

Everything that crosses from a robot (simulated or real) to the navigator is a `SensorFrame`;
everything that goes back is a `MotionCommand`; everything the panels show about one step is a
`NavTelemetry`. Nothing else crosses, so the simulator, the serial link and the app all work
with the same navigator unchanged.

Conventions (used everywhere in FusionNav):
- World frame: x right, y up, metres. Headings in radians, counter-clockwise from +x,
  wrapped to [-pi, pi).
- Robot frame: x forward, y to the left; a sensor angle of +40 deg points front-left.
- Per-sensor tuples are ordered by mounting angle, right to left (ascending angle), exactly as
  `RobotParams.sonar_angles_rad` / `ir_angles_rad` / `pir_angles_rad` list them.
- Missing or invalid readings are explicit, never 0: a range of `math.inf` means "no echo
  within the sensor's maximum range" (free space); a `False` in the `*_valid` tuple means the
  robot itself marks the reading invalid; `None` means "no reading this cycle".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np

NO_ECHO = math.inf  # range value meaning "nothing within the sensor's maximum range"

# Range-sensor kind (nav.params.RangeSensorSpec.kind) -> the SensorFrame fields that carry its
# readings: (ranges, validity flags or None when the kind has none: NaN marks a bad reading).
RANGE_FRAME_FIELDS: dict[str, tuple[str, str | None]] = {
    "sonar": ("sonar_range_m", "sonar_valid"),
    "ir": ("ir_range_m", "ir_valid"),
    "laser": ("laser_range_m", None),
}

_T = TypeVar("_T")
_new = object.__new__  # (frozen_from_fields: looked up once)
_set_attr = object.__setattr__


def frozen_from_fields(cls: type[_T], /, **values: object) -> _T:
    """An instance of the frozen dataclass `cls` (no __post_init__, no slots) from keyword
    values for EVERY field, defaults included, without running its __init__.

    For the objects built every control cycle: a frozen __init__ sets each field through
    object.__setattr__ (~0.1 us a field); this makes the keyword dict the instance dict at
    once. The instance is the same (equal, frozen, same repr); tests/nav/test_unchecked.py
    checks each call site passes exactly the class's fields.
    """
    obj = _new(cls)
    _set_attr(obj, "__dict__", values)  # the fresh keyword dict itself: no copy
    return obj


def frozen_from_dict(cls: type[_T], values: dict[str, object], /) -> _T:
    """`frozen_from_fields` from a dict of every field that the caller hands over: it becomes
    the instance dict (not copied; the caller must not use it again)."""
    obj = _new(cls)
    _set_attr(obj, "__dict__", values)
    return obj


@dataclass(frozen=True)
class Pose2D:
    """A planar pose: position [m] and heading [rad, CCW from +x]."""

    x_m: float
    y_m: float
    heading_rad: float

    def as_array(self) -> np.ndarray:
        """Shape (3,): [x_m, y_m, heading_rad]."""
        return np.array([self.x_m, self.y_m, self.heading_rad], dtype=float)


@dataclass(frozen=True)
class SensorFrame:
    """One control cycle's readings, robot -> navigator.

    time_s: robot clock [s], monotonic.
    ticks_left / ticks_right: cumulative encoder counters [counts] as the robot reports them,
        modulo 2**RobotParams.encoder_counter_bits (the navigator handles wrap-around).
    sonar_range_m / ir_range_m: one range per sonar / IR sensor of the robot's suite [m]
        (the paper suite: 8 each; sonar-ring: 16 sonars, no IR; lidar: none); math.inf = no
        echo within max range.
    sonar_valid / ir_valid: False where the robot marks a reading invalid (the range is then
        ignored whatever it says).
    laser_range_m: the laser scan of the lidar suite, one range per beam [m] in beam order
        (ascending angle), a read-only float64 array (1081 beams: a tuple would cost ~20 us a
        frame); math.inf = no echo, NaN = the scanner marks the beam invalid. () otherwise.
        The wire protocol carries the paper suite only (docs/protocol.md).
    pir_detected: one flag per motion detector: a warm moving body (human) in its field.
    compass_heading_rad: magnetic-compass heading in the world frame [rad], None = no reading.
    gps_counts: indoor-GPS time-of-flight counter values, one per ceiling receiver in the order
        of LocalizationParams.gps_receivers_m; None for the whole tuple when the GPS did not fire
        this cycle, None for one entry when that receiver heard nothing.
    """

    time_s: float
    ticks_left: int
    ticks_right: int
    sonar_range_m: tuple[float, ...]
    ir_range_m: tuple[float, ...]
    sonar_valid: tuple[bool, ...] = (True,) * 8
    ir_valid: tuple[bool, ...] = (True,) * 8
    pir_detected: tuple[bool, ...] = (False, False)
    compass_heading_rad: float | None = None
    gps_counts: tuple[int | None, ...] | None = None
    laser_range_m: np.ndarray | tuple[float, ...] = ()


@dataclass(frozen=True)
class MotionCommand:
    """Navigator -> robot: wheel surface speeds [m/s], and the (v, w) they came from."""

    left_m_s: float
    right_m_s: float
    v_m_s: float
    omega_rad_s: float
    stop: bool = False

    @staticmethod
    def halt() -> MotionCommand:
        return MotionCommand(0.0, 0.0, 0.0, 0.0, stop=True)


# AGPM modes, as shown in telemetry.
AGPM_GOAL = "goal"  # heading for the real goal
AGPM_AVOID = "avoid-trap"  # Avoid-Trap-Mode: a virtual goal toward the nearest free direction
AGPM_ESCAPE = "escape-trap"  # Escape-Trap-Mode: trapped; virtual goal placed farther each time


# slots: built every step (Navigator.step sets the fields one by one; a misspelt name raises)
# and kept by the thousand in timelines
@dataclass(slots=True)
class NavTelemetry:
    """Everything the panels show about one navigator step.

    Arrays are owned by this object (copies), so a timeline can keep them.
    Angles are radians; world positions are (x_m, y_m) tuples; robot-relative angles are CCW
    from the robot's forward axis.
    """

    time_s: float
    method: str
    fusion: str
    # Localisation
    pose: Pose2D  # fused estimate (what the navigator steers by)
    pose_covariance: np.ndarray  # (3, 3) over [x_m, y_m, heading_rad]
    dead_reckoning_pose: Pose2D  # pure dead reckoning from the same start, for its own trail
    gps_fix: tuple[float, float] | None  # trilaterated position this step, if any
    gps_residual_m: float | None  # RMS range residual of that fix
    gps_status: str  # "none", "accepted", "rejected: <why>"
    compass_used: bool
    # VFH
    grid_window: np.ndarray  # (ws, ws) certainty values 0..15, [row=y, col=x]
    grid_window_origin_m: tuple[float, float]  # world (x, y) of the window's lower-left corner
    grid_cell_m: float
    pod: np.ndarray  # (n_sectors,) polar obstacle density h_k, sector 0 at world angle 0
    spod: np.ndarray  # (n_sectors,) smoothed POD
    pod_threshold: float
    pod_binary: np.ndarray  # (n_sectors,) bool, spod > threshold
    # Network
    sector_bits: np.ndarray  # (8,) 0/1, robot-relative sectors right to left
    human_bits: np.ndarray  # (2,) 0/1, PIR right, left
    nn_inputs: np.ndarray  # (10,)
    nn_hidden: np.ndarray  # (5,)
    nn_outputs: np.ndarray  # (8,)
    nn_choice: int  # index of the winning output (-1 when the network was not consulted)
    # Steering
    correction_rad: float  # theta of (3.1)
    theta_target_rad: float  # world heading toward the active (real or virtual) goal
    theta_steer_rad: float  # world heading commanded = theta_target + theta
    collision_radius_m: float
    nearest_obstacle_m: float  # nearest valid range reading, math.inf if none
    # AGPM
    agpm_mode: str
    goal: tuple[float, float]
    active_goal: tuple[float, float]  # the real goal or the virtual goal
    virtual_goal: tuple[float, float] | None
    trap_point: tuple[float, float] | None
    trap_count: int
    direction_error_accum_rad: float
    # Outcome
    command: MotionCommand
    goal_reached: bool
    invalid_readings: tuple[str, ...] = field(default_factory=tuple)  # e.g. "sonar[3]: NaN"
    method_view: object | None = None  # the method's internals (nav.methods.views); None: paper's
