"""`dwa`: the Dynamic Window Approach (Fox, Burgard & Thrun 1997), as ROS's dwa_local_planner /
DWB use it, on the robot's own fused certainty grid.

Each step:
1. the current (v, w) is the previous step's command (the robot ramps its wheels toward it);
2. the dynamic window: the velocities reachable within one control period at the
   acceleration limits, [v - a dt, v + a dt] x [w - a_w dt, w + a_w dt], cut to the robot's
   limits (0 <= v <= v_max, |w| <= w_max) and to what the wheels can drive (|v| + |w| W/2 <=
   v_max); n_v x n_w samples evenly spaced in it;
3. each sample is simulated forward over horizon_s as a circular arc, against a distance field
   of the certainty grid (cells of certainty >= obstacle_min_certainty are obstacles),
   interpolated between cell centres: the robot sees what it has sensed, nothing more. The
   body is radius + obstacle_extent_m + safety_margin_m (ROS's footprint_padding), + the
   sonar_margin_m with sonar cones;
4. samples that cannot stop before their first contact are inadmissible (a robot already
   touching may turn on the spot or move away, never nearer); the others score w_heading
   heading + w_progress progress + w_clearance clearance + w_velocity velocity + w_path path
   (DWB's PathDist), each term in [-1, 1] (nav/methods/dwa_kernels.rollout_scores says how),
   and the best is driven. Samples slower than min_trans_m_s and min_rot_rad_s stand (ROS's
   stopped velocities): driven only when nothing else is admissible; with none admissible the
   robot brakes (the lowest v of the window, w = 0).
5. recovery (DwaRecoveryParams, as move_base and base_local_planner do): standing for
   patience_s, or no progress_m in progress_window_s, backs the robot up (if the grid behind is
   clear), rotates it in place and plans again.
Heading, progress and path aim at a local goal: by default a waypoint on a path planned on the
same grid (nav/methods/grid_plan.py) with costmap_2d's inflation and the body as its lethal
(inscribed) distance, as ROS runs dwa_local_planner behind a global planner on its costmap;
`plan=None` aims at the goal itself, as Fox et al. did.
The navigator's heading controller then reproduces w: theta_steer = heading + w / gain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from nav.methods.base import (
    NO_NN_HIDDEN,
    NO_NN_INPUTS,
    NO_NN_OUTPUTS,
    NO_SECTOR_BITS,
    Method,
    MethodContext,
    SteeringDecision,
    check_finite_numbers,
)
from nav.methods.dwa_kernels import (
    distance_field,
    field_bilinear,
    rollout_scores,
    window_samples_into,
)
from nav.methods.grid_plan import GridPlanner, GridPlanParams
from nav.methods.views import DwaView
from nav.params import range_sensor_specs
from nav.types import frozen_from_fields

VIEW_STRIDE = 2  # the view keeps every second trajectory point (a timeline keeps thousands)


@dataclass(frozen=True)
class DwaRecoveryParams:
    """What the robot does when DWA has no way forward (ROS move_base's recovery behaviours and
    base_local_planner's escape). Recovery starts when DWA's best sample has stood (none that
    moves was admissible) for patience_s (move_base's controller_patience), or when the robot has moved less than
    progress_m in progress_window_s (its oscillation_distance and oscillation_timeout). Then:
    1. back up straight at backup_speed_m_s for backup_distance_m (base_local_planner's
       escape_vel and escape_reset_dist), if the grid shows the way behind clear;
    2. rotate in place by rotate_rad at rotate_speed_rad_s (rotate_recovery), toward the side
       of the local goal, so that the sensors see round the robot;
    3. plan the path again (move_base replans after a recovery); DWA resumes."""

    patience_s: float = 1.0
    progress_m: float = 0.3
    progress_window_s: float = 8.0
    backup_speed_m_s: float = 0.2
    backup_distance_m: float = 0.2
    rotate_rad: float = math.pi
    rotate_speed_rad_s: float = 1.0

    def validate(self) -> None:
        check_finite_numbers(self, ("patience_s", "progress_m", "progress_window_s",
                                    "backup_speed_m_s", "rotate_speed_rad_s"),
                             positive=True, prefix="recovery.")
        check_finite_numbers(self, ("backup_distance_m", "rotate_rad"), positive=False,
                             prefix="recovery.")


def dwa_plan_params() -> GridPlanParams:
    """The path DWA follows: costmap_2d's inflation over the grid (lethal_m is replaced by the
    DWA body when DwaParams.plan_lethal_is_body)."""
    return GridPlanParams(comfort_m=0.8, penalty=4.0, inflation_decay_per_m=5.0)


@dataclass(frozen=True)
class DwaParams:
    """Dynamic Window Approach parameters (weights of the score terms, samples, horizon)."""

    # dwa_local_planner's defaults (vx_samples 3, vth_samples 20, sim_time 1.7 s)
    v_samples: int = 3  # samples of v across the window
    w_samples: int = 20  # samples of w across the window
    horizon_s: float = 1.7  # forward simulation time
    sim_step_s: float = 0.1  # integration step of the forward simulation
    w_heading: float = 0.8  # end heading toward the goal (Fox's "heading")
    w_progress: float = 1.0  # distance gained toward the goal (DWB's goal-distance critic)
    w_clearance: float = 0.5  # distance to obstacles (Fox's "dist")
    w_velocity: float = 0.2  # forward speed (Fox's "velocity")
    clearance_cap_m: float = 0.5  # clearance beyond this scores as this
    obstacle_min_certainty: int = 3  # grid cells this certain are obstacles
    obstacle_extent_m: float = 0.05  # an obstacle cell's half size: body = radius + this ...
    # ... + this (ROS's footprint_padding). On the 50 BARN worlds with the lidar (5 seeds):
    # 0 m 73 % success (13 % collided), 0.0125 m 67 % (6 %), 0.025 m 59 % (4 %), 0.05 m about
    # 55 % (1 %): a third of the worlds pass only through 0.75 m gaps, for a 0.5 m robot ...
    safety_margin_m: float = 0.0
    # ... + this when the suite has sonar cones: HIMM puts a cone's echo on its axis, while the
    # obstacle may lie anywhere across it (0.27 m to either side at 1 m for 30 degrees)
    sonar_margin_m: float = 0.1
    # samples slower than both stand (ROS's trans_stopped_vel / theta_stopped_vel): standing
    # is for braking only, never the best of several admissible samples
    min_trans_m_s: float = 0.05
    min_rot_rad_s: float = 0.2
    w_path: float = 0.6  # end point near the planned path (DWB's PathDist critic) ...
    path_cap_m: float = 0.5  # ... a distance beyond this scores 0
    # braking decelerations for admissibility; None: the robot's max_accel_m_s2 and the
    # angular acceleration its wheels give, 2 a / W
    brake_m_s2: float | None = None
    brake_rad_s2: float | None = None
    # The local goal the heading and progress terms aim at: a waypoint on a path planned on
    # the same grid (as ROS pairs a global planner with dwa_local_planner), or None: the goal
    # itself (Fox et al.'s original; it parks in front of an obstacle on the goal line)
    plan: GridPlanParams | None = field(default_factory=dwa_plan_params)
    # the plan keeps the robot's centre a body (radius + extent + margin) from obstacle cells,
    # as costmap_2d makes the robot's inscribed radius lethal (instead of plan.lethal_m)
    plan_lethal_is_body: bool = True
    # None: no recovery (the robot brakes and waits when DWA finds no way)
    recovery: DwaRecoveryParams | None = field(default_factory=DwaRecoveryParams)

    def validate(self) -> None:
        if self.plan is not None:
            self.plan.validate()
        if self.recovery is not None:
            self.recovery.validate()
        for name in ("v_samples", "w_samples"):
            value = getattr(self, name)
            if not (isinstance(value, int) and 1 <= value <= 101):
                raise ValueError(f"{name}: must be an integer in 1..101, got {value!r}")
        check_finite_numbers(self, ("horizon_s", "sim_step_s", "clearance_cap_m", "path_cap_m"),
                             positive=True)
        if self.sim_step_s > self.horizon_s:
            raise ValueError("sim_step_s: must not exceed horizon_s")
        check_finite_numbers(self, ("w_heading", "w_progress", "w_clearance", "w_velocity",
                                    "w_path", "obstacle_extent_m", "safety_margin_m",
                                    "sonar_margin_m", "min_trans_m_s", "min_rot_rad_s"),
                             positive=False)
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
        sonar = any(spec.kind == "sonar" for spec in range_sensor_specs(robot, params.vfh))
        self.body_m = (robot.radius_m + mp.obstacle_extent_m + mp.safety_margin_m
                       + (mp.sonar_margin_m if sonar else 0.0))
        # the patch must hold every trajectory and the clearance cap around it
        reach_m = robot.max_speed_m_s * self.n_steps * mp.sim_step_s + mp.clearance_cap_m \
            + self.body_m
        self.half_cells = int(math.ceil(reach_m / cell)) + 1
        size = 2 * self.half_cells + 1
        self._field = np.empty((size, size))
        self._field_cap_m = mp.clearance_cap_m + self.body_m
        # the path points the path term measures against: those within the horizon's reach
        self._path_points = int(math.ceil(
            (robot.max_speed_m_s * self.n_steps * mp.sim_step_s + mp.path_cap_m) / cell)) + 1
        plan = mp.plan
        if plan is not None and mp.plan_lethal_is_body:
            plan = replace(plan, lethal_m=self.body_m,
                           comfort_m=max(plan.comfort_m, self.body_m + cell))
        self.planner = None if plan is None else GridPlanner(params, plan)
        n = mp.v_samples * mp.w_samples
        self._samples = np.empty((n, 2))
        self._trajectories = np.empty((n, self.n_steps + 1, 2))
        self._pose3 = np.empty(3)
        self._goal2 = np.empty(2)
        self._settings = np.array([
            self.n_steps, mp.sim_step_s, self.body_m, mp.clearance_cap_m, robot.max_speed_m_s,
            self.accel_m_s2 if mp.brake_m_s2 is None else mp.brake_m_s2,
            self.accel_rad_s2 if mp.brake_rad_s2 is None else mp.brake_rad_s2,
            mp.w_heading, mp.w_progress, mp.w_clearance, mp.w_velocity, mp.min_trans_m_s,
            mp.min_rot_rad_s, mp.w_path, mp.path_cap_m])
        self._no_path = np.zeros((0, 2))
        self.reset((0.0, 0.0))

    def reset(self, goal_xy: tuple[float, float]) -> None:
        if self.planner is not None:
            self.planner.reset()
        self._blocked_since_s: float | None = None  # no moving sample admissible since
        self._anchor: tuple[float, float, float] | None = None  # (x, y, t) of last progress
        self._recovery: str | None = None  # None, "backup" or "rotate"
        self._recovery_start: tuple[float, float, float] = (0.0, 0.0, 0.0)  # x, y, heading
        self._rotate_sign = 1.0
        self._turned_rad = 0.0
        self.recoveries = 0  # recoveries started this run

    def current_velocity(self, ctx: MethodContext) -> tuple[float, float]:
        command = ctx.previous_command
        if command is None or command.stop:
            return 0.0, 0.0
        return float(command.v_m_s), float(command.omega_rad_s)

    def _needs_recovery(self, moving: bool, x: float, y: float, t: float) -> bool:
        """Update the stuck timers; True when a recovery is due (DwaRecoveryParams)."""
        rp = self.method_params.recovery
        if moving:
            self._blocked_since_s = None
        elif self._blocked_since_s is None:
            self._blocked_since_s = t
        anchor = self._anchor
        if anchor is None or math.hypot(x - anchor[0], y - anchor[1]) >= rp.progress_m:
            self._anchor = anchor = (x, y, t)
        return ((self._blocked_since_s is not None and t - self._blocked_since_s >= rp.patience_s)
                or t - anchor[2] >= rp.progress_window_s)

    def _start_recovery(self, pose, local_goal, x0: float, y0: float) -> None:
        rp = self.method_params.recovery
        self.recoveries += 1
        self._recovery_start = (pose.x_m, pose.y_m, pose.heading_rad)
        bearing = math.atan2(local_goal[1] - pose.y_m, local_goal[0] - pose.x_m)
        self._rotate_sign = 1.0 if math.remainder(bearing - pose.heading_rad,
                                                  2.0 * math.pi) >= 0.0 else -1.0
        self._turned_rad = 0.0  # rotated so far in the rotate stage
        clear = rp.backup_distance_m > 0.0 and self._backup_clear(pose, x0, y0)
        self._recovery = "backup" if clear else "rotate"

    def _backup_clear(self, pose, x0: float, y0: float) -> bool:
        """The grid shows no contact on the straight way backup_distance_m behind the robot."""
        rp = self.method_params.recovery
        cell = self.params.vfh.cell_m
        n = max(1, int(math.ceil(rp.backup_distance_m / (0.5 * cell))))
        c, s = math.cos(pose.heading_rad), math.sin(pose.heading_rad)
        start = field_bilinear(self._field, x0, y0, 1.0 / cell, self._field_cap_m, pose.x_m,
                               pose.y_m) - self.body_m
        for k in range(1, n + 1):
            d = rp.backup_distance_m * k / n
            clear = field_bilinear(self._field, x0, y0, 1.0 / cell, self._field_cap_m,
                                   pose.x_m - d * c, pose.y_m - d * s) - self.body_m
            if clear <= 0.0 and clear < start:
                return False
        return True

    def _recovery_command(self, pose, x0: float, y0: float) -> tuple[float, float] | None:
        """(v, w) of the running recovery stage, None when it has ended."""
        rp = self.method_params.recovery
        sx, sy, sh = self._recovery_start
        if self._recovery == "backup":
            if (math.hypot(pose.x_m - sx, pose.y_m - sy) < rp.backup_distance_m
                    and self._backup_clear(pose, x0, y0)):
                return -rp.backup_speed_m_s, 0.0
            self._recovery = "rotate"
            self._recovery_start = sx, sy, sh = (pose.x_m, pose.y_m, pose.heading_rad)
        if self._recovery == "rotate":
            self._turned_rad += abs(math.remainder(pose.heading_rad - sh, 2.0 * math.pi))
            self._recovery_start = (sx, sy, pose.heading_rad)
            if self._turned_rad < rp.rotate_rad:
                return 0.0, self._rotate_sign * rp.rotate_speed_rad_s
        self._recovery = None
        self._blocked_since_s = None
        self._anchor = None  # progress is measured afresh from here
        if self.planner is not None:
            self.planner.replan_next()
        return None

    def decide(self, ctx: MethodContext) -> SteeringDecision:
        params, mp = self.params, self.method_params
        robot = params.robot
        pose, goal = ctx.pose, ctx.goal_xy
        local_goal = goal
        path_near = self._no_path
        if self.planner is not None:
            waypoint = self.planner.waypoint(ctx)
            if waypoint is not None:
                local_goal = waypoint
                k = self.planner.progress_index
                path_near = self.planner.path_xy[k:k + self._path_points]
        v0, w0 = self.current_velocity(ctx)
        window = dynamic_window(v0, w0, ctx.dt_s, self.accel_m_s2, self.accel_rad_s2,
                                robot.max_speed_m_s, robot.max_omega_rad_s)
        count = window_samples_into(*window, mp.v_samples, mp.w_samples, robot.max_speed_m_s,
                                    robot.wheelbase_m / 2.0, self._samples)
        samples = self._samples[:count].copy()
        cell = params.vfh.cell_m
        ox, oy = ctx.grid_origin_cell
        ix = math.floor(pose.x_m / cell + 1e-9)
        iy = math.floor(pose.y_m / cell + 1e-9)
        h = self.half_cells
        distance_field(ctx.grid, iy - oy - h, ix - ox - h, mp.obstacle_min_certainty, cell,
                       self._field_cap_m, self._field)
        x0, y0 = (ix - h) * cell, (iy - h) * cell
        n = samples.shape[0]
        trajectories = self._trajectories[:n]  # only the view's float32 copy is kept
        terms = np.empty((n, 5))
        scores = np.empty(n)
        admissible = np.empty(n, dtype=np.bool_)
        pose3, goal2 = self._pose3, self._goal2
        pose3[0], pose3[1], pose3[2] = pose.x_m, pose.y_m, pose.heading_rad
        goal2[0], goal2[1] = local_goal
        best = rollout_scores(self._field, x0, y0, 1.0 / cell, pose3, goal2, path_near,
                              samples, self._settings, trajectories, terms, scores, admissible)
        # blocked: the best sample stands (or none is admissible); patience_s of it recovers
        moving = best >= 0 and (samples[best, 0] >= mp.min_trans_m_s
                                or abs(samples[best, 1]) >= mp.min_rot_rad_s)
        if best >= 0:
            v, w = float(samples[best, 0]), float(samples[best, 1])
        else:  # nothing can stop in time: brake as hard as the window allows, straight
            v, w = window[0], 0.0
        recovery = mp.recovery
        if recovery is not None:
            if self._recovery is None and self._needs_recovery(moving, pose.x_m, pose.y_m,
                                                               ctx.time_s):
                self._start_recovery(pose, local_goal, x0, y0)
            if self._recovery is not None:
                command = self._recovery_command(pose, x0, y0)
                if command is not None:
                    v, w = command
                    best = -1
        # the navigator's heading controller turns theta_steer back into w
        theta_steer = math.remainder(pose.heading_rad + w / params.steering.heading_gain_per_s,
                                     2.0 * math.pi)
        target = math.atan2(goal[1] - pose.y_m, goal[0] - pose.x_m)
        view = frozen_from_fields(
            DwaView, samples=samples,
            trajectories_xy=trajectories[:, ::VIEW_STRIDE].astype(np.float32), scores=scores,
            terms=terms, admissible=admissible, chosen=best, local_goal_xy=local_goal,
            path_xy=self._no_path if self.planner is None else self.planner.path_xy,
            recovery=self._recovery)
        return frozen_from_fields(
            SteeringDecision, theta_target_rad=target,
            correction_rad=math.remainder(theta_steer - target, 2.0 * math.pi),
            theta_steer_rad=theta_steer, speed_m_s=v,
            collision_radius_m=params.steering.collision_radius_m, active_goal=goal,
            sector_bits=NO_SECTOR_BITS, nn_inputs=NO_NN_INPUTS, nn_hidden=NO_NN_HIDDEN,
            nn_outputs=NO_NN_OUTPUTS, nn_choice=-1, agpm=None, method_view=view)


METHODS = (Dwa,)
