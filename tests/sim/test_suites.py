"""The simulated sensor suites: the lidar's geometry and datasheet noise, the per-obstacle scan
cast against World.cast_rays, the sonar ring, the suite in the scenario file, and a closed-loop
run with each suite reaching its goal."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from nav.params import NavParams, range_sensor_specs
from nav.types import Pose2D
from sim.engine import Simulation
from sim.params import SimParams
from sim.robot import SimRobot
from sim.scenario import (
    CircleObstacle,
    Human,
    PolygonObstacle,
    Scenario,
    ScenarioError,
    WallObstacle,
)
from sim.scenario_file import load_scenario, save_scenario, scenario_from_dict, scenario_to_dict
from sim.sensor_kernels import scan_readings
from sim.sensors import LaserScanner
from sim.world import World

NOISELESS = SimParams(laser_noise_sigma_m=0.0, laser_far_noise_sigma_m=0.0,
                      sonar_noise_sigma_m=0.0, sonar_noise_rel=0.0, ir_noise_sigma_m=0.0)


def _suite(name: str, **robot) -> NavParams:
    return NavParams().replace_in("robot", sensor_suite=name, **robot)


def _room(suite: str, size_m: float = 10.0, obstacles=(), sim: SimParams = NOISELESS,
          start: Pose2D | None = None, **robot) -> Scenario:
    half = size_m / 2
    return Scenario(name="room", bounds_m=(0.0, 0.0, size_m, size_m), obstacles=list(obstacles),
                    start=start or Pose2D(half, half, 0.0), goal=(size_m - 1, half),
                    nav=_suite(suite, **robot), sim=sim).validate()


def _beam_angles_deg() -> np.ndarray:
    return np.degrees(range_sensor_specs(_suite("lidar").robot)[0].angles_rad)


# ------------------------------------------------------------------ lidar geometry
def test_lidar_reads_a_wall_at_a_known_distance_on_exactly_the_beams_that_meet_it():
    # a wall face at x = 6.95 from y = 4 to 6; the robot at (5, 5) looking along +x
    wall = WallObstacle(7.0, 4.0, 7.0, 6.0, 0.1)
    sc = _room("lidar", obstacles=[wall])
    frame = SimRobot(sc, World.from_scenario(sc), np.random.default_rng(0)).sense(0.0)
    scan = frame.laser_range_m
    assert frame.sonar_range_m == () and frame.ir_range_m == ()
    assert isinstance(scan, np.ndarray) and scan.shape == (1081,) and not scan.flags.writeable
    angles = np.radians(_beam_angles_deg())
    assert scan[540] == pytest.approx(1.95, abs=1e-9)  # straight ahead
    on_wall = np.abs(np.tan(angles) * 1.95) <= 1.0 - 1e-6
    on_wall &= np.abs(angles) < math.pi / 2
    np.testing.assert_allclose(scan[on_wall], 1.95 / np.cos(angles[on_wall]), atol=1e-9)
    # beams past the wall's ends hit the room's walls at x = 10, y = 0 or y = 10 instead
    assert np.all(scan[~on_wall] > 2.2)
    # beam 900 (+90 deg) reads the wall at y = 10 and beam 180 (-90 deg) the one at y = 0
    assert scan[900] == pytest.approx(5.0, abs=1e-9) and scan[180] == pytest.approx(5.0,
                                                                                  abs=1e-9)
    # the beams at +-135 deg run into the corners behind: 5 sqrt(2) m
    assert scan[0] == pytest.approx(5.0 * math.sqrt(2.0), abs=1e-9)
    assert scan[-1] == pytest.approx(5.0 * math.sqrt(2.0), abs=1e-9)


def test_lidar_turns_with_the_robot_and_nothing_within_its_max_range_is_no_echo():
    wall = WallObstacle(7.0, 4.0, 7.0, 6.0, 0.1)
    turned = _room("lidar", obstacles=[wall], start=Pose2D(5.0, 5.0, math.radians(90.0)))
    scan = SimRobot(turned, World.from_scenario(turned), np.random.default_rng(0)).sense(0.0)
    # heading +90: the beam at -90 deg (180) now looks along +x, at the wall
    assert scan.laser_range_m[180] == pytest.approx(1.95, abs=1e-9)
    short = _room("lidar", obstacles=[wall], laser_max_range_m=1.5)
    frame = SimRobot(short, World.from_scenario(short), np.random.default_rng(0)).sense(0.0)
    assert np.all(np.isinf(frame.laser_range_m))  # 1.95 m and the walls: beyond 1.5 m


def test_lidar_sees_circles_and_humans():
    sc = _room("lidar", obstacles=[CircleObstacle(7.0, 5.0, 0.5)])
    sc.humans = [Human([(5.0, 7.0)], 0.0, "stand", 0.3)]
    frame = SimRobot(sc, World.from_scenario(sc), np.random.default_rng(0)).sense(0.0)
    assert frame.laser_range_m[540] == pytest.approx(1.5, abs=1e-9)
    assert frame.laser_range_m[900] == pytest.approx(1.7, abs=1e-9)  # the human at +90 deg


# ------------------------------------------------------------------ lidar noise
@pytest.mark.parametrize(("size_m", "sigma_m", "bound_m"), [(10.0, 0.01, 0.03),
                                                            (40.0, 0.05 / 3, 0.05)])
def test_lidar_noise_matches_the_datasheet_accuracy(size_m, sigma_m, bound_m):
    """UTM-30LX: +-30 mm up to 10 m, +-50 mm beyond, read as 3-sigma bounds (clipped)."""
    sc = _room("lidar", size_m=size_m, sim=SimParams())
    world = World.from_scenario(sc)
    robot = SimRobot(sc, world, np.random.default_rng(12))
    truth = robot.scanners[0].true_ranges(world, size_m / 2, size_m / 2, 0.0, 0.0)
    ahead = slice(480, 601)  # +-15 deg: the wall ahead at half the room's size
    errors = np.concatenate([robot.sense(0.1 * k).laser_range_m[ahead] - truth[ahead]
                             for k in range(100)])  # 12,100 draws
    assert truth[540] == pytest.approx(size_m / 2)
    assert abs(errors.mean()) < 0.05 * sigma_m  # unbiased
    # the clipped normal's std is 0.9866 sigma; 12,100 draws pin it within ~1.3 %
    assert errors.std() == pytest.approx(0.9866 * sigma_m, rel=0.04)
    assert np.abs(errors).max() <= bound_m + 1e-12
    assert np.mean(np.abs(errors) > sigma_m) == pytest.approx(0.317, abs=0.02)


def test_scan_readings_kernel_equals_a_plain_loop():
    rng = np.random.default_rng(3)
    true_m = rng.uniform(0.0, 35.0, 500)
    true_m[::17] = math.inf
    noise = rng.standard_normal(500) * 2.0
    model = np.array([0.01, 0.002, 0.05, 10.0, 3.0, 0.1, 30.0])
    want = []
    for t, z in zip(true_m.tolist(), noise.tolist(), strict=True):
        if not t <= 30.0:
            want.append(math.inf)
            continue
        z = min(max(z, -3.0), 3.0)
        v = t + z * ((0.05 if t > 10.0 else 0.01) + 0.002 * t)
        want.append(math.inf if v > 30.0 else max(v, 0.1))
    assert scan_readings(true_m, noise, model).tolist() == want


# ------------------------------------------------------------------ per-obstacle cast
def test_cast_scan_gives_the_distances_of_cast_rays_in_cluttered_worlds():
    rng = np.random.default_rng(8)
    obstacles = []
    for _ in range(40):
        x, y = rng.uniform(0.5, 11.5, 2)
        kind = rng.integers(3)
        if kind == 0:
            obstacles.append(CircleObstacle(float(x), float(y), float(rng.uniform(0.1, 0.6))))
        elif kind == 1:
            a = rng.uniform(0, math.pi)
            obstacles.append(WallObstacle(float(x), float(y), float(x + math.cos(a)),
                                          float(y + math.sin(a)), 0.05))
        else:
            h = float(rng.uniform(0.1, 0.4))
            obstacles.append(PolygonObstacle([(x - h, y - h), (x + h, y - h), (x, y + h)]))
    sc = Scenario(name="clutter", bounds_m=(0.0, 0.0, 12.0, 12.0), obstacles=obstacles,
                  humans=[Human([(3.0, 3.0), (9.0, 9.0)], 0.5, "loop", 0.25)],
                  start=Pose2D(0.3, 0.3, 0.0), goal=(11.0, 11.0), nav=_suite("lidar"))
    world = World.from_scenario(sc)
    scanner = LaserScanner(range_sensor_specs(sc.nav.robot)[0], NOISELESS,
                           np.random.default_rng(0))
    angles = np.asarray(scanner.spec.angles_rad)
    checked = 0
    for _ in range(60):
        x, y = rng.uniform(0.2, 11.8, 2)
        heading, t, max_m = rng.uniform(-4, 4), rng.uniform(0, 20), rng.choice([3.0, 30.0])
        if world.inside_static(x, y):
            continue
        got = world.cast_scan(x, y, heading, scanner._body_cos, scanner._body_sin,
                              scanner._step_rad, max_m, t)
        want = world.cast_rays(np.array([x, y]), angles + heading, max_m, t)
        np.testing.assert_array_equal(np.isinf(got), np.isinf(want))
        np.testing.assert_allclose(got[np.isfinite(want)], want[np.isfinite(want)], rtol=0,
                                   atol=1e-9)
        checked += 1
    assert checked > 40


# ------------------------------------------------------------------ sonar ring
def test_sonar_ring_senses_all_round_and_its_frame_has_16_sonars_and_no_ir():
    behind = WallObstacle(3.0, 3.0, 3.0, 7.0, 0.1)  # 1.95 m behind the robot's centre
    sc = _room("sonar-ring", obstacles=[behind])
    robot = SimRobot(sc, World.from_scenario(sc), np.random.default_rng(0))
    frame = robot.sense(0.0)
    assert len(frame.sonar_range_m) == 16 and frame.sonar_valid == (True,) * 16
    assert frame.ir_range_m == () and frame.ir_valid == () and frame.laser_range_m == ()
    # the rear pair (+-168.75 deg) sees the wall: nearest echo of its 30-deg cone, from the
    # body edge (0.2 m out along the axis): x = 5 + 0.2 cos(168.75) = 4.804 -> 1.754 m
    # along the axis, nearest over the cone 1.754 / cos(15 - 11.25 deg) ... at least 1.75
    rear = (frame.sonar_range_m[0], frame.sonar_range_m[15])
    assert all(1.70 < r < 1.80 for r in rear)
    # the front sonars see the room's far wall at x = 10: out of range (3 m): no echo
    assert all(math.isinf(r) for r in frame.sonar_range_m[6:10])


# ------------------------------------------------------------------ scenario file
def test_the_suite_is_saved_and_loaded_with_the_scenario(tmp_path):
    sc = _room("lidar", laser_max_range_m=12.0)
    sc.nav = sc.nav.replace_in("vfh", laser_grid_range_m=2.5)
    data = scenario_to_dict(sc)
    assert data["nav"]["robot"] == {"sensor_suite": "lidar", "laser_max_range_m": 12.0}
    assert data["nav"]["vfh"] == {"laser_grid_range_m": 2.5}
    path = tmp_path / "lidar.json"
    save_scenario(sc, path)
    loaded = load_scenario(path)
    assert loaded.nav.robot.sensor_suite == "lidar"
    assert loaded.nav == sc.nav
    # the paper suite is the default and is not written out
    assert "nav" not in scenario_to_dict(_room("paper")) or "robot" not in scenario_to_dict(
        _room("paper")).get("nav", {})


@pytest.mark.parametrize(("robot", "message"), [
    ({"sensor_suite": "radar"}, "nav.robot.sensor_suite: must be one of paper, sonar-ring, lidar"),
    ({"sensor_suite": 3}, "nav.robot.sensor_suite: must be a string"),
    ({"sensor_suite": "lidar", "laser_max_range_m": 80}, "nav.robot.laser_max_range_m: must be a number in (0.1, 30]"),
])
def test_a_bad_suite_in_the_file_is_refused_naming_the_field(tmp_path, robot, message):
    data = scenario_to_dict(_room("paper"))
    data["nav"] = {"robot": robot}
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ScenarioError, match=message.replace("(", r"\(")):
        load_scenario(path)
    with pytest.raises(ScenarioError):
        scenario_from_dict(data)


# ------------------------------------------------------------------ closed loop per suite
@pytest.mark.parametrize("suite", ["paper", "sonar-ring", "lidar"])
def test_each_suite_drives_round_an_obstacle_to_the_goal(suite):
    sc = Scenario(name="post", bounds_m=(0.0, 0.0, 10.0, 6.0),
                  obstacles=[CircleObstacle(5.0, 3.1, 0.5)], start=Pose2D(1.0, 3.0, 0.0),
                  goal=(9.0, 3.0), goal_tolerance_m=0.3, time_limit_s=40.0,
                  nav=_suite(suite)).validate()
    metrics = Simulation(sc, method="paper", seed=1).run()
    assert metrics.success, metrics
    assert metrics.collisions == 0
    assert metrics.min_clearance_m > 0.05  # from the body surface
    assert metrics.path_length_m < 10.0  # round the post, not a wander


# ------------------------------------------------------------------ CLI and batch
def _post_scenario(path) -> str:
    sc = Scenario(name="post", bounds_m=(0.0, 0.0, 10.0, 6.0),
                  obstacles=[CircleObstacle(5.0, 3.1, 0.5)], start=Pose2D(1.0, 3.0, 0.0),
                  goal=(9.0, 3.0), time_limit_s=1.0)
    save_scenario(sc, path)
    return str(path)


def test_cli_run_takes_a_sensor_suite_and_names_it(tmp_path, capsys):
    from sim.cli import run_main
    path = _post_scenario(tmp_path / "post.json")
    assert run_main([path, "--sensors", "lidar", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["sensors"] == "lidar" and data["steps"] == 10
    assert run_main([path, "--sensors", "sonar"]) == 2
    assert "--sensors: unknown sensor suite 'sonar' (choose from paper, sonar-ring, lidar)" in (
        capsys.readouterr().err)


def test_batch_runs_each_suite_and_the_table_has_a_sensors_column(tmp_path):
    import csv

    from sim.cli import batch_main
    path = _post_scenario(tmp_path / "post.json")
    out = tmp_path / "runs.csv"
    assert batch_main([path, "--sensors", "paper,lidar", "--methods", "vfh", "--seeds", "2",
                       "--workers", "1", "--out", str(out), "--quiet"]) == 0
    rows = list(csv.DictReader(out.open()))
    assert [(r["sensors"], r["seed"]) for r in rows] == [("paper", "0"), ("paper", "1"),
                                                         ("lidar", "0"), ("lidar", "1")]
    summary = list(csv.DictReader((tmp_path / "runs.summary.csv").open()))
    assert [(s["sensors"], s["runs"]) for s in summary] == [("paper", "2"), ("lidar", "2")]
