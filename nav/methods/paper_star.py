"""`paper*`: the paper's network steering, aimed along a path planned on the robot's own grid.

Beyond the paper (issue 10 part 4, "close the clutter gap"): on BARN the paper's robot fails
mostly by roaming in front of clutter, turning away from openings and trying elsewhere,
because a reactive method forgets what it saw the moment it turns. The histogram grid
remembers (161 x 161 cells of 0.1 m around the robot by default). `paper*` keeps the paper's
network (sector bits, Table 1 corrections, human weighting, speed law, 3.1-3.3) as the local
avoidance, and replaces the straight line to the goal by an A* path through that grid
(nav/methods/grid_plan_kernels.grid_astar; cells the robot has not sensed count as free),
replanned every replan_period_s: theta_target points at the path's point lookahead_m ahead.
A trap the robot has sensed is a wall on the plan, so the plan leads out of it; with no path
at all (everything sensed closed) the robot falls back on the paper's AGPM toward the real goal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from nav.methods.base import MethodContext, SteeringDecision
from nav.methods.dwa_kernels import distance_field
from nav.methods.grid_plan_kernels import MOVES_C, MOVES_LEN, MOVES_R, grid_astar
from nav.methods.neural_vfh import PaperMethod
from nav.methods.views import PlanView


@dataclass(frozen=True)
class PaperStarParams:
    """The grid path of `paper*`."""

    replan_period_s: float = 1.0  # plan again this often (and when the path is lost)
    lookahead_m: float = 1.0  # theta_target aims at the path point this far along it
    obstacle_min_certainty: int = 3  # grid cells this certain are obstacles for the plan
    lethal_m: float = 0.2  # the path keeps the robot's centre this far from obstacle cells
    # ... or pays this factor for it (inf: never). Sonar cones close gaps with echoes of their
    # edges, so a finite factor lets the path try the least closed crossing of a sensed wall
    lethal_factor: float = 20.0
    comfort_m: float = 0.5  # ... and pays for coming nearer than this
    penalty: float = 2.0  # cost factor 1 + penalty (comfort - d) / comfort near obstacles
    off_path_m: float = 0.6  # farther than this from the path: plan again now
    # AGPM keeps watching the real goal; True: its virtual goals take over from the path
    # (measured worse on BARN: 11 vs 13 of 17 worlds)
    agpm_virtual_goals: bool = False

    def validate(self) -> None:
        for name in ("replan_period_s", "lookahead_m", "comfort_m", "off_path_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
        if not (isinstance(self.lethal_factor, (int, float)) and self.lethal_factor >= 1):
            raise ValueError(f"lethal_factor: must be a number >= 1 (inf allowed), got "
                             f"{self.lethal_factor!r}")
        for name in ("lethal_m", "penalty"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name}: must be a finite number >= 0, got {value!r}")
        if not (isinstance(self.obstacle_min_certainty, int) and self.obstacle_min_certainty >= 1):
            raise ValueError(f"obstacle_min_certainty: must be an integer >= 1, got "
                             f"{self.obstacle_min_certainty!r}")


class PaperStar(PaperMethod):
    name = "paper*"
    description = "the paper's network + AGPM, aimed along an A* path on the robot's own grid"
    params_class = PaperStarParams

    def __init__(self, params, network, method_params=None) -> None:
        super().__init__(params, network, method_params)
        n = params.vfh.grid_cells
        self._field = np.empty((n, n))
        self._path_cells = np.empty((n * n, 2), dtype=np.int64)
        self._path_xy = np.zeros((0, 2))
        self._planned_at_s = -math.inf
        self._progress = 0

    def reset(self, goal_xy: tuple[float, float]) -> None:
        super().reset(goal_xy)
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
        count, _ = grid_astar(self._field, start_r, start_c, goal_r, goal_c, cell, mp.lethal_m,
                              mp.lethal_factor, mp.comfort_m, mp.penalty, MOVES_R, MOVES_C, MOVES_LEN,
                              self._path_cells)
        cells = self._path_cells[:count]
        self._path_xy = np.column_stack([(cells[:, 1] + ox + 0.5) * cell,
                                         (cells[:, 0] + oy + 0.5) * cell])

    def _waypoint(self, ctx: MethodContext) -> tuple[float, float] | None:
        """The path point lookahead_m ahead of the nearest path point (None: no path)."""
        mp = self.method_params
        if ctx.time_s - self._planned_at_s >= mp.replan_period_s:
            self._plan(ctx)
        path = self._path_xy
        if len(path) == 0:
            return None
        x, y = ctx.pose.x_m, ctx.pose.y_m
        ahead = path[self._progress:]
        d2 = (ahead[:, 0] - x) ** 2 + (ahead[:, 1] - y) ** 2
        nearest = int(np.argmin(d2))
        if d2[nearest] > mp.off_path_m ** 2:
            self._plan(ctx)
            path = self._path_xy
            if len(path) == 0:
                return None
            ahead = path
            nearest = 0
        self._progress += nearest
        steps = max(1, int(round(mp.lookahead_m / self.params.vfh.cell_m)))
        k = min(self._progress + steps, len(path) - 1)
        return float(path[k, 0]), float(path[k, 1])

    def decide(self, ctx: MethodContext) -> SteeringDecision:
        waypoint = self._waypoint(ctx)
        if waypoint is None:
            decision = super().decide(ctx)  # no path: the paper's method on the real goal
        else:
            self._steer_goal = waypoint
            decision = super().decide(ctx)
            self._steer_goal = None
        view = PlanView(path_xy=self._path_xy.copy(), waypoint_xy=waypoint)
        return replace(decision, method_view=view)

    _steer_goal: tuple[float, float] | None = None

    def _active_goal(self, ctx: MethodContext, raw_mask: int):
        goal, state = super()._active_goal(ctx, raw_mask)
        # AGPM keeps watching the real goal; while it has no virtual goal, aim at the path
        if self._steer_goal is not None and (state.virtual_goal is None
                                             or not self.method_params.agpm_virtual_goals):
            goal = self._steer_goal
        return goal, state


METHODS = (PaperStar,)
