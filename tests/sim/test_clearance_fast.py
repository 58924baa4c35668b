"""World.clearance's one compiled call (`_static_clearance_kernel`: the bucket search for the
nearest segment, the inside-a-solid test and the circles) against references that look at
EVERY segment, solid and circle, bit for bit (the minimum over a superset is exact, so the
search must find the very same value), plus hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.types import Pose2D
from sim.scenario import CircleObstacle, PolygonObstacle, Scenario, WallObstacle
from sim.world import World
from sim.world_kernels import (
    _circle_clearance_kernel,
    _inside_solids_kernel,
    _segment_distance_kernel,
)


def _reference_static(world: World, px: float, py: float) -> float:
    """Nearest of all segments (the per-segment kernel over the whole world), negated off the
    floor or inside any solid (even-odd over all of them), then the minimum with all circles."""
    d = _segment_distance_kernel(px, py, world._x0, world._y0, world._ex, world._ey,
                                 world._len2)
    xmin, ymin, xmax, ymax = world.bounds_m
    inside = not (xmin <= px <= xmax and ymin <= py <= ymax)
    if not inside and len(world._solids):
        inside = _inside_solids_kernel(px, py, world._seg, world._solid_box,
                                       world._solid_start, world._solid_stop,
                                       np.arange(len(world._solids)))
    static = -d if inside else d
    if len(world._circ):
        static = min(static, _circle_clearance_kernel(px, py, world._circ))
    return static


def _scene(n_boxes: int, seed: int) -> Scenario:
    rng = np.random.default_rng(seed)
    obstacles = []
    for _ in range(n_boxes):
        x, y = rng.uniform(1.0, 19.0, 2)
        h = rng.uniform(0.1, 0.8)
        obstacles.append(PolygonObstacle([(x - h, y - h), (x + h, y - h), (x + h, y + h),
                                          (x - h, y + h)]))
    for _ in range(n_boxes // 2):
        x, y, a = rng.uniform(1.0, 19.0), rng.uniform(1.0, 19.0), rng.uniform(0, math.pi)
        obstacles.append(WallObstacle(x, y, x + 2.0 * math.cos(a), y + 2.0 * math.sin(a), 0.1))
    obstacles.append(CircleObstacle(10.0, 10.0, 0.7))
    return Scenario(bounds_m=(0.0, 0.0, 20.0, 20.0), obstacles=obstacles,
                    start=Pose2D(0.5, 0.5, 0.0), goal=(19.5, 19.5))


@pytest.mark.parametrize(("n_boxes", "index_min", "bucket_m"),
                         [(40, 0, 1.0), (40, 0, 0.37), (3, 0, 1.0), (40, 10**6, 1.0),
                          (0, 0, 1.0)])
def test_clearance_equals_the_all_geometry_reference(n_boxes, index_min, bucket_m):
    world = World.from_scenario(_scene(n_boxes, 11 + n_boxes), bucket_m=bucket_m,
                                index_min_segments=index_min)
    rng = np.random.default_rng(5)
    # mostly on the floor (free space and inside solids), some off it and off the grid
    points = np.vstack([rng.uniform(0.0, 20.0, (300, 2)), rng.uniform(-30.0, 50.0, (60, 2))])
    inside = 0
    for px, py in points.tolist():
        static, human = world.clearance((px, py))
        ref = _reference_static(world, px, py)
        assert static == ref, (px, py, static, ref)
        assert human == math.inf
        inside += static < 0
    assert inside > 0  # the negated branch ran


def test_clearance_by_hand():
    # a 2 x 2 box centred on (5, 5) and a circle r 0.5 at (8, 2), in a 10 x 10 floor;
    # bucket 0.5 so the search must grow its square several times from the open floor
    sc = Scenario(bounds_m=(0.0, 0.0, 10.0, 10.0), start=Pose2D(1.0, 1.0, 0.0), goal=(9.0, 9.0),
                  obstacles=[PolygonObstacle([(4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)]),
                             CircleObstacle(8.0, 2.0, 0.5)])
    world = World.from_scenario(sc, index_min_segments=0, bucket_m=0.5)
    assert world.clearance((5.0, 2.5))[0] == pytest.approx(1.5, abs=1e-12)  # box, not floor
    assert world.clearance((2.5, 5.0))[0] == pytest.approx(1.5, abs=1e-12)  # box edge x = 4
    assert world.clearance((5.5, 5.0))[0] == pytest.approx(-0.5, abs=1e-12)  # inside the box
    assert world.clearance((8.0, 2.2))[0] == pytest.approx(-0.3, abs=1e-12)  # inside the circle
    assert world.clearance((12.0, 5.0))[0] == pytest.approx(-2.0, abs=1e-12)  # off the floor
    assert world.clearance((2.0, 8.0))[0] == pytest.approx(2.0, abs=1e-12)  # floor x = 0 / y = 10
