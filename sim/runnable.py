"""Can a scenario be run at all? The checks that need the compiled world, not just the fields.

`validate_scenario` checks each field on its own; a world whose robot starts inside an obstacle,
off the floor or overlapping a wall (a robot radius too large for its start) passes those checks
but gives contradictory metrics (no collision counted, a negative clearance). The commands that
run a world (`fusionnav run`, `batch`, `emulate`) refuse it first with `check_runnable`.
"""

from __future__ import annotations

from sim.scenario import Scenario, ScenarioError


def check_runnable(scenario: Scenario, file: str | None = None) -> None:
    """Raise ScenarioError("file: start: why") when the robot cannot start where it is placed."""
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
