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
def social_step(humans_xy, zones_m, state, touching, x_m, y_m, robot_radius_m, held_s,
                contact_gap_m, release_gap_m, has_prev, prev_t_s, prev_x_m, prev_y_m, t_s):
    """One record of SocialAccumulator.add: per human i (zones_m (3, H) rows radius,
    intimate zone, personal zone [m]) the gap (centre distance minus both radii), robot time
    held_s added to state[0, i] (time in the intimate zone) / state[1, i] (personal) while
    the gap is below the zone, and a contact when the gap falls to contact_gap_m while not
    touching: the robot's when its speed toward the human over the step since the previous
    record exceeded the human's speed toward it (no previous record, or the same time: the
    human's). touching[i] holds until the gap exceeds release_gap_m. Updates state and
    touching in place and copies humans_xy into state[2:4] (the previous record's humans);
    returns (smallest gap [m], robot's contacts, humans' contacts)."""
    min_gap = np.inf
    robot_contacts = human_contacts = 0
    in_intimate_s, in_personal_s = state[0], state[1]
    for i in range(humans_xy.shape[0]):
        hx, hy = humans_xy[i, 0], humans_xy[i, 1]
        dx, dy = hx - x_m, hy - y_m
        radius = zones_m[0, i]
        # a human surely farther than every threshold of this record (the smallest gap so
        # far, its zones, the contact gaps: by the squared distance, with a margin) changes
        # nothing but its touching, which ends: no hypot for it
        bound = max(min_gap, zones_m[1, i], zones_m[2, i], contact_gap_m, release_gap_m)
        far = (bound + radius + robot_radius_m) * (1.0 + 1e-9)
        if far > 0.0 and dx * dx + dy * dy > far * far:
            touching[i] = False
            state[2, i], state[3, i] = hx, hy
            continue
        centre = math.hypot(dx, dy)
        gap = centre - radius - robot_radius_m
        if gap < min_gap:
            min_gap = gap
        if gap < zones_m[1, i]:
            in_intimate_s[i] += held_s
        if gap < zones_m[2, i]:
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
                human_in = -((hx - state[2, i]) * nx + (hy - state[3, i]) * ny) / step
            if robot_in > human_in:
                robot_contacts += 1
            else:
                human_contacts += 1
        state[2, i], state[3, i] = hx, hy
    return min_gap, robot_contacts, human_contacts
