"""Path correction, speed law and heading controller (paper 3.1, 3.3; DESIGN.md section 2).

Small pure functions, composed by the navigator as:

    radius_m, gain = human_weighting(human_bits, steering)
    occupancy = polar.sector_occupancy(window, heading_rad, radius_m)      # nav.vfh
    bits = nearest_obstacle_bits(occupancy.bits, occupancy.nearest_m)      # avoid nearest first
    theta = path_correction(network_theta_rad, bits.any(), gain)           # 0 outside radius
    theta_steer = steer_heading(theta_target_rad, theta)                   # (3.1)
    speed = speed_law(spod, heading_rad, theta_steer, robot, vfh, steering)
    command = motion_command(heading_rad, theta_steer, speed, robot, steering)

Angles are radians, positive counter-clockwise (a positive correction turns left).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np

from nav.geometry import TWO_PI, wrap_to_pi
from nav.params import RobotParams, SteeringParams, VfhParams
from nav.types import MotionCommand, frozen_from_dict

# Sectors of the world polar histogram whose centre lies within this angle of the heading are
# "ahead" for the speed law: the two central 22.5-deg wedges of paper 3.1.
AHEAD_HALF_WIDTH_RAD = math.radians(22.5)
# Set wedges within this depth [m] of the nearest one belong to the obstacle avoided first.
NEAREST_OBSTACLE_DEPTH_M = 0.3


class SteeringInputError(ValueError):
    """Bad input to the steering stage; the message starts with the offending field."""


def _finite(name: str, value: float) -> float:
    if not isinstance(value, (int, float, np.floating, np.integer)) or not math.isfinite(value):
        raise SteeringInputError(f"{name}: must be a finite number, got {value!r}")
    return float(value)


def steer_heading(theta_target_rad: float, correction_rad: float) -> float:
    """theta_steer = theta_target + theta (3.1), wrapped to [-pi, pi)."""
    return wrap_to_pi(_finite("theta_target_rad", theta_target_rad)
                      + _finite("correction_rad", correction_rad))


def human_weighting(human_bits: Sequence[int], steering: SteeringParams) -> tuple[float, float]:
    """(collision radius [m], correction gain) for this step.

    A human seen by either motion detector (human_bits: (2,) 0/1, PIR right, left) enlarges the
    radius by human_radius_gain and the correction by human_correction_gain: the paper's "more
    weight ... avoids more broadly" (3, Fig. 12). Without a human: (collision_radius_m, 1.0).
    """
    bits = np.asarray(human_bits)
    if bits.shape != (2,):
        raise SteeringInputError(f"human_bits: must list 2 flags, got {human_bits!r}")
    return human_weighting_flag(bool(bits.any()), steering)


def human_weighting_flag(human_seen: bool, steering: SteeringParams) -> tuple[float, float]:
    """`human_weighting` from one flag (a human seen by either detector), without checks."""
    if human_seen:
        return (steering.collision_radius_m * steering.human_radius_gain,
                steering.human_correction_gain)
    return steering.collision_radius_m, 1.0


def nearest_obstacle_bits(bits: np.ndarray, nearest_m: np.ndarray,
                          depth_m: float = NEAREST_OBSTACLE_DEPTH_M) -> np.ndarray:
    """Keep only the wedges of the nearest obstacle: "avoid the nearest obstacle first" (3).

    bits: (8,) 0/1 wedge bits; nearest_m: (8,) nearest occupied distance per wedge [m]
    (nav.vfh.SectorOccupancy). A set wedge stays set when its nearest cell is within depth_m of
    the nearest set wedge (one obstacle spans several wedges at about the same distance); farther
    obstacles are cleared and handled once the nearest is passed. Returns (8,) int8.
    """
    bits = np.asarray(bits)
    nearest = np.asarray(nearest_m, dtype=float)
    if bits.shape != (8,) or nearest.shape != (8,):
        raise SteeringInputError("bits / nearest_m: must both have shape (8,)")
    return np.array(nearest_obstacle_bits_list(bits.tolist(), nearest.tolist(), depth_m),
                    dtype=np.int8)


def nearest_obstacle_bits_list(bits: Sequence[int], nearest_m: Sequence[float],
                               depth_m: float = NEAREST_OBSTACLE_DEPTH_M) -> list[int]:
    """`nearest_obstacle_bits` on 8-element lists, without checks; returns a list of 0/1
    (plain Python: cheaper than numpy on 8 values)."""
    closest = None
    for b, d in zip(bits, nearest_m, strict=True):
        if b and (closest is None or d < closest):
            closest = d
    if closest is None:
        return [0] * 8
    if not math.isfinite(closest):
        return [1 if b else 0 for b in bits]  # no distances known: keep every set wedge
    limit = closest + depth_m
    return [1 if b and d <= limit else 0 for b, d in zip(bits, nearest_m, strict=True)]


@numba.njit(cache=True, nogil=True)
def _py_min(a: float, b: float) -> float:
    """min(a, b) exactly as Python's builtin picks (the first unless the second is smaller)."""
    return b if b < a else a


@numba.njit(cache=True, nogil=True)
def _py_max(a: float, b: float) -> float:
    """max(a, b) exactly as Python's builtin picks (the first unless the second is larger)."""
    return b if b > a else a


@numba.njit(cache=True, nogil=True)
def wedge_steering_inputs(density: np.ndarray, nearest_m: np.ndarray, threshold: float,
                          depth_m: float, human_right: float, human_left: float,
                          radius_m: float, r0_m: float, ahead_floor: float, side_floor: float,
                          inputs: np.ndarray, sector_bits: np.ndarray) -> tuple[int, int, float]:
    """The 8 wedges of one step turned into the network inputs and the proximity factor.

    The kernel form of `nearest_obstacle_bits_list` and `proximity_factor_list` (same
    comparisons in the same order, bit-identical): raw bit i = density[i] > threshold; the
    nearest-obstacle bits fill sector_bits (8,) and inputs[:8], the human bits inputs[8:10].
    r0_m = robot radius + stop margin. Returns (raw bits mask, kept bits mask, proximity
    factor), bit i of a mask = wedge i.
    """
    raw_mask = 0
    found = False
    closest = math.inf
    for i in range(8):
        if density[i] > threshold:
            raw_mask |= 1 << i
            if not found or nearest_m[i] < closest:
                closest = nearest_m[i]
                found = True
    kept_mask = 0
    if found:
        finite = math.isfinite(closest)  # no distances known: keep every set wedge
        limit = closest + depth_m
        for i in range(8):
            if raw_mask >> i & 1 and (not finite or nearest_m[i] <= limit):
                kept_mask |= 1 << i
    for i in range(8):
        bit = 1.0 if kept_mask >> i & 1 else 0.0
        sector_bits[i] = bit
        inputs[i] = bit
    inputs[8] = human_right
    inputs[9] = human_left
    # proximity factor: the 4 wedges ahead (2..5), then the 2 + 2 beside
    span = _py_max(radius_m - r0_m, 1e-6)
    ahead = nearest_m[2]
    for i in range(3, 6):
        ahead = _py_min(ahead, nearest_m[i])
    side = _py_min(_py_min(nearest_m[0], nearest_m[1]), _py_min(nearest_m[6], nearest_m[7]))
    factor = 1.0
    if ahead < radius_m:
        closeness = _py_min(_py_max((ahead - r0_m) / span, 0.0), 1.0)
        factor = _py_min(factor, ahead_floor + (1.0 - ahead_floor) * closeness)
    if side < radius_m:
        closeness = _py_min(_py_max((side - r0_m) / span, 0.0), 1.0)
        factor = _py_min(factor, side_floor + (1.0 - side_floor) * closeness)
    return raw_mask, kept_mask, factor


def path_correction(network_theta_rad: float, obstacle_inside_radius: bool,
                    gain: float = 1.0) -> float:
    """theta of (3.1): the network's correction times the human gain inside the collision radius,
    0 outside it (the robot then drives the straight line to its goal). Clipped to [-pi, pi]."""
    theta = _finite("network_theta_rad", network_theta_rad)
    if not obstacle_inside_radius:
        return 0.0
    return min(max(theta * _finite("gain", gain), -math.pi), math.pi)  # (np.clip: ~4 us)


def density_ahead(spod: np.ndarray, heading_rad: float,
                  half_width_rad: float = AHEAD_HALF_WIDTH_RAD) -> float:
    """Largest smoothed polar density among the world sectors whose centre is within
    half_width_rad of the heading. spod: (n_sectors,), sector 0 at world angle 0."""
    spod = np.asarray(spod, dtype=float)
    if spod.ndim != 1 or spod.size == 0:
        raise SteeringInputError(f"spod: must be a 1-D array of sector densities, got {spod.shape}")
    return density_ahead_unchecked(spod, heading_rad, half_width_rad)


def density_ahead_unchecked(spod: Sequence[float], heading_rad: float,
                            half_width_rad: float = AHEAD_HALF_WIDTH_RAD) -> float:
    """`density_ahead` without checks: spod is a non-empty 1-D float array or list."""
    n = len(spod)
    alpha = TWO_PI / n
    # Sector k (centre (k + 1/2) alpha) is ahead when |(k + 1/2) alpha - heading| <= half width:
    # k runs over a contiguous (circular) index range, found without touching every sector.
    first = math.ceil((heading_rad - half_width_rad) / alpha - 0.5 - 1e-9)
    last = math.floor((heading_rad + half_width_rad) / alpha - 0.5 + 1e-9)
    if last < first:
        return 0.0
    if last - first + 1 >= n:
        return float(max(spod))
    # Sectors k % n for k = first..last: one slice, or two when the range wraps past sector 0
    # (fewer than n sectors, so it wraps at most once). The max is taken over Python floats:
    # half the cost of a max over numpy scalars.
    lo, hi = first % n, last % n
    if lo <= hi:
        ahead = spod[lo:hi + 1]
        return float(max(ahead.tolist() if isinstance(ahead, np.ndarray) else ahead))
    high, low = spod[lo:], spod[:hi + 1]
    if isinstance(spod, np.ndarray):
        high, low = high.tolist(), low.tolist()
    return float(max(max(high), max(low)))


def speed_law(spod: np.ndarray, heading_rad: float, theta_steer_rad: float, robot: RobotParams,
              vfh: VfhParams, steering: SteeringParams) -> float:
    """Forward speed [m/s] for this step, in [0, robot.max_speed_m_s].

    v = v_min + (v_max - v_min) * f_density * f_heading, where
    f_density = clip(1 - h_ahead / (slow_density_threshold_factor * threshold), 0, 1) with h_ahead
        the largest SPOD within +/-22.5 deg of the heading (`density_ahead`): full speed in the
        clear, the floor once the density ahead reaches factor x the VFH threshold;
    f_heading = (1 + cos(pi e / e_slow)) / 2 with e = |theta_steer - heading|: 1 on course,
        falling smoothly to 0 (the floor) at e_slow = slow_heading_error_rad;
    and v = 0 (rotate in place) when e > e_slow. Non-increasing in both density and error.
    """
    theta_steer = _finite("theta_steer_rad", theta_steer_rad)
    heading = _finite("heading_rad", heading_rad)
    spod = np.asarray(spod, dtype=float)
    if spod.ndim != 1 or spod.size == 0:
        raise SteeringInputError(f"spod: must be a 1-D array of sector densities, got {spod.shape}")
    return speed_law_unchecked(spod, heading, theta_steer, robot, vfh, steering)


def speed_law_unchecked(spod: Sequence[float], heading_rad: float, theta_steer_rad: float,
                        robot: RobotParams, vfh: VfhParams, steering: SteeringParams) -> float:
    """`speed_law` without checks: finite float angles, spod a non-empty float array or list."""
    error = abs(wrap_to_pi(theta_steer_rad - heading_rad))
    if error > steering.slow_heading_error_rad:
        return 0.0
    v_max = robot.max_speed_m_s
    v_min = min(steering.min_speed_m_s, v_max)
    h_ahead = density_ahead_unchecked(spod, heading_rad)
    f_density = min(max(1.0 - h_ahead / (steering.slow_density_threshold_factor
                                         * vfh.threshold), 0.0), 1.0)
    f_heading = 0.5 * (1.0 + math.cos(math.pi * error / steering.slow_heading_error_rad))
    return v_min + (v_max - v_min) * f_density * f_heading


@numba.njit(cache=True, nogil=True)
def speed_law_kernel(spod: np.ndarray, heading_rad: float, theta_steer_rad: float,
                     v_max_m_s: float, v_min_m_s: float, slow_heading_error_rad: float,
                     slow_density: float, half_width_rad: float) -> float:
    """`speed_law_unchecked` for a (n_sectors,) float array, as one kernel call.

    Same operations in the same order (Python's float % and min/max semantics, libm cos):
    bit-identical. v_min_m_s = min(min_speed_m_s, v_max_m_s); slow_density =
    slow_density_threshold_factor * threshold; half_width_rad: AHEAD_HALF_WIDTH_RAD.
    """
    error = abs((theta_steer_rad - heading_rad + math.pi) % TWO_PI - math.pi)
    if error > slow_heading_error_rad:
        return 0.0
    # density_ahead_unchecked: the largest spod over the sectors k % n, k = first..last
    n = spod.shape[0]
    alpha = TWO_PI / n
    first = math.ceil((heading_rad - half_width_rad) / alpha - 0.5 - 1e-9)
    last = math.floor((heading_rad + half_width_rad) / alpha - 0.5 + 1e-9)
    if last < first:
        h_ahead = 0.0
    else:
        if last - first + 1 >= n:
            first, last = 0, n - 1
        h_ahead = spod[first % n]
        for k in range(first + 1, last + 1):
            h_ahead = _py_max(h_ahead, spod[k % n])
    f_density = _py_min(_py_max(1.0 - h_ahead / slow_density, 0.0), 1.0)
    f_heading = 0.5 * (1.0 + math.cos(math.pi * error / slow_heading_error_rad))
    return v_min_m_s + (v_max_m_s - v_min_m_s) * f_density * f_heading


def speed_law_constants(robot: RobotParams, vfh: VfhParams, steering: SteeringParams
                        ) -> tuple[float, float, float, float, float]:
    """(v_max_m_s, v_min_m_s, slow_heading_error_rad, slow_density, half_width_rad): the
    parameters of `speed_law_kernel`, computed as speed_law_unchecked computes them."""
    v_max = robot.max_speed_m_s
    return (v_max, min(steering.min_speed_m_s, v_max), steering.slow_heading_error_rad,
            steering.slow_density_threshold_factor * vfh.threshold, AHEAD_HALF_WIDTH_RAD)


def proximity_factor(nearest_m: np.ndarray, robot: RobotParams, radius_m: float,
                     steering: SteeringParams) -> float:
    """Speed factor in (0, 1] from the nearest occupied cell in each front wedge.

    nearest_m: (8,) distance [m] from the VCP to the nearest occupied cell inside the collision
    radius per robot-relative wedge (nav.vfh.SectorOccupancy.nearest_m; inf = none). With
    r0 = robot radius + stop_margin_m, span = radius_m - r0 and
    g(d, floor) = floor + (1 - floor) * clip((d - r0) / span, 0, 1):
    factor = min(g(d_ahead, ahead_speed_factor), g(d_side, side_speed_factor)) over the four
    wedges within +/-45 deg (ahead) and the outer four (beside): the robot slows as it nears
    something, most for what is ahead, but never stops here: stopping is the free-path cap's job
    (free_path_speed_cap), which knows whether the body would actually touch it. 1 when nothing
    is inside the radius.
    """
    nearest = np.asarray(nearest_m, dtype=float)
    if nearest.shape != (8,):
        raise SteeringInputError(f"nearest_m: must have shape (8,), got {nearest.shape}")
    return proximity_factor_list(nearest.tolist(), robot, radius_m, steering)


def proximity_factor_list(nearest_m: list[float], robot: RobotParams, radius_m: float,
                          steering: SteeringParams) -> float:
    """`proximity_factor` on a list of 8 floats, without checks."""
    r0 = robot.radius_m + steering.stop_margin_m
    span = max(radius_m - r0, 1e-6)
    factor = 1.0
    for distance, floor in ((min(nearest_m[2:6]), steering.ahead_speed_factor),
                            (min(min(nearest_m[:2]), min(nearest_m[6:])),
                             steering.side_speed_factor)):
        if distance < radius_m:
            closeness = min(max((distance - r0) / span, 0.0), 1.0)
            factor = min(factor, floor + (1.0 - floor) * closeness)
    return factor


def free_path_speed_cap(free_path_m: float, steering: SteeringParams) -> float:
    """Speed cap [m/s] from the free straight path ahead of the body (PolarHistogram.free_path_m):
    free_path_gain_per_s * (free_path - stop_margin_m), 0 once the path is shorter than the
    margin, so the robot stops before touching what it is heading for and turns in place."""
    return max(free_path_m - steering.stop_margin_m, 0.0) * steering.free_path_gain_per_s


def motion_command(heading_rad: float, theta_steer_rad: float, speed_m_s: float,
                   robot: RobotParams, steering: SteeringParams) -> MotionCommand:
    """Proportional heading controller and inverse kinematics (2.5, 2.6).

    omega = heading_gain_per_s * wrap(theta_steer - heading), clipped to +/-max_omega_rad_s;
    left = v - omega W / 2, right = v + omega W / 2. When a wheel would exceed max_speed_m_s both
    wheels (and so v and omega) are scaled by the same factor, keeping the turn radius.
    """
    return motion_command_unchecked(_finite("heading_rad", heading_rad),
                                    _finite("theta_steer_rad", theta_steer_rad),
                                    _finite("speed_m_s", speed_m_s), robot, steering)


def motion_command_unchecked(heading_rad: float, theta_steer_rad: float, speed_m_s: float,
                             robot: RobotParams, steering: SteeringParams) -> MotionCommand:
    """`motion_command` for finite float inputs, without checks."""
    left, right, v, omega = wheel_speeds_kernel(
        heading_rad, theta_steer_rad, speed_m_s, robot.max_speed_m_s, robot.max_omega_rad_s,
        steering.heading_gain_per_s, robot.wheelbase_m)
    return frozen_from_dict(MotionCommand, {"left_m_s": left, "right_m_s": right, "v_m_s": v,
                                           "omega_rad_s": omega, "stop": False})


@numba.njit(cache=True, nogil=True)
def wheel_speeds_kernel(heading_rad: float, theta_steer_rad: float, speed_m_s: float,
                        max_speed_m_s: float, max_omega_rad_s: float, heading_gain_per_s: float,
                        wheelbase_m: float) -> tuple[float, float, float, float]:
    """(left, right, v, omega) of `motion_command` (2.5, 2.6), as one kernel call.

    The operations of the Python form it replaced in the same order (Python's float % and
    min/max semantics): bit-identical (tests/nav/test_fast_round2.py keeps that form).
    """
    error = (theta_steer_rad - heading_rad + math.pi) % TWO_PI - math.pi
    v = _py_min(_py_max(speed_m_s, -max_speed_m_s), max_speed_m_s)
    omega = heading_gain_per_s * error
    omega = _py_min(_py_max(omega, -max_omega_rad_s), max_omega_rad_s)
    half_track = wheelbase_m / 2.0
    left, right = v - omega * half_track, v + omega * half_track
    peak = _py_max(abs(left), abs(right))
    if peak > max_speed_m_s:
        scale = max_speed_m_s / peak
        left, right, v, omega = left * scale, right * scale, v * scale, omega * scale
    return left, right, v, omega
