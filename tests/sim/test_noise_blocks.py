"""NormalBlocks: standard normal draws taken a block at a time must be the very numbers, in the
same order, that one `standard_normal(n)` call per request returns; and the sensors and the
robot that use it (RangeSensors and Compass with own_rng, the slip stream) read exactly what
they read with plain calls."""

from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks.worlds import named_scenario
from nav.types import MotionCommand
from sim.params import SimParams
from sim.robot import SimRobot
from sim.sensors import Compass, NormalBlocks, RangeSensors, SensorRngs
from sim.world import World
from tests.sim.test_sensors import ROBOT, WallWorld


@pytest.mark.parametrize("block", [1, 5, 16, 256])
def test_blocks_hand_out_the_calls_values_in_order(block: int) -> None:
    plain, blocked = np.random.default_rng(3), np.random.default_rng(3)
    blocks = NormalBlocks(blocked, block)
    sizes = [16, 1, 2, 16, 7, 300, 16, 1, 1, 2] * 20  # across many refills, some > block
    for k, n in enumerate(sizes):
        want = plain.standard_normal(n)
        if k % 3 == 2:
            got = np.array(blocks.take_floats(n))
        elif n == 1 and k % 2:
            got = np.array([blocks.take_float()])
        else:
            got = blocks.take(n)
        assert got.dtype == np.float64 and got.shape == (n,)
        np.testing.assert_array_equal(got, want)  # bit for bit
    assert type(blocks.take_float()) is float
    with pytest.raises(ValueError, match="block: must be an integer > 0"):
        NormalBlocks(plain, 0)


def test_handed_out_values_are_read_only() -> None:
    values = NormalBlocks(np.random.default_rng(0), 8).take(4)
    with pytest.raises(ValueError):
        values[0] = 1.0


def test_range_sensors_and_compass_read_the_same_with_blocks() -> None:
    world = WallWorld(wall_x_m=2.0)
    sim = SimParams()
    plain = RangeSensors(ROBOT, sim, np.random.default_rng(8))
    blocked = RangeSensors(ROBOT, sim, np.random.default_rng(8), own_rng=True)
    compass_plain = Compass(sim, np.random.default_rng(9))
    compass_blocked = Compass(sim, np.random.default_rng(9), own_rng=True)
    for k in range(100):  # 100 reads of 16 values: several 256-draw blocks
        heading = 0.01 * k
        assert blocked.read(world, 0.1 * k, 0.0, heading, 0.1 * k) == \
            plain.read(world, 0.1 * k, 0.0, heading, 0.1 * k)
        assert compass_blocked.read(heading, 0.1 * k) == compass_plain.read(heading, 0.1 * k)
    # with specular misses the uniform draws interleave with the noise: no blocks then
    specular = SimParams(sonar_specular_miss_prob=0.5)
    assert RangeSensors(ROBOT, specular, np.random.default_rng(8), own_rng=True)._noise is None


class PlainDraws:
    """NormalBlocks' interface drawing call by call: the robot as it was before blocks."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def take(self, n: int) -> np.ndarray:
        return self.rng.standard_normal(n)

    def take_floats(self, n: int) -> list[float]:
        return self.rng.standard_normal(n).tolist()

    def take_float(self) -> float:
        return float(self.rng.standard_normal())


def test_robot_with_blocks_senses_and_moves_as_with_plain_draws() -> None:
    """SimRobot's frames and slip-driven motion equal those of the same robot drawing each
    stream call by call (ranges 16 normals a frame, compass one, slip two a period)."""
    scenario = named_scenario("default")
    scenario.humans = []
    world = World.from_scenario(scenario)
    robots = [SimRobot(scenario, world, SensorRngs.from_seed_sequence(np.random.SeedSequence(4)))
              for _ in range(2)]
    plain = robots[1]
    plain.ranges._noise = PlainDraws(plain.rngs.ranges)
    plain.compass._noise = PlainDraws(plain.rngs.compass)
    plain._slip_noise = PlainDraws(plain.rngs.slip)
    assert isinstance(robots[0].ranges._noise, NormalBlocks)
    commands = [MotionCommand(0.30, 0.34, 0.32, 0.13), MotionCommand(0.4, 0.1, 0.25, -1.0)]
    moved = 0.0
    for k in range(120):
        frames = [robot.sense(0.1 * k) for robot in robots]
        assert frames[0] == frames[1], k
        for robot in robots:
            robot.apply(commands[(k // 30) % 2])
            robot.advance(0.1, time_s=0.1 * k)
        assert robots[0].true_pose == robots[1].true_pose, k
        assert robots[0].collisions == robots[1].collisions
        moved = robots[0].path_length_m
    assert moved > 1.0  # the robot drove (slip mattered) and its sonars saw walls
    assert any(math.isfinite(r) for r in frames[0].sonar_range_m)
