"""The compiled per-step loop of the social metrics (sim/metrics.py SocialAccumulator.add).

For a crowd the per-human numpy calls of each record cost about as much as the crowd's own
step; this kernel does the same arithmetic per human in one call. Checked against a plain
loop in tests/sim/test_social_metrics.py.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def social_step(humans_xy, x_m, y_m, radius_m, robot_radius_m, intimate_m, personal_m, held_s,
                contact_gap_m, release_gap_m, in_intimate_s, in_personal_s, touching, has_prev,
                prev_t_s, prev_x_m, prev_y_m, prev_humans_xy, t_s):
    """One record of SocialAccumulator.add: per human i the gap (centre distance minus both
    radii), robot time held_s added to in_intimate_s[i] / in_personal_s[i] while the gap is
    below its zone, and a contact when the gap falls to contact_gap_m while not touching:
    the robot's when its speed toward the human over the step since the previous record
    exceeded the human's speed toward it (no previous record, or the same time: the
    human's). touching[i] holds until the gap exceeds release_gap_m. Updates
    in_intimate_s, in_personal_s, touching in place and copies humans_xy into
    prev_humans_xy; returns (smallest gap [m], robot's contacts, humans' contacts)."""
    min_gap = np.inf
    robot_contacts = human_contacts = 0
    for i in range(humans_xy.shape[0]):
        hx, hy = humans_xy[i, 0], humans_xy[i, 1]
        dx, dy = hx - x_m, hy - y_m
        centre = math.hypot(dx, dy)
        gap = centre - radius_m[i] - robot_radius_m
        if gap < min_gap:
            min_gap = gap
        if gap < intimate_m[i]:
            in_intimate_s[i] += held_s
        if gap < personal_m[i]:
            in_personal_s[i] += held_s
        if touching[i]:
            touching[i] = gap <= release_gap_m
        elif gap <= contact_gap_m:
            touching[i] = True
            robot_in = human_in = 0.0
            if has_prev and t_s > prev_t_s and centre > 0.0:
                step = t_s - prev_t_s
                nx, ny = dx / centre, dy / centre  # robot -> human
                robot_in = ((x_m - prev_x_m) * nx + (y_m - prev_y_m) * ny) / step
                human_in = -((hx - prev_humans_xy[i, 0]) * nx
                             + (hy - prev_humans_xy[i, 1]) * ny) / step
            if robot_in > human_in:
                robot_contacts += 1
            else:
                human_contacts += 1
        prev_humans_xy[i, 0], prev_humans_xy[i, 1] = hx, hy
    return min_gap, robot_contacts, human_contacts
