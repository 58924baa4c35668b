"""Dead reckoning (paper 2.12-2.18): tick arithmetic and the midpoint update, by hand."""

import math

import numpy as np
import pytest

from nav.odometry import DeadReckoning, OdometryError, midpoint_update, tick_delta
from nav.params import RobotParams
from nav.types import Pose2D

ROBOT = RobotParams()  # r = 0.05 m, P = 500, G = 19, W = 0.30 m, 16-bit counters


def test_metres_per_tick_2_17():
    assert ROBOT.metres_per_tick == pytest.approx(2 * math.pi * 0.05 / (500 * 19))


@pytest.mark.parametrize("prev, now, expected", [
    (100, 350, 250),
    (350, 100, -250),
    (65530, 5, 11),  # forward through the wrap: 6 ticks to 65536, then 5
    (5, 65530, -11),  # backward through the wrap
    (0, 32768, 32768),  # exactly half the range reads as forward
    (0, 32769, -32767),  # more than half is a wrap
])
def test_tick_delta_wraps_16_bits(prev, now, expected):
    assert tick_delta(prev, now, 16) == expected


def test_tick_delta_8_bits():
    assert tick_delta(250, 3, 8) == 9
    assert tick_delta(3, 250, 8) == -9


def test_midpoint_update_arc():
    # dl = 0.1, dr = 0.2, W = 0.3: distance 0.15 m, turn 1/3 rad, midpoint heading 1/6 rad
    pose = midpoint_update(np.array([1.0, 2.0, 0.0]), 0.1, 0.2, 0.3)
    assert pose == pytest.approx([1.0 + 0.15 * math.cos(1 / 6), 2.0 + 0.15 * math.sin(1 / 6), 1 / 3])


def test_straight_1000_ticks():
    dr = DeadReckoning(ROBOT)
    dr.reset(Pose2D(0.0, 0.0, 0.0))
    assert dr.update(40000, 40000) == (0.0, 0.0)  # first update: baseline only
    d_left, d_right = dr.update(41000, 41000)
    expected = 2 * math.pi * 0.05 * 1000 / 9500  # 0.0330694 m
    assert d_left == pytest.approx(expected)
    assert d_right == pytest.approx(expected)
    pose = dr.pose
    assert (pose.x_m, pose.y_m, pose.heading_rad) == pytest.approx((expected, 0.0, 0.0))


def test_straight_along_heading_across_wrap():
    dr = DeadReckoning(ROBOT)
    dr.reset(Pose2D(1.0, 1.0, math.pi / 2))
    dr.update(65000, 65000)
    dr.update(464, 464)  # 65000 + 1000 = 66000 = 464 mod 65536
    expected = 2 * math.pi * 0.05 * 1000 / 9500
    pose = dr.pose
    assert (pose.x_m, pose.y_m) == pytest.approx((1.0, 1.0 + expected))


def test_pure_rotation():
    # right +N, left -N: da = 2 N m / W, no translation. Choose N so that da = pi/2.
    n_ticks = 3562  # 2 * 3562 * 3.307e-5 / 0.3 = 0.78531... rad
    dr = DeadReckoning(ROBOT)
    dr.reset(Pose2D(2.0, 3.0, 0.0))
    dr.update(10000, 10000)
    dr.update(10000 - n_ticks, 10000 + n_ticks)
    turn = 2 * n_ticks * (2 * math.pi * 0.05 / 9500) / 0.3
    pose = dr.pose
    assert pose.x_m == pytest.approx(2.0, abs=1e-15)
    assert pose.y_m == pytest.approx(3.0, abs=1e-15)
    assert pose.heading_rad == pytest.approx(turn)
    assert turn == pytest.approx(0.7853, abs=1e-3)


def test_reset_sets_new_baseline():
    dr = DeadReckoning(ROBOT)
    dr.update(0, 0)
    dr.update(500, 500)
    dr.reset(Pose2D(0.0, 0.0, 0.0))
    assert dr.update(9000, 100) == (0.0, 0.0)
    assert dr.pose == Pose2D(0.0, 0.0, 0.0)


@pytest.mark.parametrize("left, right, field", [
    (math.nan, 0, "ticks_left"),
    (0, math.inf, "ticks_right"),
    (1.5, 0, "ticks_left"),
    ("12", 0, "ticks_left"),
    (0, None, "ticks_right"),
])
def test_bad_ticks_name_the_field(left, right, field):
    dr = DeadReckoning(ROBOT)
    with pytest.raises(OdometryError, match=f"^{field}:"):
        dr.update(left, right)
    assert issubclass(OdometryError, ValueError)


def test_integral_floats_and_numpy_ints_are_counts():
    dr = DeadReckoning(ROBOT)
    dr.update(np.int32(10), 10.0)
    d_left, d_right = dr.update(np.uint16(20), 20.0)
    assert d_left == pytest.approx(10 * ROBOT.metres_per_tick)
    assert d_right == pytest.approx(10 * ROBOT.metres_per_tick)


def test_bad_pose_and_params():
    with pytest.raises(OdometryError, match="^pose.heading_rad:"):
        DeadReckoning(ROBOT).reset(Pose2D(0.0, 0.0, math.nan))
    with pytest.raises(ValueError, match="^wheelbase_m:"):
        DeadReckoning(RobotParams(wheelbase_m=-1.0))
    with pytest.raises(OdometryError, match="^d_right_m:"):
        midpoint_update(np.zeros(3), 0.1, math.nan, 0.3)
