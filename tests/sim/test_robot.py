"""SimRobot physics: limits, exact arcs, encoder ticks by hand, collisions that stop the robot."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from nav.params import NavParams, RobotParams
from nav.types import MotionCommand, Pose2D
from sim.params import SimParams
from sim.robot import SimRobot, arc_step
from tests.sim.test_sensors import WallWorld

EXACT = dict(wheel_radius_error_left=0.0, wheel_radius_error_right=0.0, wheelbase_error=0.0,
             wheel_slip_sigma=0.0)


def _robot(world, sim=None, robot=None, start=None, seed=0):
    start = start or Pose2D(0.0, 0.0, 0.0)
    nav = NavParams(robot=robot or RobotParams())
    scenario = SimpleNamespace(start=start, nav=nav, sim=sim or SimParams(**EXACT),
                               gps_receivers=[])
    return SimRobot(scenario, world, np.random.default_rng(seed))


def _drive(robot, left, right, seconds, dt=0.1):
    for _ in range(round(seconds / dt)):
        robot.apply(MotionCommand(left, right, 0.5 * (left + right), 0.0))
        robot.advance(dt)


def test_arc_step_quarter_circle():
    # v = 1 m/s, w = pi/2 rad/s for 1 s: a quarter circle of radius 2/pi from the origin
    x, y, h = arc_step(0.0, 0.0, 0.0, 1.0, math.pi / 2, 1.0)
    r = 2 / math.pi
    assert (x, y) == pytest.approx((r, r), abs=1e-12)
    assert h == pytest.approx(math.pi / 2)


def test_straight_move_ticks_by_hand_with_accel_limit():
    robot = _robot(WallWorld())
    _drive(robot, 0.3, 0.3, 1.0)
    # ramp 0 -> 0.3 m/s at 1 m/s^2 takes 0.3 s: travel = 0.3 * 1.0 - 0.5 * 0.3 * 0.3 = 0.255 m
    assert robot.true_pose.x_m == pytest.approx(0.255, abs=1e-9)
    assert robot.true_pose.y_m == pytest.approx(0.0, abs=1e-12)
    assert robot.path_length_m == pytest.approx(0.255, abs=1e-9)
    mpt = 2 * math.pi * 0.05 / (500 * 19.0)
    frame = robot.sense(1.0)
    assert frame.ticks_left == frame.ticks_right == math.floor(0.255 / mpt) == 7711


def test_ticks_wrap_at_counter_bits():
    robot = _robot(WallWorld())
    _drive(robot, 0.3, 0.3, 8.0)
    # 0.3 * 8 - 0.045 = 2.355 m = 71213.9 ticks -> modulo 2**16
    mpt = 2 * math.pi * 0.05 / (500 * 19.0)
    expected = math.floor(2.355 / mpt) % 65536
    assert robot.sense(8.0).ticks_left == expected == 5677


def test_true_wheel_radius_error_moves_farther_than_the_ticks_say():
    sim = SimParams(wheel_radius_error_left=0.01, wheel_radius_error_right=0.01,
                    wheelbase_error=0.0, wheel_slip_sigma=0.0)
    robot = _robot(WallWorld(), sim=sim)
    _drive(robot, 0.3, 0.3, 1.0)
    assert robot.true_pose.x_m == pytest.approx(0.255 * 1.01, abs=1e-9)
    assert robot.sense(1.0).ticks_left == 7711  # encoders count rotation at nominal geometry


def test_speed_and_turn_rate_limits():
    robot = _robot(WallWorld(), robot=RobotParams(max_accel_m_s2=100.0))
    _drive(robot, 5.0, 5.0, 0.5)
    assert robot.wheel_speeds_m_s == pytest.approx((0.6, 0.6))
    spin = _robot(WallWorld(), robot=RobotParams(max_accel_m_s2=100.0))
    _drive(spin, -1.0, 1.0, 1.0)
    # |w| <= 2.5 rad/s: wheel speeds +-0.5 * 2.5 * 0.30 = +-0.375 m/s
    assert spin.wheel_speeds_m_s == pytest.approx((-0.375, 0.375))
    assert spin.true_pose.x_m == pytest.approx(0.0, abs=1e-12)


def test_robot_stops_at_wall_and_counts_one_collision_per_contact():
    robot = _robot(WallWorld(wall_x_m=1.0))
    _drive(robot, 0.5, 0.5, 5.0)
    x = robot.true_pose.x_m
    assert x + 0.2 < 1.0  # never inside the wall
    assert x > 0.75  # it did drive up to it (one sub-step short at most)
    assert robot.collisions == 1
    assert robot.wheel_speeds_m_s == (0.0, 0.0)
    _drive(robot, 0.5, 0.5, 2.0)  # pushing on does not count again
    assert robot.collisions == 1
    _drive(robot, -0.3, -0.3, 1.0)  # back off, then hit it again: a second episode
    _drive(robot, 0.5, 0.5, 3.0)
    assert robot.collisions == 2


def test_no_tunnelling_through_a_thin_wall_with_long_steps():
    # 2-s control period, 1 configured sub-step: a single step could jump 1 m over a 1-cm slab
    sim = SimParams(physics_substeps=1, control_rate_hz=0.5, **EXACT)
    robot = _robot(WallWorld(thin_wall=(1.0, 1.01)), sim=sim, start=Pose2D(0.55, 0.0, 0.0))
    _drive(robot, 0.6, 0.6, 2.0, dt=2.0)
    assert robot.true_pose.x_m < 1.0 - 0.2
    assert robot.collisions == 1


def test_bad_command_and_dt_are_rejected():
    robot = _robot(WallWorld())
    with pytest.raises(ValueError, match="command"):
        robot.apply(MotionCommand(float("nan"), 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="dt_s"):
        robot.advance(0.0)


def test_sense_frame_shape_and_stop_command():
    robot = _robot(WallWorld(wall_x_m=1.0))
    frame = robot.sense(0.0)
    assert len(frame.sonar_range_m) == 8 and len(frame.ir_range_m) == 8
    assert frame.gps_counts is None  # no receivers in this scenario
    assert frame.compass_heading_rad is not None
    robot.apply(MotionCommand(0.3, 0.3, 0.3, 0.0))
    robot.advance(0.1)
    robot.apply(MotionCommand.halt())
    for _ in range(5):
        robot.advance(0.1)
    assert robot.wheel_speeds_m_s == (0.0, 0.0)


def test_robot_overlapped_by_a_human_may_back_out_but_not_push_in():
    # a human (r = 0.25 m) walked to 0.4 m from the centre: 0.05 m overlap with the 0.2 m body
    world = WallWorld(humans_xy=[(0.4, 0.0)])
    robot = _robot(world)
    _drive(robot, 0.3, 0.3, 0.5)
    assert robot.true_pose.x_m == 0.0 and robot.collisions == 1  # forward: refused
    _drive(robot, -0.3, -0.3, 1.0)
    assert robot.true_pose.x_m < -0.1  # backing away is allowed
    assert robot.collisions == 1


def test_steady_arc_matches_the_exact_arc():
    # wheel speeds 0.2 / 0.4 m/s on the 0.30 m wheelbase: v = 0.3 m/s, w = 2/3 rad/s
    robot = _robot(WallWorld())
    _drive(robot, 0.2, 0.4, 1.0)  # reach the steady speeds first
    p = robot.true_pose
    _drive(robot, 0.2, 0.4, 2.0)
    x, y, h = arc_step(p.x_m, p.y_m, p.heading_rad, 0.3, 0.2 / 0.3, 2.0)
    q = robot.true_pose
    assert (q.x_m, q.y_m, q.heading_rad) == pytest.approx((x, y, h), abs=1e-9)
    # radius v / w = 0.45 m: the chord of a 4/3-rad turn is 2 * 0.45 * sin(2/3)
    assert math.dist((p.x_m, p.y_m), (q.x_m, q.y_m)) == pytest.approx(0.9 * math.sin(2 / 3))
