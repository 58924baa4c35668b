"""`vfh*`: VFH* (Ulrich & Borenstein 2000): VFH+ with look-ahead verification.

The VFH+ candidate directions at the robot are not taken at face value: each is projected
step_m ahead, and VFH+ is run again at the projected position on the robot's whole certainty
grid (its memory of what it saw, not only the active window), with the projected heading the
direction it arrived by, up to goal_depth steps. An A* search over that tree, with VFH+'s cost
discounted by lambda per step and the heuristic of heading straight for the target next (see
nav/methods/vfh_plus_kernels.vfh_star_search), picks the primary direction whose branch reaches
the look-ahead depth at least cost; branches that end in a dead end the grid already shows are
dropped. With a single candidate at the robot there is nothing to choose: the search stops
there (the tree shows the robot and that one node). Speed and the turn in place as `vfh+`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from nav.methods.base import MethodContext, SteeringDecision
from nav.methods.vfh_plus import VfhPlus, VfhPlusParams
from nav.methods.vfh_plus_kernels import vfh_star_search
from nav.methods.views import VfhPlusView, VfhStarView
from nav.types import frozen_from_fields


@dataclass(frozen=True)
class VfhStarParams:
    """VFH* look-ahead on top of VFH+ (`vfh_plus`)."""

    vfh_plus: VfhPlusParams = field(default_factory=VfhPlusParams)
    step_m: float = 0.4  # d_s: projection step
    goal_depth: int = 5  # n_g: look-ahead d_t = n_g d_s
    discount: float = 0.8  # lambda: a projected step's cost counts lambda^i
    max_nodes: int = 120  # the tree's size bound (the search stops growing it there)
    # blocked threshold for projected positions (no hysteresis there); None: tau_high
    projection_threshold: float | None = None

    def validate(self) -> None:
        self.vfh_plus.validate()
        if not (isinstance(self.step_m, (int, float)) and math.isfinite(self.step_m)
                and self.step_m > 0):
            raise ValueError(f"step_m: must be a finite number > 0, got {self.step_m!r}")
        if not (isinstance(self.goal_depth, int) and 1 <= self.goal_depth <= 20):
            raise ValueError(f"goal_depth: must be an integer in 1..20, got {self.goal_depth!r}")
        if not (isinstance(self.discount, (int, float)) and 0 < self.discount <= 1):
            raise ValueError(f"discount: must be in (0, 1], got {self.discount!r}")
        if not (isinstance(self.max_nodes, int) and 2 <= self.max_nodes <= 10_000):
            raise ValueError(f"max_nodes: must be an integer in 2..10000, got "
                             f"{self.max_nodes!r}")
        t = self.projection_threshold
        if t is not None and not (isinstance(t, (int, float)) and math.isfinite(t) and t >= 0):
            raise ValueError(f"projection_threshold: must be None or a finite number >= 0, "
                             f"got {t!r}")


class VfhStar(VfhPlus):
    name = "vfh*"
    description = "VFH* (Ulrich & Borenstein 2000): VFH+ with A* look-ahead on the grid"
    params_class = VfhStarParams

    def __init__(self, params, network, method_params=None) -> None:
        super().__init__(params, network, method_params)
        self.star = method_params = self.method_params
        vp = self.vp
        n = method_params.max_nodes
        proj = vp.tau_high if method_params.projection_threshold is None else \
            method_params.projection_threshold
        self._settings[3] = proj
        self._settings = np.concatenate([self._settings, [
            method_params.discount, method_params.step_m, method_params.goal_depth, n]])
        # the search's node arrays, reused each step (the view copies what it shows)
        self._node_xy = np.empty((n, 2))
        self._node_f = np.empty(n)
        self._node_links = np.empty((2, n), dtype=np.int64)  # parent, depth
        self._branch = np.empty(method_params.goal_depth + 1, dtype=np.int64)
        t = self.tables
        self._search_tables = (t.table, t.k_lo, t.k_count, t.spans, self._settings)
        self._search_nodes = (self._node_xy, np.empty(n), self._node_links[0],
                              self._node_links[1], np.empty(n), self._node_f,
                              np.empty(n, dtype=np.int64), self._branch)

    def _vfh_plus_params(self) -> VfhPlusParams:
        return self.method_params.vfh_plus

    def decide(self, ctx: MethodContext) -> SteeringDecision:
        pose, goal = ctx.pose, ctx.goal_xy
        x_m, y_m, heading = pose.x_m, pose.y_m, pose.heading_rad
        target = math.atan2(goal[1] - y_m, goal[0] - x_m)
        primary, binary, masked = self._fresh_histograms()
        candidates = self._candidates
        self._settings[4] = self._turning_radius_m(ctx)
        previous = heading if self._previous_rad is None else self._previous_rad
        ox, oy = ctx.grid_origin_cell
        count, n_root, _, chosen_index, branch_length = vfh_star_search(
            ctx.grid, ox, oy, self.tables.inv_cell, x_m, y_m, heading, goal[0], goal[1],
            previous, *self._search_tables, self._previous_binary, primary, binary, masked,
            candidates, *self._search_nodes)
        self._previous_binary = binary
        chosen = math.nan if chosen_index < 0 else float(candidates[chosen_index])
        vp = self.vp
        root = frozen_from_fields(
            VfhPlusView, primary=primary, binary=binary, masked=masked,
            candidates_rad=candidates[:n_root].copy(), chosen_rad=chosen,
            right_limit_rad=math.nan, left_limit_rad=math.nan, tau_low=vp.tau_low,
            tau_high=vp.tau_high)
        links = self._node_links[:, :count].copy()  # parents and depths, one copy
        view = frozen_from_fields(
            VfhStarView, nodes_xy=self._node_xy[:count].copy(), parents=links[0],
            depths=links[1], costs=self._node_f[:count].copy(),
            branch=self._branch[:branch_length].copy(), root=root)
        return self.steer(ctx, target, chosen, view)


METHODS = (VfhStar,)
