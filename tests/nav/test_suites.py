"""Sensor suites as data (nav/params.py RangeSensorSpec lists) and the grid update of a laser
scan (nav/vfh.py, nav/vfh_kernels.py): geometry of each suite, validation naming the field,
the once-per-scan HIMM of a laser beam by hand and against a plain loop, and the navigator's
check of a frame against the robot's suite."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.navigator import Navigator
from nav.params import (
    SENSOR_SUITES,
    NavParams,
    RangeSensorSpec,
    RobotParams,
    VfhParams,
    range_sensor_specs,
)
from nav.types import Pose2D, SensorFrame
from nav.vfh import CELL_EPS, HistogramGrid, VfhInputError, scan_start_m

LIDAR = RobotParams(sensor_suite="lidar")
RING = RobotParams(sensor_suite="sonar-ring")
STEP_RAD = math.radians(0.25)


# ------------------------------------------------------------------ suite geometry
def test_paper_suite_is_the_robot_fields_8_sonar_cones_then_8_ir_beams():
    robot, vfh = RobotParams(), VfhParams()
    sonar, ir = range_sensor_specs(robot, vfh)
    assert (sonar.kind, sonar.beam, ir.kind, ir.beam) == ("sonar", "cone", "ir", "narrow")
    assert sonar.angles_rad == robot.sonar_angles_rad and ir.angles_rad == robot.ir_angles_rad
    assert [round(math.degrees(a), 2) for a in sonar.angles_rad] == [
        -78.75, -56.25, -33.75, -11.25, 11.25, 33.75, 56.25, 78.75]
    assert (sonar.min_range_m, sonar.max_range_m, sonar.grid_range_m) == (0.15, 3.0, 3.0)
    assert (ir.min_range_m, ir.max_range_m) == (0.10, 0.80)
    assert sonar.width_rad == pytest.approx(math.radians(30.0))
    assert sonar.mount_radius_m == ir.mount_radius_m == 0.20  # the body edge
    assert (sonar.increment, sonar.decrement) == (vfh.sonar_increment, vfh.sonar_decrement)


def test_sonar_ring_has_16_paper_sonars_evenly_over_360_deg_the_front_8_among_them():
    (ring,) = range_sensor_specs(RING)
    degrees = [math.degrees(a) for a in ring.angles_rad]
    assert len(degrees) == 16
    assert degrees[0] == pytest.approx(-168.75) and degrees[-1] == pytest.approx(168.75)
    assert np.allclose(np.diff(degrees), 22.5)
    # wrapping round: the gap from the last back to the first is 22.5 deg as well
    assert 360.0 - (degrees[-1] - degrees[0]) == pytest.approx(22.5)
    paper_front = [math.degrees(a) for a in RobotParams().sonar_angles_rad]
    assert np.allclose(degrees[4:12], paper_front)
    paper_sonar = range_sensor_specs(RobotParams())[0]
    assert (ring.kind, ring.beam, ring.min_range_m, ring.max_range_m, ring.width_rad) == (
        "sonar", "cone", paper_sonar.min_range_m, paper_sonar.max_range_m,
        paper_sonar.width_rad)


def test_lidar_is_1081_beams_over_270_deg_at_quarter_degree_steps_from_0_1_to_30_m():
    (laser,) = range_sensor_specs(LIDAR)
    angles = np.degrees(laser.angles_rad)
    assert (laser.kind, laser.beam, len(angles)) == ("laser", "scan", 1081)
    assert angles[0] == pytest.approx(-135.0) and angles[-1] == pytest.approx(135.0)
    assert angles[540] == pytest.approx(0.0, abs=1e-12)  # the middle beam looks ahead
    assert np.allclose(np.diff(angles), 0.25, rtol=0, atol=1e-9)
    assert (laser.min_range_m, laser.max_range_m, laser.mount_radius_m) == (0.1, 30.0, 0.0)
    assert laser.grid_range_m == VfhParams().laser_grid_range_m
    short = range_sensor_specs(RobotParams(sensor_suite="lidar", laser_max_range_m=8.0))[0]
    assert short.max_range_m == 8.0
    # a max range below the grid range shortens the grid range with it
    tiny = range_sensor_specs(RobotParams(sensor_suite="lidar", laser_max_range_m=2.0))[0]
    assert tiny.grid_range_m == 2.0


@pytest.mark.parametrize(("changes", "message"), [
    ({"sensor_suite": "kinect"}, "robot.sensor_suite: must be one of paper, sonar-ring, lidar"),
    ({"laser_max_range_m": 31.0}, "robot.laser_max_range_m: must be a number in (0.1, 30]"),
    ({"laser_max_range_m": 0.1}, "robot.laser_max_range_m: must be a number in (0.1, 30]"),
])
def test_bad_suite_settings_are_refused_naming_the_field(changes, message):
    params = NavParams().replace_in("robot", **changes)
    with pytest.raises(ValueError, match=re_escape(message)):
        params.validate()


def re_escape(text: str) -> str:
    import re
    return re.escape(text)


def test_a_spec_validates_each_field_by_name():
    good = range_sensor_specs(LIDAR)[0]
    from dataclasses import replace
    with pytest.raises(ValueError, match=r"^laser\.grid_range_m: must be <= max_range_m"):
        replace(good, grid_range_m=40.0).validate("laser")
    with pytest.raises(ValueError, match=r"^laser\.beam: must be one of cone, narrow, scan"):
        replace(good, beam="fan").validate("laser")
    with pytest.raises(ValueError, match=r"^laser\.kind: must be one of sonar, ir, laser"):
        replace(good, kind="radar").validate("laser")
    assert isinstance(good, RangeSensorSpec) and set(SENSOR_SUITES) == {
        "paper", "sonar-ring", "lidar"}


# ------------------------------------------------------------------ laser HIMM by hand
AT_ORIGIN = Pose2D(0.05, 0.05, 0.0)  # centre of world cell (0, 0)
BEAM_AHEAD = 512  # -7 deg: a beam of level 9, sampled from 0.022 m out (nearly all of it)


def _scan(**ranges: float) -> np.ndarray:
    """A lidar scan with every beam invalid (NaN) but the ones given as beam_<k>=range."""
    scan = np.full(1081, math.nan)
    for name, value in ranges.items():
        scan[int(name.split("_")[1])] = value
    return scan


def _heading_for(beam: int) -> float:
    """The robot heading that points beam `beam` along world +x."""
    return -range_sensor_specs(LIDAR)[0].angles_rad[beam]


def test_a_laser_beam_adds_the_increment_on_its_echo_cell_and_takes_the_decrement_before():
    grid = HistogramGrid(VfhParams(), LIDAR)
    grid.reset((0.0, 0.0))
    pose = Pose2D(0.05, 0.05, _heading_for(BEAM_AHEAD))
    # The scanner sits at the centre (0.05, 0.05); an echo at 0.5 m -> x = 0.55: cell ix = 5.
    grid.update_readings(pose, [_scan(beam_512=0.5)])
    assert grid.certainty_at(0.55, 0.05) == 3
    assert np.count_nonzero(grid.grid) == 1
    # An echo at 1.0 m -> x = 1.05: cell 10 +3; cells 0..9 before it -1 (cell 5: 3 -> 2).
    grid.update_readings(pose, [_scan(beam_512=1.0)])
    assert grid.certainty_at(1.05, 0.05) == 3 and grid.certainty_at(0.55, 0.05) == 2
    grid.update_readings(pose, [_scan(beam_512=1.0)])
    assert grid.certainty_at(1.05, 0.05) == 6 and grid.certainty_at(0.55, 0.05) == 1
    assert np.count_nonzero(grid.grid) == 2


def test_a_scan_changes_each_cell_once_and_an_echo_beats_a_crossing():
    grid = HistogramGrid(VfhParams(), LIDAR)
    grid.reset((0.0, 0.0))
    pose = Pose2D(0.05, 0.05, _heading_for(BEAM_AHEAD))
    # Beams 512 and 513 are 0.25 deg apart: both echoes at 1.0 m fall in cell (10, 0). Summed
    # like sonar readings that would be +6; one scan changes a cell once: +3.
    grid.update_readings(pose, [_scan(beam_512=1.0, beam_513=1.0)])
    assert grid.certainty_at(1.05, 0.05) == 3
    # Beam 513's echo at 0.5 m lies in cell (5, 0) (y = 0.05 + 0.5 sin 0.25 deg = 0.052),
    # which beam 512 crosses on its way to 1.0 m: the echo wins, +3 (not +3 - 1).
    grid.update_readings(pose, [_scan(beam_512=1.0, beam_513=0.5)])
    assert grid.certainty_at(0.55, 0.05) == 3
    assert grid.certainty_at(1.05, 0.05) == 6


def test_no_laser_echo_within_the_grid_range_only_decrements_up_to_it():
    vfh = VfhParams(laser_grid_range_m=1.0)
    grid = HistogramGrid(vfh, LIDAR)
    grid.reset((0.0, 0.0))
    pose = Pose2D(0.05, 0.05, _heading_for(BEAM_AHEAD))
    grid.update_readings(pose, [_scan(beam_512=0.95)])  # echo in cell 10 (x = 1.0)
    grid.update_readings(pose, [_scan(beam_512=0.55)])  # echo in cell 6 (x = 0.6)
    assert grid.certainty_at(1.05, 0.05) == 3 and grid.certainty_at(0.65, 0.05) == 3
    # an echo at 5 m is beyond the 1 m the laser enters the grid: cells up to 1 m get -1
    grid.update_readings(pose, [_scan(beam_512=5.0)])
    assert grid.certainty_at(1.05, 0.05) == 2 and grid.certainty_at(0.65, 0.05) == 2
    grid.update_readings(pose, [_scan(beam_512=math.inf)])  # no echo: the same
    assert grid.certainty_at(1.05, 0.05) == 1 and grid.certainty_at(0.65, 0.05) == 1
    assert grid.certainty_at(1.55, 0.05) == 0


def test_scan_start_distances_follow_the_level_of_each_beam():
    cell = 0.1
    start = scan_start_m(range_sensor_specs(LIDAR)[0].angles_rad, cell)
    assert start[0] == 0.0 and start[-1] == 0.0  # the edges: sampled all the way in
    # odd beams (level 0): from 0.5 cell / one step = 0.05 / 0.004363 = 11.46 m out
    assert start[1] == pytest.approx(0.05 / STEP_RAD)
    assert start[2] == pytest.approx(0.05 / (2 * STEP_RAD))  # level 1: half that
    assert start[512] == pytest.approx(0.05 / (512 * STEP_RAD))  # level 9: 0.022 m
    assert start[540] == pytest.approx(0.05 / (4 * STEP_RAD))  # 540 = 4 x 135: level 2
    # at any distance the beams sampled there are at most one cell apart
    for r in (0.3, 0.9, 2.0, 3.9):
        active = np.nonzero(start <= r)[0]
        assert (np.diff(active) * STEP_RAD * r).max() <= cell + 1e-12


# ------------------------------------------------------------------ laser HIMM: plain loop
def reference_scan_himm(grid: HistogramGrid, before: np.ndarray, pose: Pose2D,
                        ranges: np.ndarray, vfh: VfhParams) -> np.ndarray:
    """The laser scan's HIMM, cell by cell: each beam from its echo back every cell to its
    start distance (0.5 cell / (2^level x step) for beam k of level = trailing zero bits
    of k; 0 for the first and last), each cell once per scan: +increment if some beam's echo
    lies in it, else -decrement if some beam crossed it."""
    cell = grid.cell_m
    ox, oy = grid.origin_cell
    angles = range_sensor_specs(LIDAR, vfh)[0].angles_rad
    limit_m = min(vfh.laser_grid_range_m, LIDAR.laser_max_range_m)
    n = len(angles)
    echo_cells, crossed = set(), set()
    c, s = math.cos(pose.heading_rad), math.sin(pose.heading_rad)
    for k in range(n):
        r = ranges[k]
        if math.isnan(r) or r < 0:
            continue
        level = (k & -k).bit_length() - 1
        start_cells = 0.0 if k in (0, n - 1) else 0.5 / (2.0 ** level * STEP_RAD)
        hit = r <= limit_m
        reach = (r if hit else limit_m) / cell
        ca, sa = math.cos(angles[k]), math.sin(angles[k])
        dx, dy = ca * c - sa * s, sa * c + ca * s  # the beam axis in the world
        j = 0
        while reach - 1.0 * j >= -1e-9 and (j == 0 or reach - 1.0 * j >= start_cells - 1e-9):
            dist = reach - 1.0 * j
            col = math.floor(pose.x_m / cell + dist * dx + CELL_EPS) - ox
            row = math.floor(pose.y_m / cell + dist * dy + CELL_EPS) - oy
            (echo_cells if j == 0 and hit else crossed).add((row, col))
            j += 1
    delta = np.zeros_like(before, dtype=np.int64)
    for row, col in echo_cells:
        delta[row, col] += vfh.laser_increment
    for row, col in crossed - echo_cells:
        delta[row, col] -= vfh.laser_decrement
    return np.clip(before + delta, 0, vfh.certainty_max)


@pytest.mark.parametrize("seed", [0, 1])
def test_laser_grid_update_kernel_matches_the_plain_loop(seed: int) -> None:
    vfh = VfhParams(laser_increment=4, laser_decrement=2)
    rng = np.random.default_rng(seed)
    grid = HistogramGrid(vfh, LIDAR)
    grid.reset((0.0, 0.0))
    for k in range(12):
        pose = Pose2D(float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-0.5, 0.5)),
                      float(rng.uniform(-math.pi, math.pi)))
        ranges = rng.uniform(0.1, 6.0, 1081)
        ranges[rng.random(1081) < 0.1] = math.inf  # no echo
        ranges[rng.random(1081) < 0.05] = math.nan  # invalid
        if k == 3:
            ranges[:] = math.inf  # an open field: every beam to the grid range
        before = grid.grid.astype(np.int64)
        grid.update_readings(pose, [ranges])
        expected = reference_scan_himm(grid, before, pose, ranges, vfh)
        np.testing.assert_array_equal(grid.grid, expected)
        assert (grid._mark == 0).all()  # the scratch marks are clear again


def test_update_window_density_with_a_scan_equals_update_then_window():
    """The navigator's one-call path (update + window + POD) with a laser scan gives the grid
    and window of the separate checked calls."""
    from nav.vfh import PolarHistogram
    rng = np.random.default_rng(4)
    a, b = HistogramGrid(VfhParams(), LIDAR), HistogramGrid(VfhParams(), LIDAR)
    polar = PolarHistogram(VfhParams())
    for k in range(20):
        pose = Pose2D(0.1 * k, 0.05 * k, float(rng.uniform(-math.pi, math.pi)))
        ranges = rng.uniform(0.2, 8.0, 1081)
        a.update_readings(pose, [ranges])
        window_a, origin_a = a.window(pose.x_m, pose.y_m)
        window_b, origin_b, pod, _spod, _binary = b.update_window_density(
            pose.x_m, pose.y_m, pose.heading_rad, ranges, polar, None)
        np.testing.assert_array_equal(window_a, window_b)
        assert origin_a == origin_b
        np.testing.assert_array_equal(pod, polar.pod(window_a))


def test_sonar_ring_rear_sensor_enters_its_echo_behind_the_robot():
    grid = HistogramGrid(VfhParams(), RING)
    grid.reset((0.0, 0.0))
    readings = [math.inf] * 16
    readings[0] = 0.5  # -168.75 deg: behind, slightly right
    grid.update(AT_ORIGIN, readings, (True,) * 16, (), ())
    angle = math.radians(-168.75)
    reach = 0.2 + 0.5  # mounted on the body edge
    assert grid.certainty_at(0.05 + reach * math.cos(angle), 0.05 + reach * math.sin(angle)) == 3
    with pytest.raises(VfhInputError, match="sonar_range_m: must list 16 values"):
        grid.update(AT_ORIGIN, readings[:8], (True,) * 8, (), ())


def test_checked_update_of_a_lidar_grid_wants_update_readings():
    grid = HistogramGrid(VfhParams(), LIDAR)
    with pytest.raises(VfhInputError, match="use update_readings"):
        grid.update(AT_ORIGIN, (math.inf,) * 8, (True,) * 8, (math.inf,) * 8, (True,) * 8)
    with pytest.raises(VfhInputError, match="laser: must list 1081 values, got 1080"):
        grid.update_readings(AT_ORIGIN, [np.zeros(1080)])


# ------------------------------------------------------------------ the navigator's check
def _lidar_frame(scan: object, t: float = 0.1) -> SensorFrame:
    return SensorFrame(t, 0, 0, (), (), sonar_valid=(), ir_valid=(), laser_range_m=scan)


def test_navigator_takes_a_lidar_scan_and_reports_its_nearest_echo():
    nav = Navigator(NavParams(robot=LIDAR), method="vfh", fusion="odometry")
    nav.reset(Pose2D(0.0, 0.0, 0.0), (5.0, 0.0))
    scan = np.full(1081, math.inf)
    scan[540] = 0.8  # straight ahead
    scan[100] = math.nan  # the scanner marks one beam bad: skipped, not an error
    _cmd, tel = nav.step(_lidar_frame(scan))
    assert tel.invalid_readings == ()
    assert tel.nearest_obstacle_m == 0.8
    assert tel.grid_window[16, 16 + 8] == 3  # the echo's cell, 0.8 m ahead of the VCP


@pytest.mark.parametrize(("scan", "message"), [
    (np.full(1000, 2.0), "laser: expected 1081 ranges, got 1000"),
    ("garbage", "laser: not a list of numbers"),
])
def test_navigator_refuses_a_scan_of_the_wrong_size_with_a_message(scan, message):
    nav = Navigator(NavParams(robot=LIDAR), method="vfh", fusion="odometry")
    nav.reset(Pose2D(0.0, 0.0, 0.0), (5.0, 0.0))
    _cmd, tel = nav.step(_lidar_frame(scan))
    assert tel.invalid_readings == (message,)
    assert not tel.grid_window.any()  # nothing entered the grid
    assert tel.nearest_obstacle_m == math.inf


def test_navigator_lists_negative_scan_ranges_and_skips_them():
    nav = Navigator(NavParams(robot=LIDAR), method="vfh", fusion="odometry")
    nav.reset(Pose2D(0.0, 0.0, 0.0), (5.0, 0.0))
    scan = np.full(1081, 2.5)
    scan[7] = -1.0
    scan[9] = -3.0
    _cmd, tel = nav.step(_lidar_frame(scan))
    assert tel.invalid_readings == ("laser: 2 negative ranges (first laser[7] = -1)",)
    assert tel.nearest_obstacle_m == 2.5


def test_navigator_checks_a_sonar_ring_frame_against_16_sonars():
    nav = Navigator(NavParams(robot=RING), method="vfh", fusion="odometry")
    nav.reset(Pose2D(0.0, 0.0, 0.0), (5.0, 0.0))
    ok = SensorFrame(0.1, 0, 0, (1.5,) * 16, (), sonar_valid=(True,) * 16, ir_valid=())
    _cmd, tel = nav.step(ok)
    assert tel.invalid_readings == () and tel.nearest_obstacle_m == 1.5
    paper_frame = SensorFrame(0.2, 0, 0, (1.5,) * 8, (math.inf,) * 8)  # a paper robot's
    _cmd, tel = nav.step(paper_frame)
    assert "sonar: expected 16 ranges, got 8" in tel.invalid_readings
    assert "ir: " not in " ".join(tel.invalid_readings)  # the ring has no IR: ignored
