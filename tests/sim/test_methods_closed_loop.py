"""Each baseline method (dwa, vfh+, vfh*, paper*) drives the simulated robot round an obstacle to
its goal, bounded by robot time (the engine's fixed steps)."""

from __future__ import annotations

import pytest

from nav.types import Pose2D
from sim.engine import Simulation
from sim.scenario import CircleObstacle, Scenario, WallObstacle


def obstacle_course() -> Scenario:
    # a post on the straight line to the goal and a short wall beyond it, off to one side
    return Scenario(name="course", bounds_m=(0.0, 0.0, 10.0, 10.0),
                    obstacles=[CircleObstacle(4.0, 5.1, 0.4),
                               WallObstacle(6.5, 3.5, 6.5, 4.8, 0.1)],
                    start=Pose2D(1.0, 5.0, 0.0), goal=(9.0, 5.0), goal_tolerance_m=0.3,
                    time_limit_s=60.0).validate()


@pytest.mark.parametrize("method", ["dwa", "vfh+", "vfh*", "paper*"])
def test_method_reaches_the_goal_round_the_obstacles(method: str) -> None:
    sim = Simulation(obstacle_course(), method=method, fusion="ekf", seed=1)
    metrics = sim.run()
    assert metrics.success, metrics
    assert metrics.collisions == 0
    assert metrics.min_clearance_m > 0.1  # the body surface stayed 0.1 m off every obstacle
    assert metrics.time_s < 40.0
    record = sim.last_record
    assert record.telemetry.method_view is not None  # the method's internals travel along
