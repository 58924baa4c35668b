"""paper*'s path following gets the robot (lidar suite, BARN's 0.25 m body) through a 0.7 m gap
in a row of posts, where paper* without it (its earlier default) turns in place in front of the
gap until the time runs out. Bound by simulated time (the scenario's time limit)."""

from __future__ import annotations

from nav.methods.grid_plan import GridPlanParams
from nav.methods.paper_star import PaperStarParams
from nav.navigator import Navigator
from nav.types import Pose2D
from sim.engine import Simulation
from sim.scenario import CircleObstacle, Scenario

POST_RADIUS_M = 0.15
GAP_M = 0.7  # surface to surface: the body (0.5 m) has 0.1 m either side


def row_of_posts() -> Scenario:
    # posts 0.4 m apart (0.1 m between them) across y = 5, with one 0.7 m gap near x = 6.9,
    # far off the straight line from the start to the goal
    xs = [0.3 + 0.4 * k for k in range(16)]
    right = xs[-1] + 2 * POST_RADIUS_M + GAP_M
    xs += [right + 0.4 * k for k in range(8)]
    scenario = Scenario(name="row of posts", bounds_m=(0.0, 0.0, 10.0, 10.0),
                        obstacles=[CircleObstacle(x, 5.0, POST_RADIUS_M) for x in xs],
                        start=Pose2D(2.0, 2.0, 1.5708), goal=(2.0, 8.0), goal_tolerance_m=0.5,
                        time_limit_s=60.0)
    scenario.nav = scenario.nav.replace_in("robot", radius_m=0.25, sensor_suite="lidar")
    return scenario.validate()


def run(method_params: PaperStarParams | None):
    sim = Simulation(row_of_posts(), method="paper*", seed=1)
    if method_params is not None:
        sim.navigator = Navigator(sim.nav_params, method="paper*", fusion=sim.fusion,
                                  method_params=method_params)
        sim.navigator.reset(sim.scenario.start, sim.goal_xy)
    return sim.run()


def test_path_following_passes_the_gap():
    metrics = run(None)
    assert metrics.success, metrics
    assert metrics.collisions == 0
    assert metrics.time_s < 45.0


def test_without_path_following_the_robot_does_not_get_through():
    old = PaperStarParams(follow_path=False, plan=GridPlanParams())
    metrics = run(old)
    assert not metrics.success and metrics.outcome == "timeout", metrics
    assert metrics.collisions == 0
