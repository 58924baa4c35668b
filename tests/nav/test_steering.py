"""Steering: (3.1), human weighting, nearest-first, speed law and heading controller."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.params import RobotParams, SteeringParams, VfhParams
from nav.steering import (
    SteeringInputError,
    density_ahead,
    free_path_speed_cap,
    human_weighting,
    motion_command,
    nearest_obstacle_bits,
    path_correction,
    proximity_factor,
    speed_law,
    steer_heading,
)

ROBOT = RobotParams()  # max 0.6 m/s, 2.5 rad/s, wheelbase 0.3 m
VFH = VfhParams()  # threshold 500
STEER = SteeringParams()  # radius 0.8 m, gains 1.5, heading gain 2.5/s, floor 0.05 m/s


def test_theta_steer_is_target_plus_correction_wrapped():
    assert steer_heading(0.5, 0.3) == pytest.approx(0.8)
    assert steer_heading(3.0, 0.5) == pytest.approx(3.5 - 2 * math.pi)
    with pytest.raises(SteeringInputError, match="correction_rad"):
        steer_heading(0.0, math.nan)


def test_a_human_enlarges_radius_and_correction():
    assert human_weighting((0, 0), STEER) == (0.8, 1.0)
    assert human_weighting((1, 0), STEER) == pytest.approx((1.2, 1.5))
    assert human_weighting((0, 1), STEER) == pytest.approx((1.2, 1.5))
    with pytest.raises(SteeringInputError, match="human_bits"):
        human_weighting((1, 0, 0), STEER)


def test_correction_is_zero_outside_the_radius_and_weighted_inside():
    twenty = math.radians(20)
    assert path_correction(twenty, False, 1.5) == 0.0
    assert path_correction(twenty, True) == pytest.approx(twenty)
    assert path_correction(-twenty, True, 1.5) == pytest.approx(-math.radians(30))
    assert path_correction(math.radians(150), True, 1.5) == pytest.approx(math.pi)  # clipped


def test_nearest_obstacle_first_keeps_only_the_nearest_cluster():
    bits = np.array([1, 1, 0, 0, 0, 0, 1, 1])
    nearest = np.array([0.9, 1.0, math.inf, math.inf, math.inf, math.inf, 0.4, 0.55])
    assert list(nearest_obstacle_bits(bits, nearest)) == [0, 0, 0, 0, 0, 0, 1, 1]
    assert list(nearest_obstacle_bits(bits, nearest, depth_m=0.6)) == [1, 1, 0, 0, 0, 0, 1, 1]
    assert not nearest_obstacle_bits(np.zeros(8), nearest).any()


def test_density_ahead_takes_the_sectors_within_22_5_deg_of_the_heading():
    spod = np.zeros(72)
    spod[3] = 300.0  # centre 17.5 deg: inside
    spod[5] = 900.0  # centre 27.5 deg: outside
    assert density_ahead(spod, 0.0) == 300.0
    spod[71] = 400.0  # centre 357.5 deg = -2.5 deg: wraps around
    assert density_ahead(spod, 0.0) == 400.0
    assert density_ahead(spod, math.radians(27.5)) == 900.0


def test_speed_law_by_hand():
    clear = np.zeros(72)
    assert speed_law(clear, 0.0, 0.0, ROBOT, VFH, STEER) == pytest.approx(0.6)
    # density ahead = threshold with factor 16: f = 1 - 500 / 8000 = 0.9375
    dense = np.zeros(72)
    dense[0] = 500.0
    assert speed_law(dense, 0.0, 0.0, ROBOT, VFH, STEER) == pytest.approx(0.05 + 0.55 * 0.9375)
    # heading error 45 deg of a 90 deg fall: f = (1 + cos(pi / 2)) / 2 = 0.5
    assert speed_law(clear, 0.0, math.radians(45), ROBOT, VFH, STEER) == pytest.approx(0.325)
    assert speed_law(clear, 0.0, math.radians(90), ROBOT, VFH, STEER) == pytest.approx(0.05)
    assert speed_law(clear, 0.0, math.radians(91), ROBOT, VFH, STEER) == 0.0  # rotate in place
    very_dense = np.full(72, 9000.0)
    assert speed_law(very_dense, 0.0, 0.0, ROBOT, VFH, STEER) == pytest.approx(0.05)


def test_speed_law_is_monotonic_and_bounded():
    errors = np.radians(np.linspace(0.0, 180.0, 91))
    densities = np.linspace(0.0, 2000.0, 41)
    table = np.array([[speed_law(np.full(72, h), 0.0, e, ROBOT, VFH, STEER) for e in errors]
                      for h in densities])
    assert table.max() <= ROBOT.max_speed_m_s + 1e-12 and table.min() >= 0.0
    assert (np.diff(table, axis=0) <= 1e-12).all()  # more density: never faster
    assert (np.diff(table, axis=1) <= 1e-12).all()  # more heading error: never faster
    assert table[0, 0] == pytest.approx(0.6) and table[-1, 0] < table[0, 0]


def test_motion_command_steer_left_makes_the_right_wheel_faster():
    cmd = motion_command(0.0, 0.2, 0.3, ROBOT, STEER)
    omega = 2.5 * 0.2
    assert cmd.omega_rad_s == pytest.approx(omega)
    assert cmd.left_m_s == pytest.approx(0.3 - omega * 0.15)
    assert cmd.right_m_s == pytest.approx(0.3 + omega * 0.15)
    assert cmd.right_m_s > cmd.left_m_s
    right_turn = motion_command(0.0, -0.2, 0.3, ROBOT, STEER)
    assert right_turn.left_m_s > right_turn.right_m_s
    straight = motion_command(1.0, 1.0, 0.3, ROBOT, STEER)
    assert straight.left_m_s == straight.right_m_s == pytest.approx(0.3)


def test_motion_command_wraps_the_error_and_clips_omega():
    # heading 170 deg, steer -170 deg: the short way is +20 deg (left)
    cmd = motion_command(math.radians(170), math.radians(-170), 0.0, ROBOT, STEER)
    assert cmd.omega_rad_s == pytest.approx(2.5 * math.radians(20))
    spin = motion_command(0.0, 3.0, 0.0, ROBOT, STEER)  # 2.5 * 3 = 7.5 -> 2.5 rad/s
    assert spin.omega_rad_s == pytest.approx(2.5)
    assert spin.left_m_s == pytest.approx(-0.375) and spin.right_m_s == pytest.approx(0.375)


def test_motion_command_scales_both_wheels_when_one_exceeds_max_speed():
    cmd = motion_command(0.0, 3.0, 0.6, ROBOT, STEER)  # left 0.225, right 0.975 before scaling
    scale = 0.6 / 0.975
    assert cmd.right_m_s == pytest.approx(0.6)
    assert cmd.left_m_s == pytest.approx(0.225 * scale)
    assert cmd.v_m_s == pytest.approx(0.6 * scale)
    assert cmd.omega_rad_s == pytest.approx(2.5 * scale)
    # the (v, omega) stay consistent with the wheels: v = (l + r) / 2, omega = (r - l) / W
    assert cmd.v_m_s == pytest.approx((cmd.left_m_s + cmd.right_m_s) / 2)
    assert cmd.omega_rad_s == pytest.approx((cmd.right_m_s - cmd.left_m_s) / 0.3)


def test_motion_command_rejects_nan():
    with pytest.raises(SteeringInputError, match="speed_m_s"):
        motion_command(0.0, 0.0, math.nan, ROBOT, STEER)


def test_proximity_factor_by_hand():
    # r0 = 0.2 + 0.02 = 0.22 m, span = 0.8 - 0.22 = 0.58 m; floors 0.2 ahead, 0.5 beside
    free = np.full(8, math.inf)
    assert proximity_factor(free, ROBOT, 0.8, STEER) == 1.0
    ahead = free.copy()
    ahead[3] = 0.22 + 0.58 / 2  # half way between the stop distance and the radius
    assert proximity_factor(ahead, ROBOT, 0.8, STEER) == pytest.approx(0.2 + 0.8 * 0.5)
    ahead[4] = 0.1  # inside the stop distance: the floor (stopping is the free path's job)
    assert proximity_factor(ahead, ROBOT, 0.8, STEER) == pytest.approx(0.2)
    beside = free.copy()
    beside[0] = 0.22  # at the stop distance, but beside
    assert proximity_factor(beside, ROBOT, 0.8, STEER) == pytest.approx(0.5)
    beside[0] = 0.79  # just inside the radius: almost no slowing
    assert proximity_factor(beside, ROBOT, 0.8, STEER) == pytest.approx(0.5 + 0.5 * 0.57 / 0.58)
    with pytest.raises(ValueError, match="nearest_m: must have shape"):
        proximity_factor(np.ones(3), ROBOT, 0.8, STEER)


def test_free_path_cap_stops_before_the_margin():
    # gain 1/s, margin 0.02 m
    assert free_path_speed_cap(math.inf, STEER) == math.inf
    assert free_path_speed_cap(0.52, STEER) == pytest.approx(0.5)
    assert free_path_speed_cap(0.01, STEER) == 0.0
