"""A path to the goal on the robot's own certainty grid, and the waypoint a method aims at.

Used by `paper*` and `dwa` (as ROS pairs a global planner on the costmap with its local
planner): an A* path (nav/methods/grid_plan_kernels.grid_astar) through the grid the robot has
sensed, cells it has not sensed counting as free, replanned every replan_period_s and when the
robot strays off_path_m from it; the waypoint is the path point lookahead_m ahead of the
robot's nearest path point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nav.methods.base import MethodContext, check_finite_numbers
from nav.methods.dwa_kernels import distance_field
from nav.methods.grid_plan_kernels import (
    MOVES_C,
    MOVES_LEN,
    MOVES_R,
    grid_astar,
    nearest_path_point,
)
from nav.params import NavParams


@dataclass(frozen=True)
class GridPlanParams:
    """The path on the robot's grid (`GridPlanner`)."""

    replan_period_s: float = 1.0  # plan again this often (and when the path is lost)
    lookahead_m: float = 1.0  # theta_target aims at the path point this far along it
    obstacle_min_certainty: int = 3  # grid cells this certain are obstacles for the plan
    lethal_m: float = 0.2  # the path keeps the robot's centre this far from obstacle cells
    # With no path that keeps lethal_m, plan again paying this factor per cell nearer (inf:
    # never): sonar cones close gaps with echoes of their edges, so the least closed crossing
    # of a sensed wall is still worth trying
    lethal_factor: float = 20.0
    comfort_m: float = 0.5  # ... and pays for coming nearer than this
    penalty: float = 2.0  # cost factor 1 + penalty (comfort - d) / comfort near obstacles
    off_path_m: float = 0.6  # farther than this from the path: plan again now
    # 0: the linear penalty above; > 0: costmap_2d's inflation layer out to comfort_m (its
    # inflation_radius), factor 1 + penalty exp(-inflation_decay_per_m (d - lethal_m)), with
    # lethal_m its inscribed radius and this its cost_scaling_factor [1/m]
    inflation_decay_per_m: float = 0.0

    def validate(self) -> None:
        check_finite_numbers(self, ("replan_period_s", "lookahead_m", "comfort_m", "off_path_m"),
                             positive=True)
        if not (isinstance(self.lethal_factor, (int, float)) and self.lethal_factor >= 1):
            raise ValueError(f"lethal_factor: must be a number >= 1 (inf allowed), got "
                             f"{self.lethal_factor!r}")
        check_finite_numbers(self, ("lethal_m", "penalty", "inflation_decay_per_m"),
                             positive=False)
        if not (isinstance(self.obstacle_min_certainty, int) and self.obstacle_min_certainty >= 1):
            raise ValueError(f"obstacle_min_certainty: must be an integer >= 1, got "
                             f"{self.obstacle_min_certainty!r}")


class GridPlanner:
    """The path and waypoint of one run (`reset` forgets them)."""

    def __init__(self, params: NavParams, plan: GridPlanParams) -> None:
        plan.validate()
        self.params = params
        self.method_params = plan
        n = params.vfh.grid_cells
        self._field = np.empty((n, n))
        self._path_cells = np.empty((n * n, 2), dtype=np.int64)
        self.reset()

    @property
    def path_xy(self) -> np.ndarray:
        """(p, 2) [m]: the current path, robot first (empty: none)."""
        return self._path_xy

    @property
    def progress_index(self) -> int:
        """Index in path_xy of the path point nearest the robot at the last `waypoint` call."""
        return self._progress

    def plan_now(self, ctx: MethodContext) -> None:
        """Plan again at once (the next `waypoint` call uses the new path)."""
        self._plan(ctx)

    def replan_next(self) -> None:
        """Plan again at the next waypoint call (after a recovery)."""
        self._planned_at_s = -math.inf

    def reset(self) -> None:
        self._path_xy = np.zeros((0, 2))
        self._planned_at_s = -math.inf
        self._progress = 0

    def _plan(self, ctx: MethodContext) -> None:
        mp = self.method_params
        cell = self.params.vfh.cell_m
        grid = ctx.grid
        n = grid.shape[0]
        ox, oy = ctx.grid_origin_cell
        distance_field(grid, 0, 0, mp.obstacle_min_certainty, cell, mp.comfort_m, self._field)
        pose = ctx.pose
        start_c = math.floor(pose.x_m / cell + 1e-9) - ox
        start_r = math.floor(pose.y_m / cell + 1e-9) - oy
        gx, gy = ctx.goal_xy
        # a goal beyond the grid: plan to where the line toward it leaves the grid
        goal_c = math.floor(gx / cell + 1e-9) - ox
        goal_r = math.floor(gy / cell + 1e-9) - oy
        inside = max(abs(goal_c - start_c), abs(goal_r - start_r))
        limit = min(start_c, start_r, n - 1 - start_c, n - 1 - start_r) - 1
        if inside > limit > 0:
            scale = limit / inside
            goal_c = start_c + int((goal_c - start_c) * scale)
            goal_r = start_r + int((goal_r - start_r) * scale)
        self._planned_at_s = ctx.time_s
        self._progress = 0
        if not (0 <= start_c < n and 0 <= start_r < n and 0 <= goal_c < n and 0 <= goal_r < n):
            self._path_xy = np.zeros((0, 2))
            return
        count = 0
        for factor in (math.inf, mp.lethal_factor):
            count, _ = grid_astar(self._field, start_r, start_c, goal_r, goal_c, cell,
                                  mp.lethal_m, factor, mp.comfort_m, mp.penalty, MOVES_R,
                                  MOVES_C, MOVES_LEN, self._path_cells,
                                  mp.inflation_decay_per_m)
            if count or mp.lethal_factor == math.inf:
                break
        cells = self._path_cells[:count]
        self._path_xy = np.column_stack([(cells[:, 1] + ox + 0.5) * cell,
                                         (cells[:, 0] + oy + 0.5) * cell])

    def waypoint(self, ctx: MethodContext) -> tuple[float, float] | None:
        """The path point lookahead_m ahead of the nearest path point (None: no path)."""
        mp = self.method_params
        if ctx.time_s - self._planned_at_s >= mp.replan_period_s:
            self._plan(ctx)
        path = self._path_xy
        if len(path) == 0:
            return None
        x, y = float(ctx.pose.x_m), float(ctx.pose.y_m)
        nearest, d2 = nearest_path_point(path, self._progress, x, y)
        if d2 > mp.off_path_m ** 2:
            self._plan(ctx)
            path = self._path_xy
            if len(path) == 0:
                return None
            nearest = 0
        self._progress = nearest
        steps = max(1, int(round(mp.lookahead_m / self.params.vfh.cell_m)))
        k = min(self._progress + steps, len(path) - 1)
        return float(path[k, 0]), float(path[k, 1])

