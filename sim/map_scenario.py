"""A `Scenario` from a ROS map + start/goal: `fusionnav run --map` and BARN index.json entries.

The map's extent is the floor (bounds_m) and its occupied cells the static layer. Indoor-GPS
receivers are placed automatically over the map (`auto_gps_receivers`): a grid on the ceiling,
inset `GPS_INSET_FRACTION` of each side from the map's edges, at `GPS_HEIGHT_M` above the robot's
transmitter, at least 2 x 2 receivers and no more than `GPS_MAX_SPACING_M` apart along either
axis, so every point of the map has receivers on both sides (good trilateration geometry).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from pathlib import Path

from nav.params import NavParams
from nav.types import Pose2D
from sim.params import SimParams
from sim.rosmap import load_ros_map
from sim.scenario import GpsReceiver, Scenario, ScenarioError
from sim.scenario_file import read_json_file

GPS_HEIGHT_M = 2.5  # ceiling receivers this far above the transmitter
GPS_INSET_FRACTION = 0.1  # receivers sit this fraction of the map's side in from each edge
GPS_MAX_SPACING_M = 6.0  # more receivers along a side longer than this


@dataclass(frozen=True)
class MapTask:
    """A plain, picklable description of a map run (what a batch worker receives)."""

    map_path: str
    start: tuple[float, float, float]  # x_m, y_m, heading_deg
    goal: tuple[float, float]
    goal_tolerance_m: float = 0.5
    time_limit_s: float = 120.0
    stop_on_collision: bool = False
    name: str = ""


def auto_gps_receivers(bounds_m: tuple[float, float, float, float],
                       height_m: float = GPS_HEIGHT_M) -> list[GpsReceiver]:
    """Grid of receivers over bounds (xmin, ymin, xmax, ymax): see the module docstring."""
    xmin, ymin, xmax, ymax = bounds_m
    w, h = xmax - xmin, ymax - ymin
    x0, x1 = xmin + GPS_INSET_FRACTION * w, xmax - GPS_INSET_FRACTION * w
    y0, y1 = ymin + GPS_INSET_FRACTION * h, ymax - GPS_INSET_FRACTION * h
    nx = max(2, math.ceil((x1 - x0) / GPS_MAX_SPACING_M) + 1)
    ny = max(2, math.ceil((y1 - y0) / GPS_MAX_SPACING_M) + 1)
    return [GpsReceiver(x0 + (x1 - x0) * i / (nx - 1), y0 + (y1 - y0) * j / (ny - 1), height_m)
            for j in range(ny) for i in range(nx)]


def _finite_tuple(values, n: int, field: str) -> tuple[float, ...]:
    try:
        if isinstance(values, (str, bytes)) or any(
                isinstance(v, (bool, str, bytes)) for v in values):
            raise TypeError("not numbers")
        out = tuple(float(v) for v in values)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an int no float holds
        raise ScenarioError(field, f"must be {n} numbers, got {str(values)[:60]}") from None
    if len(out) != n:
        raise ScenarioError(field, f"must be {n} numbers, got {len(out)}")
    if not all(math.isfinite(v) for v in out):
        raise ScenarioError(field, f"must be finite numbers, got {str(values)[:60]}")
    return out


def scenario_from_map(task: MapTask, nav: NavParams | None = None,
                      sim: SimParams | None = None) -> Scenario:
    """Build and validate the Scenario of `task` (ScenarioError naming the field otherwise)."""
    start = _finite_tuple(task.start, 3, "start")
    goal = _finite_tuple(task.goal, 2, "goal")
    raster = load_ros_map(task.map_path)
    bounds = tuple(float(v) for v in raster.extent_m)
    sim = sim if sim is not None else SimParams()
    if task.stop_on_collision:
        sim = replace(sim, stop_on_collision=True)
    nav = nav if nav is not None else NavParams()
    # the navigator's own stop radius must not exceed the task's success radius
    tol = float(task.goal_tolerance_m)
    if nav.steering.goal_tolerance_m > tol:
        nav = nav.replace_in("steering", goal_tolerance_m=tol)
    scenario = Scenario(
        name=task.name or Path(task.map_path).stem,
        description=f"ROS map {Path(task.map_path).name}",
        bounds_m=bounds, obstacles=[], humans=[], traps=[],
        gps_receivers=auto_gps_receivers(bounds),
        start=Pose2D(start[0], start[1], math.radians(start[2])), goal=goal,
        goal_tolerance_m=tol, time_limit_s=float(task.time_limit_s), raster=raster,
        nav=nav, sim=sim)
    try:
        return scenario.validate()
    except ScenarioError as exc:  # start/goal outside the map: name the map they were put on
        raise exc.in_file(Path(task.map_path).name) from None


def load_map_index(index_path: str | os.PathLike) -> list[MapTask]:
    """Entries of a BARN-style index.json: [{map, start [x, y, heading_deg], goal [x, y],
    goal_tolerance_m, time_limit_s}, ...]; map paths relative to the index's folder.
    BARN counts touching an obstacle as failure, so every task stops on collision."""
    path = Path(index_path)
    data = read_json_file(path)
    if not isinstance(data, list):
        raise ScenarioError("", "must be a JSON list of tasks", path.name)
    tasks = []
    for i, entry in enumerate(data):
        where = f"[{i}]"
        if not isinstance(entry, dict):
            raise ScenarioError(where, "must be an object", path.name)
        for key in ("map", "start", "goal"):
            if key not in entry:
                raise ScenarioError(f"{where}.{key}", "missing", path.name)
        if not isinstance(entry["map"], str):
            raise ScenarioError(f"{where}.map", "must be a file name", path.name)
        try:
            start = _finite_tuple(entry["start"], 3, f"{where}.start")
            goal = _finite_tuple(entry["goal"], 2, f"{where}.goal")
            tol = _finite_tuple([entry.get("goal_tolerance_m", 1.0)], 1,
                                f"{where}.goal_tolerance_m")[0]
            limit = _finite_tuple([entry.get("time_limit_s", 100.0)], 1,
                                  f"{where}.time_limit_s")[0]
        except ScenarioError as exc:
            raise exc.in_file(path.name) from None
        tasks.append(MapTask(map_path=str(path.parent / entry["map"]), start=start, goal=goal,
                             goal_tolerance_m=tol, time_limit_s=limit, stop_on_collision=True,
                             name=Path(entry["map"]).stem))
    return tasks
