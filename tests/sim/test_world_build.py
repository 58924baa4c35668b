"""World.from_scenario builds the static geometry of every shape in one pass; each piece is
checked against the per-shape reference (wall_corners, polygon_edges) it replaces."""

from __future__ import annotations

import numpy as np

from nav.types import Pose2D
from sim.scenario import (
    CircleObstacle,
    PolygonObstacle,
    Scenario,
    TrapPrefab,
    WallObstacle,
)
from sim.traps import trap_walls
from sim.world import (
    World,
    _Solid,
    _solid_boxes,
    polygon_edges,
    polygons_edges,
    wall_corners,
    wall_corners_many,
)


def _walls(rng: np.random.Generator, n: int) -> list[WallObstacle]:
    ends = rng.uniform(0.0, 20.0, size=(n, 4))
    return [WallObstacle(*map(float, e), thickness_m=float(t))
            for e, t in zip(ends, rng.uniform(0.05, 0.5, n), strict=True)]


def test_wall_corners_many_gives_each_walls_corners_bit_for_bit():
    walls = _walls(np.random.default_rng(3), 200)
    many = wall_corners_many(walls)
    assert many.shape == (200, 4, 2)
    for wall, corners in zip(walls, many, strict=True):
        assert np.array_equal(corners, wall_corners(wall))


def test_polygons_edges_stacks_each_shapes_closed_edges():
    rng = np.random.default_rng(4)
    shapes = [rng.uniform(0, 10, size=(k, 2)) for k in (3, 4, 7, 3, 12)]
    edges, offsets = polygons_edges(shapes)
    assert offsets.tolist() == [0, 3, 7, 14, 17, 29]
    for i, pts in enumerate(shapes):
        assert np.array_equal(edges[offsets[i]:offsets[i + 1]], polygon_edges(pts))
    # a triangle by hand: the last edge closes on the first vertex
    tri, off = polygons_edges([np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0]])])
    assert tri.tolist() == [[0, 0, 1, 0], [1, 0, 0, 2], [0, 2, 0, 0]] and off.tolist() == [0, 3]
    empty, off = polygons_edges([])
    assert empty.shape == (0, 4) and off.tolist() == [0]


def test_solid_boxes_of_consecutive_and_scattered_solids_equal_the_plain_loop():
    seg = np.random.default_rng(5).uniform(-5, 5, size=(40, 4))
    for solids in ([_Solid(4, 7), _Solid(7, 11), _Solid(11, 30)],  # one reduceat
                   [_Solid(30, 33), _Solid(4, 9)]):  # out of order: the loop
        plain = np.array([[seg[s.start:s.stop, 0::2].min(), seg[s.start:s.stop, 1::2].min(),
                           seg[s.start:s.stop, 0::2].max(), seg[s.start:s.stop, 1::2].max()]
                          for s in solids])
        assert np.array_equal(_solid_boxes(seg, solids), plain)
    assert _solid_boxes(seg, []).shape == (0, 4)


def test_a_mixed_world_has_the_segments_and_solids_the_per_shape_build_gives():
    rng = np.random.default_rng(6)
    polygons = [PolygonObstacle([tuple(p) for p in (rng.uniform(1, 19, 2)
                                                    + np.array([[0, 0], [0.5, 0], [0.2, 0.4]]))])
                for _ in range(30)]
    walls = _walls(rng, 30)
    trap = TrapPrefab("U", 10.0, 10.0, 30.0, 2.0, 2.0, 0.1)
    sc = Scenario(name="mixed", bounds_m=(0.0, 0.0, 20.0, 20.0),
                  obstacles=[*polygons, CircleObstacle(3.0, 3.0, 0.2), *walls],
                  traps=[trap], start=Pose2D(0.5, 0.5, 0.0), goal=(19.0, 19.0))
    world = World.from_scenario(sc)
    shapes = ([np.asarray(p.points, float) for p in polygons]
              + [wall_corners(w) for w in walls + trap_walls(trap)])
    reference = np.vstack([world.segments[:4]] + [polygon_edges(p) for p in shapes])
    assert np.array_equal(world.segments, reference)
    assert world.circles.tolist() == [[3.0, 3.0, 0.2]]
    assert [(s.start, s.stop) for s in world._solids][:2] == [(4, 7), (7, 10)]
    assert world._solids[-1].stop == len(reference)
