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

Path following (follow_path, measured on BARN: the network's 8 wedges within 0.6 m see both
sides of the 0.7 m gaps BARN's hardest worlds leave, and its free path, from the window's
centre cell with a cell's extent added, is blocked in them: the robot turned in place in front
of the gap its path led through). While the grid shows nothing within follow_clearance_m of
the path ahead, the robot steers at a carrot on the path, along the heading nearest it where
the body, from its exact position, has room (nav/methods/path_follow_kernels.py); the network
steers where the path is blocked (and the path is planned again at once).

Human-aware speed (human_speed, issue 14; beyond the paper, whose PIR weighting acts on the
steering only, 3.1-3.3; nav/methods/human_speed.py). Traced robot-caused contact
(crowd_corridor, seed 8, t = 44.6 s): a walker crossing from the front-left first set the left
PIR at a 0.46 m gap, closing at about 1.2 m/s, with the robot at 0.5 m/s; at 1 m/s^2 it still
moved at 0.3 m/s when the gap closed. So while a PIR side holds a human (and for hold_s after
it last fired: a PIR misses a walker that stops), the speed, whichever of the network or the
path follower set it, is capped so that the robot, reacting after one control period L and
braking at max_accel_m_s2 = a, stands before the gap it measures on its grid toward that side
closes: v L + v^2 / (2 a) + h T + b T^2 / 2 <= gap - margin, T = L + v / a, h the rate at which
that gap shrinks beyond the robot's own motion (over 0.3 s; 1.3 m/s, a walker, before a rate
is known), b = 2 m/s^2 a walker speeding up toward the robot meanwhile. Without a PIR
detection the rule does nothing (paper* runs without humans are bit-identical).
Measured (crowds, 4 scenarios x 20 seeds, without -> with): robot-caused contacts 1 -> 0,
crowd_corridor success 90 -> 65 % (time 75.6 -> 80.5 s), crossing / standing group / doorway
100 % both, 0.9-2.8 s slower; 100 seeds: contacts 2 -> 0 of 400, corridor success 91 -> 79 %.
With b = 0 (a constant approach rate): 4 of 400, 86 %: the walker who turns toward the robot
is the case that remains.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from nav.methods.base import (
    NO_HUMAN_BITS,
    MethodContext,
    SteeringDecision,
    check_finite_numbers,
)
from nav.methods.grid_plan import GridPlanner, GridPlanParams
from nav.methods.human_speed import HumanSpeedParams, HumanSpeedRule
from nav.methods.neural_vfh import PaperMethod
from nav.methods.path_follow_kernels import carrot_point, first_blocked_point, follow_step
from nav.methods.views import PlanView
from nav.steering import speed_law_kernel
from nav.types import frozen_from_dict


@dataclass(frozen=True)
class PaperStarParams:
    """`paper*`: the grid path, whether AGPM's virtual goals may take over from it, and the
    path following."""

    # the path keeps the robot's centre a BARN body radius (0.25 m) from sensed cells (the
    # planner's own default, 0.2 m, let paths through gaps the body cannot pass). BARN, lidar
    # suite with path following, 25 tuning worlds: 0.2 -> 96 %, 0.25 and 0.3 -> 100 %; paper
    # suite: 0.2 -> 90.4 % (collided 0.0 % with follow_side_margin_m 0.08), 0.25 -> 90.4 %,
    # 0.3 -> 84.8 %
    plan: GridPlanParams = field(default_factory=lambda: GridPlanParams(lethal_m=0.25))
    # AGPM keeps watching the real goal; True: its virtual goals take over from the path
    # (measured worse on BARN: 11 vs 13 of 17 worlds)
    agpm_virtual_goals: bool = False
    # the network's collision radius [m] (None: SteeringParams.collision_radius_m, 0.8 m): with
    # the path keeping off what the grid shows, the network need only catch what comes near.
    # BARN, 25 tuning worlds (even index): 0.5 -> 80 %, 0.6 -> 88 %, 0.7 -> 76 %, 0.8 -> 72 %;
    # the other 25 at 0.6: 80 %
    collision_radius_m: float | None = 0.6
    # Path following: while no sensed cell lies within follow_clearance_m of the path's next
    # follow_check_m, the robot steers at the carrot follow_lookahead_m along the path (pure
    # pursuit) instead of the network's correction; a path that has become blocked is planned
    # again at once (at most every blocked_replan_s) and the network steers until the path is
    # clear again.
    # BARN, 25 tuning worlds: lidar 76 % -> 100 %, paper suite 84.8 % -> 90.4 %
    follow_path: bool = True
    follow_clearance_m: float = 0.25
    follow_check_m: float = 1.5
    blocked_replan_s: float = 0.3
    # The robot steers to the heading nearest the carrot along which the body has
    # follow_min_free_m of room, tried in follow_turn_step_deg steps up to follow_max_turn_deg
    # either side; none has: the network steers
    follow_min_free_m: float = 0.2
    follow_turn_step_deg: float = 5.0
    follow_max_turn_deg: float = 90.0
    # While following, the free path is that of a body this much [m] wider than the robot's,
    # from its exact position (the network's is body + stop margin + a cell's extent, from the
    # window's centre cell: in BARN's 0.7 m gaps it is always blocked, and the robot turned in
    # place in front of the gap its path led through). A cell's centre lies up to half a cell
    # from the surface it saw. Paper suite, lethal_m 0.2, 25 tuning worlds: 0.05 -> 89.6 %
    # (2.4 % collided), 0.08 -> 90.4 % (0.0 %), 0.1 -> 88.8 % (0.0 %); lidar, lethal_m 0.3:
    # 0.05 and 0.08 -> 100 %
    follow_side_margin_m: float = 0.08
    # the pure-pursuit carrot: this far along the path [m] (paper suite, 25 tuning worlds:
    # 0.4 -> 86.4 %, 0.6 -> 90.4 %, 0.9 -> 86.4 %; at 1.0 the robot cut the path's corners
    # into posts)
    follow_lookahead_m: float = 0.6
    # Near a human its PIR detectors report, no faster than the robot can brake to a standstill
    # before the gap to that side closes, the human walking toward it meanwhile
    # (nav/methods/human_speed.py; enabled=False: the speed of paper* before issue 14)
    human_speed: HumanSpeedParams = field(default_factory=HumanSpeedParams)

    def validate(self) -> None:
        self.plan.validate()
        if not isinstance(self.human_speed, HumanSpeedParams):
            raise ValueError(f"human_speed: must be a HumanSpeedParams, got "
                             f"{type(self.human_speed).__name__}")
        self.human_speed.validate()
        if not isinstance(self.follow_path, bool):
            raise ValueError(f"follow_path: must be true or false, got {self.follow_path!r}")
        check_finite_numbers(self, ("follow_side_margin_m",), positive=False)
        check_finite_numbers(self, ("follow_clearance_m", "follow_check_m", "follow_lookahead_m",
                                    "follow_min_free_m", "follow_turn_step_deg",
                                    "follow_max_turn_deg"), positive=True)
        check_finite_numbers(self, ("blocked_replan_s",), positive=False)
        r = self.collision_radius_m
        if r is not None and not (isinstance(r, (int, float)) and math.isfinite(r) and r > 0):
            raise ValueError(f"collision_radius_m: must be None or a finite number > 0, got "
                             f"{r!r}")
        if not isinstance(self.agpm_virtual_goals, bool):
            raise ValueError(f"agpm_virtual_goals: must be true or false, got "
                             f"{self.agpm_virtual_goals!r}")


FREE_PATH_REACH_M = 1.0  # the follow mode's free path looks this far (its speed cap: 1 m/s/m)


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
        mp = self.method_params
        self._check_points = max(1, int(math.ceil(mp.follow_check_m / params.vfh.cell_m)))
        self._turn_step_rad = math.radians(mp.follow_turn_step_deg)
        self._max_turn_rad = math.radians(mp.follow_max_turn_deg)
        self._blocked_replanned_s = -math.inf
        self._follow_half_width_m = params.robot.radius_m + mp.follow_side_margin_m
        # follow_step's constant arguments, looked up once
        self._cell_m = params.vfh.cell_m
        self._check_args = (self._check_points, mp.follow_clearance_m,
                            mp.plan.obstacle_min_certainty)
        self._heading_args = (mp.follow_lookahead_m, self._turn_step_rad, self._max_turn_rad,
                              self._follow_half_width_m, FREE_PATH_REACH_M,
                              mp.follow_min_free_m, self._min_certainty)
        self._cap_args = (params.steering.stop_margin_m, params.steering.free_path_gain_per_s)
        self.human_speed = (HumanSpeedRule(mp.human_speed, params.robot.radius_m,
                                           params.vfh.cell_m, params.robot.max_accel_m_s2,
                                           params.vfh.wedge_min_certainty)
                            if mp.human_speed.enabled else None)

    def reset(self, goal_xy: tuple[float, float]) -> None:
        super().reset(goal_xy)
        self.planner.reset()
        self._blocked_replanned_s = -math.inf
        if self.human_speed is not None:
            self.human_speed.reset()

    def decide(self, ctx: MethodContext) -> SteeringDecision:
        waypoint = self.planner.waypoint(ctx)
        if waypoint is None:
            values = self._decision_fields(ctx)  # no path: the paper's method on the real goal
        else:
            self._steer_goal = waypoint
            values = self._decision_fields(ctx)
            self._steer_goal = None
        if waypoint is not None and self.method_params.follow_path:
            values.update(self._follow(ctx))
        rule = self.human_speed
        if rule is not None:
            bits = ctx.human_bits
            cap = (rule.cap(ctx, False, False) if bits is NO_HUMAN_BITS
                   else rule.cap(ctx, bool(bits[0]), bool(bits[1])))
            if cap < values["speed_m_s"]:
                values["speed_m_s"] = cap
        values["method_view"] = PlanView(path_xy=self.planner.path_xy.copy(),
                                         waypoint_xy=waypoint,
                                         human_speed=None if rule is None else rule.view())
        return frozen_from_dict(SteeringDecision, values)

    _steer_goal: tuple[float, float] | None = None

    def carrot(self) -> tuple[float, float]:
        """The pure-pursuit point of the current path (see `carrot_point`)."""
        return carrot_point(self.planner.path_xy, self.planner.progress_index,
                            self.method_params.follow_lookahead_m)

    def path_blocked(self, ctx: MethodContext) -> bool:
        """Whether a sensed cell now lies within follow_clearance_m of the path's next
        follow_check_m (from the path point nearest the robot)."""
        mp = self.method_params
        start = self.planner.progress_index
        ox, oy = ctx.grid_origin_cell
        return first_blocked_point(ctx.grid, ox, oy, self.params.vfh.cell_m,
                                   self.planner.path_xy, start, start + self._check_points,
                                   mp.follow_clearance_m, mp.plan.obstacle_min_certainty) >= 0

    def _follow(self, ctx: MethodContext) -> dict:
        """The fields of the network's decision that pure pursuit of the carrot changes while
        the path ahead is clear; none (the network steers) where it is blocked (and then a new
        plan at once) or where no heading near the carrot has room."""
        pose = ctx.pose
        heading = pose.heading_rad
        ox, oy = ctx.grid_origin_cell
        # one kernel call: the path ahead blocked?, the carrot's bearing, the heading nearest
        # it along which the body (plus a margin) has room, the free path along the heading
        blocked, toward, theta, free_m = follow_step(
            ctx.grid, ox, oy, self._cell_m, self.planner.path_xy, self.planner.progress_index,
            *self._check_args, float(pose.x_m), float(pose.y_m), heading, *self._heading_args)
        if blocked:
            if ctx.time_s - self._blocked_replanned_s >= self.method_params.blocked_replan_s:
                self._blocked_replanned_s = ctx.time_s
                self.planner.plan_now(ctx)
            return {}
        if theta != theta:
            return {}  # NaN: no room near the path's direction, the network steers
        # free_path_speed_cap, inline: no room along the current heading, turn in place first
        stop_margin_m, gain_per_s = self._cap_args
        cap = max(free_m - stop_margin_m, 0.0) * gain_per_s
        speed = (min(speed_law_kernel(ctx.spod, heading, theta, *self._speed_law)
                     * self._proximity, cap) if cap > 0.0 else 0.0)
        self._turn_sign = 0
        return {"theta_target_rad": toward,
                "correction_rad": math.remainder(theta - toward, 2.0 * math.pi),
                "theta_steer_rad": theta, "speed_m_s": speed, "nn_choice": -1}

    def _active_goal(self, ctx: MethodContext, raw_mask: int):
        goal, state = super()._active_goal(ctx, raw_mask)
        # AGPM keeps watching the real goal; while it has no virtual goal, aim at the path
        if self._steer_goal is not None and (state.virtual_goal is None
                                             or not self.method_params.agpm_virtual_goals):
            goal = self._steer_goal
        return goal, state


METHODS = (PaperStar,)
