"""`vfh`: classic VFH steering (Borenstein & Koren 1991), the baseline without network or AGPM.

The robot steers into the free valley of the binary polar histogram nearest the target
direction (nav.vfh.select_valley); with every sector occupied it turns toward the least dense
sector. No trap recovery: this is the method the paper's section 3.4 says can loop in a trap.
"""

from __future__ import annotations

import math

import numpy as np

from nav.methods.base import (
    NO_NN_HIDDEN,
    NO_NN_INPUTS,
    NO_NN_OUTPUTS,
    NO_SECTOR_BITS,
    Method,
    MethodContext,
    SteeringDecision,
    wedges_and_free_path,
)
from nav.steering import (
    free_path_speed_cap,
    proximity_factor_list,
    speed_law_constants,
    speed_law_kernel,
)
from nav.types import frozen_from_fields
from nav.vfh import select_valley_unchecked


class ClassicVfh(Method):
    name = "vfh"
    description = "classic VFH: the free valley nearest the target direction"

    def decide(self, ctx: MethodContext) -> SteeringDecision:
        pose, goal = ctx.pose, ctx.goal_xy
        theta_target = math.atan2(goal[1] - pose.y_m, goal[0] - pose.x_m)
        target_sector = ctx.polar.sector_of(theta_target)
        chosen = select_valley_unchecked(ctx.binary, target_sector,
                                         self.params.vfh.valley_wide_sectors)
        if chosen is None:
            chosen = int(np.argmin(ctx.spod))
        if chosen == target_sector and not ctx.binary[target_sector]:
            theta_steer = theta_target  # the target direction itself is free: go straight there
        else:
            theta_steer = ctx.polar.sector_centre_rad(chosen)
        theta_steer = math.remainder(theta_steer, 2.0 * math.pi)
        correction = math.remainder(theta_steer - theta_target, 2.0 * math.pi)
        # The checked steering/VFH functions' unchecked cores: ctx comes from the navigator.
        speed = speed_law_kernel(ctx.spod, pose.heading_rad, theta_steer,
                                 *speed_law_constants(self.params.robot, self.params.vfh,
                                                      self.params.steering))
        radius_m = self.params.steering.collision_radius_m
        _, nearest_m, _, free_m = wedges_and_free_path(ctx, self.params, radius_m)
        speed *= proximity_factor_list(nearest_m.tolist(), self.params.robot, radius_m,
                                       self.params.steering)
        speed = min(speed, free_path_speed_cap(free_m, self.params.steering))
        return frozen_from_fields(
            SteeringDecision, theta_target_rad=theta_target, correction_rad=correction,
            theta_steer_rad=theta_steer, speed_m_s=speed,
            collision_radius_m=self.params.steering.collision_radius_m, active_goal=goal,
            sector_bits=NO_SECTOR_BITS, nn_inputs=NO_NN_INPUTS, nn_hidden=NO_NN_HIDDEN,
            nn_outputs=NO_NN_OUTPUTS, nn_choice=-1, agpm=None, method_view=None)


METHODS = (ClassicVfh,)
