"""Sensor models: noise statistics for a fixed seed, ranges, PIR, compass, GPS counts, encoders.

The world here is a tiny analytic double (vertical walls x = const, circle humans) so every
expected number can be computed by hand; the closed-loop tests use the real sim.world.World.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.params import LocalizationParams, RobotParams
from sim.params import SimParams
from sim.scenario import Human
from sim.sensors import Compass, Encoders, IndoorGps, PirSensors, RangeSensors, RateGate


class WallWorld:
    """Vertical walls: the half-plane x >= wall_x is solid (and optional thin walls); humans are
    circles that hold their place but report a walking speed (human_speed_m_s each, so the PIR
    sees them). Implements the parts of sim.world.World the robot uses."""

    def __init__(self, wall_x_m: float = math.inf, humans_xy=(), human_radius_m: float = 0.25,
                 thin_wall=None, human_speed_m_s: float = 1.0):
        self.wall_x_m = wall_x_m
        self.humans_xy = np.asarray(humans_xy, dtype=float).reshape(-1, 2)
        self.human_radii = np.full(len(self.humans_xy), human_radius_m)
        self.human_speeds = np.full(len(self.humans_xy), human_speed_m_s)
        self.thin_wall = thin_wall  # (x0, x1): a solid slab x0 <= x <= x1
        self.cast_calls = 0

    def cast_rays(self, origins, angles_rad, max_range_m, time_s=0.0, include_humans=True,
                  return_incidence=False):
        self.cast_calls += 1
        origins = np.asarray(origins, dtype=float)
        c, s = np.cos(angles_rad), np.sin(angles_rad)
        dist = np.full(len(origins), math.inf)
        with np.errstate(divide="ignore", invalid="ignore"):
            walls = [self.wall_x_m] + ([self.thin_wall[0]] if self.thin_wall else [])
            for wx in walls:
                t = (wx - origins[:, 0]) / c
                dist = np.where((c > 0) & (t >= 0), np.minimum(dist, t), dist)
        if include_humans:
            for (hx, hy), hr in zip(self.humans_xy, self.human_radii, strict=True):
                ox, oy = hx - origins[:, 0], hy - origins[:, 1]
                b = ox * c + oy * s
                disc = b * b - (ox * ox + oy * oy - hr * hr)
                t = b - np.sqrt(np.maximum(disc, 0.0))
                dist = np.where((disc >= 0) & (t >= 0), np.minimum(dist, t), dist)
        dist = np.where(dist <= max_range_m, dist, math.inf)
        if return_incidence:
            return dist, np.abs(np.asarray(angles_rad, dtype=float))  # wall normal is -x
        return dist

    def human_positions(self, time_s):
        return self.humans_xy.copy()

    def human_speeds_m_s(self, time_s):
        return self.human_speeds.copy()

    def clearance(self, xy, time_s):
        """(static_m, human_m) from the point to the nearest surfaces (negative inside)."""
        x, y = xy
        static = self.wall_x_m - x
        if self.thin_wall:
            x0, x1 = self.thin_wall
            static = min(static, x0 - x if x < x0 else x - x1 if x > x1 else -min(x - x0, x1 - x))
        human = math.inf
        if len(self.humans_xy):
            human = float((np.hypot(self.humans_xy[:, 0] - x, self.humans_xy[:, 1] - y)
                           - self.human_radii).min())
        return static, human


ROBOT = RobotParams()


def _single_ray_sim(**kw) -> SimParams:
    return SimParams(sonar_rays_per_cone=1, **kw)


def test_sonar_noise_statistics_at_known_wall_distance():
    # Heading so that sonar 4 (axis +11.25 deg) points straight at the wall along +x: its
    # origin sits on the body edge at x = 0.2, so the true range is 2.2 - 0.2 = 2.0 m.
    sim = _single_ray_sim()
    sensors = RangeSensors(ROBOT, sim, np.random.default_rng(1))
    heading = -ROBOT.sonar_angles_rad[4]
    world = WallWorld(wall_x_m=2.2)
    readings = np.array([sensors.read(world, 0.0, 0.0, heading, 0.0)[0][4]
                         for _ in range(2000)])
    expected_sigma = 0.02 + 0.01 * 2.0  # sigma + rel * range
    assert abs(readings.mean() - 2.0) < 4 * expected_sigma / math.sqrt(2000)
    assert readings.std() == pytest.approx(expected_sigma, rel=0.06)


def test_sonar_cone_returns_nearest_ray_and_batches_one_cast():
    sim = SimParams(sonar_rays_per_cone=7, sonar_noise_sigma_m=0.0, sonar_noise_rel=0.0)
    sensors = RangeSensors(ROBOT, sim, np.random.default_rng(0))
    world = WallWorld(wall_x_m=2.0)
    sonar, ir = sensors.read(world, 0.0, 0.0, 0.0, 0.0)
    assert world.cast_calls == 1  # all 56 sonar + 8 IR rays in one batch
    # sonar 4: axis 11.25 deg, cone rays at 11.25 + (-15, -10, ..., 15): the most frontal ray
    # is at 1.25 deg; origin on the body edge at 0.2 (cos 11.25, sin 11.25)
    axis = math.radians(11.25)
    expected = (2.0 - 0.2 * math.cos(axis)) / math.cos(math.radians(1.25))
    assert sonar[4] == pytest.approx(expected, abs=1e-12)
    # sonar 0 (axis -78.75 deg): most frontal ray -63.75 deg, range (2 - 0.2 cos)/cos = 4.2 m
    assert sonar[0] == math.inf
    assert all(r == math.inf for r in ir)  # walls beyond 0.8 m are out of IR range


def test_sonar_blind_zone_and_max_range():
    sim = _single_ray_sim(sonar_noise_sigma_m=0.0, sonar_noise_rel=0.0)
    sensors = RangeSensors(ROBOT, sim, np.random.default_rng(0))
    heading = -ROBOT.sonar_angles_rad[4]
    near = sensors.read(WallWorld(wall_x_m=0.25), 0.0, 0.0, heading, 0.0)[0][4]
    assert near == ROBOT.sonar_min_range_m  # 0.05 m true range reads as the 0.15 m minimum
    far = sensors.read(WallWorld(wall_x_m=3.3), 0.0, 0.0, heading, 0.0)[0][4]
    assert far == math.inf  # 3.1 m > sonar_max_range_m


def test_specular_miss_loses_grazing_echoes_only():
    sim = _single_ray_sim(sonar_noise_sigma_m=0.0, sonar_noise_rel=0.0,
                          sonar_specular_miss_prob=1.0, sonar_specular_max_incidence_deg=30.0)
    sensors = RangeSensors(ROBOT, sim, np.random.default_rng(0))
    sonar, _ = sensors.read(WallWorld(wall_x_m=1.0), 0.0, 0.0, 0.0, 0.0)
    # the double reports incidence = |ray angle|: sonars 3, 4 (11.25 deg) keep their echo,
    # 2, 5 (33.75 deg) lose it
    assert math.isfinite(sonar[3]) and math.isfinite(sonar[4])
    assert sonar[2] == math.inf and sonar[5] == math.inf


def test_ir_range_limits_and_noise():
    sim = SimParams(ir_noise_sigma_m=0.0)
    sensors = RangeSensors(ROBOT, sim, np.random.default_rng(0))
    heading = -ROBOT.ir_angles_rad[4]
    in_range = sensors.read(WallWorld(wall_x_m=0.9), 0.0, 0.0, heading, 0.0)[1][4]
    assert in_range == pytest.approx(0.7, abs=1e-12)
    assert sensors.read(WallWorld(wall_x_m=1.05), 0.0, 0.0, heading, 0.0)[1][4] == math.inf
    assert sensors.read(WallWorld(wall_x_m=0.25), 0.0, 0.0, heading, 0.0)[1][4] == 0.1
    noisy = RangeSensors(ROBOT, SimParams(ir_noise_sigma_m=0.01), np.random.default_rng(2))
    vals = np.array([noisy.read(WallWorld(wall_x_m=0.7), 0.0, 0.0, heading, 0.0)[1][4]
                     for _ in range(1000)])
    assert vals.mean() == pytest.approx(0.5, abs=0.002)
    assert vals.std() == pytest.approx(0.01, rel=0.1)


def test_pir_sees_a_human_never_a_wall():
    pir = PirSensors(ROBOT)
    # human at bearing ~15 deg, 1.4 m: inside the left detector's field (0..80 deg), outside
    # the right one's (-80..0 deg)
    world = WallWorld(humans_xy=[(1.5, 0.5)])
    assert pir.read(world, 0.0, 0.0, 0.0, 0.0) == (False, True)
    # mirror image -> right detector
    assert pir.read(WallWorld(humans_xy=[(1.5, -0.5)]), 0.0, 0.0, 0.0, 0.0) == (True, False)
    # a wall right in front triggers nothing
    assert pir.read(WallWorld(wall_x_m=0.5), 0.0, 0.0, 0.0, 0.0) == (False, False)
    # a human behind the wall is hidden; a human beyond pir_max_range_m is not seen
    assert pir.read(WallWorld(wall_x_m=1.0, humans_xy=[(1.5, 0.5)]), 0.0, 0.0, 0.0,
                    0.0) == (False, False)
    assert pir.read(WallWorld(humans_xy=[(3.5, 0.5)]), 0.0, 0.0, 0.0, 0.0) == (False, False)
    # behind the robot: outside both fields
    assert pir.read(WallWorld(humans_xy=[(-1.0, 0.0)]), 0.0, 0.0, 0.0, 0.0) == (False, False)


def test_pir_sees_motion_not_presence():
    """A PIR sees a change of heat: a human in the left detector's cone (the detector at
    0.2 m along +40 deg, (0.153, 0.129); the human at (1.5, 0.5) lies 1.40 m from it at
    bearing 15.4 deg, 24.6 deg off its axis) is not seen standing, and is seen walking. The
    threshold is RobotParams.pir_motion_threshold_m_s (0.2 m/s)."""
    assert ROBOT.pir_motion_threshold_m_s == 0.2
    pir = PirSensors(ROBOT)
    at = [(1.5, 0.5)]
    assert pir.read(WallWorld(humans_xy=at, human_speed_m_s=0.0), 0.0, 0.0, 0.0,
                    0.0) == (False, False)
    assert pir.read(WallWorld(humans_xy=at, human_speed_m_s=1.2), 0.0, 0.0, 0.0,
                    0.0) == (False, True)
    # just below and at the threshold
    assert pir.read(WallWorld(humans_xy=at, human_speed_m_s=0.19), 0.0, 0.0, 0.0,
                    0.0) == (False, False)
    assert pir.read(WallWorld(humans_xy=at, human_speed_m_s=0.2), 0.0, 0.0, 0.0,
                    0.0) == (False, True)
    # threshold 0: presence is enough (the model before the threshold existed)
    presence = PirSensors(RobotParams(pir_motion_threshold_m_s=0.0))
    assert presence.read(WallWorld(humans_xy=at, human_speed_m_s=0.0), 0.0, 0.0, 0.0,
                         0.0) == (False, True)


def test_pir_in_the_simulator_ignores_a_standing_human_and_sees_a_walker():
    """The World's humans: one standing at (1.5, 0.4), 28.6 deg off the left detector's axis,
    and one walking down x = 1.5 m at 1 m/s; only the walker fires its detector."""
    from sim.world import World

    standing = Human([(1.5, 0.4)], 0.0, "stand")
    walker = Human([(1.5, -0.2), (1.5, -2.2)], 1.0, "pingpong")
    world = World(np.zeros((0, 4)), np.zeros((0, 3)), [standing], (-5.0, -5.0, 5.0, 5.0))
    pir = PirSensors(ROBOT)
    assert world.human_speeds_m_s(0.0).tolist() == [0.0]
    assert pir.read(world, 0.0, 0.0, 0.0, 0.0) == (False, False)
    both = World(np.zeros((0, 4)), np.zeros((0, 3)), [standing, walker],
                 (-5.0, -5.0, 5.0, 5.0))
    assert both.human_speeds_m_s(0.5).tolist() == [0.0, 1.0]
    # at 0.5 s the walker is at (1.5, -0.7): bearing -25 deg, inside the right detector's
    # -80..0 deg; the standing human is still invisible to the left one
    assert pir.read(both, 0.0, 0.0, 0.0, 0.5) == (True, False)


def test_compass_bias_recovered_and_rate():
    sim = SimParams(compass_bias_rad=math.radians(2.0), compass_noise_sigma_rad=math.radians(3.0))
    compass = Compass(sim, np.random.default_rng(3))
    true_heading = 3.1  # near +pi so the wrap is exercised
    errors = np.array([math.remainder(compass.read(true_heading, 0.1 * k) - true_heading,
                                      2 * math.pi) for k in range(2000)])
    assert abs(errors.mean() - math.radians(2.0)) < 4 * math.radians(3.0) / math.sqrt(2000)
    assert errors.std() == pytest.approx(math.radians(3.0), rel=0.06)
    slow = Compass(SimParams(compass_rate_hz=2.0), np.random.default_rng(0))
    fired = [slow.read(0.0, 0.1 * k) is not None for k in range(11)]
    assert fired == [True, False, False, False, False, True, False, False, False, False, True]


def test_rate_gate_rejects_bad_rate():
    with pytest.raises(ValueError, match="rate_hz"):
        RateGate(float("nan"))


def test_gps_count_for_known_slant_range():
    sim = SimParams(gps_jitter_counts=0.0, gps_outlier_prob=0.0, gps_dropout_prob=0.0)
    loc = LocalizationParams()
    # receiver 2 m across, 3 m along and 6 m above: slant = sqrt(4 + 9 + 36) = 7 m
    gps = IndoorGps(np.array([[2.0, 3.0, 6.0], [0.0, 0.0, 2.5]]), sim, loc,
                    np.random.default_rng(0))
    counts = gps.read(0.0, 0.0, 0.0)
    assert counts == (round(7.0 * 1_000_000 / 340.0), round(2.5 * 1_000_000 / 340.0))
    assert counts[0] == 20588
    assert gps.read(0.0, 0.0, 0.1) is None  # 2 Hz: next fix at 0.5 s
    assert gps.read(0.0, 0.0, 0.5) is not None


def test_gps_dropouts_and_outliers():
    loc = LocalizationParams()
    drop = IndoorGps(np.array([[0.0, 0.0, 2.0]] * 3), SimParams(gps_dropout_prob=1.0), loc,
                     np.random.default_rng(0))
    assert drop.read(0.0, 0.0, 0.0) == (None, None, None)
    sim = SimParams(gps_jitter_counts=0.0, gps_outlier_prob=1.0, gps_dropout_prob=0.0,
                    gps_outlier_extra_m=1.0)
    out = IndoorGps(np.array([[0.0, 0.0, 2.0]]), sim, loc, np.random.default_rng(0))
    clean = round(2.0 * 1_000_000 / 340.0)
    longer = [out.read(0.0, 0.0, 0.5 * k)[0] - clean for k in range(400)]
    assert min(longer) >= 0
    # mean extra path 1 m = 2941 counts
    assert np.mean(longer) == pytest.approx(1_000_000 / 340.0, rel=0.15)


def test_encoder_ticks_quantise_and_wrap():
    robot = RobotParams(encoder_counter_bits=16)
    enc = Encoders(robot)
    mpt = 2 * math.pi * 0.05 / (500 * 19.0)  # 2 pi r / (P G) = 3.3069e-5 m
    enc.add_rotation(1.0, -0.001)
    assert enc.ticks() == (math.floor(1.0 / mpt), 65536 + math.floor(-0.001 / mpt))
    assert enc.ticks()[0] == 30239
    enc.add_rotation(1.5, 0.0)  # 2.5 m = 75598 ticks -> wraps past 65536
    assert enc.ticks()[0] == math.floor(2.5 / mpt) - 65536 == 10062
