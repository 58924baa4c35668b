"""The crowd scenarios of the bundled library (issue 14): social humans in four layouts.

Registered in sim/library.py's BUILDERS, so `python -m sim.library` writes them with the rest.
Every human here is `social` (sim/crowd.py); the robot's task is a straight line through them.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from nav.types import Pose2D
from sim.scenario import GpsReceiver, Human, Scenario, WallObstacle


def _receivers(xmax: float, ymax: float, height_m: float = 2.5) -> list[GpsReceiver]:
    """Four receivers near the corners of a (0, 0)-(xmax, ymax) floor."""
    return [GpsReceiver(0.5, 0.5, height_m), GpsReceiver(xmax - 0.5, 0.5, height_m),
            GpsReceiver(xmax - 0.5, ymax - 0.5, height_m), GpsReceiver(0.5, ymax - 0.5, height_m)]


def _social(path, speed_m_s: float, mode: str = "loop", group: int | None = None) -> Human:
    return Human([(float(x), float(y)) for x, y in path], speed_m_s, mode, 0.25,
                 behaviour="social", group=group)


def crowd_corridor() -> Scenario:
    """A 20 m x 4 m corridor: 5 walkers come toward the robot, 5 walk its way ahead of it,
    each in one of three lanes, looping end to end."""
    lanes = (1.0, 2.0, 3.0)
    humans = []
    for i in range(5):  # toward the robot
        y = lanes[i % 3]
        humans.append(_social([(18.5 - 3.2 * i, y), (1.0, y), (19.0, y)], 0.9 + 0.1 * (i % 3)))
    for i in range(5):  # the robot's way, ahead of it
        y = lanes[(i + 1) % 3]
        humans.append(_social([(4.0 + 3.0 * i, y), (19.0, y), (1.0, y)], 0.8 + 0.1 * (i % 2)))
    return Scenario(
        name="crowd_corridor", description="A 4 m corridor with counter-flow: 10 social "
                                           "walkers, 5 each way.",
        bounds_m=(0.0, 0.0, 20.0, 4.0), humans=humans, gps_receivers=_receivers(20.0, 4.0),
        start=Pose2D(0.8, 2.0, 0.0), goal=(19.2, 2.0), time_limit_s=120.0)


def crowd_crossing() -> Scenario:
    """Two flows of 6 walkers crossing at right angles in a 14 m x 14 m hall; the robot
    crosses both on the diagonal."""
    humans = [_social([(1.0 + 1.7 * i, 5.0 + 0.8 * i), (13.0, 5.0 + 0.8 * i),
                       (1.0, 5.0 + 0.8 * i)], 0.9 + 0.05 * i) for i in range(6)]
    humans += [_social([(5.0 + 0.8 * i, 13.0 - 1.7 * i), (5.0 + 0.8 * i, 1.0),
                        (5.0 + 0.8 * i, 13.0)], 0.85 + 0.05 * i) for i in range(6)]
    return Scenario(
        name="crowd_crossing", description="Two crossing flows of 6 social walkers each in a "
                                           "14 x 14 m hall; the robot crosses both on the "
                                           "diagonal.",
        bounds_m=(0.0, 0.0, 14.0, 14.0), humans=humans, gps_receivers=_receivers(14.0, 14.0),
        start=Pose2D(1.0, 1.0, math.radians(45.0)), goal=(13.0, 13.0), time_limit_s=150.0)


def crowd_standing_group() -> Scenario:
    """Four people stand talking (one group) on the robot's straight line; one walker
    crosses in front of them."""
    humans = [_social([(6.0 + dx, 4.0 + dy)], 0.0, "stand", group=0)
              for dx, dy in ((-0.45, 0.0), (0.45, 0.0), (0.0, -0.45), (0.0, 0.45))]
    humans.append(_social([(3.0, 7.0), (3.0, 1.0)], 0.8, "pingpong"))
    return Scenario(
        name="crowd_standing_group", description="A group of four people stands talking on "
                                                 "the robot's straight line; one walker "
                                                 "crosses.",
        bounds_m=(0.0, 0.0, 12.0, 8.0), humans=humans, gps_receivers=_receivers(12.0, 8.0),
        start=Pose2D(1.0, 4.0, 0.0), goal=(11.0, 4.0), time_limit_s=120.0)


def crowd_doorway() -> Scenario:
    """Two rooms joined by a 1.2 m doorway in a wall at x = 6 m; four walkers go from room
    to room through it, both ways."""
    walls = [WallObstacle(6.0, 0.0, 6.0, 3.4, 0.2), WallObstacle(6.0, 4.6, 6.0, 8.0, 0.2)]
    door = (6.0, 4.0)
    routes = (((10.0, 6.0), (2.0, 6.5), 0.9), ((9.0, 1.5), (2.5, 2.0), 0.8),
              ((2.0, 2.0), (10.0, 2.5), 1.0), ((3.0, 7.0), (10.5, 6.5), 0.85))
    humans = [_social([a, door, b, door], speed) for a, b, speed in routes]
    return Scenario(
        name="crowd_doorway", description="Two rooms joined by a 1.2 m doorway; four social "
                                          "walkers pass through it both ways.",
        bounds_m=(0.0, 0.0, 12.0, 8.0), obstacles=walls, humans=humans,
        gps_receivers=_receivers(12.0, 8.0), start=Pose2D(1.5, 4.0, 0.0), goal=(10.5, 4.0),
        time_limit_s=120.0)


CROWD_BUILDERS: dict[str, Callable[[], Scenario]] = {
    "crowd_corridor": crowd_corridor, "crowd_crossing": crowd_crossing,
    "crowd_standing_group": crowd_standing_group, "crowd_doorway": crowd_doorway,
}
