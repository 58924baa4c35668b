"""The compiled loops of `vfh+` (Ulrich & Borenstein 1998) and `vfh*` (2000), one file so the
kernels that call each other share numba's cache.

Grids are the navigator's certainty grid (int16 or uint8, [row = y, col = x]) with the world
cell index (ox, oy) of grid[0, 0]. The active region is a disc of cells around a centre cell,
given as offset tables (see nav/methods/vfh_plus.py, `VfhPlusTables`). Sector k covers world
angles [k alpha, (k + 1) alpha); its direction is its centre (k + 1/2) alpha.
"""

from __future__ import annotations

import math

import numba
import numpy as np

TWO_PI = 2.0 * math.pi
CELL_EPS = 1e-9  # as nav.vfh: a coordinate on a cell border lands in the cell it starts


@numba.njit(cache=True, nogil=True)
def wrap_angle(angle_rad: float) -> float:
    """angle wrapped to [-pi, pi): (angle + pi) % 2 pi - pi, Python's float modulo.

    The modulo (a libm fmod) costs more than the rest of a sector's arithmetic; within one
    turn either way of the range, which is every angle here, fmod(x, 2 pi) is x itself, so the
    result is the same float without it (tests/nav/test_vfh_plus.py checks that bit for bit).
    """
    x = angle_rad + math.pi
    if 0.0 <= x < TWO_PI:
        return x - math.pi
    if -TWO_PI < x < 0.0:
        return (x + TWO_PI) - math.pi
    return x % TWO_PI - math.pi


@numba.njit(cache=True, nogil=True)
def sector_distance(a_rad: float, b_rad: float, alpha_rad: float) -> float:
    """Delta(a, b) of the cost function: the angle between two directions, in sectors."""
    return abs(wrap_angle(a_rad - b_rad)) / alpha_rad


@numba.njit(cache=True, nogil=True)
def add_enlarged_cell(hist, value, weight: float, k_lo: int, k_count: int,
                      n_sectors: int) -> None:
    """One cell's c^2 (a - b d^2) added to the k_count sectors from k_lo (its enlarged range)."""
    m = float(value) * float(value) * weight
    # the range k_lo .. k_lo + k_count - 1 (mod n) as one or two plain runs: no modulo a sector
    end = k_lo + k_count
    if end <= n_sectors:
        for k in range(k_lo, end):
            hist[k] += m
    else:
        for k in range(k_lo, n_sectors):
            hist[k] += m
        for k in range(end - n_sectors):
            hist[k] += m


@numba.njit(cache=True, nogil=True)
def primary_histogram(grid, row0: int, col0: int, off_r, off_c, weight, k_lo, k_count,
                      n_sectors: int, out) -> None:
    """VFH+ primary polar histogram of the active disc centred on grid cell (row0, col0):
    out[k] = sum of c^2 (a - b d^2) over the cells whose enlarged direction range
    [beta - gamma, beta + gamma] holds the centre of sector k (k_lo, k_count per cell)."""
    n_rows, n_cols = grid.shape
    for k in range(n_sectors):
        out[k] = 0.0
    for i in range(off_r.size):
        r = row0 + off_r[i]
        c = col0 + off_c[i]
        if r < 0 or c < 0 or r >= n_rows or c >= n_cols:
            continue
        value = grid[r, c]
        if value <= 0:
            continue
        add_enlarged_cell(out, value, weight[i], k_lo[i], k_count[i], n_sectors)


@numba.njit(cache=True, nogil=True)
def hysteresis_binary(primary, previous, tau_low: float, tau_high: float, out) -> None:
    """Binary polar histogram with two thresholds: 1 above tau_high, 0 below tau_low, the
    previous step's value in between."""
    for k in range(primary.size):
        h = primary[k]
        if h > tau_high:
            out[k] = 1
        elif h < tau_low:
            out[k] = 0
        else:
            out[k] = previous[k]


@numba.njit(cache=True, nogil=True)
def masked_histogram(grid, row0: int, col0: int, off_r, off_c, dx, dy, beta, heading_rad: float,
                     turn_radius_m: float, enlarged_radius_m: float, min_certainty: int, binary,
                     alpha_rad: float, out) -> tuple[float, float]:
    """VFH+ masked polar histogram (trajectory-based masking).

    The robot turns right or left on circles of radius turn_radius_m; an occupied cell
    (certainty >= min_certainty) within turn_radius + enlarged_radius of a turning centre blocks
    every direction beyond it on that side. Returns (right limit, left limit) as angles
    relative to the heading (-pi and +pi when nothing blocks); out[k] = 0 (free) when binary[k]
    is 0 and sector k's centre lies strictly between the limits, 1 otherwise.
    """
    n_rows, n_cols = grid.shape
    s = math.sin(heading_rad)
    co = math.cos(heading_rad)
    rx, ry = turn_radius_m * s, -turn_radius_m * co  # right turning centre
    lx, ly = -turn_radius_m * s, turn_radius_m * co  # left turning centre
    reach2 = (turn_radius_m + enlarged_radius_m) ** 2
    right_lim = -math.pi
    left_lim = math.pi
    for i in range(off_r.size):
        r = row0 + off_r[i]
        c = col0 + off_c[i]
        if r < 0 or c < 0 or r >= n_rows or c >= n_cols:
            continue
        if grid[r, c] < min_certainty:
            continue
        rel = wrap_angle(beta[i] - heading_rad)
        if rel < 0.0:
            if rel > right_lim and (dx[i] - rx) ** 2 + (dy[i] - ry) ** 2 < reach2:
                right_lim = rel
        elif rel > 0.0:
            if rel < left_lim and (dx[i] - lx) ** 2 + (dy[i] - ly) ** 2 < reach2:
                left_lim = rel
    for k in range(binary.size):
        rel_k = wrap_angle((k + 0.5) * alpha_rad - heading_rad)
        out[k] = 0 if (binary[k] == 0 and right_lim < rel_k < left_lim) else 1
    return right_lim, left_lim


@numba.njit(cache=True, nogil=True)
def candidate_directions(masked, alpha_rad: float, target_rad: float, s_max: int, out) -> int:
    """Candidate directions [rad] of the VFH+ selection into out; returns their count.

    Every opening (run of free sectors k_r..k_l, counter-clockwise) gives: if wider than s_max
    sectors, c_r = k_r + s_max/2 and c_l = k_l - s_max/2, plus the target direction when it lies
    between them; otherwise its centre (k_r + k_l)/2. A sector index c stands for the direction
    (c + 1/2) alpha. No occupied sector at all: the target direction alone.
    """
    n = masked.size
    start = -1
    for k in range(n):
        if masked[k] != 0:
            start = k
            break
    if start < 0:
        out[0] = target_rad
        return 1
    count = 0
    run_first = -1
    for j in range(1, n + 1):
        k = start + j  # unwrapped index; start + n is start itself (blocked)
        free = masked[k % n] == 0
        if free and run_first < 0:
            run_first = k
        elif not free and run_first >= 0:
            k_r, k_l = run_first, k - 1
            width = k_l - k_r + 1
            if width > s_max:
                c_r = (k_r + 0.5 * s_max + 0.5) * alpha_rad
                c_l = (k_l - 0.5 * s_max + 0.5) * alpha_rad
                if count < out.size:
                    out[count] = wrap_angle(c_r)
                    count += 1
                if count < out.size:
                    out[count] = wrap_angle(c_l)
                    count += 1
                span = c_l - c_r
                rel = (target_rad - c_r) % TWO_PI
                if rel <= span and count < out.size:
                    out[count] = wrap_angle(target_rad)
                    count += 1
            elif count < out.size:
                out[count] = wrap_angle((0.5 * (k_r + k_l) + 0.5) * alpha_rad)
                count += 1
            run_first = -1
    return count


@numba.njit(cache=True, nogil=True)
def direction_cost(c_rad: float, target_rad: float, heading_rad: float, previous_rad: float,
                   mu1: float, mu2: float, mu3: float, alpha_rad: float) -> float:
    """g(c) = mu1 Delta(c, k_t) + mu2 Delta(c, theta / alpha) + mu3 Delta(c, k_(n-1))."""
    return (mu1 * sector_distance(c_rad, target_rad, alpha_rad)
            + mu2 * sector_distance(c_rad, heading_rad, alpha_rad)
            + mu3 * sector_distance(c_rad, previous_rad, alpha_rad))


@numba.njit(cache=True, nogil=True)
def cell_of(ox: int, oy: int, inv_cell: float, x_m: float, y_m: float) -> tuple[int, int]:
    """(row, col) in the grid of the cell holding (x_m, y_m)."""
    ix = int(math.floor(x_m * inv_cell + CELL_EPS))
    iy = int(math.floor(y_m * inv_cell + CELL_EPS))
    return iy - oy, ix - ox


@numba.njit(cache=True, nogil=True)
def vfh_plus_at(grid, ox: int, oy: int, inv_cell: float, x_m: float, y_m: float,
                heading_rad: float, target_rad: float, tables, k_lo, k_count, spans,
                alpha_rad: float, tau_low: float, tau_high: float, previous_binary,
                turn_radius_m: float, enlarged_radius_m: float, mask_min_certainty: int,
                s_max: int, primary, binary, masked, candidates) -> tuple[int, float, float]:
    """The VFH+ stages at one position: primary, binary (hysteresis against previous_binary;
    tau_low == tau_high gives one threshold), masked histogram and candidate directions.
    tables: (4, M) rows dx_m, dy_m, beta_rad, weight; spans: (S, 4) the disc's rows of cells
    (row offset, first and end column offset, index of the first cell in the tables), see
    `VfhPlusTables.spans`. Returns (candidate count, right limit, left limit)."""
    row0, col0 = cell_of(ox, oy, inv_cell, x_m, y_m)
    n_sectors = primary.size
    # primary_histogram and masked_histogram's limits in one pass over the disc (the same
    # arithmetic, the cells in the same order, row by row: only the grid's own cells are
    # visited; tests/nav/test_vfh_plus.py checks it against the two kernels)
    n_rows, n_cols = grid.shape
    for k in range(n_sectors):
        primary[k] = 0.0
    s = math.sin(heading_rad)
    co = math.cos(heading_rad)
    rx, ry = turn_radius_m * s, -turn_radius_m * co
    lx, ly = -turn_radius_m * s, turn_radius_m * co
    reach2 = (turn_radius_m + enlarged_radius_m) ** 2
    right_lim = -math.pi
    left_lim = math.pi
    dx, dy, beta, weight = tables[0], tables[1], tables[2], tables[3]
    for j in range(spans.shape[0]):
        r = row0 + spans[j, 0]
        if r < 0 or r >= n_rows:
            continue
        c_first = col0 + spans[j, 1]
        c_end = col0 + spans[j, 2]
        index_shift = spans[j, 3] - c_first  # the tables' index of column c: index_shift + c
        c_first = max(c_first, 0)
        c_end = min(c_end, n_cols)
        for c in range(c_first, c_end):
            value = grid[r, c]
            if value <= 0:
                continue
            i = index_shift + c
            add_enlarged_cell(primary, value, weight[i], k_lo[i], k_count[i], n_sectors)
            if value < mask_min_certainty:
                continue
            # the turning circles' reach first: most cells are beyond both, and need no angle
            near_right = (dx[i] - rx) ** 2 + (dy[i] - ry) ** 2 < reach2
            near_left = (dx[i] - lx) ** 2 + (dy[i] - ly) ** 2 < reach2
            if not (near_right or near_left):
                continue
            rel = wrap_angle(beta[i] - heading_rad)
            if rel < 0.0:
                if rel > right_lim and near_right:
                    right_lim = rel
            elif rel > 0.0:
                if rel < left_lim and near_left:
                    left_lim = rel
    hysteresis_binary(primary, previous_binary, tau_low, tau_high, binary)
    for k in range(n_sectors):
        if binary[k] != 0:
            masked[k] = 1  # blocked whatever the limits: no angle needed
            continue
        rel_k = wrap_angle((k + 0.5) * alpha_rad - heading_rad)
        masked[k] = 0 if right_lim < rel_k < left_lim else 1
    count = candidate_directions(masked, alpha_rad, target_rad, s_max, candidates)
    return count, right_lim, left_lim


@numba.njit(cache=True, nogil=True)
def cheapest_candidate(candidates, count: int, target_rad: float, heading_rad: float,
                       previous_rad: float, mu1: float, mu2: float, mu3: float,
                       alpha_rad: float) -> int:
    """Index of the first candidate of least direction_cost among candidates[:count] (-1:
    none)."""
    best = -1
    best_cost = math.inf
    for i in range(count):
        cost = direction_cost(candidates[i], target_rad, heading_rad, previous_rad, mu1, mu2,
                              mu3, alpha_rad)
        if cost < best_cost:
            best_cost = cost
            best = i
    return best


@numba.njit(cache=True, nogil=True)
def vfh_plus_choice(grid, ox: int, oy: int, inv_cell: float, x_m: float, y_m: float,
                    heading_rad: float, target_rad: float, previous_rad: float, tables, k_lo,
                    k_count, spans, settings, previous_binary, primary, binary, masked,
                    candidates) -> tuple[int, float, float, int]:
    """VFH+ at the robot and its choice in one call: `vfh_plus_at` (with hysteresis against
    previous_binary) and `cheapest_candidate` (previous_rad: the previous step's direction).
    settings: the first 11 entries of `vfh_star_search`'s. Returns (candidate count, right
    limit, left limit, index of the chosen candidate or -1)."""
    alpha = settings[0]
    count, right, left = vfh_plus_at(
        grid, ox, oy, inv_cell, x_m, y_m, heading_rad, target_rad, tables, k_lo, k_count,
        spans, alpha, settings[1], settings[2], previous_binary, settings[4], settings[5],
        int(settings[6]), int(settings[7]), primary, binary, masked, candidates)
    chosen = cheapest_candidate(candidates, count, target_rad, heading_rad, previous_rad,
                                settings[8], settings[9], settings[10], alpha)
    return count, right, left, chosen


@numba.njit(cache=True, nogil=True)
def vfh_star_search(grid, ox: int, oy: int, inv_cell: float, x0: float, y0: float,
                    heading0: float, goal_x: float, goal_y: float, previous_rad: float,
                    tables, k_lo, k_count, spans, settings, previous_binary,
                    root_primary, root_binary, root_masked, root_candidates,
                    node_xy, node_dir, node_parent, node_depth, node_g, node_f,
                    node_primary, branch) -> tuple[int, int, int, int, int]:
    """VFH* (Ulrich & Borenstein 2000): A* over candidate directions projected ahead.

    settings (float64): alpha_rad, tau_low, tau_high, projection_threshold, turn_radius_m,
    enlarged_radius_m, mask_min_certainty, s_max, mu1, mu2, mu3, lambda, step_m, goal_depth,
    max_nodes (node arrays hold at least that many).

    Node 0 is the robot. Its candidates (VFH+ with hysteresis, into root_*) become depth-1
    nodes step_m ahead along each direction; a node expanded at depth i has the VFH+
    candidates of its own position (one threshold, heading = the direction it was reached
    by) as children. g(child) = g(node) + lambda^i cost(c), the cost of VFH+ with the target
    direction from the node and its arrival direction for both theta and the previous
    direction; h(node) = lambda^depth (mu2 + mu3) Delta(k_t, arrival direction): the cost of
    heading straight for the target next (admissible: the mu1 term is then zero). The first
    node popped at goal_depth, or within step_m of the goal, ends the search. With no node at
    goal depth, the chosen branch is the one that reached deepest (then least f): a dead end
    it can foresee is left for the branch that goes farther. Returns (node count, depth-1 node
    count, the node that ended the search or -1, the root candidate index of the chosen branch
    or -1, b); branch[:b] holds the chosen branch's node indices from the robot to that node
    (or the branch's first deepest node), b = 0 with none (branch holds goal_depth + 1).
    """
    alpha = settings[0]
    tau_low, tau_high, tau_proj = settings[1], settings[2], settings[3]
    turn_r, enlarged_r = settings[4], settings[5]
    min_cert = int(settings[6])
    s_max = int(settings[7])
    mu1, mu2, mu3, lam = settings[8], settings[9], settings[10], settings[11]
    step_m = settings[12]
    goal_depth = int(settings[13])
    max_nodes = min(int(settings[14]), node_depth.size)
    n_sectors = root_primary.size
    primary = np.empty(n_sectors)
    binary = np.zeros(n_sectors, dtype=np.int8)  # also its own 'previous' (one threshold)
    masked = np.empty(n_sectors, dtype=np.int8)
    candidates = np.empty(root_candidates.size)
    is_open = np.zeros(max_nodes, dtype=np.bool_)

    target0 = math.atan2(goal_y - y0, goal_x - x0)
    n_root, _, _ = vfh_plus_at(grid, ox, oy, inv_cell, x0, y0, heading0, target0, tables, k_lo,
                               k_count, spans, alpha, tau_low, tau_high, previous_binary,
                               turn_r, enlarged_r, min_cert, s_max, root_primary, root_binary,
                               root_masked, root_candidates)
    node_xy[0, 0], node_xy[0, 1] = x0, y0
    node_dir[0] = heading0
    node_parent[0] = -1
    node_depth[0] = 0
    node_g[0] = 0.0
    node_f[0] = 0.0
    node_primary[0] = -1
    count = 1
    n_placed = min(n_root, max_nodes - 1)
    for i in range(n_root):
        if count >= max_nodes:
            break
        c = root_candidates[i]
        x, y = x0 + step_m * math.cos(c), y0 + step_m * math.sin(c)
        node_xy[count, 0], node_xy[count, 1] = x, y
        node_dir[count] = c
        node_parent[count] = 0
        node_depth[count] = 1
        node_g[count] = direction_cost(c, target0, heading0, previous_rad, mu1, mu2, mu3, alpha)
        kt = math.atan2(goal_y - y, goal_x - x)
        at_goal = (goal_x - x) ** 2 + (goal_y - y) ** 2 <= step_m * step_m
        h = 0.0 if (at_goal or goal_depth <= 1) else lam * (mu2 + mu3) * sector_distance(
            kt, c, alpha)
        node_f[count] = node_g[count] + h
        node_primary[count] = i
        is_open[count] = True
        count += 1
    if n_placed == 1:
        # one candidate: the look-ahead could only confirm it; the tree stays at its first node
        is_open[1] = False

    goal_node = -1
    while True:
        best = -1
        best_f = math.inf
        for j in range(1, count):
            if is_open[j] and node_f[j] < best_f:
                best_f = node_f[j]
                best = j
        if best < 0:
            break
        is_open[best] = False
        bx, by = node_xy[best, 0], node_xy[best, 1]
        if (node_depth[best] >= goal_depth
                or (goal_x - bx) ** 2 + (goal_y - by) ** 2 <= step_m * step_m):
            goal_node = best
            break
        if count >= max_nodes:
            continue  # no room: the remaining open nodes are only compared
        arrival = node_dir[best]
        kt = math.atan2(goal_y - by, goal_x - bx)
        n_c, _, _ = vfh_plus_at(grid, ox, oy, inv_cell, bx, by, arrival, kt, tables, k_lo,
                                k_count, spans, alpha, tau_proj, tau_proj, binary,
                                turn_r, enlarged_r, min_cert, s_max, primary, binary, masked,
                                candidates)
        discount = lam ** node_depth[best]
        for i in range(n_c):
            if count >= max_nodes:
                break
            c = candidates[i]
            x, y = bx + step_m * math.cos(c), by + step_m * math.sin(c)
            node_xy[count, 0], node_xy[count, 1] = x, y
            node_dir[count] = c
            node_parent[count] = best
            depth = node_depth[best] + 1
            node_depth[count] = depth
            node_g[count] = node_g[best] + discount * direction_cost(c, kt, arrival, arrival,
                                                                      mu1, mu2, mu3, alpha)
            kt_child = math.atan2(goal_y - y, goal_x - x)
            at_goal = (goal_x - x) ** 2 + (goal_y - y) ** 2 <= step_m * step_m
            h = 0.0 if (at_goal or depth >= goal_depth) else (
                lam ** depth * (mu2 + mu3) * sector_distance(kt_child, c, alpha))
            node_f[count] = node_g[count] + h
            node_primary[count] = node_primary[best]
            is_open[count] = True
            count += 1
    if goal_node >= 0:
        chosen = node_primary[goal_node]
        end = goal_node
    else:
        deepest = -1
        for j in range(1, count):
            if deepest < 0 or node_depth[j] > node_depth[deepest] or (
                    node_depth[j] == node_depth[deepest] and node_f[j] < node_f[deepest]):
                deepest = j
        if deepest < 0:
            return count, n_placed, -1, -1, 0
        chosen = node_primary[deepest]
        end = -1  # the chosen branch's deepest node (the first of them)
        for j in range(1, count):
            if node_primary[j] == chosen and (end < 0 or node_depth[j] > node_depth[end]):
                end = j
    length = node_depth[end] + 1
    j = end
    for d in range(length - 1, -1, -1):
        branch[d] = j
        j = node_parent[j]
    return count, n_placed, goal_node, chosen, length
