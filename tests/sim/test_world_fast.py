"""The fast paths of sim.world (cached bucket windows, one matrix product for all rays, the
body-fixed `RayFan`, windowed clearance) against brute-force references written out ray by ray
and segment by segment in plain Python, on random scenes with per-sensor origins."""

from __future__ import annotations

import math

import numpy as np
import pytest

import sim.world as world_mod
from nav.params import RobotParams
from nav.types import Pose2D
from sim.params import SimParams
from sim.scenario import CircleObstacle, Human, PolygonObstacle, Scenario, WallObstacle
from sim.sensors import RangeSensors
from sim.world import RayFan, World

TOL = 1e-9


def _brute_cast(segments, circles, origins, angles, max_range_m):
    """Reference: each ray against each segment (p0 + s e, 0 <= s <= 1, t >= 0) and each circle
    (nearest root, 0 from inside). Returns (N,) distances and (N,) incidences [rad]."""
    dist, inc = [], []
    for (ox, oy), a in zip(origins, angles, strict=True):
        dx, dy = math.cos(a), math.sin(a)
        best, best_inc = math.inf, math.nan
        for x0, y0, x1, y1 in segments:
            ex, ey = x1 - x0, y1 - y0
            den = dx * ey - dy * ex
            if den == 0.0:
                continue
            wx, wy = x0 - ox, y0 - oy
            t = (wx * ey - wy * ex) / den
            s = (wx * dy - wy * dx) / den
            if t >= 0.0 and 0.0 <= s <= 1.0 and t < best:
                best = t
                best_inc = math.acos(min(abs(den) / math.hypot(ex, ey), 1.0))
        for cx, cy, r in circles:
            fx, fy = ox - cx, oy - cy
            cc = fx * fx + fy * fy - r * r
            if cc <= 0.0:
                t, cos_i = 0.0, 1.0
            else:
                b = fx * dx + fy * dy
                disc = b * b - cc
                if disc < 0.0 or -b - math.sqrt(disc) < 0.0:
                    continue
                t, cos_i = -b - math.sqrt(disc), math.sqrt(disc) / r
            if t < best:
                best, best_inc = t, math.acos(min(cos_i, 1.0))
        if best > max_range_m:
            best, best_inc = math.inf, math.nan
        dist.append(best)
        inc.append(best_inc)
    return np.array(dist), np.array(inc)


def _brute_segment_distance(segments, px, py):
    best = math.inf
    for x0, y0, x1, y1 in segments:
        ex, ey = x1 - x0, y1 - y0
        u = min(max(((px - x0) * ex + (py - y0) * ey) / max(ex * ex + ey * ey, 1e-300), 0.0),
                1.0)
        best = min(best, math.hypot(px - x0 - u * ex, py - y0 - u * ey))
    return best


def _random_world(rng, n_segments=120, n_circles=6, side_m=12.0, bucket_m=0.7):
    """Random segments (some long, crossing many buckets) and circles, indexed (any size)."""
    p0 = rng.uniform(0.0, side_m, (n_segments, 2))
    length = np.where(rng.random(n_segments) < 0.2, rng.uniform(2.0, 6.0, n_segments),
                      rng.uniform(0.05, 0.6, n_segments))
    ang = rng.uniform(0.0, 2 * math.pi, n_segments)
    seg = np.hstack([p0, p0 + length[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])])
    # a few exactly axis-aligned segments: rays at 0 / 90 deg meet them parallel (den == 0)
    seg[:4] = [[1.0, 1.0, 5.0, 1.0], [2.0, 2.0, 2.0, 7.0], [6.0, 3.0, 9.0, 3.0],
               [3.0, 9.0, 3.0, 11.0]]
    circ = np.column_stack([rng.uniform(0.0, side_m, (n_circles, 2)),
                            rng.uniform(0.1, 0.6, n_circles)])
    world = World(seg, circ, [], (0.0, 0.0, side_m, side_m), bucket_m=bucket_m,
                  index_min_segments=0)
    return world, seg, circ


@pytest.mark.parametrize("seed", range(6))
def test_cast_rays_per_sensor_origins_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    world, seg, circ = _random_world(rng)
    for _ in range(8):
        centre = rng.uniform(1.0, 11.0, 2)
        mount = rng.uniform(0.0, 2 * math.pi, 40)
        origins = centre + 0.2 * np.column_stack([np.cos(mount), np.sin(mount)])
        angles = mount + rng.uniform(-0.3, 0.3, 40)
        angles[:4] = [0.0, math.pi / 2, math.pi, -math.pi / 2]  # parallel to the axis walls
        dist, inc = world.cast_rays(origins, angles, 3.0, return_incidence=True)
        ref_d, ref_i = _brute_cast(seg, circ, origins, angles, 3.0)
        np.testing.assert_allclose(dist, ref_d, rtol=TOL, atol=TOL)
        np.testing.assert_allclose(inc, ref_i, rtol=1e-7, atol=1e-7)
        assert world.cast_rays(origins, angles, 3.0).tolist() == dist.tolist()


@pytest.mark.parametrize("seed", range(4))
def test_shared_origin_matches_brute_force(seed):
    rng = np.random.default_rng(100 + seed)
    world, seg, circ = _random_world(rng, n_segments=300, side_m=20.0, bucket_m=1.0)
    angles = np.linspace(-math.pi, math.pi, 64, endpoint=False)
    for _ in range(6):
        origin = rng.uniform(0.5, 19.5, 2)
        dist = world.cast_rays(origin, angles, 4.0)
        ref_d, _ = _brute_cast(seg, circ, [origin] * 64, angles, 4.0)
        np.testing.assert_allclose(dist, ref_d, rtol=TOL, atol=TOL)


def test_fan_on_a_wall_by_hand():
    # Wall along y = 2. Robot at (0, 0) heading +90 deg; the mount (0.2, 0) in the body frame
    # sits at world (0, 0.2). Body ray 0 points along world +y: 2 - 0.2 = 1.8 m. Body ray
    # +30 deg points 30 deg left of +y: 1.8 / cos(30 deg) m, incidence 30 deg.
    world = World(np.array([[-5.0, 2.0, 5.0, 2.0]]), np.zeros((0, 3)), [],
                  (-6.0, -6.0, 6.0, 6.0))
    fan = RayFan(np.array([[0.2, 0.0], [0.2, 0.0]]), np.radians([0.0, 30.0]))
    dist, inc = world.cast_fan(fan, 0.0, 0.0, math.pi / 2, 3.0, return_incidence=True)
    assert dist[0] == pytest.approx(1.8, abs=1e-12)
    assert dist[1] == pytest.approx(1.8 / math.cos(math.radians(30.0)), abs=1e-12)
    assert inc[1] == pytest.approx(math.radians(30.0), abs=1e-9)
    # Turned to heading 0 both rays run parallel to the wall: no echo, and no warning.
    far = world.cast_fan(fan, 0.0, 0.0, 0.0, 3.0)
    assert far[0] == math.inf


@pytest.mark.parametrize("seed", range(4))
def test_fan_matches_brute_force_with_humans(seed):
    rng = np.random.default_rng(200 + seed)
    world, seg, circ = _random_world(rng)
    walker = Human(path=[(3.0, 3.0), (9.0, 8.0)], speed_m_s=0.7, radius_m=0.3, mode="pingpong")
    world = World(seg, circ, [walker], world.bounds_m, bucket_m=0.7, index_min_segments=0)
    mount_ang = np.repeat(np.radians(np.linspace(-78.75, 78.75, 8)), 3)
    mount = 0.2 * np.column_stack([np.cos(mount_ang), np.sin(mount_ang)])
    rel = mount_ang + np.tile(np.radians([-15.0, 0.0, 15.0]), 8)
    fan = RayFan(mount, rel)
    for k in range(8):
        x, y, h = rng.uniform(1.0, 11.0), rng.uniform(1.0, 11.0), rng.uniform(-math.pi, math.pi)
        t = 0.9 * k
        dist, inc = world.cast_fan(fan, x, y, h, 3.0, t, return_incidence=True)
        c, s = math.cos(h), math.sin(h)
        origins = [(x + c * mx - s * my, y + s * mx + c * my) for mx, my in mount]
        hx, hy = walker.position_at(t)
        ref_d, ref_i = _brute_cast(seg, np.vstack([circ, [[hx, hy, 0.3]]]), origins, rel + h,
                                   3.0)
        np.testing.assert_allclose(dist, ref_d, rtol=TOL, atol=TOL)
        np.testing.assert_allclose(inc, ref_i, rtol=1e-7, atol=1e-7)
        no_humans = world.cast_fan(fan, x, y, h, 3.0, t, include_humans=False)
        np.testing.assert_allclose(no_humans, _brute_cast(seg, circ, origins, rel + h, 3.0)[0],
                                   rtol=TOL, atol=TOL)


@pytest.mark.parametrize("seed", range(4))
def test_clearance_matches_brute_force(seed):
    rng = np.random.default_rng(300 + seed)
    world, seg, circ = _random_world(rng, n_circles=0)
    for px, py in rng.uniform(0.3, 11.7, (40, 2)):
        static, human = world.clearance((float(px), float(py)))
        d = _brute_segment_distance(seg.tolist(), px, py)
        assert static == pytest.approx(d, abs=1e-12)  # open segments: nothing is inside
        assert human == math.inf


def test_clearance_inside_a_solid_is_negative_depth():
    # A 2 x 2 box centred on (5, 5): from (5.3, 5.0) the nearest edge is x = 6, 0.7 m away.
    sc = Scenario(bounds_m=(0.0, 0.0, 10.0, 10.0), start=Pose2D(1.0, 1.0, 0.0), goal=(9.0, 9.0),
                  obstacles=[PolygonObstacle([(4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)]),
                             WallObstacle(1.0, 8.0, 3.0, 8.0, 0.2),
                             CircleObstacle(8.0, 2.0, 0.5)])
    world = World.from_scenario(sc, index_min_segments=0, bucket_m=0.5)
    assert world.clearance((5.3, 5.0))[0] == pytest.approx(-0.7, abs=1e-12)
    assert world.clearance((2.0, 8.05))[0] == pytest.approx(-0.05, abs=1e-12)  # in the wall
    assert world.clearance((5.0, 7.5))[0] == pytest.approx(1.5, abs=1e-12)  # above the box
    assert world.clearance((8.0, 3.0))[0] == pytest.approx(0.5, abs=1e-12)  # circle
    assert world.clearance(np.array([5.0, 7.5]))[0] == pytest.approx(1.5, abs=1e-12)
    with pytest.raises(ValueError, match="xy: must be finite"):
        world.clearance((math.nan, 1.0))


def test_results_do_not_depend_on_the_window_cache(monkeypatch):
    poses = np.random.default_rng(8).uniform(1.0, 11.0, (30, 3))
    fan = RayFan(np.array([[0.2, 0.0], [0.0, 0.2]]), np.array([0.1, 1.5]))

    def answers(world, order):
        out = {}
        for i in order:
            p = poses[i]
            out[i] = world.cast_fan(fan, *p, 3.0).tolist() + list(world.clearance((p[0], p[1])))
        return out

    cached, _seg, _circ = _random_world(np.random.default_rng(7))
    first = answers(cached, range(30))
    monkeypatch.setattr(world_mod, "MAX_CACHED_WINDOWS", 3)  # forces constant rebuilding
    starved, _seg, _circ = _random_world(np.random.default_rng(7))
    again = answers(starved, reversed(range(30)))
    assert again == first  # bit-identical: a result is a pure function of the query
    assert len(starved._windows) <= 3
    monkeypatch.setattr(world_mod, "MAX_CACHED_WINDOWS", 4096)
    monkeypatch.setattr(world_mod, "MAX_CACHED_FLOATS", 1000)  # the size budget bounds it too
    budget, _seg, _circ = _random_world(np.random.default_rng(7))
    assert answers(budget, range(30)) == first
    assert budget._cached_floats <= 1000 + 30 * len(budget.segments) + 100


def test_range_sensors_fan_path_equals_generic_path():
    """RangeSensors on the real World (cast_fan) and on a view offering only cast_rays give the
    same readings from the same seed, specular misses included."""
    rng = np.random.default_rng(11)
    world, _seg, _circ = _random_world(rng)

    class RaysOnly:
        def cast_rays(self, *args, **kw):
            return world.cast_rays(*args, **kw)

    sim = SimParams(sonar_specular_miss_prob=0.5)
    fast = RangeSensors(RobotParams(), sim, np.random.default_rng(3))
    generic = RangeSensors(RobotParams(), sim, np.random.default_rng(3))
    for x, y, h in rng.uniform(1.0, 11.0, (25, 3)):
        a = fast.read(world, x, y, h, 0.0)
        b = generic.read(RaysOnly(), x, y, h, 0.0)
        np.testing.assert_allclose(np.array(a), np.array(b), rtol=TOL, atol=TOL)


def test_ray_fan_rejects_bad_input():
    with pytest.raises(ValueError, match="mount_xy_m: must have shape"):
        RayFan(np.zeros((3, 2)), np.zeros(2))
    with pytest.raises(ValueError, match="must be finite"):
        RayFan(np.array([[0.0, math.nan]]), np.zeros(1))
    world = World(np.zeros((0, 4)), np.zeros((0, 3)), [], (0.0, 0.0, 1.0, 1.0))
    fan = RayFan(np.zeros((1, 2)), np.zeros(1))
    with pytest.raises(ValueError, match="pose: must be finite"):
        world.cast_fan(fan, math.inf, 0.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="max_range_m"):
        world.cast_fan(fan, 0.5, 0.5, 0.0, -1.0)


def test_precomputed_walks_match_human_position_at():
    humans = [Human(path=[(1.0, 1.0), (4.0, 1.0), (4.0, 5.0)], speed_m_s=0.8, mode="loop"),
              Human(path=[(2.0, 2.0), (2.0, 6.0), (5.0, 6.0)], speed_m_s=1.1, mode="pingpong"),
              Human(path=[(7.0, 7.0)], speed_m_s=0.5, mode="stand"),
              Human(path=[(3.0, 3.0), (3.0, 3.0)], speed_m_s=0.5, mode="loop")]
    world = World(np.zeros((0, 4)), np.zeros((0, 3)), humans, (0.0, 0.0, 10.0, 10.0))
    for t in np.concatenate([[0.0, -1.0, 12.0], np.random.default_rng(5).uniform(0, 60, 50)]):
        expected = [h.position_at(float(t)) for h in humans]
        assert world.human_positions(float(t)).tolist() == [list(p) for p in expected]
    # by hand: the loop walker after 5 s has walked 4 m: 3 m along x, then 1 m up
    assert world.human_positions(5.0)[0].tolist() == [4.0, 2.0]


def test_circle_hits_by_hand():
    # Disc of radius 1 at (3, 0). A ray from (0, 0) along +x meets it at x = 2, head-on; one
    # from (0, 0.5) meets it at x = 3 - sqrt(1 - 0.25), where the normal is 30 deg off the ray
    # (cos(incidence) = sqrt(0.75) / 1); from inside (3.2, 0) the distance is 0; a ray along +y
    # from the origin misses; with max range 1.5 the first hit (2 m) is reported as no echo.
    world = World(np.zeros((0, 4)), np.array([[3.0, 0.0, 1.0]]), [], (-6.0, -6.0, 6.0, 6.0))
    origins = np.array([[0.0, 0.0], [0.0, 0.5], [3.2, 0.0], [0.0, 0.0]])
    angles = np.array([0.0, 0.0, 1.0, math.pi / 2])
    dist, inc = world.cast_rays(origins, angles, 3.0, return_incidence=True)
    assert dist[0] == pytest.approx(2.0, abs=1e-12)
    assert inc[0] == pytest.approx(0.0, abs=1e-6)
    assert dist[1] == pytest.approx(3.0 - math.sqrt(0.75), abs=1e-12)
    assert inc[1] == pytest.approx(math.radians(30.0), abs=1e-9)
    assert dist[2] == 0.0 and inc[2] == 0.0
    assert dist[3] == math.inf and math.isnan(inc[3])
    assert world.cast_rays(origins[:1], angles[:1], 1.5).tolist() == [math.inf]


def test_nearest_of_several_segments_and_circles_by_hand():
    # Along +x from the origin: a wall at x = 2.5, a disc (x = 1.75, r = 0.25) nearer at 1.5,
    # and a wall at x = 1 that the ray passes below (it spans y in [0.5, 1]): nearest is 1.5,
    # head-on. Without the disc the wall at 2.5 is next, its incidence 0 as well.
    seg = np.array([[2.5, -1.0, 2.5, 1.0], [1.0, 0.5, 1.0, 1.0]])
    for circles, expected in ((np.array([[1.75, 0.0, 0.25]]), 1.5), (np.zeros((0, 3)), 2.5)):
        world = World(seg, circles, [], (-6.0, -6.0, 6.0, 6.0))
        dist, inc = world.cast_rays(np.zeros(2), np.array([0.0]), 3.0, return_incidence=True)
        assert dist[0] == pytest.approx(expected, abs=1e-12)
        assert inc[0] == pytest.approx(0.0, abs=1e-6)
