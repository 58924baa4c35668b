"""Dead reckoning from wheel encoders (paper 2.2, equations 2.12-2.18).

Per wheel, a tick change z moves the wheel delta = 2 pi r z / (P G) metres (2.17, 2.18:
RobotParams.metres_per_tick). The pose follows the midpoint-heading update (2.12-2.14):
    da = (dr - dl) / W
    x += (dr + dl)/2 cos(theta + da/2),  y += (dr + dl)/2 sin(theta + da/2),  theta += da.
The robot's tick counters wrap modulo 2**encoder_counter_bits; tick_delta unwraps them.
"""

from __future__ import annotations

import math

import numpy as np

from nav.kinematics import wrap_heading
from nav.params import RobotParams
from nav.types import Pose2D


class OdometryError(ValueError):
    """Bad encoder input: the message names the field and says what is wrong."""


def as_tick_count(value: object, name: str) -> int:
    """An encoder reading as an int; NaN, inf, fractions and non-numbers raise OdometryError."""
    if type(value) is int:  # the common case, checked first because this runs every step
        return value
    if isinstance(value, (bool, np.bool_)):
        raise OdometryError(f"{name}: must be an integer count, got a bool")
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (float, np.floating)):
        if not math.isfinite(value):
            raise OdometryError(f"{name}: must be a finite integer count, got {value!r}")
        if not float(value).is_integer():
            raise OdometryError(f"{name}: must be an integer count, got {value!r}")
        return int(value)
    raise OdometryError(f"{name}: must be an integer count, got {type(value).__name__}")


def tick_delta(prev: int, now: int, counter_bits: int) -> int:
    """Signed tick change from prev to now on a counter that wraps modulo 2**counter_bits.

    A jump of more than half the counter range is read as a wrap the other way, so
    tick_delta(65530, 5, 16) == +11 and tick_delta(5, 65530, 16) == -11. Exactly half the
    range is read as forward.
    """
    prev_i = as_tick_count(prev, "prev")
    now_i = as_tick_count(now, "now")
    if type(counter_bits) is not int or counter_bits < 1:
        raise OdometryError(f"counter_bits: must be a positive integer, got {counter_bits!r}")
    modulus = 1 << counter_bits
    delta = (now_i - prev_i) % modulus
    return delta - modulus if delta > modulus >> 1 else delta


def midpoint_update_floats(x_m: float, y_m: float, heading_rad: float, d_left_m: float,
                           d_right_m: float, wheelbase_m: float) -> tuple[float, float, float]:
    """(2.12-2.14) on plain floats, no checks: the fast inner-loop form of midpoint_update."""
    distance = 0.5 * (d_right_m + d_left_m)
    turn = (d_right_m - d_left_m) / wheelbase_m
    mid = heading_rad + 0.5 * turn
    return (x_m + distance * math.cos(mid), y_m + distance * math.sin(mid),
            wrap_heading(heading_rad + turn))


def midpoint_update(pose: np.ndarray, d_left_m: float, d_right_m: float,
                    wheelbase_m: float) -> np.ndarray:
    """Pose after the wheels moved d_left_m and d_right_m (2.12-2.14).

    pose: shape (3,) [x_m, y_m, heading_rad]. Returns a new shape (3,) array, heading wrapped.
    """
    arr = np.asarray(pose, dtype=float)
    if arr.shape != (3,):
        raise OdometryError(f"pose: must have shape (3,), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise OdometryError(f"pose: must be finite, got {arr.tolist()}")
    for name, value in (("d_left_m", d_left_m), ("d_right_m", d_right_m)):
        if not isinstance(value, (int, float, np.integer, np.floating)) or not math.isfinite(value):
            raise OdometryError(f"{name}: must be a finite number, got {value!r}")
    if not (isinstance(wheelbase_m, (int, float)) and math.isfinite(wheelbase_m)
            and wheelbase_m > 0):
        raise OdometryError(f"wheelbase_m: must be a finite number > 0, got {wheelbase_m!r}")
    return np.array(midpoint_update_floats(float(arr[0]), float(arr[1]), float(arr[2]),
                                           float(d_left_m), float(d_right_m), float(wheelbase_m)))


class DeadReckoning:
    """Pose from cumulative encoder counters alone.

    The first update after reset (or construction) only records the tick baseline and moves
    nothing, because a robot's counters start at an arbitrary value.
    """

    __slots__ = ("_metres_per_tick", "_wheelbase_m", "_modulus", "_half_modulus", "_x_m", "_y_m",
                 "_heading_rad", "_prev_left", "_prev_right")

    def __init__(self, robot: RobotParams) -> None:
        robot.validate()
        self._metres_per_tick = robot.metres_per_tick
        self._wheelbase_m = float(robot.wheelbase_m)
        self._modulus = 1 << robot.encoder_counter_bits
        self._half_modulus = self._modulus >> 1
        self._x_m = 0.0
        self._y_m = 0.0
        self._heading_rad = 0.0
        self._prev_left: int | None = None
        self._prev_right = 0

    @property
    def metres_per_tick(self) -> float:
        return self._metres_per_tick

    @property
    def pose(self) -> Pose2D:
        return Pose2D(self._x_m, self._y_m, self._heading_rad)

    def pose_floats(self) -> tuple[float, float, float]:
        """(x_m, y_m, heading_rad) without building a Pose2D."""
        return self._x_m, self._y_m, self._heading_rad

    def reset(self, pose: Pose2D | None = None) -> None:
        """Start again from pose (the origin when None); the next update sets the baseline."""
        pose = pose if pose is not None else Pose2D(0.0, 0.0, 0.0)
        values = (pose.x_m, pose.y_m, pose.heading_rad)
        for name, value in zip(("pose.x_m", "pose.y_m", "pose.heading_rad"), values, strict=True):
            if not isinstance(value, (int, float, np.integer, np.floating)) or not math.isfinite(value):
                raise OdometryError(f"{name}: must be a finite number, got {value!r}")
        self._x_m = float(pose.x_m)
        self._y_m = float(pose.y_m)
        self._heading_rad = wrap_heading(float(pose.heading_rad))
        self._prev_left = None

    def _delta(self, prev: int, now: int) -> int:
        delta = (now - prev) % self._modulus
        return delta - self._modulus if delta > self._half_modulus else delta

    def update(self, ticks_left: int, ticks_right: int) -> tuple[float, float]:
        """Advance by the counters' change since the last call: returns (d_left_m, d_right_m)."""
        # as_tick_count's common case (an int) tested here: this runs every control cycle
        left = ticks_left if type(ticks_left) is int else as_tick_count(ticks_left, "ticks_left")
        right = (ticks_right if type(ticks_right) is int
                 else as_tick_count(ticks_right, "ticks_right"))
        if self._prev_left is None:
            self._prev_left, self._prev_right = left, right
            return 0.0, 0.0
        # _delta inlined (this runs every control cycle)
        modulus, half = self._modulus, self._half_modulus
        delta_left = (left - self._prev_left) % modulus
        delta_right = (right - self._prev_right) % modulus
        if delta_left > half:
            delta_left -= modulus
        if delta_right > half:
            delta_right -= modulus
        d_left_m = delta_left * self._metres_per_tick
        d_right_m = delta_right * self._metres_per_tick
        self._prev_left, self._prev_right = left, right
        # midpoint_update_floats inlined (same expressions, bit-identical): one call less
        heading = self._heading_rad
        distance = 0.5 * (d_right_m + d_left_m)
        turn = (d_right_m - d_left_m) / self._wheelbase_m
        mid = heading + 0.5 * turn
        self._x_m += distance * math.cos(mid)
        self._y_m += distance * math.sin(mid)
        heading += turn
        self._heading_rad = heading if -math.pi <= heading < math.pi else wrap_heading(heading)
        return d_left_m, d_right_m
