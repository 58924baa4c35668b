"""The bundled scenario library, built in code so the JSON files always validate.

`python -m sim.library [folder]` (default resources/scenarios/) rewrites every file; the test
suite loads each of them. Layouts follow the paper's figures (Fig. 7, 11, 12) plus a few
general test beds; every scenario has >= 3 ceiling GPS receivers at about 2.5 m.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from nav.types import Pose2D
from sim.crowd_library import CROWD_BUILDERS
from sim.rosmap import load_ros_map, write_pgm
from sim.scenario import (
    CircleObstacle,
    GpsReceiver,
    Human,
    PolygonObstacle,
    Scenario,
    TrapPrefab,
    WallObstacle,
)
from sim.scenario_file import save_scenario

DEFAULT_FOLDER = Path(__file__).resolve().parent.parent / "resources" / "scenarios"
BARN_EXAMPLE_SEED = 7  # the obstacle field of barn_example is drawn from this seed


def _receivers(xmax: float, ymax: float, height_m: float = 2.5) -> list[GpsReceiver]:
    """Four receivers near the corners of a (0, 0)-(xmax, ymax) floor: good geometry."""
    return [GpsReceiver(0.5, 0.5, height_m), GpsReceiver(xmax - 0.5, 0.5, height_m),
            GpsReceiver(xmax - 0.5, ymax - 0.5, height_m), GpsReceiver(0.5, ymax - 0.5, height_m)]


def fig11_obstacle() -> Scenario:
    return Scenario(
        name="fig11_obstacle",
        description="Paper Fig. 11: one general obstacle on the straight line from start to goal.",
        bounds_m=(0.0, 0.0, 10.0, 8.0), obstacles=[CircleObstacle(5.0, 4.0, 0.6)],
        gps_receivers=_receivers(10.0, 8.0), start=Pose2D(1.0, 4.0, 0.0), goal=(9.0, 4.0))


def fig12_human_obstacle() -> Scenario:
    return Scenario(
        name="fig12_human_obstacle",
        description="Paper Fig. 12: a general obstacle and a human near the path at once; the "
                    "robot should avoid the human more broadly. The human paces on the spot "
                    "(0.6 m at 0.3 m/s): the motion detectors see motion, not a standing body.",
        bounds_m=(0.0, 0.0, 10.0, 8.0),
        obstacles=[PolygonObstacle([(3.6, 3.3), (4.4, 3.3), (4.4, 4.1), (3.6, 4.1)])],
        # pacing, not standing: a PIR sees motion (RobotParams.pir_motion_threshold_m_s)
        humans=[Human([(6.2, 4.2), (6.8, 4.2)], 0.3, "pingpong")],
        gps_receivers=_receivers(10.0, 8.0), start=Pose2D(1.0, 4.0, 0.0), goal=(9.0, 4.0))


def fig7_trap() -> Scenario:
    return Scenario(
        name="fig7_trap",
        description="Paper Fig. 7: a U trap opening toward the robot between start and goal "
                    "(AGPM must escape it).",
        bounds_m=(0.0, 0.0, 12.0, 10.0),
        traps=[TrapPrefab("U", 6.0, 5.0, 0.0, 2.4, 1.6, 0.1)],
        gps_receivers=_receivers(12.0, 10.0), start=Pose2D(1.5, 5.0, 0.0), goal=(10.5, 5.0))


def corridor() -> Scenario:
    walls = [WallObstacle(1.0, 3.0, 11.0, 3.0, 0.1), WallObstacle(1.0, 5.0, 11.0, 5.0, 0.1)]
    return Scenario(
        name="corridor", description="A 2 m corridor with two boxes to weave around.",
        bounds_m=(0.0, 0.0, 12.0, 8.0),
        obstacles=walls + [PolygonObstacle([(4.0, 3.05), (4.6, 3.05), (4.6, 3.7), (4.0, 3.7)]),
                           PolygonObstacle([(7.5, 4.3), (8.1, 4.3), (8.1, 4.95), (7.5, 4.95)])],
        gps_receivers=_receivers(12.0, 8.0), start=Pose2D(0.6, 4.0, 0.0), goal=(11.4, 4.0))


def furnished_room() -> Scenario:
    return Scenario(
        name="furnished_room", description="A 10 x 8 m room with a table, chairs, shelves and "
                                           "a partition wall with a door gap.",
        bounds_m=(0.0, 0.0, 10.0, 8.0),
        obstacles=[
            PolygonObstacle([(3.0, 3.0), (4.6, 3.0), (4.6, 4.0), (3.0, 4.0)]),  # table
            CircleObstacle(2.6, 3.5, 0.25), CircleObstacle(5.0, 3.5, 0.25),  # chairs
            PolygonObstacle([(0.1, 6.8), (2.5, 6.8), (2.5, 7.3), (0.1, 7.3)]),  # shelf
            WallObstacle(6.5, 0.0, 6.5, 3.5, 0.12), WallObstacle(6.5, 4.7, 6.5, 8.0, 0.12),
            PolygonObstacle([(8.0, 6.0), (9.2, 6.5), (8.6, 7.4)]),  # armchair
        ],
        gps_receivers=_receivers(10.0, 8.0), start=Pose2D(1.0, 1.0, math.radians(30.0)),
        goal=(8.8, 2.0))


def cluttered_field() -> Scenario:
    rng = np.random.default_rng(11)
    circles: list[CircleObstacle] = []
    while len(circles) < 18:  # rejection sampling keeps a free zone around start and goal
        x, y, r = rng.uniform(2.0, 10.0), rng.uniform(0.8, 9.2), rng.uniform(0.15, 0.4)
        if math.hypot(x - 1.0, y - 5.0) < 1.5 or math.hypot(x - 11.0, y - 5.0) < 1.5:
            continue
        if any(math.hypot(x - c.x_m, y - c.y_m) < r + c.radius_m + 0.7 for c in circles):
            continue
        circles.append(CircleObstacle(round(x, 3), round(y, 3), round(r, 3)))
    return Scenario(
        name="cluttered_field", description="18 round obstacles scattered with >= 0.7 m gaps.",
        bounds_m=(0.0, 0.0, 12.0, 10.0), obstacles=list(circles),
        gps_receivers=_receivers(12.0, 10.0), start=Pose2D(1.0, 5.0, 0.0), goal=(11.0, 5.0))


def walking_humans() -> Scenario:
    return Scenario(
        name="walking_humans", description="Three people cross the robot's path.",
        bounds_m=(0.0, 0.0, 12.0, 8.0),
        humans=[Human([(4.0, 1.0), (4.0, 7.0)], 0.8, "pingpong"),
                Human([(7.0, 7.0), (7.0, 1.0)], 0.6, "pingpong"),
                Human([(9.0, 2.0), (10.5, 4.0), (9.0, 6.0)], 0.5, "loop")],
        gps_receivers=_receivers(12.0, 8.0), start=Pose2D(1.0, 4.0, 0.0), goal=(11.0, 4.0))


def default() -> Scenario:
    return Scenario(
        name="default", description="Shows everything: obstacles, a U trap, walking humans "
                                    "and four GPS receivers.",
        bounds_m=(0.0, 0.0, 12.0, 10.0),
        obstacles=[CircleObstacle(3.5, 3.0, 0.5),
                   PolygonObstacle([(3.0, 6.5), (4.2, 6.2), (4.5, 7.4), (3.3, 7.8)]),
                   WallObstacle(9.0, 6.5, 11.0, 6.5, 0.1)],
        humans=[Human([(5.0, 1.0), (5.0, 8.5)], 0.6, "pingpong"),
                Human([(9.5, 2.0), (10.5, 3.5)], 0.4, "loop")],
        traps=[TrapPrefab("U", 7.5, 5.0, 0.0, 2.2, 1.5, 0.1)],
        gps_receivers=_receivers(12.0, 10.0), start=Pose2D(1.0, 5.0, 0.0), goal=(11.0, 8.5))


def barn_example_map(folder: Path) -> Path:
    """Write a small BARN-like ROS map (cylinders on a 0.15 m pitch) next to the scenarios."""
    rng = np.random.default_rng(BARN_EXAMPLE_SEED)
    res_m, rows, cols = 0.05, 160, 100  # 5 x 8 m
    occupied = np.zeros((rows, cols), dtype=bool)  # row 0 = lowest y
    yy, xx = np.mgrid[0:rows, 0:cols]
    for _ in range(14):
        cx, cy = rng.uniform(0.5, 4.5), rng.uniform(2.0, 6.0)
        occupied |= np.hypot((xx + 0.5) * res_m - cx, (yy + 0.5) * res_m - cy) <= 0.15
    grey = np.where(occupied, 0, 254).astype(np.uint8)[::-1]  # image row 0 = top
    write_pgm(folder / "barn_example.pgm", grey)
    yaml = folder / "barn_example.yaml"
    yaml.write_text("image: barn_example.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n"
                    "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n")
    return yaml


def barn_example(folder: Path) -> Scenario:
    raster = load_ros_map(barn_example_map(folder))
    raster.source = "barn_example.yaml"
    return Scenario(
        name="barn_example", description="A BARN-style ROS map (raster layer): cylinders "
                                         "between start and goal.",
        bounds_m=(0.0, 0.0, 5.0, 8.0), raster=raster,
        gps_receivers=_receivers(5.0, 8.0), start=Pose2D(2.5, 0.8, math.radians(90.0)),
        goal=(2.5, 7.4), goal_tolerance_m=0.5, time_limit_s=100.0)


BUILDERS: dict[str, Callable[[], Scenario]] = {
    "fig11_obstacle": fig11_obstacle, "fig12_human_obstacle": fig12_human_obstacle,
    "fig7_trap": fig7_trap, "corridor": corridor, "furnished_room": furnished_room,
    "cluttered_field": cluttered_field, "walking_humans": walking_humans, "default": default,
}
BUILDERS.update(CROWD_BUILDERS)  # the crowd scenarios (sim/crowd_library.py)


def write_library(folder: str | Path = DEFAULT_FOLDER) -> list[Path]:
    """(Re)write every bundled scenario into `folder`; returns the JSON paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, build in BUILDERS.items():
        path = folder / f"{name}.json"
        save_scenario(build(), path)
        written.append(path)
    path = folder / "barn_example.json"
    save_scenario(barn_example(folder), path)
    written.append(path)
    return written


if __name__ == "__main__":
    for p in write_library(sys.argv[1] if len(sys.argv) > 1 else DEFAULT_FOLDER):
        print(p)
