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
from dataclasses import dataclass, field, replace

from nav.methods.base import MethodContext, SteeringDecision
from nav.methods.grid_plan import GridPlanner, GridPlanParams
from nav.methods.neural_vfh import PaperMethod
from nav.methods.views import PlanView


@dataclass(frozen=True)
class PaperStarParams:
    """`paper*`: the grid path, and whether AGPM's virtual goals may take over from it."""

    plan: GridPlanParams = field(default_factory=GridPlanParams)
    # AGPM keeps watching the real goal; True: its virtual goals take over from the path
    # (measured worse on BARN: 11 vs 13 of 17 worlds)
    agpm_virtual_goals: bool = False
    # the network's collision radius [m] (None: SteeringParams.collision_radius_m, 0.8 m): with
    # the path keeping off what the grid shows, the network need only catch what comes near.
    # BARN, 25 tuning worlds (even index): 0.5 -> 80 %, 0.6 -> 88 %, 0.7 -> 76 %, 0.8 -> 72 %;
    # the other 25 at 0.6: 80 %
    collision_radius_m: float | None = 0.6

    def validate(self) -> None:
        self.plan.validate()
        r = self.collision_radius_m
        if r is not None and not (isinstance(r, (int, float)) and math.isfinite(r) and r > 0):
            raise ValueError(f"collision_radius_m: must be None or a finite number > 0, got "
                             f"{r!r}")
        if not isinstance(self.agpm_virtual_goals, bool):
            raise ValueError(f"agpm_virtual_goals: must be true or false, got "
                             f"{self.agpm_virtual_goals!r}")


class PaperStar(PaperMethod):
    name = "paper*"
    description = "the paper's network + AGPM, aimed along an A* path on the robot's own grid"
    params_class = PaperStarParams

    def __init__(self, params, network, method_params=None) -> None:
        own = PaperStarParams() if method_params is None else method_params
        if isinstance(own, PaperStarParams) and own.collision_radius_m is not None:
            params = params.replace_in("steering", collision_radius_m=own.collision_radius_m)
        super().__init__(params, network, method_params)
        self.planner = GridPlanner(params, self.method_params.plan)

    def reset(self, goal_xy: tuple[float, float]) -> None:
        super().reset(goal_xy)
        self.planner.reset()

    def decide(self, ctx: MethodContext) -> SteeringDecision:
        waypoint = self.planner.waypoint(ctx)
        if waypoint is None:
            decision = super().decide(ctx)  # no path: the paper's method on the real goal
        else:
            self._steer_goal = waypoint
            decision = super().decide(ctx)
            self._steer_goal = None
        view = PlanView(path_xy=self.planner.path_xy.copy(), waypoint_xy=waypoint)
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
