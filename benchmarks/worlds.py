"""The benchmark worlds shared by bench_world, bench_closed_loop, bench_navigator and
golden_runs: random circle fields, boxes, walls, a mixed 100,000-obstacle floor and the
bundled BARN raster scenario. Every world is a plain `Scenario`, seeded, so a figure can be
reproduced from its name alone (`named_scenario`)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from nav.types import Pose2D
from sim.scenario import (
    CircleObstacle,
    GpsReceiver,
    PolygonObstacle,
    Scenario,
    WallObstacle,
)
from sim.scenario_file import load_scenario

SCENARIOS_DIR = Path(__file__).resolve().parent.parent / "resources" / "scenarios"
CIRCLE_SIDE_M = 20.0  # the circle worlds: a 20 m x 20 m floor ...
CIRCLE_RADIUS_M = (0.1, 0.3)  # ... with circles of radius 0.1-0.3 m placed at random
KEEP_CLEAR_M = 0.8  # no obstacle centre this close to the start or the goal


def _receivers(side_x_m: float, side_y_m: float) -> list[GpsReceiver]:
    """4 ceiling receivers 0.5 m in from the corners, 2.5 m high."""
    return [GpsReceiver(0.5, 0.5, 2.5), GpsReceiver(side_x_m - 0.5, 0.5, 2.5),
            GpsReceiver(side_x_m - 0.5, side_y_m - 0.5, 2.5),
            GpsReceiver(0.5, side_y_m - 0.5, 2.5)]


def circles_scenario(n_circles: int, side_m: float = CIRCLE_SIDE_M, seed: int = 0) -> Scenario:
    """n_circles random circles (radius 0.1-0.3 m) on a side_m square floor; start (2, 2)
    heading 45 deg, goal (side - 2, side - 2), 4 GPS receivers (the issue's circle worlds)."""
    rng = np.random.default_rng(seed)
    start, goal = (2.0, 2.0), (side_m - 2.0, side_m - 2.0)
    xy = rng.uniform(0.0, side_m, (int(n_circles * 1.2) + 16, 2))
    keep = ((np.hypot(*(xy - start).T) > KEEP_CLEAR_M)
            & (np.hypot(*(xy - goal).T) > KEEP_CLEAR_M))
    xy = xy[keep][:n_circles]
    while len(xy) < n_circles:  # (only for absurd densities) top up one by one
        p = rng.uniform(0.0, side_m, 2)
        if math.dist(p, start) > KEEP_CLEAR_M and math.dist(p, goal) > KEEP_CLEAR_M:
            xy = np.vstack([xy, p])
    radii = rng.uniform(*CIRCLE_RADIUS_M, n_circles)
    obstacles = [CircleObstacle(float(x), float(y), float(r))
                 for (x, y), r in zip(xy, radii, strict=True)]
    return Scenario(name=f"circles{n_circles}", bounds_m=(0.0, 0.0, side_m, side_m),
                    obstacles=obstacles, gps_receivers=_receivers(side_m, side_m),
                    start=Pose2D(*start, math.radians(45.0)), goal=goal,
                    time_limit_s=1e5)


def circle_side_m(n_circles: int) -> float:
    """Floor side of the benchmark circle world of n_circles: 20 m up to 1,000 circles (the
    issue's table), then grown so the density stays that of the 1,000-circle world (2.5 per
    square metre, the densest): 10,000 circles lie on 63.2 m x 63.2 m."""
    return max(CIRCLE_SIDE_M, CIRCLE_SIDE_M * math.sqrt(n_circles / 1000.0))


def boxes_scenario(n_boxes: int, size_m: float, rng: np.random.Generator,
                   keep_clear: tuple[tuple[float, float], ...] = ((1.0, 1.0), (19.0, 19.0)),
                   ) -> Scenario:
    """A 20 m x 20 m floor with n_boxes square boxes (4 segments each) away from start/goal."""
    obstacles = []
    while len(obstacles) < n_boxes:
        x, y = rng.uniform(1.0, 19.0, 2)
        if any(np.hypot(x - cx, y - cy) < 1.5 for cx, cy in keep_clear):
            continue
        h = size_m / 2
        obstacles.append(PolygonObstacle([(x - h, y - h), (x + h, y - h), (x + h, y + h),
                                          (x - h, y + h)]))
    return Scenario(name=f"boxes{n_boxes}", bounds_m=(0.0, 0.0, 20.0, 20.0),
                    obstacles=obstacles, start=Pose2D(1.0, 1.0, 0.78), goal=(19.0, 19.0),
                    goal_tolerance_m=0.3, time_limit_s=1e5)


def walls_scenario(n_walls: int, rng: np.random.Generator) -> Scenario:
    """Short thin walls scattered over a floor sized so density stays ~constant."""
    side = max(20.0, float(np.sqrt(n_walls)) * 2.0)
    obstacles = []
    for _ in range(n_walls):
        x, y = rng.uniform(0.0, side, 2)
        a = rng.uniform(0, np.pi)
        obstacles.append(WallObstacle(x, y, x + 0.5 * np.cos(a), y + 0.5 * np.sin(a), 0.05))
    return Scenario(name=f"walls{n_walls}", bounds_m=(0.0, 0.0, side, side), obstacles=obstacles,
                    start=Pose2D(side / 2, side / 2, 0.0), goal=(side / 2 + 1, side / 2),
                    time_limit_s=1e5)


def mixed_scenario(n_obstacles: int, seed: int = 0) -> Scenario:
    """n_obstacles obstacles, a third each circles (radius 0.1-0.3 m), square boxes (0.2-0.5 m)
    and thin walls (0.3-1 m long, 0.05 m thick), at 0.5 obstacles per square metre on a square
    floor (100,000 obstacles: 447 m x 447 m). The robot starts in a cleared 2 m disc at the
    centre, heading for a goal 15 m away."""
    rng = np.random.default_rng(seed)
    side = math.sqrt(n_obstacles / 0.5)
    mid = side / 2.0
    start, goal = (mid, mid), (mid + 10.6, mid + 10.6)
    xy = rng.uniform(0.0, side, (int(n_obstacles * 1.1) + 16, 2))
    keep = ((np.hypot(*(xy - start).T) > 2.0) & (np.hypot(*(xy - goal).T) > 1.0))
    xy = xy[keep][:n_obstacles]
    kind = np.arange(len(xy)) % 3
    size = rng.uniform(0.0, 1.0, len(xy))
    ang = rng.uniform(0.0, math.pi, len(xy))
    obstacles: list = []
    for (x, y), k, s, a in zip(xy.tolist(), kind, size, ang, strict=True):
        if k == 0:
            obstacles.append(CircleObstacle(x, y, 0.1 + 0.2 * s))
        elif k == 1:
            h = 0.1 + 0.15 * s
            obstacles.append(PolygonObstacle([(x - h, y - h), (x + h, y - h), (x + h, y + h),
                                              (x - h, y + h)]))
        else:
            length = 0.3 + 0.7 * s
            obstacles.append(WallObstacle(x, y, x + length * math.cos(a),
                                          y + length * math.sin(a), 0.05))
    return Scenario(name=f"mixed{n_obstacles}", bounds_m=(0.0, 0.0, side, side),
                    obstacles=obstacles, gps_receivers=_receivers(side, side),
                    start=Pose2D(*start, math.radians(45.0)), goal=goal, time_limit_s=1e5)


def barn_scenario() -> Scenario:
    """The bundled BARN-style ROS map (raster layer): resources/scenarios/barn_example.json."""
    return load_scenario(SCENARIOS_DIR / "barn_example.json")


def named_scenario(name: str) -> Scenario:
    """'circlesN', 'mixedN', 'barn' or a bundled scenario's file stem ('default', ...)."""
    if name.startswith("circles"):
        n = int(name[len("circles"):])
        return circles_scenario(n, circle_side_m(n))
    if name.startswith("mixed"):
        return mixed_scenario(int(name[len("mixed"):]))
    if name == "barn":
        return barn_scenario()
    return load_scenario(SCENARIOS_DIR / f"{name}.json")
