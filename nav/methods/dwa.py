"""`dwa`: the Dynamic Window Approach (Fox, Burgard & Thrun 1997), as ROS's dwa_local_planner /
DWB use it, on the robot's own fused certainty grid.

Each step:
1. the current (v, w) is the previous step's command (the robot ramps its wheels toward it);
2. the dynamic window: the velocities reachable within one control period at the
   acceleration limits, [v - a dt, v + a dt] x [w - a_w dt, w + a_w dt], cut to the robot's
   limits (0 <= v <= v_max, |w| <= w_max) and to what the wheels can drive (|v| + |w| W/2 <=
   v_max); n_v x n_w samples evenly spaced in it;
3. each sample is simulated forward over horizon_s as a circular arc, against a distance field
   of the certainty grid (cells of certainty >= obstacle_min_certainty are obstacles): the
   robot sees what it has sensed, nothing more;
4. samples that cannot stop before their first contact are inadmissible; the others score
   w_heading heading + w_progress progress + w_clearance clearance + w_velocity velocity, each
   term in [-1, 1] (nav/methods/dwa_kernels.rollout_scores says how), and the best is driven.
   With none admissible the robot brakes (the lowest v of the window, w = 0).
Heading and progress aim at a local goal: by default a waypoint on a path planned on the same
grid (nav/methods/grid_plan.py), as ROS runs dwa_local_planner behind a global planner on its
costmap; `plan=None` aims at the goal itself, as Fox et al. did.
The navigator's heading controller then reproduces w: theta_steer = heading + w / gain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from nav.methods.base import Method, MethodContext, SteeringDecision
from nav.methods.dwa_kernels import distance_field, rollout_scores, window_samples_into
from nav.methods.grid_plan import GridPlanner, GridPlanParams
from nav.methods.views import DwaView
from nav.types import frozen_from_fields

ZERO_BITS = np.zeros(8, dtype=np.int8)
VIEW_STRIDE = 2  # the view keeps every second trajectory point (a timeline keeps thousands)


@dataclass(frozen=True)
class DwaParams:
    """Dynamic Window Approach parameters (weights of the score terms, samples, horizon)."""

    v_samples: int = 7  # samples of v across the window
    w_samples: int = 15  # samples of w across the window
    horizon_s: float = 2.0  # forward simulation time
    sim_step_s: float = 0.1  # integration step of the forward simulation
    w_heading: float = 0.8  # end heading toward the goal (Fox's "heading")
    w_progress: float = 1.0  # distance gained toward the goal (DWB's goal-distance critic)
    w_clearance: float = 0.5  # distance to obstacles (Fox's "dist")
    w_velocity: float = 0.2  # forward speed (Fox's "velocity")
    clearance_cap_m: float = 0.5  # clearance beyond this scores as this
    obstacle_min_certainty: int = 3  # grid cells this certain are obstacles
    obstacle_extent_m: float = 0.05  # an obstacle cell's half size: body = radius + this
    # braking decelerations for admissibility; None: the robot's max_accel_m_s2 and the
    # angular acceleration its wheels give, 2 a / W
    brake_m_s2: float | None = None
    brake_rad_s2: float | None = None
    # The local goal the heading and progress terms aim at: a waypoint on a path planned on
    # the same grid (as ROS pairs a global planner with dwa_local_planner), or None: the goal
    # itself (Fox et al.'s original; it parks in front of an obstacle on the goal line)
    plan: GridPlanParams | None = field(default_factory=GridPlanParams)

    def validate(self) -> None:
        if self.plan is not None:
            self.plan.validate()
        for name in ("v_samples", "w_samples"):
            value = getattr(self, name)
            if not (isinstance(value, int) and 1 <= value <= 101):
                raise ValueError(f"{name}: must be an integer in 1..101, got {value!r}")
        for name in ("horizon_s", "sim_step_s", "clearance_cap_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
        if self.sim_step_s > self.horizon_s:
            raise ValueError("sim_step_s: must not exceed horizon_s")
        for name in ("w_heading", "w_progress", "w_clearance", "w_velocity",
                     "obstacle_extent_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name}: must be a finite number >= 0, got {value!r}")
        if not (isinstance(self.obstacle_min_certainty, int) and self.obstacle_min_certainty >= 1):
            raise ValueError(f"obstacle_min_certainty: must be an integer >= 1, got "
                             f"{self.obstacle_min_certainty!r}")
        for name in ("brake_m_s2", "brake_rad_s2"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, float))
                                          and math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be None or a finite number > 0, got {value!r}")


def dynamic_window(v_m_s: float, w_rad_s: float, dt_s: float, accel_m_s2: float,
                   accel_rad_s2: float, v_max_m_s: float, w_max_rad_s: float
                   ) -> tuple[float, float, float, float]:
    """(v_lo, v_hi, w_lo, w_hi): the velocities reachable from (v, w) within dt_s, inside
    0 <= v <= v_max and |w| <= w_max."""
    v_lo = min(max(v_m_s - accel_m_s2 * dt_s, 0.0), v_max_m_s)
    v_hi = min(max(v_m_s + accel_m_s2 * dt_s, 0.0), v_max_m_s)
    w_lo = min(max(w_rad_s - accel_rad_s2 * dt_s, -w_max_rad_s), w_max_rad_s)
    w_hi = min(max(w_rad_s + accel_rad_s2 * dt_s, -w_max_rad_s), w_max_rad_s)
    return v_lo, v_hi, w_lo, w_hi


def window_samples(window: tuple[float, float, float, float], n_v: int, n_w: int,
                   v_max_m_s: float, half_track_m: float) -> np.ndarray:
    """(n, 2) (v, w) samples evenly spaced in the window, without those a wheel cannot drive
    (|v| + |w| W/2 > v_max) unless none is left (then the ones nearest the wheel limit)."""
    out = np.empty((n_v * n_w, 2))
    count = window_samples_into(*window, n_v, n_w, v_max_m_s, half_track_m, out)
    return out[:count]


class Dwa(Method):
    name = "dwa"
    description = "Dynamic Window Approach (Fox, Burgard & Thrun 1997) on the certainty grid"
    params_class = DwaParams

    def __init__(self, params, network, method_params=None) -> None:
        super().__init__(params, network, method_params)
        mp, robot = self.method_params, params.robot
        self.accel_m_s2 = robot.max_accel_m_s2
        self.accel_rad_s2 = 2.0 * robot.max_accel_m_s2 / robot.wheelbase_m
        self.n_steps = max(1, int(round(mp.horizon_s / mp.sim_step_s)))
        cell = params.vfh.cell_m
        # the patch must hold every trajectory and the clearance cap around it
        reach_m = robot.max_speed_m_s * self.n_steps * mp.sim_step_s + mp.clearance_cap_m \
            + robot.radius_m + mp.obstacle_extent_m
        self.half_cells = int(math.ceil(reach_m / cell)) + 1
        size = 2 * self.half_cells + 1
        self._field = np.empty((size, size))
        self.planner = None if mp.plan is None else GridPlanner(params, mp.plan)
        self._settings = np.array([
            self.n_steps, mp.sim_step_s, robot.radius_m + mp.obstacle_extent_m,
            mp.clearance_cap_m, robot.max_speed_m_s,
            self.accel_m_s2 if mp.brake_m_s2 is None else mp.brake_m_s2,
            self.accel_rad_s2 if mp.brake_rad_s2 is None else mp.brake_rad_s2,
            mp.w_heading, mp.w_progress, mp.w_clearance, mp.w_velocity])

    def reset(self, goal_xy: tuple[float, float]) -> None:
        if self.planner is not None:
            self.planner.reset()

    def current_velocity(self, ctx: MethodContext) -> tuple[float, float]:
        command = ctx.previous_command
        if command is None or command.stop:
            return 0.0, 0.0
        return float(command.v_m_s), float(command.omega_rad_s)

    def decide(self, ctx: MethodContext) -> SteeringDecision:
        params, mp = self.params, self.method_params
        robot = params.robot
        pose, goal = ctx.pose, ctx.goal_xy
        local_goal = goal
        if self.planner is not None:
            waypoint = self.planner.waypoint(ctx)
            if waypoint is not None:
                local_goal = waypoint
        v0, w0 = self.current_velocity(ctx)
        window = dynamic_window(v0, w0, ctx.dt_s, self.accel_m_s2, self.accel_rad_s2,
                                robot.max_speed_m_s, robot.max_omega_rad_s)
        samples = window_samples(window, mp.v_samples, mp.w_samples, robot.max_speed_m_s,
                                 robot.wheelbase_m / 2.0)
        cell = params.vfh.cell_m
        ox, oy = ctx.grid_origin_cell
        ix = math.floor(pose.x_m / cell + 1e-9)
        iy = math.floor(pose.y_m / cell + 1e-9)
        h = self.half_cells
        distance_field(ctx.grid, iy - oy - h, ix - ox - h, mp.obstacle_min_certainty, cell,
                       mp.clearance_cap_m + self._settings[2], self._field)
        n = samples.shape[0]
        trajectories = np.empty((n, self.n_steps + 1, 2))
        terms = np.empty((n, 4))
        scores = np.empty(n)
        admissible = np.empty(n, dtype=np.bool_)
        best = rollout_scores(self._field, (ix - h) * cell, (iy - h) * cell, 1.0 / cell,
                              np.array([pose.x_m, pose.y_m, pose.heading_rad]),
                              np.array(local_goal, dtype=float), samples, self._settings,
                              trajectories, terms, scores, admissible)
        if best >= 0:
            v, w = float(samples[best, 0]), float(samples[best, 1])
        else:  # nothing can stop in time: brake as hard as the window allows, straight
            v, w = window[0], 0.0
        # the navigator's heading controller turns theta_steer back into w
        theta_steer = math.remainder(pose.heading_rad + w / params.steering.heading_gain_per_s,
                                     2.0 * math.pi)
        target = math.atan2(goal[1] - pose.y_m, goal[0] - pose.x_m)
        view = DwaView(samples=samples,
                       trajectories_xy=trajectories[:, ::VIEW_STRIDE].astype(np.float32),
                       scores=scores, terms=terms, admissible=admissible, chosen=best,
                       local_goal_xy=local_goal,
                       path_xy=(np.zeros((0, 2)) if self.planner is None
                                else self.planner.path_xy.copy()))
        return frozen_from_fields(
            SteeringDecision, theta_target_rad=target,
            correction_rad=math.remainder(theta_steer - target, 2.0 * math.pi),
            theta_steer_rad=theta_steer, speed_m_s=v,
            collision_radius_m=params.steering.collision_radius_m, active_goal=goal,
            sector_bits=ZERO_BITS, nn_inputs=np.zeros(10), nn_hidden=np.zeros(5),
            nn_outputs=np.zeros(8), nn_choice=-1, agpm=None, method_view=view)


METHODS = (Dwa,)
