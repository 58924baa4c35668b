"""`vfh+`: VFH+ (Ulrich & Borenstein 1998) on the robot's fused certainty grid.

Each step, on the disc of cells of radius (ws - 1)/2 around the robot's cell (the active
region, the same 33 x 33 window as the paper's VFH by default):
1. primary polar histogram: every cell adds m = c^2 (a - b d^2) (a - b d_max^2 = 1) to each
   sector whose centre lies within its enlargement angle gamma = asin(r_rs / d) of its
   direction, r_rs = robot radius + safety distance (gamma = 90 deg closer than r_rs);
2. binary histogram with hysteresis: blocked above tau_high, free below tau_low, unchanged
   in between (fewer oscillations between steps);
3. masked histogram: the robot cannot turn sharper than its minimum turning radius
   r = v / w_max at its current speed, so an obstacle beside it within r + r_rs of the right
   (left) turning centre blocks every direction beyond it on that side;
4. selection: the candidate directions of each opening of the masked histogram (its borders
   s_max/2 inside for a wide one, plus the target direction if it lies between them; the centre
   of a narrow one) and the cheapest by g(c) = mu1 Delta(c, k_t) + mu2 Delta(c, theta/alpha) +
   mu3 Delta(c, k_(n-1)), mu1 > mu2 + mu3 (goal-oriented).
The speed is the project's speed law (as `vfh`), with the free-path cap and a committed turn in
place when nothing is free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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
    free_path_half_width_m,
)
from nav.methods.vfh_plus_kernels import vfh_plus_choice
from nav.methods.views import VfhPlusView
from nav.params import NavParams
from nav.steering import free_path_speed_cap, speed_law_constants, speed_law_kernel
from nav.types import frozen_from_fields

MAX_CANDIDATES = 64  # 3 per opening; more openings than 21 cannot fit in 72 sectors anyway
BLOCKED_TURN_RAD = math.pi / 2.0  # steering offset while turning in place, nothing free


@dataclass(frozen=True)
class VfhPlusParams:
    """VFH+ (Ulrich & Borenstein 1998). Thresholds are in units of the histogram (certainty^2
    x weight): one cell of certainty c at distance d adds c^2 (a - b d^2)."""

    safety_distance_m: float = 0.05  # d_s: r_rs = robot radius + d_s
    weight_near: float = 5.0  # a: a cell's weight at the robot (1 at the active region's edge)
    tau_low: float = 150.0  # free below this (hysteresis)
    tau_high: float = 400.0  # blocked above this
    mask_min_certainty: int = 3  # cells at least this certain block a turning circle
    s_max_sectors: int = 16  # an opening wider than this is "wide" (80 deg at 5-deg sectors)
    mu1: float = 5.0  # target direction
    mu2: float = 2.0  # current heading
    mu3: float = 2.0  # previous direction

    def validate(self) -> None:
        check_finite_numbers(self, ("safety_distance_m", "tau_low", "mu1", "mu2", "mu3"),
                             positive=False)
        if not (isinstance(self.weight_near, (int, float)) and math.isfinite(self.weight_near)
                and self.weight_near >= 1.0):
            raise ValueError(f"weight_near: must be a finite number >= 1, got "
                             f"{self.weight_near!r}")
        if not (isinstance(self.tau_high, (int, float)) and math.isfinite(self.tau_high)
                and self.tau_high >= self.tau_low):
            raise ValueError(f"tau_high: must be a finite number >= tau_low, got "
                             f"{self.tau_high!r}")
        for name in ("mask_min_certainty", "s_max_sectors"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"{name}: must be an integer >= 1, got {value!r}")


class VfhPlusTables:
    """The active disc's per-cell tables for a given enlarged radius (computed once).

    For the cells within (ws - 1)/2 cells of the centre cell (the centre itself excluded):
    off_r, off_c: (M,) row / column offsets, row by row; spans: (S, 4) the same as runs of
    consecutive cells in a row (row offset, first column offset, end column offset, index of
    the run's first cell); table: (4, M) rows dx_m, dy_m (from the centre
    cell's centre), beta_rad (direction, [0, 2 pi)), weight a - b d^2 with a - b d_max^2 = 1;
    k_lo, k_count: (M,) the sectors k_lo .. k_lo + k_count - 1 (mod n) whose centres lie within
    [beta - gamma, beta + gamma], gamma = asin(min(1, r_rs / d)).
    """

    def __init__(self, params: NavParams, enlarged_radius_m: float, weight_near: float) -> None:
        vfh = params.vfh
        half = vfh.window_cells // 2
        self.cell_m = cell = vfh.cell_m
        self.inv_cell = 1.0 / cell
        self.alpha_rad = alpha = math.radians(vfh.sector_deg)
        self.n_sectors = n = vfh.n_sectors
        d_max = half * cell
        b = (weight_near - 1.0) / d_max ** 2
        rows, cols = np.mgrid[-half:half + 1, -half:half + 1]
        inside = (rows ** 2 + cols ** 2 <= half ** 2) & ((rows != 0) | (cols != 0))
        self.off_r = rows[inside].astype(np.int64)
        self.off_c = cols[inside].astype(np.int64)
        dx, dy = self.off_c * cell, self.off_r * cell
        d = np.hypot(dx, dy)
        beta = np.mod(np.arctan2(dy, dx), 2.0 * math.pi)
        weight = weight_near - b * d ** 2
        gamma = np.arcsin(np.minimum(1.0, enlarged_radius_m / d))
        # sector centres (k + 1/2) alpha inside [beta - gamma, beta + gamma]
        k_lo = np.ceil((beta - gamma) / alpha - 0.5 - 1e-9).astype(np.int64)
        k_hi = np.floor((beta + gamma) / alpha - 0.5 + 1e-9).astype(np.int64)
        self.k_count = np.minimum(k_hi - k_lo + 1, n).astype(np.int64)
        self.k_lo = np.mod(k_lo, n).astype(np.int64)
        self.table = np.ascontiguousarray(np.stack([dx, dy, beta, weight]))
        # the disc's runs of consecutive cells in a row (the centre splits its row in two):
        # row offset, first column offset, end column offset, index of the first cell
        starts = np.flatnonzero(np.r_[True, (np.diff(self.off_r) != 0)
                                      | (np.diff(self.off_c) != 1)])
        ends = np.r_[starts[1:], self.off_r.size]
        self.spans = np.ascontiguousarray(np.stack(
            [self.off_r[starts], self.off_c[starts], self.off_c[ends - 1] + 1, starts],
            axis=1).astype(np.int64))
        self.enlarged_radius_m = enlarged_radius_m


class VfhPlus(Method):
    name = "vfh+"
    description = "VFH+ (Ulrich & Borenstein 1998): enlarged cells, hysteresis, masked histogram"
    params_class = VfhPlusParams

    def __init__(self, params, network, method_params=None) -> None:
        super().__init__(params, network, method_params)
        self.vp = mp = self._vfh_plus_params()
        self.tables = t = VfhPlusTables(params, params.robot.radius_m + mp.safety_distance_m,
                                        mp.weight_near)
        self._speed_law = speed_law_constants(params.robot, params.vfh, params.steering)
        self._n = t.n_sectors
        # the kernels' settings (see vfh_plus_kernels.vfh_star_search); [4], the turning
        # radius, is set each step; [3] and from [11] on are VFH*'s
        self._settings = np.array([
            t.alpha_rad, mp.tau_low, mp.tau_high, mp.tau_high, 0.0, t.enlarged_radius_m,
            mp.mask_min_certainty, mp.s_max_sectors, mp.mu1, mp.mu2, mp.mu3], dtype=float)
        self._candidates = np.empty(MAX_CANDIDATES)  # scratch: the view copies its part
        steering = params.steering
        self._collision_radius_m = steering.collision_radius_m
        self._free_path_half_width_m = free_path_half_width_m(params)
        self._wedge_min_certainty = params.vfh.wedge_min_certainty
        self._r0_m = params.robot.radius_m + steering.stop_margin_m  # proximity's r0
        self._ahead_floor = steering.ahead_speed_factor
        self._side_floor = steering.side_speed_factor
        self._scratch_inputs, self._scratch_bits = np.empty(10), np.empty(8)
        self._max_omega_rad_s = params.robot.max_omega_rad_s
        self.reset((0.0, 0.0))

    def _vfh_plus_params(self) -> VfhPlusParams:
        return self.method_params

    def reset(self, goal_xy: tuple[float, float]) -> None:
        self._previous_binary = np.zeros(self._n, dtype=np.int8)
        self._previous_rad: float | None = None
        self._turn_sign = 0

    def _turning_radius_m(self, ctx: MethodContext) -> float:
        """Minimum turning radius [m] at the current speed: v / w_max (0 standing)."""
        command = ctx.previous_command
        v = 0.0 if command is None else abs(command.v_m_s)
        return v / self._max_omega_rad_s

    def _fresh_histograms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(primary, binary, masked) sector arrays, new each step: the step's view (which a
        timeline keeps) owns them."""
        n = self._n
        return np.empty(n), np.empty(n, dtype=np.int8), np.empty(n, dtype=np.int8)

    def decide(self, ctx: MethodContext) -> SteeringDecision:
        pose, goal = ctx.pose, ctx.goal_xy
        heading = pose.heading_rad
        target = math.atan2(goal[1] - pose.y_m, goal[0] - pose.x_m)
        previous = heading if self._previous_rad is None else self._previous_rad
        t, mp = self.tables, self.vp
        primary, binary, masked = self._fresh_histograms()
        candidates = self._candidates
        self._settings[4] = self._turning_radius_m(ctx)
        ox, oy = ctx.grid_origin_cell
        count, right, left, chosen_index = vfh_plus_choice(
            ctx.grid, ox, oy, t.inv_cell, pose.x_m, pose.y_m, heading, target, previous,
            t.table, t.k_lo, t.k_count, t.spans, self._settings, self._previous_binary,
            primary, binary, masked, candidates)
        self._previous_binary = binary
        chosen = math.nan if chosen_index < 0 else float(candidates[chosen_index])
        view = frozen_from_fields(
            VfhPlusView, primary=primary, binary=binary, masked=masked,
            candidates_rad=candidates[:count].copy(), chosen_rad=chosen, right_limit_rad=right,
            left_limit_rad=left, tau_low=mp.tau_low, tau_high=mp.tau_high)
        return self.steer(ctx, target, chosen, view)

    def steer(self, ctx: MethodContext, target: float, chosen: float,
              view: object) -> SteeringDecision:
        """The decision for a chosen direction [rad] (nan: none free): the speed law, free-path
        cap and proximity slowing of `vfh`; with no direction, or nothing free ahead, a turn in
        place committed to one side until the path clears."""
        params = self.params
        heading = ctx.pose.heading_rad
        radius_m = self._collision_radius_m
        if math.isnan(chosen):
            theta_steer, speed = heading, 0.0
        else:
            self._previous_rad = chosen
            theta_steer = chosen
            # the wedges, proximity factor and free path in one kernel call (the unchecked
            # form: the navigator built ctx.window); its network inputs are not used
            _, _, proximity, free_m = ctx.polar.wedge_inputs(
                ctx.window.ravel(), heading, radius_m, self._free_path_half_width_m,
                self._wedge_min_certainty, 0.0, 0.0, 0.0, self._r0_m, self._ahead_floor,
                self._side_floor, self._scratch_inputs, self._scratch_bits)
            speed = speed_law_kernel(ctx.spod, heading, theta_steer, *self._speed_law)
            speed *= proximity
            speed = min(speed, free_path_speed_cap(free_m, params.steering))
        if speed > 0.0:
            self._turn_sign = 0
        elif math.isnan(chosen) or abs(math.remainder(chosen - heading, 2 * math.pi)) < 0.2:
            # nothing free, or the chosen direction is the blocked heading: turn in place
            if self._turn_sign == 0:
                toward = (math.remainder(target - heading, 2 * math.pi) if math.isnan(chosen)
                          else math.remainder(chosen - heading, 2 * math.pi))
                self._turn_sign = 1 if toward >= 0.0 else -1
            theta_steer = heading + self._turn_sign * BLOCKED_TURN_RAD
        theta_steer = math.remainder(theta_steer, 2.0 * math.pi)
        correction = math.remainder(theta_steer - target, 2.0 * math.pi)
        return frozen_from_fields(
            SteeringDecision, theta_target_rad=target, correction_rad=correction,
            theta_steer_rad=theta_steer, speed_m_s=speed, collision_radius_m=radius_m,
            active_goal=ctx.goal_xy, sector_bits=NO_SECTOR_BITS, nn_inputs=NO_NN_INPUTS,
            nn_hidden=NO_NN_HIDDEN, nn_outputs=NO_NN_OUTPUTS, nn_choice=-1, agpm=None,
            method_view=view)


METHODS = (VfhPlus,)
