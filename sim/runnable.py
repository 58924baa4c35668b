"""Can a scenario be run at all? The checks that need the compiled world, not just the fields.

`validate_scenario` checks each field on its own; a world whose robot starts inside an obstacle,
off the floor or overlapping a wall (a robot radius too large for its start) passes those checks
but gives contradictory metrics (no collision counted, a negative clearance), and a goal inside an
obstacle with no room for the robot within the goal tolerance can only time out. The commands that
run a world (`fusionnav run`, `batch`, `emulate`) refuse it first with `check_runnable`.
"""

from __future__ import annotations

import math

from sim.scenario import Scenario, ScenarioError

# where a goal inside an obstacle is looked around for free room: fractions of the tolerance and
# bearings; a coarse search, as the question is only "can this goal be reached at all?"
_GOAL_SEARCH_FRACTIONS = (0.25, 0.5, 0.75, 1.0)
_GOAL_SEARCH_BEARINGS = 16


def _goal_has_room(world, goal_xy: tuple[float, float], tolerance_m: float,
                   radius_m: float) -> bool:
    """Is there a point within `tolerance_m` of the goal where the robot's disc fits?"""
    gx, gy = goal_xy
    points = [(gx, gy)] + [
        (gx + f * tolerance_m * math.cos(2 * math.pi * k / _GOAL_SEARCH_BEARINGS),
         gy + f * tolerance_m * math.sin(2 * math.pi * k / _GOAL_SEARCH_BEARINGS))
        for f in _GOAL_SEARCH_FRACTIONS for k in range(_GOAL_SEARCH_BEARINGS)]
    return any(not world.inside_static(x, y) and world.clearance((x, y), 0.0)[0] >= radius_m
               for x, y in points)


def check_runnable(scenario: Scenario, file: str | None = None) -> None:
    """Raise ScenarioError("file: field: why") when the robot cannot start where it is placed,
    or its goal lies inside an obstacle (or off the floor) with no room for it within the goal
    tolerance."""
    from nav.methods import available_methods
    from sim.world import World  # lazy: the world compiles numba kernels

    known = list(available_methods())
    if scenario.method not in known:
        raise ScenarioError("method", f"unknown method {scenario.method[:40]!r} (choose from "
                            f"{', '.join(known)})", file)
    world = World.from_scenario(scenario)
    x, y = float(scenario.start.x_m), float(scenario.start.y_m)
    radius = float(scenario.nav.robot.radius_m)
    where = f"({x:g}, {y:g})"
    static_m, human_m = world.clearance((x, y), 0.0)  # static_m <= 0: inside (or off the floor)
    if static_m <= 0.0 or world.inside_static(x, y):
        raise ScenarioError("start", f"{where} lies inside an obstacle or off the floor", file)
    if static_m < radius:
        raise ScenarioError("nav.robot.radius_m", f"a robot of radius {radius:g} m at the start "
                            f"{where} overlaps an obstacle or the floor's edge (nearest "
                            f"{static_m:.3g} m from its centre)", file)
    if human_m < radius:
        raise ScenarioError("start", f"{where}: the robot overlaps a human at time 0 (nearest "
                            f"{human_m:.3g} m from its surface)", file)
    gx, gy = float(scenario.goal[0]), float(scenario.goal[1])
    if world.inside_static(gx, gy) and not _goal_has_room(
            world, (gx, gy), float(scenario.goal_tolerance_m), radius):
        raise ScenarioError("goal", f"({gx:g}, {gy:g}) lies inside an obstacle or off the floor, "
                            f"with no room for a robot of radius {radius:g} m within the goal "
                            f"tolerance of {float(scenario.goal_tolerance_m):g} m: the run could "
                            f"only time out", file)
