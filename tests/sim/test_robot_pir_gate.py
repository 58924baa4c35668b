"""SimRobot.sense's PIR gate: with few humans it asks the detectors (PirSensors.read) only when
a human centre lies within pir_max_range_m + sensor_offset_m of the body centre. The flags must
be exactly those of PirSensors.read at every pose: far, near, and a hair inside and outside
the reach along a detector's axis (where a detector does fire)."""

from __future__ import annotations

import math

import numpy as np

from nav.types import Pose2D
from sim.robot import PIR_GATE_MARGIN_M, SimRobot
from sim.scenario import Human, Scenario, WallObstacle
from sim.sensors import SensorRngs
from sim.world import World


def _robot() -> tuple[SimRobot, World]:
    humans = [Human(path=[(2.0, 2.0), (8.0, 2.0)], speed_m_s=0.6, mode="pingpong"),
              Human(path=[(5.0, 8.0), (5.0, 3.0)], speed_m_s=0.4, mode="loop")]
    sc = Scenario(bounds_m=(0.0, 0.0, 10.0, 10.0), start=Pose2D(1.0, 1.0, 0.0),
                  goal=(9.0, 9.0), obstacles=[WallObstacle(3.0, 6.0, 7.0, 6.0, 0.1)],
                  humans=humans)
    world = World.from_scenario(sc)
    return SimRobot(sc, world, SensorRngs.from_seed_sequence(np.random.SeedSequence(4))), world


def _place(robot: SimRobot, x: float, y: float, h: float) -> None:
    robot._x, robot._y, robot._h = x, y, h


def test_gate_gives_the_detectors_flags_at_random_poses():
    robot, world = _robot()
    rng = np.random.default_rng(11)
    reach_m = robot.robot.pir_max_range_m + robot.robot.sensor_offset_m
    gated = fired = 0
    for k in range(600):
        t = 0.1 * k
        x, y, h = rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5), rng.uniform(-math.pi, math.pi)
        _place(robot, x, y, h)
        expected = robot.pir.read(world, x, y, h, t)
        humans = world.human_positions(t)
        assert robot.sense(t).pir_detected == expected
        assert robot.sense(t, humans).pir_detected == expected  # the caller's positions
        nearest = min(math.hypot(hx - x, hy - y) for hx, hy in humans.tolist())
        gated += nearest > reach_m
        fired += any(expected)
    assert gated > 100 and fired > 50  # both sides of the gate are exercised


def test_gate_keeps_a_human_just_inside_the_reach_of_a_detector():
    robot, world = _robot()
    r = robot.robot
    off, max_m = r.sensor_offset_m, r.pir_max_range_m
    t = 1.0
    hx, hy = world.human_positions(t)[0].tolist()
    axis = r.pir_angles_rad[0]
    for slack_m, fires in ((-1e-9, True), (1e-9, False), (2.0 * PIR_GATE_MARGIN_M, False)):
        # the robot placed east of the human, who lies on detector 0's axis, off + max_m +
        # slack away (nothing between them)
        direction = math.pi
        h = direction - axis
        d = off + max_m + slack_m
        x, y = hx - d * math.cos(direction), hy - d * math.sin(direction)
        _place(robot, x, y, h)
        expected = robot.pir.read(world, x, y, h, t)
        assert expected[0] is fires  # the detector's own answer at the edge of its range
        assert robot.sense(t).pir_detected == expected
