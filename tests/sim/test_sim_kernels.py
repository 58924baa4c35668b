"""The compiled sensing kernels of sim.world / sim.sensors against plain references written
here: the fan placement (fused multiply-add chains, as numpy's matmul computed them), the
segment pre-selection of a fan cast (it must never change a distance), and the one-call range
readings (bit-identical to casting, taking each cone's minimum and adding the noise in Python
with the same draws)."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from nav.params import RobotParams
from sim.params import SimParams
from sim.scenario import Human
from sim.sensors import RangeSensors
from sim.world import RayFan, World
from sim.world_kernels import _cast_kernel, _fan_segments, _place_fan

from .test_world_fast import _brute_cast, _random_world


def _fma_exact(a: float, b: float, c: float) -> float:
    """a * b + c rounded once (exact rational arithmetic, then one rounding to float)."""
    return float(Fraction(a) * Fraction(b) + Fraction(c))


def _placement(xr, yr, c, s):
    return [[1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [xr, c, -s, 0.0, 0.0, 0.0],
            [yr, s, c, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, c, -s, 0.0],
            [0.0, 0.0, 0.0, s, c, 0.0],
            [0.0, 0.0, 0.0, c * yr - s * xr, -(s * yr + c * xr), 1.0]]


def _sensor_fan():
    return RangeSensors(RobotParams(), SimParams(), np.random.default_rng(0))._fan


def test_place_fan_is_the_fma_chain_of_the_placement_product():
    bodies = [_sensor_fan().body,
              RayFan(np.array([[0.0, 0.0], [-0.0, 0.3], [0.2, -0.0], [0.0, 0.0], [-0.1, 0.1]]),
                     np.array([0.0, math.pi / 2, math.pi, -math.pi / 2, 1.0])).body]
    rng = np.random.default_rng(4)
    cases = [(rng.uniform(-4.0, 4.0), rng.uniform(-4.0, 4.0), math.cos(h), math.sin(h))
             for h in rng.uniform(-4.0, 4.0, 12)]
    # signed zeros and exact axis headings, where a dropped zero term could show
    cases += [(-0.0, 0.0, 1.0, 0.0), (0.0, -0.0, 0.0, 1.0), (-0.0, -0.0, -1.0, 0.0),
              (1.0, -2.0, 0.0, -1.0), (-0.0, 3.0, -0.0, 1.0), (2.0, -0.0, 1.0, -0.0)]
    for body, (xr, yr, c, s) in ((b, case) for b in bodies for case in cases):
        ray = _place_fan(body, xr, yr, c, s)
        place = _placement(xr, yr, c, s)
        ref = [[0.0] * body.shape[1] for _ in range(6)]
        for i in range(6):
            for j in range(body.shape[1]):
                acc = 0.0
                for k in range(6):
                    acc = _fma_exact(place[i][k], float(body[k, j]), acc)
                ref[i][j] = acc
        assert ray.tolist() == ref  # bit for bit, the sign of zeros included
        assert np.array_equal(np.signbit(ray), np.signbit(np.array(ref)))
        # and it is the placement product up to rounding
        np.testing.assert_allclose(ray, np.array(place) @ body, rtol=0, atol=1e-12)


def test_place_fan_by_hand():
    # A ray mounted at (0.2, 0) pointing along the body x axis, body at (1, 2) heading 90 deg:
    # origin (1, 2.2), direction (0, 1), cross(d, o) = dx oy - dy ox = -1.
    body = np.array([[1.0], [0.2], [0.0], [1.0], [0.0], [0.0]])
    ray = _place_fan(body, 1.0, 2.0, 0.0, 1.0)
    np.testing.assert_allclose(ray[:, 0], [1.0, 1.0, 2.2, 0.0, 1.0, -1.0], atol=1e-15)


@pytest.mark.parametrize("seed", range(6))
def test_fan_segment_selection_never_changes_a_distance(seed):
    rng = np.random.default_rng(500 + seed)
    world, seg, circ = _random_world(rng, n_segments=200, side_m=12.0, bucket_m=0.5)
    fan = _sensor_fan()
    kept = total = 0
    for _ in range(20):
        x, y, h = rng.uniform(1.0, 11.0), rng.uniform(1.0, 11.0), rng.uniform(-4.0, 4.0)
        max_range = float(rng.choice([0.8, 3.0, 5.0]))
        win = world.fan_window(fan, x, y, max_range)
        c, s = math.cos(h), math.sin(h)
        xr, yr = x - win.ref_x, y - win.ref_y
        ray = _place_fan(fan.body, xr, yr, c, s)
        zeros = np.zeros(len(fan), dtype=np.int64)
        every = _cast_kernel(win.ray_mat, win.seg_len, win.all_segments, win.all_count, zeros,
                             ray, win.circles, np.zeros((0, 3)), win.ref_x, win.ref_y,
                             max_range, False)[0]
        cand, count = _fan_segments(win.seg_rel, fan.sensor_axis, fan.sensor_box(max_range),
                                    xr, yr, c, s)
        some = _cast_kernel(win.ray_mat, win.seg_len, cand, count, fan.sensor_of_ray, ray,
                            win.circles, np.zeros((0, 3)), win.ref_x, win.ref_y, max_range,
                            False)[0]
        assert some.tolist() == every.tolist()
        for g in range(fan.n_sensors):
            assert np.all(np.diff(cand[g, :count[g]]) > 0)
        fast = world.cast_fan(fan, x, y, h, max_range)
        assert fast.tolist() == every.tolist()
        origins = ray[1:3].T + (win.ref_x, win.ref_y)
        np.testing.assert_allclose(fast, _brute_cast(seg, circ, origins, np.arctan2(ray[4],
                                                                                  ray[3]),
                                                     max_range)[0], rtol=1e-9, atol=1e-9)
        kept += count.sum()
        total += len(win.seg_ids) * fan.n_sensors
    assert kept < 0.5 * total  # the selection does rule segments out


def test_fan_segment_selection_by_hand():
    # Robot at the origin heading +x; one ray from (0.2, 0) along +x, range 1: its box is
    # x in [0.2, 1.2], y = 0. A wall at x = 1 crossing y = 0 is kept; one at x = 2 (beyond the
    # range), one behind (x = -1) and one beside (y = 0.5 .. 1, at x = 0.5) are ruled out.
    # A second sensor's ray from (0, 0.2) along +y (box y in [0.2, 1.2]) keeps only the one
    # beside.
    fan = RayFan(np.array([[0.2, 0.0], [0.0, 0.2]]), np.array([0.0, math.pi / 2]))
    seg_rel = np.array([[1.0, -0.5, 0.0, 1.0], [2.0, -0.5, 0.0, 1.0], [-1.0, -0.5, 0.0, 1.0],
                        [-0.1, 0.5, 0.2, 0.5]])

    def kept(cos_h, sin_h, max_range):
        cand, count = _fan_segments(seg_rel, fan.sensor_axis, fan.sensor_box(max_range), 0.0,
                                    0.0, cos_h, sin_h)
        return [cand[g, :count[g]].tolist() for g in range(2)]

    assert kept(1.0, 0.0, 1.0) == [[0], [3]]
    # turned to heading 180 deg sensor 0 looks along -x: only the wall behind can be met
    assert kept(-1.0, 0.0, 1.5) == [[2], []]


def _reference_read(sensors: RangeSensors, world: World, x, y, h, t):
    """RangeSensors.read without specular misses, the plain way: cast the fan, each cone's
    nearest echo, 16 noise draws, limits (as sim/sensors.py did before its kernel)."""
    dist = world.cast_fan(sensors._fan, x, y, h, sensors.max_range_m, t)
    assert np.array_equal(world.fan_nearest_m(sensors._fan, x, y, h, sensors.max_range_m, t),
                          np.concatenate([dist[:sensors.n_sonar * sensors.n_cone].reshape(
                              sensors.n_cone, sensors.n_sonar).min(axis=0),
                              dist[sensors.n_sonar * sensors.n_cone:]]))
    ns, nc = sensors.n_sonar, sensors.n_cone
    true_m = dist[:ns * nc].reshape(nc, ns).min(axis=0).tolist() + dist[ns * nc:].tolist()
    noise = sensors.rng.standard_normal(len(true_m)).tolist()
    robot, sim = sensors.robot, sensors.sim
    model = ([(sim.sonar_noise_sigma_m, sim.sonar_noise_rel, robot.sonar_min_range_m,
               robot.sonar_max_range_m)] * ns
             + [(sim.ir_noise_sigma_m, 0.0, robot.ir_min_range_m, robot.ir_max_range_m)]
             * sensors.n_ir)
    out = []
    for true, z, (sigma, rel, lo, hi) in zip(true_m, noise, model, strict=True):
        v = true + z * (sigma + rel * true)
        out.append((v if v > lo else lo) if v <= hi else math.inf)
    return tuple(out[:ns]), tuple(out[ns:])


@pytest.mark.parametrize("rays_per_cone", [1, 3, 7])
def test_range_readings_kernel_equals_the_plain_reading(rays_per_cone):
    rng = np.random.default_rng(40 + rays_per_cone)
    world, seg, circ = _random_world(rng, n_segments=150, side_m=8.0, bucket_m=0.6)
    walker = Human(path=[(2.0, 2.0), (6.0, 6.0)], speed_m_s=0.8, radius_m=0.3, mode="pingpong")
    world = World(seg, circ, [walker], world.bounds_m, bucket_m=0.6, index_min_segments=0)
    sim = SimParams(sonar_rays_per_cone=rays_per_cone)
    fast = RangeSensors(RobotParams(), sim, np.random.default_rng(9))
    ref = RangeSensors(RobotParams(), sim, np.random.default_rng(9))
    finite = 0
    for k in range(40):
        x, y, h = rng.uniform(0.5, 7.5), rng.uniform(0.5, 7.5), rng.uniform(-4.0, 4.0)
        a = fast.read(world, x, y, h, 0.25 * k)
        b = _reference_read(ref, world, x, y, h, 0.25 * k)
        assert a == b  # bit for bit, and the same draws (the streams stay in step)
        finite += sum(math.isfinite(v) for v in a[0] + a[1])
    assert finite > 100  # the scenes do produce echoes
    assert fast.rng.random() == ref.rng.random()


def test_standard_normal_batch_equals_single_draws():
    # the readings draw their 16 normals in one call; that is the same stream as 16 calls
    a, b = np.random.default_rng(5), np.random.default_rng(5)
    assert a.standard_normal(16).tolist() == [float(b.standard_normal()) for _ in range(16)]


def test_fan_nearest_by_hand_and_sensor_groups_checked():
    # Wall x = 2. Two sensors at the origin (mount offset 0): sensor 0 has rays at 0 and 60 deg
    # (2 m and 4 m: nearest 2), sensor 1 one ray at 180 deg (nothing within 5 m).
    world = World(np.array([[2.0, -9.0, 2.0, 9.0]]), np.zeros((0, 3)), [],
                  (-10.0, -10.0, 10.0, 10.0))
    fan = RayFan(np.zeros((3, 2)), np.radians([0.0, 60.0, 180.0]), np.array([0, 0, 1]))
    near = world.fan_nearest_m(fan, 0.0, 0.0, 0.0, 5.0)
    assert near[0] == pytest.approx(2.0, abs=1e-12) and near[1] == math.inf
    assert world.fan_nearest_m(fan, 0.0, 0.0, math.pi, 5.0).tolist() == [math.inf, 2.0]
    with pytest.raises(ValueError, match="sensor_of_ray"):
        RayFan(np.zeros((2, 2)), np.zeros(2), np.array([0, -1]))
    with pytest.raises(ValueError, match="sensor_of_ray"):
        RayFan(np.zeros((2, 2)), np.zeros(2), np.array([0]))


def _numpy_clearance(world: World, px: float, py: float, time_s: float) -> tuple[float, float]:
    """World.clearance as numpy array expressions over ALL segments, solids and circles (the
    arithmetic sim/world.py used before its kernels): the kernels must give the same floats."""
    seg = np.asarray(world.segments)
    wx, wy = px - seg[:, 0], py - seg[:, 1]
    ex, ey = seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]
    u = np.clip((wx * ex + wy * ey) / np.maximum(np.hypot(ex, ey) ** 2, 1e-300), 0.0, 1.0)
    d_seg = float(np.hypot(wx - u * ex, wy - u * ey).min()) if len(seg) else math.inf
    xmin, ymin, xmax, ymax = world.bounds_m
    inside = not (xmin <= px <= xmax and ymin <= py <= ymax)
    for solid in world._solids:
        e = seg[solid.start:solid.stop]
        y0, y1 = e[:, 1], e[:, 3]
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = e[:, 0] + (py - y0) * (e[:, 2] - e[:, 0]) / (y1 - y0)
        inside |= np.count_nonzero(((y0 > py) != (y1 > py)) & (xc > px)) % 2 == 1
    static = -d_seg if inside else d_seg
    c = np.asarray(world.circles)
    if len(c):
        static = min(static, float((np.hypot(c[:, 0] - px, c[:, 1] - py) - c[:, 2]).min()))
    human = math.inf
    if world.humans:
        h = np.column_stack([world.human_positions(time_s), world.human_radii])
        human = float((np.hypot(h[:, 0] - px, h[:, 1] - py) - h[:, 2]).min())
    return static, human


@pytest.mark.parametrize("seed", range(3))
def test_clearance_kernels_equal_the_numpy_expressions(seed):
    from nav.types import Pose2D
    from sim.scenario import CircleObstacle, PolygonObstacle, Scenario, WallObstacle
    rng = np.random.default_rng(60 + seed)
    obstacles = []
    for _ in range(25):
        x, y = rng.uniform(1.0, 11.0, 2)
        w, h = rng.uniform(0.2, 1.5, 2)
        obstacles.append(PolygonObstacle([(x, y), (x + w, y), (x + w, y + h), (x, y + h)]))
    for _ in range(10):
        x, y, a = rng.uniform(1.0, 11.0), rng.uniform(1.0, 11.0), rng.uniform(0.0, math.pi)
        obstacles.append(WallObstacle(x, y, x + math.cos(a), y + math.sin(a), 0.1))
    obstacles += [CircleObstacle(*rng.uniform(1.0, 11.0, 2), 0.4) for _ in range(3)]
    humans = [Human(path=[(2.0, 2.0), (10.0, 9.0)], speed_m_s=0.9, mode="pingpong")]
    sc = Scenario(bounds_m=(0.0, 0.0, 12.0, 12.0), start=Pose2D(0.5, 0.5, 0.0),
                  goal=(11.5, 11.5), obstacles=obstacles, humans=humans)
    world = World.from_scenario(sc, index_min_segments=0, bucket_m=0.8)
    inside = 0
    for k, (px, py) in enumerate(rng.uniform(-0.5, 12.5, (300, 2)).tolist()):
        got = world.clearance((px, py), 0.3 * k)
        assert got == _numpy_clearance(world, px, py, 0.3 * k)  # bit for bit
        inside += got[0] < 0
    assert inside > 20  # points inside solids (and off the floor) were tried


def test_gps_float_path_equals_the_array_expressions():
    from nav.params import LocalizationParams
    from sim.sensors import IndoorGps
    rec = np.array([[1.0, 2.0, 2.5], [9.0, 1.5, 2.4], [5.0, 8.0, 2.6], [0.5, 7.5, 2.5]])
    sim = SimParams(gps_rate_hz=10.0, gps_outlier_prob=0.3, gps_dropout_prob=0.2)
    loc = LocalizationParams()
    gps = IndoorGps(rec, sim, loc, np.random.default_rng(21))
    rng = np.random.default_rng(21)
    cpm = loc.gps_counter_clock_hz / loc.speed_of_sound_m_s
    seen = set()
    for k, (x, y) in enumerate(np.random.default_rng(2).uniform(0.0, 10.0, (200, 2)).tolist()):
        got = gps.read(x, y, 0.1 * k)
        # the array expressions IndoorGps used before its float path
        slant = np.sqrt((rec[:, 0] - x) ** 2 + (rec[:, 1] - y) ** 2 + rec[:, 2] ** 2)
        u_drop, u_out = rng.random(4), rng.random(4)
        extra = rng.exponential(1.0, 4) * sim.gps_outlier_extra_m
        jitter = rng.standard_normal(4) * sim.gps_jitter_counts
        path = slant + np.where(u_out < sim.gps_outlier_prob, extra, 0.0)
        counts = np.maximum(np.rint(path * cpm + jitter), 0).astype(np.int64)
        want = tuple(None if d else int(c) for c, d in zip(counts.tolist(),
                                                          (u_drop < sim.gps_dropout_prob).tolist(),
                                                          strict=True))
        assert got == want
        seen.update(type(c) for c in got)
    assert seen == {int, type(None)}


def test_frozen_from_fields_equals_the_dataclass_init_for_the_sim_records():
    import dataclasses

    from nav.types import MotionCommand, Pose2D, SensorFrame, frozen_from_fields
    from sim.engine import StepRecord

    frame_values = dict(time_s=0.1, ticks_left=3, ticks_right=4, sonar_range_m=(1.0,) * 8,
                        ir_range_m=(math.inf,) * 8, sonar_valid=(True,) * 8,
                        ir_valid=(True,) * 8, pir_detected=(False, True),
                        compass_heading_rad=None, gps_counts=(5, None), laser_range_m=())
    record_values = dict(index=2, time_s=0.2, true_pose=Pose2D(1.0, 2.0, 0.5),
                         frame=SensorFrame(**frame_values),
                         command=MotionCommand(0.1, 0.2, 0.15, 0.5), telemetry=None,
                         human_positions=np.zeros((0, 2)), collided=False, collisions=1,
                         outcome="running", done=False, clearance_m=0.4,
                         human_clearance_m=None, path_length_m=1.5, end_time_s=0.3)
    pose_values = dict(x_m=1.0, y_m=-2.0, heading_rad=0.25)
    for cls, values in ((SensorFrame, frame_values), (StepRecord, record_values),
                        (Pose2D, pose_values)):
        # the shortcut is only valid for plain frozen dataclasses given every field
        assert not hasattr(cls, "__post_init__") and not hasattr(cls, "__slots__")
        assert [f.name for f in dataclasses.fields(cls)] == list(values)
        fast, slow = frozen_from_fields(cls, **values), cls(**values)
        assert type(fast) is cls
        assert dataclasses.asdict(fast).keys() == dataclasses.asdict(slow).keys()
        for name in values:
            assert getattr(fast, name) is getattr(slow, name)
        with pytest.raises(dataclasses.FrozenInstanceError):
            fast.time_s = 1.0
    assert frozen_from_fields(SensorFrame, **frame_values) == SensorFrame(**frame_values)
    assert frozen_from_fields(Pose2D, **pose_values) == Pose2D(**pose_values)
    assert hash(frozen_from_fields(Pose2D, **pose_values)) == hash(Pose2D(**pose_values))


def test_point_items_equal_the_box_query_of_the_point():
    world, _seg, _circ = _random_world(np.random.default_rng(12), n_segments=150, bucket_m=0.7)
    index = world._seg_index
    for px, py in np.random.default_rng(13).uniform(-2.0, 14.0, (400, 2)).tolist():
        assert index.point_items(px, py).tolist() == index.query(px, py, px, py).tolist()
    assert index.point_items(-5.0, 1.0).size == 0 and index.point_items(1.0, 99.0).size == 0


def test_window_key_equals_the_clamped_floor_divisions():
    world, _seg, _circ = _random_world(np.random.default_rng(14), bucket_m=0.7)
    index = world._seg_index
    b, x0, y0 = index.bucket_m, index.x0, index.y0
    for xlo, ylo, w, h in np.random.default_rng(15).uniform(-5.0, 15.0, (500, 4)).tolist():
        xhi, yhi = xlo + abs(w), ylo + abs(h)
        assert index.window(xlo, ylo, xhi, yhi) == (
            max(0, int((xlo - x0) // b)), min(index.nx - 1, int((xhi - x0) // b)),
            max(0, int((ylo - y0) // b)), min(index.ny - 1, int((yhi - y0) // b)))
