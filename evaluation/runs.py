"""Batch job functions that keep what the figures and the failure analysis need.

`sim.batch.run_job` returns only the metrics row; `run_traced` returns that row plus a thinned
trace (true path, human positions, localisation error) and a failure cause computed from the
telemetry at the end of the run. `run_patrol` drives a long waypoint patrol for the localisation
claim. Both are module-level functions of a picklable `sim.batch.Job`, so they run on any
`concurrent.futures.Executor` through `sim.batch.run_batch(jobs, executor, job_fn=...)`.
"""

from __future__ import annotations

import math

import numpy as np

from nav.types import Pose2D
from sim.batch import Job, load_task
from sim.scenario import CircleObstacle, GpsReceiver, Scenario

TRACE_EVERY_STEPS = 5  # keep every 5th control step (0.5 s at 10 Hz): enough for a path plot
STUCK_WINDOW_S = 20.0  # a timeout that moved less than STUCK_MOVE_M in its last 20 s is "stuck"
STUCK_MOVE_M = 0.5
NEAR_OBSTACLE_M = 0.3  # body-surface clearance below this at the end = "near an obstacle"
NEAR_GOAL_FACTOR = 3.0  # a timeout ending within 3 goal tolerances of the goal is "near goal"

CAUSES = ("success", "collision", "timeout: stuck near an obstacle", "timeout: stuck in the open",
          "timeout: near the goal", "timeout: moving, far from the goal")

# The long patrol of the localisation claim: an open 12 m x 10 m hall, 4 ceiling receivers,
# two pillars off the route; the robot circles the waypoints until the time limit.
PATROL_WAYPOINTS = ((10.0, 2.0), (10.0, 8.0), (2.0, 8.0), (2.0, 2.0))
PATROL_SWITCH_M = 0.6  # next waypoint once the ESTIMATE is this close (the robot's own belief)
PATROL_TIME_S = 300.0


def classify_outcome(outcome: str, final_goal_m: float, goal_tolerance_m: float,
                     moved_recent_m: float, final_clearance_m: float) -> str:
    """Failure cause of one run (one of CAUSES).

    final_goal_m: true distance to the goal at the end; moved_recent_m: displacement over the
    last STUCK_WINDOW_S; final_clearance_m: body-surface clearance to static obstacles at the end.
    """
    if outcome == "success":
        return CAUSES[0]
    if outcome == "collision":
        return CAUSES[1]
    if final_goal_m <= NEAR_GOAL_FACTOR * goal_tolerance_m:
        return CAUSES[4]
    if moved_recent_m < STUCK_MOVE_M:
        return CAUSES[2] if final_clearance_m < NEAR_OBSTACLE_M else CAUSES[3]
    return CAUSES[5]


def barn_score(success: bool, time_s: float, optimal_time_s: float) -> float:
    """BARN score = success x t_opt / clip(t, 2 t_opt, 8 t_opt) (0 for a failure)."""
    if not (math.isfinite(optimal_time_s) and optimal_time_s > 0):
        raise ValueError(f"optimal_time_s: must be a finite number > 0, got {optimal_time_s!r}")
    if not success:
        return 0.0
    if not math.isfinite(time_s):
        raise ValueError(f"time_s: must be finite for a successful run, got {time_s!r}")
    return optimal_time_s / min(max(time_s, 2.0 * optimal_time_s), 8.0 * optimal_time_s)


BARN_SPEED_M_S = 2.0  # optimal_time = straight-line distance / 2 m/s (the BARN definition)


def optimal_time_s(start_xy, goal_xy) -> float:
    """Straight-line start-goal distance / BARN_SPEED_M_S."""
    return math.dist(start_xy, goal_xy) / BARN_SPEED_M_S


CONTACT_RAYS = 72  # rays around the robot to find where a collision touched (5-deg steps)
CONTACT_RANGE_M = 1.5


def contact_bearing_deg(world, x_m: float, y_m: float, heading_rad: float,
                        time_s: float) -> float:
    """Bearing [deg, +CCW, 0 = straight ahead] of the nearest surface seen from (x, y):
    where a collision touched the body. NaN if nothing lies within CONTACT_RANGE_M."""
    ang = heading_rad + np.linspace(-math.pi, math.pi, CONTACT_RAYS, endpoint=False)
    dist = np.asarray(world.cast_rays(np.array([x_m, y_m]), ang, CONTACT_RANGE_M, time_s))
    if not np.isfinite(dist).any():
        return math.nan
    rel = ang[int(np.argmin(dist))] - heading_rad
    return math.degrees(math.atan2(math.sin(rel), math.cos(rel)))


def _moved_recent(trace_t: list[float], trace_xy: list[tuple[float, float]]) -> float:
    if not trace_t:
        return 0.0
    t_end = trace_t[-1]
    i = next(k for k, t in enumerate(trace_t) if t >= t_end - STUCK_WINDOW_S)
    return math.dist(trace_xy[i], trace_xy[-1])


def _simulate(scenario: Scenario, job: Job, patrol: bool) -> dict:
    from sim.engine import Simulation  # lazy, as sim.batch does: keeps imports light

    sim = Simulation(scenario, method=job.method, fusion=job.fusion, seed=job.seed)
    if job.time_limit_s is not None:
        sim.time_limit_s = float(job.time_limit_s)
    route = list(PATROL_WAYPOINTS) if patrol else []
    if patrol:
        # the patrol never "arrives": success is judged on a vanishing radius
        sim.goal_tolerance_m = 1e-9
        sim.goal_xy = route[0]
        sim.navigator.set_goal(route[0])
    t_s: list[float] = []
    xy: list[tuple[float, float]] = []
    humans: list[list[float]] = []
    err_t: list[float] = []
    err_m: list[float] = []
    wp = 0
    contact_deg = math.nan
    while not sim.done:
        record = sim.step()
        tel = record.telemetry
        pose = record.true_pose
        if record.collided and math.isnan(contact_deg):
            now = sim.robot.true_pose  # after the move that collided
            contact_deg = contact_bearing_deg(sim.world, now.x_m, now.y_m, now.heading_rad,
                                              sim.time_s)
        if patrol and tel is not None:
            target = route[wp % len(route)]
            if math.hypot(tel.pose.x_m - target[0], tel.pose.y_m - target[1]) < PATROL_SWITCH_M:
                wp += 1
                sim.goal_xy = route[wp % len(route)]
                sim.navigator.set_goal(sim.goal_xy)
        if record.index % TRACE_EVERY_STEPS == 0 or record.done:
            t_s.append(float(record.time_s))
            xy.append((float(pose.x_m), float(pose.y_m)))
            humans.append([float(v) for v in np.asarray(record.human_positions).ravel()])
            if tel is not None:
                err_t.append(float(record.time_s))
                err_m.append(math.hypot(tel.pose.x_m - pose.x_m, tel.pose.y_m - pose.y_m))
    metrics = sim.metrics()
    row = {"source": job.task.source, "scenario": scenario.name, "method": sim.method,
           "fusion": sim.fusion, "sensors": sim.nav_params.robot.sensor_suite, "seed": job.seed}
    row.update(metrics.to_dict())
    final = sim.robot.true_pose
    goal = (float(scenario.goal[0]), float(scenario.goal[1]))
    final_goal_m = math.hypot(final.x_m - goal[0], final.y_m - goal[1])
    radius = sim.nav_params.robot.radius_m
    clearance_m = float(sim.world.clearance((final.x_m, final.y_m), sim.time_s)[0]) - radius
    moved = _moved_recent(t_s, xy)
    opt = optimal_time_s((scenario.start.x_m, scenario.start.y_m), goal)
    row.update({
        "final_goal_m": final_goal_m, "final_clearance_m": clearance_m,
        "moved_last_20s_m": moved, "optimal_time_s": opt,
        "robot_radius_m": radius, "waypoints_reached": wp,
        "first_contact_bearing_deg": contact_deg,
        "cause": classify_outcome(metrics.outcome, final_goal_m, scenario.goal_tolerance_m,
                                  moved, clearance_m),
        "barn_score": barn_score(metrics.success, metrics.time_s, opt) if opt > 0 else 0.0,
    })
    trace = {"t_s": t_s, "xy": xy, "humans": humans, "err_t_s": err_t, "err_m": err_m}
    return {"row": row, "trace": trace}


def run_traced(job: Job) -> dict:
    """Run one batch job; {"row": metrics + cause/score columns, "trace": thinned arrays}."""
    return _simulate(load_task(job.task, job.robot_radius_m, job.sensor_suite), job,
                     patrol=False)


def patrol_scenario() -> Scenario:
    """The long loop of the localisation claim (built in code: nothing to keep in sync)."""
    sc = Scenario(
        name="patrol", description="open hall, waypoint patrol for localisation drift",
        bounds_m=(0.0, 0.0, 12.0, 10.0),
        obstacles=[CircleObstacle(6.0, 5.0, 0.6), CircleObstacle(4.0, 5.0, 0.3)],
        gps_receivers=[GpsReceiver(0.5, 0.5, 2.5), GpsReceiver(11.5, 0.5, 2.5),
                       GpsReceiver(11.5, 9.5, 2.5), GpsReceiver(0.5, 9.5, 2.5)],
        start=Pose2D(2.0, 2.0, 0.0), goal=PATROL_WAYPOINTS[-1], goal_tolerance_m=0.3,
        time_limit_s=PATROL_TIME_S, method="paper", fusion="ekf")
    return sc.validate()


def run_patrol(job: Job) -> dict:
    """The patrol for one (fusion, seed); job.task is ignored, job.time_limit_s caps the run."""
    return _simulate(patrol_scenario(), job, patrol=True)
