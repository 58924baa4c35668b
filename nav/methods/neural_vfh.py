"""`vfh-nn` and `paper`: VFH sector bits into the 10-5-8 network (paper 3), with and without AGPM.

Each step (paper 3.1-3.3):
- the collision radius (enlarged by a human seen by either PIR) selects the grid cells that
  count; the 8 robot-relative 22.5-deg wedges become the sector bits, keeping only the nearest
  obstacle's wedges ("avoid the nearest obstacle first");
- with no bit set the correction is 0 and the robot drives the straight line to its goal;
  otherwise the network maps the 8 bits + 2 human bits to one of Table 1's corrections, enlarged
  for a human, and theta_steer = theta_target + theta (3.1);
- `paper` adds AGPM (3.4): a wall ahead sets a virtual goal toward the nearest free direction,
  circling near the saved trap point is detected as a trap, and the virtual goal moves farther
  each time until the robot is out. theta_target then points at the active (virtual) goal.

Beyond the paper, `paper` brakes for humans (PaperParams, nav/methods/human_brake.py, issue 14):
while a PIR side holds a human, its speed is capped so it can stand before the gap on that side
closes, and while it is faster than that it brakes straight. Without a PIR detection it is the
literal method; PaperParams(human_speed=HumanSpeedParams(enabled=False)) is it always.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from nav.agpm import Agpm, AgpmState
from nav.geometry import TWO_PI, wrap_to_pi
from nav.methods.base import (
    HUMAN_BITS_BY_FLAGS,
    NO_HUMAN_BITS,
    NO_NN_HIDDEN,
    NO_NN_OUTPUTS,
    Method,
    MethodContext,
    SteeringDecision,
    free_path_half_width_m,
)
from nav.methods.human_brake import HumanBrake, PaperParams
from nav.steering import (
    NEAREST_OBSTACLE_DEPTH_M,
    human_weighting_flag,
    speed_law_constants,
    speed_law_kernel,
)
from nav.types import frozen_from_dict

N_INPUTS, N_HIDDEN, N_OUTPUTS = 10, 5, 8
BLOCKED_TURN_RAD = math.pi / 2.0  # steering offset while turning in place, blocked ahead
# the navigator's four shared PIR bit arrays (MethodContext.human_bits) by identity: with the
# kept wedges they fix a step's network inputs and sector bits (NeuralVfh._shared_inputs)
_HUMAN_BITS_KEY = {id(bits): key for key, bits in enumerate(HUMAN_BITS_BY_FLAGS.values())}


def _read_only_copy(values: np.ndarray) -> np.ndarray:
    copy = values.copy()
    copy.flags.writeable = False
    return copy


class NeuralVfh(Method):
    name = "vfh-nn"
    description = "the paper's network steering without trap recovery"
    uses_network = True

    def __init__(self, params, network, method_params=None) -> None:
        super().__init__(params, network, method_params)
        self._corrections_rad = tuple(math.radians(d)
                                      for d in params.network.output_corrections_deg)
        self._inputs = np.zeros(N_INPUTS)
        # the wedge kernel's output buffers, overwritten each step (never handed out), and
        # the read-only (inputs, sector_bits) it has produced, by (kept wedges mask, human
        # bits key): at most 256 x 4, shared by the decisions like nav.methods.base's zeros
        self._wedge_out = (np.empty(N_INPUTS), np.empty(8))
        self._shared_inputs: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        self._turn_sign = 0  # committed turn direction while blocked ahead (0: not blocked)
        self._proximity = 1.0  # the last step's proximity speed factor
        steering = params.steering
        # read every step: looked up once
        self._r0_m = params.robot.radius_m + steering.stop_margin_m  # proximity's r0
        self._floors = (steering.ahead_speed_factor, steering.side_speed_factor)
        self._half_width_m = free_path_half_width_m(params)
        self._min_certainty = params.vfh.wedge_min_certainty
        self._turn_from_heading = steering.correction_reference == "heading"
        self._speed_law = speed_law_constants(params.robot, params.vfh, steering)
        # (collision radius, correction gain) without / with a human seen (frozen params)
        self._weighting = (human_weighting_flag(False, steering),
                           human_weighting_flag(True, steering))
        self._stop_margin_m = steering.stop_margin_m  # free_path_speed_cap's parameters
        self._free_path_gain_per_s = steering.free_path_gain_per_s
        # valley width of AGPM's free direction (PaperMethod), None: no free direction wanted
        self._valley_sectors: int | None = None
        self._free_centre_rad: float | None = None  # this step's (decide sets it for AGPM)

    def reset(self, goal_xy: tuple[float, float]) -> None:
        self._turn_sign = 0

    def _active_goal(self, ctx: MethodContext, raw_mask: int
                     ) -> tuple[tuple[float, float], AgpmState | None]:
        """The goal to steer to; raw_mask: the wedges above threshold (bit i = wedge i)."""
        return ctx.goal_xy, None

    def decide(self, ctx: MethodContext) -> SteeringDecision:
        # every field (frozen_from_dict: no __init__ per step)
        return frozen_from_dict(SteeringDecision, self._decision_fields(ctx))

    def _decision_fields(self, ctx: MethodContext) -> dict:
        """`decide`'s SteeringDecision as a dict of its fields (paper* changes some of them
        before it builds its decision once)."""
        # Runs every control cycle inside Navigator.step: the 8 wedges, network inputs,
        # proximity factor and free path are one kernel call (PolarHistogram.wedge_inputs; for
        # `paper` also AGPM's free direction, wedge_inputs_valley), the speed law another; the
        # rest uses the checked steering functions' unchecked cores (ctx comes from the
        # navigator, which validated it).
        pose = ctx.pose
        heading = pose.heading_rad
        human_bits = ctx.human_bits
        if human_bits is NO_HUMAN_BITS:  # the navigator's: no motion detector fired
            human_right = human_left = 0.0
            radius_m, gain = self._weighting[0]
        else:
            human_list = human_bits.tolist()
            human_right, human_left = (human_list + [0.0, 0.0])[:2]
            radius_m, gain = self._weighting[any(human_list)]
        inputs, sector_bits = self._wedge_out  # filled by the kernel, then shared copies
        ahead_floor, side_floor = self._floors
        # the unchecked form: the navigator built ctx.window with the right shape
        valley_sectors = self._valley_sectors
        if valley_sectors is None:
            raw_mask, kept_mask, proximity, free_m = ctx.polar.wedge_inputs(
                ctx.window.ravel(), heading, radius_m, self._half_width_m, self._min_certainty,
                NEAREST_OBSTACLE_DEPTH_M, human_right, human_left, self._r0_m, ahead_floor,
                side_floor, inputs, sector_bits)
        else:
            # the valley nearest the real goal's direction, for _active_goal (AGPM)
            goal = ctx.goal_xy
            goal_direction = math.atan2(goal[1] - pose.y_m, goal[0] - pose.x_m)
            raw_mask, kept_mask, proximity, free_m, self._free_centre_rad = \
                ctx.polar.wedge_inputs_valley(
                    ctx.window.ravel(), heading, radius_m, self._half_width_m,
                    self._min_certainty, NEAREST_OBSTACLE_DEPTH_M, human_right, human_left,
                    self._r0_m, ahead_floor, side_floor, inputs, sector_bits, ctx.binary,
                    goal_direction, valley_sectors)
        # the decision's arrays: the shared read-only copies of this pattern (a pattern of
        # the navigator's human bits), else copies of its own
        bits_key = _HUMAN_BITS_KEY.get(id(human_bits))
        if bits_key is None:
            inputs, sector_bits = inputs.copy(), sector_bits.copy()
        else:
            key = (kept_mask, bits_key)
            shared = self._shared_inputs.get(key)
            if shared is None:
                shared = self._shared_inputs[key] = (_read_only_copy(inputs),
                                                     _read_only_copy(sector_bits))
            inputs, sector_bits = shared
        self._proximity = proximity  # kept for paper*'s path following (its own speed)
        active_goal, agpm_state = self._active_goal(ctx, raw_mask)
        theta_target = math.atan2(active_goal[1] - pose.y_m, active_goal[0] - pose.x_m)

        if kept_mask != 0:  # blocked: an obstacle inside the collision radius
            # memoised per pattern (read-only arrays, the winner found once)
            hidden, outputs, choice = self.network.forward_choice(inputs)
            # path_correction of (3.1), inline: the network's theta times the human gain,
            # clipped to [-pi, pi]
            correction = min(max(self._corrections_rad[choice] * gain, -math.pi), math.pi)
        else:
            # the network not consulted: the shared read-only zeros of nav.methods.base
            hidden, outputs = NO_NN_HIDDEN, NO_NN_OUTPUTS
            choice, correction = -1, 0.0
        # (3.1) theta_steer = theta_Tar + theta. The sector bits, and so theta, are robot-relative:
        # with correction_reference "heading" theta is a turn from the current heading (which is
        # theta_Tar at first contact); "target" applies it to theta_Tar throughout.
        reference = (heading if correction != 0.0 and self._turn_from_heading
                     else theta_target)
        # wrap_to_pi, inline
        theta_steer = (float(reference) + correction + math.pi) % TWO_PI - math.pi
        speed = speed_law_kernel(ctx.spod, heading, theta_steer, *self._speed_law) * proximity
        # free_path_speed_cap, inline
        cap = max(free_m - self._stop_margin_m, 0.0) * self._free_path_gain_per_s
        if cap > 0.0:
            self._turn_sign = 0
            speed = min(speed, cap)
        else:
            # Blocked ahead: turn in place, committed to one side until the path clears. Left to
            # the network, near-symmetric patterns get +/-10 deg answers that rock the robot on
            # the spot forever (measured on BARN maps).
            if self._turn_sign == 0:
                toward = correction if correction != 0.0 else wrap_to_pi(theta_target - heading)
                self._turn_sign = 1 if toward >= 0.0 else -1
            correction = self._turn_sign * BLOCKED_TURN_RAD
            theta_steer = wrap_to_pi(float(heading) + correction)
            speed = 0.0
        return {"theta_target_rad": theta_target, "correction_rad": correction,
                "theta_steer_rad": theta_steer, "speed_m_s": speed,
                "collision_radius_m": radius_m, "active_goal": active_goal,
                "sector_bits": sector_bits, "nn_inputs": inputs, "nn_hidden": hidden,
                "nn_outputs": outputs, "nn_choice": choice, "agpm": agpm_state,
                "method_view": None}


class PaperMethod(NeuralVfh):
    name = "paper"
    description = "the paper's full method: network steering + AGPM trap recovery"
    uses_agpm = True
    params_class = PaperParams

    def __init__(self, params, network, method_params=None) -> None:
        super().__init__(params, network, method_params)
        mp = self.method_params
        # the human-aware braking (beyond the paper); paper* (a subclass with its own
        # parameters) has its own speed rule
        self._human_brake = (HumanBrake(mp, params.robot.radius_m, params.vfh.cell_m,
                                        params.robot.max_accel_m_s2,
                                        params.vfh.wedge_min_certainty)
                             if type(mp) is PaperParams and mp.human_speed.enabled else None)
        self._agpm = Agpm(params.agpm)
        # A wall ahead: every one of the wall_wedges central wedges above threshold.
        half = params.agpm.wall_wedges // 2
        self._wall_mask = sum(1 << i for i in range(4 - half, 4 + half))
        # Valley selection for AGPM's free direction: a valley counts as wide from twice the
        # margin, so the direction lies free_direction_margin_deg inside its border.
        margin_sectors = max(1, round(params.agpm.free_direction_margin_deg / params.vfh.sector_deg))
        self._free_direction_vfh = replace(params.vfh, valley_wide_sectors=2 * margin_sectors)
        self._valley_sectors = self._free_direction_vfh.valley_wide_sectors

    def reset(self, goal_xy: tuple[float, float]) -> None:
        super().reset(goal_xy)
        self._agpm.reset(goal_xy)
        if self._human_brake is not None:
            self._human_brake.reset()

    def decide(self, ctx: MethodContext) -> SteeringDecision:
        values = self._decision_fields(ctx)
        if self._human_brake is not None:
            self._human_brake.apply(ctx, values)
        return frozen_from_dict(SteeringDecision, values)

    def _active_goal(self, ctx: MethodContext, raw_mask: int
                     ) -> tuple[tuple[float, float], AgpmState]:
        pose, goal = ctx.pose, ctx.goal_xy
        wall_ahead = (raw_mask & self._wall_mask) == self._wall_mask
        # The nearest free direction to the goal (classic VFH valley selection), also when no
        # wall is ahead: Escape-Trap-Mode needs it wherever the trap is detected. decide
        # found its valley centre with the wedges (PolarHistogram.wedge_inputs_valley).
        centre = self._free_centre_rad
        free_direction = None if centre is None else math.remainder(centre, 2.0 * math.pi)
        # unchecked: the navigator checked the pose, and its goal is a pair of finite floats
        state = self._agpm.update_unchecked(float(pose.x_m), float(pose.y_m), pose.heading_rad,
                                            goal, wall_ahead, free_direction, ctx.time_s)
        return state.active_goal, state


METHODS = (NeuralVfh, PaperMethod)
