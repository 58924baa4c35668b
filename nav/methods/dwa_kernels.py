"""The compiled loops of `dwa` (nav/methods/dwa.py), one file so the kernels share numba's cache.

A distance field of the certainty grid around the robot (chamfer, two passes), then every
velocity sample's forward simulation, clearance, admissibility and score against it.
"""

from __future__ import annotations

import math

import numba
import numpy as np

TWO_PI = 2.0 * math.pi
DIAGONAL = math.sqrt(2.0)
CELL_EPS = 1e-9  # as nav.vfh: a coordinate on a cell border lands in the cell it starts
CLEAR_EPS_M = 1e-9  # a touching start: only a clearance this much smaller counts as nearer


@numba.njit(cache=True, nogil=True)
def distance_field(grid, row0: int, col0: int, min_certainty: int, cell_m: float,
                   cap_m: float, out) -> None:
    """out[i, j] = distance [m] from the centre of grid cell (row0 + i, col0 + j) to the centre
    of the nearest cell of certainty >= min_certainty inside the patch, capped at cap_m.

    The 3 x 3 chamfer distance (steps cell_m and sqrt(2) cell_m) in a forward and a backward
    pass: at most 8 % above the Euclidean distance. Cells outside the grid count as free.
    A patch with no obstacle cell is cap_m everywhere (the passes would change nothing). The
    passes treat the first and last row and column apart, so the inner loop has no branch
    (the same minima over the same neighbours: the same numbers).

    The passes skip the rows more than reach = ceil(cap_m / cell_m) + 1 rows from every row
    with an obstacle cell: a path from an obstacle to such a row takes more than reach moves
    of at least cell_m each, so the passes, which only ever lower a cell from cap_m, would
    leave those rows at cap_m, and the rows next to them read cap_m from them either way: the
    same numbers, and on a sparse grid (much of a robot's map) a fraction of the work.
    """
    size_r, size_c = out.shape
    n_rows, n_cols = grid.shape
    diag = DIAGONAL * cell_m
    any_obstacle = False
    # +1 at the first row within reach of an obstacle row, -1 after the last: a difference
    # array whose running sum is > 0 on the rows the passes visit
    near = np.zeros(size_r + 1, dtype=np.int64)
    reach = int(math.ceil(cap_m / cell_m)) + 1
    inside = row0 >= 0 and col0 >= 0 and row0 + size_r <= n_rows and col0 + size_c <= n_cols
    for i in range(size_r):
        r = row0 + i
        row_obstacle = False
        if inside:  # the whole patch on the grid (the planner's): no test per cell
            src = grid[r]
            dst = out[i]
            for j in range(size_c):
                obstacle = src[col0 + j] >= min_certainty
                dst[j] = 0.0 if obstacle else cap_m
                row_obstacle |= obstacle
        else:
            row_inside = 0 <= r < n_rows
            for j in range(size_c):
                c = col0 + j
                if row_inside and 0 <= c < n_cols and grid[r, c] >= min_certainty:
                    out[i, j] = 0.0
                    row_obstacle = True
                else:
                    out[i, j] = cap_m
        if row_obstacle:
            any_obstacle = True
            near[max(i - reach, 0)] += 1
            near[min(i + reach + 1, size_r)] -= 1
    if not any_obstacle or size_r == 0 or size_c == 0:
        return
    visit = np.empty(size_r, dtype=np.bool_)
    count = 0
    for i in range(size_r):
        count += near[i]
        visit[i] = count > 0
    last_c = size_c - 1
    # forward pass: the neighbours above and to the left
    if visit[0]:
        for j in range(1, size_c):
            out[0, j] = min(out[0, j], out[0, j - 1] + cell_m)
    for i in range(1, size_r):
        if not visit[i]:
            continue
        up = i - 1
        if last_c == 0:
            out[i, 0] = min(out[i, 0], out[up, 0] + cell_m)
            continue
        out[i, 0] = min(out[i, 0], out[up, 0] + cell_m, out[up, 1] + diag)
        for j in range(1, last_c):
            out[i, j] = min(out[i, j], out[up, j] + cell_m, out[up, j - 1] + diag,
                            out[up, j + 1] + diag, out[i, j - 1] + cell_m)
        out[i, last_c] = min(out[i, last_c], out[up, last_c] + cell_m,
                             out[up, last_c - 1] + diag, out[i, last_c - 1] + cell_m)
    # backward pass: the neighbours below and to the right
    last_r = size_r - 1
    if visit[last_r]:
        for j in range(last_c - 1, -1, -1):
            out[last_r, j] = min(out[last_r, j], out[last_r, j + 1] + cell_m)
    for i in range(last_r - 1, -1, -1):
        if not visit[i]:
            continue
        down = i + 1
        if last_c == 0:
            out[i, 0] = min(out[i, 0], out[down, 0] + cell_m)
            continue
        out[i, last_c] = min(out[i, last_c], out[down, last_c] + cell_m,
                             out[down, last_c - 1] + diag)
        for j in range(last_c - 1, 0, -1):
            out[i, j] = min(out[i, j], out[down, j] + cell_m, out[down, j - 1] + diag,
                            out[down, j + 1] + diag, out[i, j + 1] + cell_m)
        out[i, 0] = min(out[i, 0], out[down, 0] + cell_m, out[down, 1] + diag,
                        out[i, 1] + cell_m)


@numba.njit(cache=True, nogil=True)
def window_samples_into(v_lo: float, v_hi: float, w_lo: float, w_hi: float, n_v: int,
                        n_w: int, v_max_m_s: float, half_track_m: float, out) -> int:
    """(v, w) samples evenly spaced in the window (n_v x n_w, v-major; one sample: the
    middle) into out (n_v n_w, 2), leaving out those a wheel cannot drive (|v| + |w| W/2 >
    v_max); returns their count. With none left, the ones nearest the wheel limit."""
    count = 0
    least = math.inf
    for pass_ in range(2):
        for i in range(n_v):
            v = 0.5 * (v_lo + v_hi) if n_v == 1 else v_lo + (v_hi - v_lo) * i / (n_v - 1)
            for j in range(n_w):
                w = 0.5 * (w_lo + w_hi) if n_w == 1 else w_lo + (w_hi - w_lo) * j / (n_w - 1)
                load = abs(v) + abs(w) * half_track_m
                if pass_ == 0:
                    least = min(least, load)
                    if load <= v_max_m_s + 1e-9:
                        out[count, 0], out[count, 1] = v, w
                        count += 1
                elif load == least:
                    out[count, 0], out[count, 1] = v, w
                    count += 1
        if count:
            break
    return count


@numba.njit(cache=True, nogil=True)
def field_at(field, x0_m: float, y0_m: float, inv_cell: float, cap_m: float,
             x_m: float, y_m: float) -> float:
    """The distance field at a world point; (x0_m, y0_m) is the patch's lower-left corner."""
    j = int(math.floor((x_m - x0_m) * inv_cell + CELL_EPS))
    i = int(math.floor((y_m - y0_m) * inv_cell + CELL_EPS))
    if i < 0 or j < 0 or i >= field.shape[0] or j >= field.shape[1]:
        return cap_m
    return field[i, j]


@numba.njit(cache=True, nogil=True)
def field_bilinear(field, x0_m: float, y0_m: float, inv_cell: float, cap_m: float,
                   x_m: float, y_m: float) -> float:
    """The distance field at a world point, interpolated between the four cell centres around
    it (outside the patch: cap_m)."""
    u = (x_m - x0_m) * inv_cell - 0.5
    w = (y_m - y0_m) * inv_cell - 0.5
    j = int(math.floor(u))
    i = int(math.floor(w))
    if i < 0 or j < 0 or i + 1 >= field.shape[0] or j + 1 >= field.shape[1]:
        return cap_m
    fu = u - j
    fw = w - i
    return ((field[i, j] * (1.0 - fu) + field[i, j + 1] * fu) * (1.0 - fw)
            + (field[i + 1, j] * (1.0 - fu) + field[i + 1, j + 1] * fu) * fw)


@numba.njit(cache=True, nogil=True)
def rollout_scores(field, x0_m: float, y0_m: float, inv_cell: float, pose, goal, path_xy,
                   samples, settings, trajectories, terms, scores, admissible) -> int:
    """Forward-simulate every (v, w) sample and score it; returns the best admissible sample's
    index (-1: none). A sample slower than min_trans_m_s that turns slower than min_rot_rad_s
    "stands" (ROS's trans/theta stopped velocities): it is the answer only when no other
    sample is admissible.

    pose: (x, y, heading); goal: (x, y); path_xy: (p, 2) the path points the path term
    measures against (p = 0: no path, the term is 0); samples: (n, 2) [(v m/s, w rad/s)].
    settings: n_steps, step_s, body_m (robot radius + obstacle extent + safety margin),
    clearance_cap_m, v_max_m_s, brake_m_s2, brake_rad_s2, w_heading, w_progress, w_clearance,
    w_velocity, min_trans_m_s, min_rot_rad_s, w_path, path_cap_m.
    trajectories: (n, n_steps + 1, 2) out, the poses' positions every step_s (exact arcs);
    terms: (n, 5) out: heading = 1 - |angle to the goal from the end pose| / pi, progress =
    clip((d_goal start - d_goal end) / (v_max horizon), -1, 1), clearance = min(clearance
    along the trajectory, cap) / cap (0 on contact), velocity = v / v_max, path = 1 -
    min(distance from the end point to the nearest path point, path_cap) / path_cap (DWB's
    PathDist critic); scores: (n,) the weighted sum, nan if inadmissible. Clearance is the
    distance field interpolated bilinearly between cell centres, minus body_m. A point is in
    contact when its clearance is <= 0, unless the start touches already and the point is
    not nearer than the start or the sample turns on the spot (so the robot can get away from
    a touch, never creep into it); a sample is admissible when it can stop before the first
    contact: v <= sqrt(2 brake dist) and |w| <= sqrt(2 brake_rad angle) over the distance and
    angle travelled up to it.
    """
    n_steps = int(settings[0])
    step_s = settings[1]
    body = settings[2]
    cap = settings[3]
    v_max = settings[4]
    brake_v, brake_w = settings[5], settings[6]
    wh, wp, wc, wv = settings[7], settings[8], settings[9], settings[10]
    min_trans, min_rot = settings[11], settings[12]
    wpath, path_cap = settings[13], settings[14]
    n_path = path_xy.shape[0]
    px, py, ph = pose[0], pose[1], pose[2]
    gx, gy = goal[0], goal[1]
    d_start = math.hypot(gx - px, gy - py)
    clear_start = field_bilinear(field, x0_m, y0_m, inv_cell, cap, px, py) - body
    horizon_m = v_max * n_steps * step_s
    best = -1
    best_score = -math.inf
    best_stands = True
    for s in range(samples.shape[0]):
        v, w = samples[s, 0], samples[s, 1]
        x, y = px, py
        trajectories[s, 0, 0], trajectories[s, 0, 1] = x, y
        min_clear = cap
        contact = -1
        # exact arcs; the heading's cos/sin advance by one rotation of w step_s per step
        c, sn = math.cos(ph), math.sin(ph)
        turning = abs(w) > 1e-9
        cd, sd = math.cos(w * step_s), math.sin(w * step_s)
        radius = v / w if turning else 0.0
        for k in range(1, n_steps + 1):
            if turning:
                c_next = c * cd - sn * sd
                s_next = sn * cd + c * sd
                x += radius * (s_next - sn)
                y -= radius * (c_next - c)
                c, sn = c_next, s_next
            else:
                x += v * step_s * c
                y += v * step_s * sn
            trajectories[s, k, 0], trajectories[s, k, 1] = x, y
            if contact >= 0:
                continue  # after the first contact only the end pose matters
            clear = field_bilinear(field, x0_m, y0_m, inv_cell, cap, x, y) - body
            if clear < min_clear:
                min_clear = clear
            if clear <= 0.0 and (clear_start > 0.0 or (
                    clear < clear_start - CLEAR_EPS_M and v > 0.0)):
                contact = k
        ok = True
        if contact >= 0:
            travel_s = (contact - 1) * step_s
            ok = (v <= math.sqrt(2.0 * brake_v * abs(v) * travel_s)
                  and abs(w) <= math.sqrt(2.0 * brake_w * abs(w) * travel_s))
            min_clear = 0.0
        bearing = math.atan2(gy - y, gx - x)
        h = ph + w * step_s * n_steps
        heading_term = 1.0 - abs((bearing - h + math.pi) % TWO_PI - math.pi) / math.pi
        progress = (d_start - math.hypot(gx - x, gy - y)) / horizon_m
        progress = min(max(progress, -1.0), 1.0)
        clearance = min(max(min_clear, 0.0), cap) / cap
        velocity = v / v_max
        path_term = 0.0
        if n_path > 0:
            d2 = math.inf
            for q in range(n_path):
                e2 = (path_xy[q, 0] - x) ** 2 + (path_xy[q, 1] - y) ** 2
                if e2 < d2:
                    d2 = e2
            path_term = 1.0 - min(math.sqrt(d2), path_cap) / path_cap
        terms[s, 0], terms[s, 1], terms[s, 2], terms[s, 3] = (heading_term, progress,
                                                              clearance, velocity)
        terms[s, 4] = path_term
        admissible[s] = ok
        if ok:
            score = (wh * heading_term + wp * progress + wc * clearance + wv * velocity
                     + wpath * path_term)
            scores[s] = score
            # standing still is for braking only: the heading term alone would keep a robot
            # facing the goal parked in front of an obstacle (a local minimum of the score)
            stands = v < min_trans and abs(w) < min_rot
            if stands:
                if best < 0:
                    best = s
                continue
            if best_stands or score > best_score:
                best_score = score
                best = s
                best_stands = False
        else:
            scores[s] = np.nan
    return best
