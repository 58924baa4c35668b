"""World geometry: ray casting, incidence, clearance, collision, raster edges, index vs brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.types import Pose2D
from sim.scenario import (
    CircleObstacle,
    Human,
    PolygonObstacle,
    RasterLayer,
    Scenario,
    TrapPrefab,
    WallObstacle,
)
from sim.traps import trap_mouth_xy, trap_walls
from sim.world import World, raster_edges


def _scene(**kw) -> Scenario:
    kw.setdefault("bounds_m", (-10.0, -10.0, 10.0, 10.0))
    return Scenario(start=Pose2D(0.0, 0.0, 0.0), goal=(5.0, 5.0), **kw)


def test_ray_against_vertical_wall_at_30_deg():
    # A thin polygon whose left edge is the line x = 2.
    world = World.from_scenario(_scene(obstacles=[
        PolygonObstacle([(2.0, -5.0), (2.5, -5.0), (2.5, 5.0), (2.0, 5.0)])]))
    dist, inc = world.cast_rays(np.zeros((2, 2)), np.radians([30.0, 0.0]), 9.0,
                                return_incidence=True)
    assert dist[0] == pytest.approx(2.0 / math.cos(math.radians(30.0)))
    assert dist[1] == pytest.approx(2.0)
    assert inc[0] == pytest.approx(math.radians(30.0))  # normal is +-x
    assert inc[1] == pytest.approx(0.0)


def test_ray_misses_beyond_max_range_and_sees_boundary():
    world = World.from_scenario(_scene())
    d = world.cast_rays(np.array([[0.0, 0.0], [9.0, 0.0]]), np.array([0.0, 0.0]), 3.0)
    assert d[0] == math.inf  # boundary at x = 10 is 10 m away
    assert d[1] == pytest.approx(1.0)


def test_ray_against_circle_and_incidence():
    world = World.from_scenario(_scene(obstacles=[CircleObstacle(4.0, 0.0, 1.0)]))
    # Ray along y = 0.5: hits x = 4 - sqrt(1 - 0.25); normal makes angle asin(0.5) with the ray.
    d, inc = world.cast_rays(np.array([[0.0, 0.5]]), np.array([0.0]), 9.0,
                             return_incidence=True)
    assert d[0] == pytest.approx(4.0 - math.sqrt(0.75))
    assert inc[0] == pytest.approx(math.asin(0.5))
    inside = world.cast_rays(np.array([[4.0, 0.0]]), np.array([1.0]), 9.0)
    assert inside[0] == 0.0


def test_thick_wall_is_a_rectangle():
    world = World.from_scenario(_scene(obstacles=[WallObstacle(3.0, -2.0, 3.0, 2.0, 0.2)]))
    d = world.cast_rays(np.array([[0.0, 0.0], [0.0, 2.05], [3.0, 5.0]]),
                        np.radians([0.0, 0.0, -90.0]), 9.0)
    assert d[0] == pytest.approx(2.9)  # face at x = 3 - 0.1
    assert d[1] == math.inf  # passes just above the wall's end (no end extension)
    assert d[2] == pytest.approx(3.0)  # top end at y = 2


def test_shared_and_separate_origins_agree():
    world = World.from_scenario(_scene(obstacles=[
        CircleObstacle(2.0, 2.0, 0.5), PolygonObstacle([(-3, -1), (-2, -1), (-2.5, 1)])]))
    ang = np.linspace(-math.pi, math.pi, 64, endpoint=False)
    shared = world.cast_rays(np.zeros(2), ang, 3.0)
    # Nearly the same origin, but not identical: takes the dense (N, K) path.
    near = world.cast_rays(np.column_stack([np.full(64, 1e-12), np.zeros(64)]), ang, 3.0)
    assert np.allclose(shared, near, equal_nan=True)
    assert np.isfinite(shared).sum() > 5


def _brute_force(segs, circles, origins, angles, max_range):
    """Reference: one ray at a time, pure Python."""
    out = []
    for (ox, oy), a in zip(origins, angles, strict=True):
        dx, dy = math.cos(a), math.sin(a)
        best = math.inf
        for x0, y0, x1, y1 in segs:
            ex, ey = x1 - x0, y1 - y0
            den = dx * ey - dy * ex
            if den == 0:
                continue
            wx, wy = x0 - ox, y0 - oy
            t = (wx * ey - wy * ex) / den
            s = (wx * dy - wy * dx) / den
            if 0 <= s <= 1 and t >= 0:
                best = min(best, t)
        for cx, cy, r in circles:
            fx, fy = ox - cx, oy - cy
            b = fx * dx + fy * dy
            c = fx * fx + fy * fy - r * r
            if c <= 0:
                best = 0.0
            elif b * b - c >= 0 and -b - math.sqrt(b * b - c) >= 0:
                best = min(best, -b - math.sqrt(b * b - c))
        out.append(best if best <= max_range else math.inf)
    return np.array(out)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_index_matches_brute_force_on_random_scenes(seed):
    rng = np.random.default_rng(seed)
    p0 = rng.uniform(0, 30, (400, 2))
    ang = rng.uniform(0, 2 * math.pi, 400)
    length = rng.uniform(0.05, 2.0, 400)
    segs = np.column_stack([p0, p0 + length[:, None] * np.column_stack([np.cos(ang),
                                                                         np.sin(ang)])])
    circles = np.column_stack([rng.uniform(0, 30, (20, 2)), rng.uniform(0.1, 0.5, 20)])
    indexed = World(segs, circles, [], (0, 0, 30, 30), index_min_segments=0)
    brute = World(segs, circles, [], (0, 0, 30, 30), index_min_segments=10**9)
    for _ in range(5):
        origin = rng.uniform(2, 28, 2)
        rays = rng.uniform(-math.pi, math.pi, 64)
        expected = _brute_force(segs, circles, np.tile(origin, (64, 1)), rays, 3.0)
        assert np.allclose(indexed.cast_rays(origin, rays, 3.0), expected)
        assert np.allclose(brute.cast_rays(origin, rays, 3.0), expected)
        origins = origin + rng.uniform(-0.3, 0.3, (64, 2))
        expected = _brute_force(segs, circles, origins, rays, 3.0)
        assert np.allclose(indexed.cast_rays(origins, rays, 3.0), expected)
        point = rng.uniform(0, 30, 2)
        assert indexed.clearance(point)[0] == pytest.approx(brute.clearance(point)[0])


def test_clearance_to_segment_and_circle():
    world = World.from_scenario(_scene(obstacles=[
        PolygonObstacle([(3.0, -1.0), (4.0, -1.0), (4.0, 1.0), (3.0, 1.0)]),
        CircleObstacle(-4.0, 0.0, 1.0)]))
    assert world.clearance((0.0, 0.0))[0] == pytest.approx(3.0)  # edge x = 3
    assert world.clearance((2.0, 4.0))[0] == pytest.approx(math.hypot(1.0, 3.0))  # corner
    assert world.clearance((-1.0, 0.0))[0] == pytest.approx(2.0)  # circle: 3 - 1
    assert world.clearance((-4.5, 0.0))[0] == pytest.approx(-0.5)  # inside the circle
    assert world.clearance((3.2, 0.0))[0] == pytest.approx(-0.2)  # inside the polygon
    assert world.clearance((0.0, 0.0))[1] == math.inf  # no humans
    assert world.clearance((0.0, 9.5))[0] == pytest.approx(0.5)  # boundary wall y = 10


def test_circle_collides_static_and_human():
    world = World.from_scenario(_scene(obstacles=[CircleObstacle(2.0, 0.0, 0.5)],
                                       humans=[Human([(0.0, 3.0)], 0.0, "stand", 0.25)]))
    assert world.circle_collides((1.0, 0.0), 0.6)  # gap 0.5 < 0.6
    assert not world.circle_collides((1.0, 0.0), 0.4)
    assert world.circle_collides((0.0, 2.5), 0.3)  # human surface 0.25 away
    assert not world.circle_collides((0.0, 2.0), 0.3)
    assert world.circle_collides((10.5, 0.0), 0.1)  # off the floor


def test_humans_walk_loop_and_pingpong():
    loop = Human([(0.0, 0.0), (4.0, 0.0), (4.0, 3.0)], 1.0, "loop")  # perimeter 4 + 3 + 5
    assert loop.position_at(0.0) == pytest.approx((0.0, 0.0))
    assert loop.position_at(2.0) == pytest.approx((2.0, 0.0))
    assert loop.position_at(5.5) == pytest.approx((4.0, 1.5))
    # 9.5 s: 2.5 m along the closing leg (4,3) -> (0,0) of length 5: halfway.
    assert loop.position_at(9.5) == pytest.approx((2.0, 1.5))
    assert loop.position_at(12.0 + 2.0) == pytest.approx((2.0, 0.0))
    ping = Human([(0.0, 0.0), (4.0, 0.0), (4.0, 3.0)], 2.0, "pingpong")  # length 7
    assert ping.position_at(3.0) == pytest.approx((4.0, 2.0))  # 6 m out
    assert ping.position_at(4.0) == pytest.approx((4.0, 2.0))  # 8 m = 1 m back from the end
    assert ping.position_at(6.0) == pytest.approx((2.0, 0.0))  # 12 m = 2 m from the start
    stand = Human([(1.0, 2.0), (5.0, 5.0)], 1.0, "stand")
    assert stand.position_at(10.0) == (1.0, 2.0)
    world = World.from_scenario(_scene(humans=[ping]))
    assert world.human_positions(6.0) == pytest.approx(np.array([[2.0, 0.0]]))
    d = world.cast_rays(np.array([[2.0, -3.0]]), np.array([math.pi / 2]), 5.0, time_s=6.0)
    assert d[0] == pytest.approx(3.0 - 0.25)
    d = world.cast_rays(np.array([[2.0, -3.0]]), np.array([math.pi / 2]), 5.0, time_s=6.0,
                        include_humans=False)
    assert d[0] == math.inf


def test_raster_centre_cell_gives_four_unit_edges():
    occupied = np.array([[0, 0, 0],
                         [0, 1, 0],
                         [0, 0, 0]], dtype=bool)
    edges = raster_edges(occupied, 1.0, (10.0, 20.0))
    expected = {(10 + 1, 20 + 1, 10 + 2, 20 + 1), (11, 22, 12, 22),  # bottom, top
                (11, 21, 11, 22), (12, 21, 12, 22)}  # left, right
    assert {tuple(e) for e in edges.tolist()} == expected
    raster = RasterLayer(occupied, 1.0, (10.0, 20.0))
    world = World.from_scenario(Scenario(bounds_m=(10.0, 20.0, 13.0, 23.0), raster=raster,
                                         start=Pose2D(10.5, 21.5, 0.0), goal=(12.5, 22.5)))
    d = world.cast_rays(np.array([[10.5, 21.5], [10.2, 20.2]]), np.radians([0.0, 45.0]), 5.0)
    assert d[0] == pytest.approx(0.5)
    assert d[1] == pytest.approx(0.8 * math.sqrt(2.0))  # reaches corner (11, 21)
    assert world.clearance((11.5, 21.5))[0] == pytest.approx(-0.5)  # inside the cell


def test_raster_runs_are_merged():
    occupied = np.array([[1, 1, 1, 1],
                         [1, 1, 1, 1]], dtype=bool)
    edges = raster_edges(occupied, 0.5, (0.0, 0.0))
    assert len(edges) == 4  # one rectangle, not 12 unit edges
    assert {tuple(e) for e in edges.tolist()} == {(0, 0, 2, 0), (0, 1, 2, 1), (0, 0, 0, 1),
                                                  (2, 0, 2, 1)}


def test_u_trap_geometry_and_heading():
    trap = TrapPrefab("U", 5.0, 0.0, 0.0, 2.0, 1.0, 0.1)  # heading +x: enter moving +x
    walls = trap_walls(trap)
    assert len(walls) == 3
    assert trap_mouth_xy(trap) == pytest.approx((4.5, 0.0))
    world = World.from_scenario(_scene(traps=[trap]))
    # Driving +x from the left enters the mouth and meets the back wall at x = 5.5 - 0.05.
    d = world.cast_rays(np.array([[0.0, 0.0]]), np.array([0.0]), 9.0)
    assert d[0] == pytest.approx(5.45)
    # From the right (travelling -x) the closed back blocks at x = 5.5 + 0.05.
    d = world.cast_rays(np.array([[9.0, 0.0]]), np.array([math.pi]), 9.0)
    assert d[0] == pytest.approx(9.0 - 5.55)
    rotated = TrapPrefab("V", 0.0, 0.0, 90.0, 2.0, 2.0, 0.1)
    v = trap_walls(rotated)
    # The apex lies at local (u = +1, v = 0) -> world (0, 1) for heading 90 deg.
    # Walls are extended by thickness/2 = 0.05 along (2, 1)/sqrt(5) in local (u, v).
    assert max(max(w.y0_m, w.y1_m) for w in v) == pytest.approx(1.0 + 0.05 * 2 / math.sqrt(5))
    box = trap_walls(TrapPrefab("box", 0.0, 0.0, 0.0, 2.0, 1.0, 0.1))
    assert len(box) == 5


def test_bad_ray_inputs_raise():
    world = World.from_scenario(_scene())
    with pytest.raises(ValueError, match="origins"):
        world.cast_rays(np.zeros((3, 2)), np.zeros(2), 3.0)
    with pytest.raises(ValueError, match="max_range_m"):
        world.cast_rays(np.zeros((1, 2)), np.zeros(1), math.nan)
    with pytest.raises(ValueError, match="xy"):
        world.clearance((math.nan, 0.0))
