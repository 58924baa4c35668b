"""Differential-drive kinematics (paper 2.1, equations 2.2-2.8).

Conventions: wheel speeds are surface speeds [m/s]; omega is CCW-positive [rad/s]; W is the
distance between the two drive wheels [m]; poses are arrays [x_m, y_m, heading_rad].
"""

from __future__ import annotations

import math

import numpy as np

from nav.geometry import wrap_to_pi

# Below this turn angle |omega * dt| [rad] the arc is integrated as a straight segment: the
# chord factor sin(a/2)/(a/2) equals 1 to double precision there, and dividing by a is unsafe.
STRAIGHT_LINE_EPS_RAD = 1e-9


def wrap_heading(angle_rad: float) -> float:
    """wrap_to_pi that returns angles already in [-pi, pi) unchanged (bit-exact, and cheaper:
    the modulo of wrap_to_pi perturbs the last bit, e.g. 0.2 -> 0.20000000000000018)."""
    if -math.pi <= angle_rad < math.pi:
        return angle_rad
    return wrap_to_pi(angle_rad)


def _finite(value: float, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name}: must be a number, got {type(value).__name__}")
    if not math.isfinite(value):
        raise ValueError(f"{name}: must be finite, got {value!r}")
    return float(value)


def _positive(value: float, name: str) -> float:
    value = _finite(value, name)
    if value <= 0.0:
        raise ValueError(f"{name}: must be > 0, got {value!r}")
    return value


def body_velocity(left_m_s: float, right_m_s: float, wheelbase_m: float) -> tuple[float, float]:
    """(2.2-2.4): v = (vl + vr)/2 [m/s], omega = (vr - vl)/W [rad/s]."""
    left = _finite(left_m_s, "left_m_s")
    right = _finite(right_m_s, "right_m_s")
    wheelbase = _positive(wheelbase_m, "wheelbase_m")
    return 0.5 * (left + right), (right - left) / wheelbase


def wheel_speeds(v_m_s: float, omega_rad_s: float, wheelbase_m: float) -> tuple[float, float]:
    """Inverse of body_velocity: wheel surface speeds (left, right) [m/s] = v -/+ W omega / 2."""
    v = _finite(v_m_s, "v_m_s")
    omega = _finite(omega_rad_s, "omega_rad_s")
    half_turn = 0.5 * _positive(wheelbase_m, "wheelbase_m") * omega
    return v - half_turn, v + half_turn


def wheel_angular_speeds(v_m_s: float, omega_rad_s: float, wheelbase_m: float,
                         wheel_radius_m: float) -> tuple[float, float]:
    """(2.5, 2.6): wheel angular speeds (w_right, w_left) [rad/s].

    w_r = (2 v + W omega) / (2 r), w_l = (2 v - W omega) / (2 r).
    """
    v = _finite(v_m_s, "v_m_s")
    omega = _finite(omega_rad_s, "omega_rad_s")
    wheelbase = _positive(wheelbase_m, "wheelbase_m")
    two_r = 2.0 * _positive(wheel_radius_m, "wheel_radius_m")
    return (2.0 * v + wheelbase * omega) / two_r, (2.0 * v - wheelbase * omega) / two_r


def integrate_pose_floats(x_m: float, y_m: float, heading_rad: float, v_m_s: float,
                          omega_rad_s: float, dt_s: float) -> tuple[float, float, float]:
    """Exact-arc pose integration on plain floats (no checks; the fast inner-loop form).

    Moving at constant (v, omega) for dt traces an arc whose chord has length
    v dt sin(a/2)/(a/2), a = omega dt, and points along heading + a/2.
    """
    turn = omega_rad_s * dt_s
    chord = v_m_s * dt_s
    if abs(turn) >= STRAIGHT_LINE_EPS_RAD:
        half = 0.5 * turn
        chord *= math.sin(half) / half
    mid = heading_rad + 0.5 * turn
    return (x_m + chord * math.cos(mid), y_m + chord * math.sin(mid),
            wrap_heading(heading_rad + turn))


def integrate_pose(pose: np.ndarray, v_m_s: float, omega_rad_s: float, dt_s: float) -> np.ndarray:
    """Pose after moving at constant (v, omega) for dt_s along the exact arc.

    pose: shape (3,) [x_m, y_m, heading_rad]. Returns a new shape (3,) array, heading wrapped
    to [-pi, pi). Straight-line limit when |omega dt| < STRAIGHT_LINE_EPS_RAD.
    """
    arr = np.asarray(pose, dtype=float)
    if arr.shape != (3,):
        raise ValueError(f"pose: must have shape (3,), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"pose: must be finite, got {arr.tolist()}")
    dt = _finite(dt_s, "dt_s")
    if dt < 0.0:
        raise ValueError(f"dt_s: must be >= 0, got {dt!r}")
    x, y, heading = integrate_pose_floats(float(arr[0]), float(arr[1]), float(arr[2]),
                                          _finite(v_m_s, "v_m_s"),
                                          _finite(omega_rad_s, "omega_rad_s"), dt)
    return np.array([x, y, heading])
