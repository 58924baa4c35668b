"""The compiled loops of the social force model (sim/crowd.py): forces, integration, waypoints.

One file, because the kernels call each other and numba's cache does not see a callee's edits
in another module. Every kernel is checked against a plain Python loop in
tests/sim/test_crowd.py, and the force terms against hand-computed cases.

Conventions: positions and velocities are (H, 2) float64 arrays [m], [m/s]; `params` is the
float64 vector built by `SocialForceParams.as_array()`, read through the P_* indices below;
obstacle primitives are rows [x0, y0, x1, y1, r]: a segment (r = 0) or a disc (x0 = x1,
y0 = y1, r = its radius), found through a uniform grid in CSR form (cell_start, cell_items).
"""

from __future__ import annotations

import math

import numba
import numpy as np

# indices into the params vector (SocialForceParams.as_array)
P_TAU = 0  # relaxation time of the desired force [s]
P_VMAX_FACTOR = 1  # v_max = factor * desired speed
P_V0 = 2  # pedestrian potential strength V0 [m^2/s^2]
P_SIGMA = 3  # pedestrian potential range sigma [m]
P_ELL_DT = 4  # the step Delta t of the elliptical potential [s]
P_COS_PHI = 5  # cos of the half field of view phi
P_FOV_C = 6  # weight of what lies outside the field of view
P_U0 = 7  # wall potential strength U0 [m^2/s^2]
P_R = 8  # wall potential range R [m]
P_GROUP_COH = 9  # group coherence acceleration beta2 [m/s^2]
P_GROUP_REP = 10  # group repulsion acceleration beta3 [m/s^2]
P_GROUP_REP_D = 11  # group repulsion below this centre distance [m]
P_ROBOT_FACTOR = 12  # the robot's potential = factor * a pedestrian's
P_WP_TOL = 13  # a waypoint is reached within this distance [m]
P_STAND_SPEED = 14  # a standing human walks back to its place at most this fast [m/s]
P_STAND_ARRIVE = 15  # ... with desired velocity (place - x) / this [s]
P_PED_CUTOFF = 16  # others farther than this (centre distance) are ignored [m]
P_WALL_CUTOFF = 17  # walls whose surface gap exceeds this are ignored [m]
P_KEEP_RIGHT = 18  # sideways share of a head-on push (to the walker's right)
N_PARAMS = 19
# crowd_substeps' params vector: the obstacle grid [x0, y0, cell_m, nx, ny] after the P_* values
GRID_X0 = N_PARAMS
N_STEP_PARAMS = N_PARAMS + 5

MODE_LOOP = 0
MODE_PINGPONG = 1
MODE_STILL = 2  # "stand", a single point or speed 0: keeps its place p0

# the primitives' geometry table (`prim_geometry`): per row the primitive [x0, y0, x1, y1, r]
# (G_X0 .. G_R), its box [xmin, xmax, ymin, ymax] and its direction e = (x1 - x0, y1 - y0)
# with |e|^2: what every wall test recomputed per human, computed once per crowd
G_X0, G_Y0, G_X1, G_Y1, G_R = 0, 1, 2, 3, 4
G_XMIN, G_XMAX, G_YMIN, G_YMAX = 5, 6, 7, 8
G_EX, G_EY, G_L2 = 9, 10, 11
N_GEOM = 12

SEPARATION_SLACK_M = 1.0  # the overlap pass pushes a body by less than this in one sub-step
WALL_MEMO = 4  # wall forces remembered per human (a box's 4 edges)
B_MIN_M = 1e-6  # the ellipse's semi-minor axis never reaches 0 (a head-on walker at distance s)


@numba.njit(cache=True, nogil=True)
def desired_acceleration(px, py, vx, vy, tx, ty, v0, still, params):
    """Desired force per unit mass (HM95 eq. 2): (v0 e - v) / tau, e the unit vector to the
    target; a still human's desired velocity is (target - x) / stand_arrive_s, at most
    stand_speed. Returns (ax, ay, ex, ey); e = (0, 0) for a still human (no walking direction)."""
    dx, dy = tx - px, ty - py
    d = math.hypot(dx, dy)
    tau = params[P_TAU]
    if still:
        s = params[P_STAND_SPEED]
        k = 1.0 / params[P_STAND_ARRIVE]
        wx, wy = dx * k, dy * k
        w = d * k
        if w > s:
            wx, wy = wx * s / w, wy * s / w
        return (wx - vx) / tau, (wy - vy) / tau, 0.0, 0.0
    if d <= 0.0:
        return -vx / tau, -vy / tau, 0.0, 0.0
    ex, ey = dx / d, dy / d
    return (v0 * ex - vx) / tau, (v0 * ey - vy) / tau, ex, ey


@numba.njit(cache=True, nogil=True)
def pedestrian_repulsion(rx, ry, bvx, bvy, radius_sum_m, strength, sigma, ell_dt):
    """Repulsion of a by b per unit mass (HM95 eqs. 3-4), r = x_a - x_b, b moving at (bvx, bvy):
    V(b) = strength * exp(-(b - radius_sum) / sigma), with b the semi-minor axis of the ellipse
    2b = sqrt((|r| + |r - s e_b|)^2 - s^2), s = |v_b| * ell_dt; the force is -grad_r V =
    (strength / sigma) exp(-(b - radius_sum) / sigma) * db/dr,
    db/dr = (|r| + |r - s e_b|) / (4 b) * (r/|r| + (r - s e_b)/|r - s e_b|).
    The body radii come off b (HM95 treats pedestrians as points; as Helbing et al. 2000).
    `pedestrian_repulsion_from` with b's step s e_b = v_b ell_dt."""
    sx, sy = bvx * ell_dt, bvy * ell_dt  # s e_b
    return pedestrian_repulsion_from(rx, ry, sx, sy, sx * sx + sy * sy, radius_sum_m,
                                     strength / sigma, sigma)


@numba.njit(cache=True, nogil=True)
def pedestrian_repulsion_from(rx, ry, sx, sy, s2, radius_sum_m, strength_per_sigma, sigma):
    """`pedestrian_repulsion` from b's step (sx, sy) = s e_b, s2 = sx^2 + sy^2 and
    strength / sigma, which depend on b alone (the crowd step computes them once per human,
    not once per pair: the same values)."""
    # sqrt of squares, not hypot: the pair loop is the crowd's whole cost, and no value here
    # comes near hypot's overflow range
    rn = math.sqrt(rx * rx + ry * ry)
    if rn <= 0.0:
        return 0.0, 0.0
    qx, qy = rx - sx, ry - sy
    qn = math.sqrt(qx * qx + qy * qy)
    total = rn + qn
    q = total * total - s2
    b = 0.5 * math.sqrt(q) if q > 0.0 else 0.0
    if b < B_MIN_M or qn <= 0.0:
        b = B_MIN_M if b < B_MIN_M else b
        gx, gy = rx / rn, ry / rn  # degenerate ellipse: push straight away
    else:
        k = total / (4.0 * b)
        gx = k * (rx / rn + qx / qn)
        gy = k * (ry / rn + qy / qn)
    mag = strength_per_sigma * math.exp(-(b - radius_sum_m) / sigma)
    return mag * gx, mag * gy


@numba.njit(cache=True, nogil=True)
def fov_weight(ex, ey, fx, fy, cos_phi, behind_weight):
    """HM95 eq. 8: 1 when the source of the force f (which lies along -f) is inside the field of
    view around the walking direction e (e . (-f) >= |f| cos phi), else behind_weight; 1 for a
    human without a walking direction (e = 0: a standing one looks around)."""
    if ex == 0.0 and ey == 0.0:
        return 1.0
    ahead = -(ex * fx + ey * fy)
    if ahead >= 0.0 and cos_phi <= 0.0:  # phi >= 90 deg: no sqrt needed to know it is in view
        return 1.0
    if ahead >= math.sqrt(fx * fx + fy * fy) * cos_phi:
        return 1.0
    return behind_weight


@numba.njit(cache=True, nogil=True)
def keep_right(ex, ey, fx, fy, share):
    """The push (fx, fy) from someone ahead plus share x its head-on part (against the walking
    direction e) turned to the walker's right (ey, -ex): people facing each other both step
    to their right, so a symmetric head-on meeting does not freeze (beyond HM95)."""
    head_on = -(ex * fx + ey * fy)
    if head_on <= 0.0:
        return fx, fy
    return fx + share * head_on * ey, fy - share * head_on * ex


@numba.njit(cache=True, nogil=True)
def wall_repulsion(px, py, radius_m, x0, y0, x1, y1, prim_r, strength, range_m, cutoff_m):
    """Repulsion from one obstacle primitive per unit mass (HM95 eq. 5): U = strength *
    exp(-gap / range_m), gap = distance from the centre to the nearest point of the segment
    minus prim_r and the body radius; force (strength / range_m) exp(-gap / range_m) along the
    normal, 0 beyond cutoff_m. `wall_nearest_point`, then `wall_force_from`."""
    near, qx, qy = wall_nearest_point(px, py, radius_m, x0, y0, x1, y1, prim_r, cutoff_m)
    if not near:
        return 0.0, 0.0
    return wall_force_from(px, py, radius_m, qx, qy, prim_r, strength, range_m, cutoff_m)


@numba.njit(cache=True, nogil=True)
def wall_nearest_point(px, py, radius_m, x0, y0, x1, y1, prim_r, cutoff_m):
    """(near, qx, qy): the point (qx, qy) of the segment (x0, y0)-(x1, y1) nearest the centre,
    near False when the primitive lies surely beyond the wall cutoff (no force)."""
    # most primitives of a cell lie beyond the cutoff: reject those, with a margin so only
    # ones that hypot would also reject are skipped (the same numbers); first on the box of
    # the segment (no division), then on the squared distance
    far = (cutoff_m + prim_r + radius_m) * (1.0 + 1e-9)
    if (px - (x0 if x0 > x1 else x1) > far or (x0 if x0 < x1 else x1) - px > far
            or py - (y0 if y0 > y1 else y1) > far or (y0 if y0 < y1 else y1) - py > far):
        return False, 0.0, 0.0
    ex, ey = x1 - x0, y1 - y0
    return _nearest_on_segment(px, py, x0, y0, ex, ey, ex * ex + ey * ey, far)


@numba.njit(cache=True, nogil=True)
def _nearest_on_segment(px, py, x0, y0, ex, ey, l2, far):
    """The rest of `wall_nearest_point` once a primitive passed the box test: the nearest
    point q = (x0, y0) + u e (u clamped to [0, 1]; l2 = |e|^2) and whether it lies within far."""
    u = 0.0
    if l2 > 0.0:
        u = ((px - x0) * ex + (py - y0) * ey) / l2
        u = 0.0 if u < 0.0 else 1.0 if u > 1.0 else u
    qx, qy = x0 + u * ex, y0 + u * ey
    nx, ny = px - qx, py - qy
    if nx * nx + ny * ny > far * far:
        return False, qx, qy
    return True, qx, qy


@numba.njit(cache=True, nogil=True)
def prim_geometry(prims):
    """(P, N_GEOM) geometry table of the primitives (P, 5) [x0, y0, x1, y1, r] (columns G_*):
    the row itself, its box and e = (x1 - x0, y1 - y0), |e|^2, with the very expressions of
    `wall_nearest_point` (hence the same values)."""
    m = prims.shape[0]
    geom = np.empty((m, N_GEOM))
    for p in range(m):
        x0, y0, x1, y1 = prims[p, 0], prims[p, 1], prims[p, 2], prims[p, 3]
        geom[p, G_X0], geom[p, G_Y0], geom[p, G_X1], geom[p, G_Y1] = x0, y0, x1, y1
        geom[p, G_R] = prims[p, 4]
        geom[p, G_XMIN] = x0 if x0 < x1 else x1
        geom[p, G_XMAX] = x0 if x0 > x1 else x1
        geom[p, G_YMIN] = y0 if y0 < y1 else y1
        geom[p, G_YMAX] = y0 if y0 > y1 else y1
        ex, ey = x1 - x0, y1 - y0
        geom[p, G_EX], geom[p, G_EY], geom[p, G_L2] = ex, ey, ex * ex + ey * ey
    return geom


@numba.njit(cache=True, nogil=True)
def wall_nearest_point_of(px, py, radius_m, geom, p, cutoff_m):
    """`wall_nearest_point` of primitive p of the geometry table (`prim_geometry`): the same
    arithmetic on the stored box, direction and |e|^2."""
    far = (cutoff_m + geom[p, G_R] + radius_m) * (1.0 + 1e-9)
    if (px - geom[p, G_XMAX] > far or geom[p, G_XMIN] - px > far
            or py - geom[p, G_YMAX] > far or geom[p, G_YMIN] - py > far):
        return False, 0.0, 0.0
    return _nearest_on_segment(px, py, geom[p, G_X0], geom[p, G_Y0], geom[p, G_EX],
                               geom[p, G_EY], geom[p, G_L2], far)


@numba.njit(cache=True, nogil=True)
def wall_force_from(px, py, radius_m, qx, qy, prim_r, strength, range_m, cutoff_m):
    """The wall force of `wall_repulsion` from a primitive's nearest point (qx, qy): a
    function of that point (and prim_r) alone, so two primitives with the same nearest point
    (the two edges of a corner) push alike."""
    nx, ny = px - qx, py - qy
    d = math.hypot(nx, ny)
    if d <= 0.0:
        return 0.0, 0.0
    gap = d - prim_r - radius_m
    if gap > cutoff_m:
        return 0.0, 0.0
    mag = strength / range_m * math.exp(-gap / range_m)
    return mag * nx / d, mag * ny / d


@numba.njit(cache=True, nogil=True)
def neighbour_lists(pos, reach_m, nb_count, nb):
    """For every human a, nb[a, :nb_count[a]] = the others b whose centre lies within reach_m
    of a's (squared distance <= reach_m^2), in increasing b (so sums over them add in the
    order of a loop over every b). One test per pair: the squared distance is symmetric."""
    n = pos.shape[0]
    r2 = reach_m * reach_m
    for a in range(n):
        nb_count[a] = 0
    for a in range(n):
        for b in range(a + 1, n):
            rx, ry = pos[a, 0] - pos[b, 0], pos[a, 1] - pos[b, 1]
            if rx * rx + ry * ry <= r2:
                nb[a, nb_count[a]] = b
                nb_count[a] += 1
                nb[b, nb_count[b]] = a
                nb_count[b] += 1


@numba.njit(cache=True, nogil=True)
def social_accelerations(pos, vel, radius, social, target, v0, still, group, robot, prims,
                         cell_start, cell_items, grid, params, out):
    """`social_accelerations_listed` with the neighbours within the pedestrian cutoff."""
    n = pos.shape[0]
    nb_count = np.empty(n, dtype=np.int64)
    nb = np.empty((n, max(n - 1, 1)), dtype=np.int64)
    neighbour_lists(pos, params[P_PED_CUTOFF], nb_count, nb)
    social_accelerations_listed(pos, vel, radius, social, target, v0, still, group, robot,
                                prim_geometry(prims), cell_start, cell_items, grid, params,
                                nb_count, nb, out)


@numba.njit(cache=True, nogil=True)
def social_accelerations_listed(pos, vel, radius, social, target, v0, still, group, robot,
                                geom, cell_start, cell_items, grid, params, nb_count, nb,
                                out):
    """Total acceleration (H, 2) of every social human into out (0 for the others):
    desired force + sum over the other humans and the robot of the FOV-weighted elliptical
    repulsion (with its keep-right share) + the walls' repulsion + the group terms (Moussaid et al. 2010: coherence toward
    the group's centre of mass when it is farther than (N - 1) / 2 m, repulsion from members
    closer than group_repulsion_distance). Members of one group feel the group terms in place
    of each other's elliptical repulsion (they chose to stand or walk close together).
    robot: [x, y, vx, vy, radius, present]; geom: the obstacle primitives' `prim_geometry`;
    grid: [x0, y0, cell_m, nx, ny]; (nb_count, nb): `neighbour_lists` of a reach >= the
    pedestrian cutoff (the others lie beyond it)."""
    n = pos.shape[0]
    v0p, sigma, ell_dt = params[P_V0], params[P_SIGMA], params[P_ELL_DT]
    cos_phi, fov_c = params[P_COS_PHI], params[P_FOV_C]
    keep, wall_cut = params[P_KEEP_RIGHT], params[P_WALL_CUTOFF]
    u0, wall_r = params[P_U0], params[P_R]
    cut2 = params[P_PED_CUTOFF] * params[P_PED_CUTOFF]
    gx0, gy0, cell_m = grid[0], grid[1], grid[2]
    gnx, gny = int(grid[3]), int(grid[4])
    memo = np.empty((WALL_MEMO, 5))  # [qx, qy, r, fx, fy] of the last forces computed
    # each human's step s e_b = v_b ell_dt and s^2 (`pedestrian_repulsion`), once per human
    # rather than once per pair
    step_b = np.empty((n, 3))
    for b in range(n):
        sx, sy = vel[b, 0] * ell_dt, vel[b, 1] * ell_dt
        step_b[b, 0], step_b[b, 1], step_b[b, 2] = sx, sy, sx * sx + sy * sy
    v0_sigma = v0p / sigma
    robot_sigma = v0p * params[P_ROBOT_FACTOR] / sigma
    for a in range(n):
        if not social[a]:
            out[a, 0] = 0.0
            out[a, 1] = 0.0
            continue
        px, py = pos[a, 0], pos[a, 1]
        ax, ay, ex, ey = desired_acceleration(px, py, vel[a, 0], vel[a, 1], target[a, 0],
                                              target[a, 1], v0[a], still[a], params)
        g = group[a]
        for j in range(nb_count[a]):
            b = nb[a, j]
            if g >= 0 and group[b] == g:  # members: the group terms below instead
                continue
            rx, ry = px - pos[b, 0], py - pos[b, 1]
            if rx * rx + ry * ry > cut2:
                continue
            fx, fy = pedestrian_repulsion_from(rx, ry, step_b[b, 0], step_b[b, 1],
                                               step_b[b, 2], radius[a] + radius[b], v0_sigma,
                                               sigma)
            w = fov_weight(ex, ey, fx, fy, cos_phi, fov_c)
            fx, fy = keep_right(ex, ey, fx, fy, keep)
            ax += w * fx
            ay += w * fy
        if robot[5] > 0.0:
            rx, ry = px - robot[0], py - robot[1]
            if rx * rx + ry * ry <= cut2:
                sx, sy = robot[2] * ell_dt, robot[3] * ell_dt
                fx, fy = pedestrian_repulsion_from(rx, ry, sx, sy, sx * sx + sy * sy,
                                                   radius[a] + robot[4], robot_sigma, sigma)
                w = fov_weight(ex, ey, fx, fy, cos_phi, fov_c)
                fx, fy = keep_right(ex, ey, fx, fy, keep)
                ax += w * fx
                ay += w * fy
        if cell_start.shape[0] > 1:
            ci = int(math.floor((px - gx0) / cell_m))
            cj = int(math.floor((py - gy0) / cell_m))
            ci = 0 if ci < 0 else gnx - 1 if ci >= gnx else ci
            cj = 0 if cj < 0 else gny - 1 if cj >= gny else cj
            c = cj * gnx + ci
            # the forces of the last few primitives (nearest point, radius): the two edges
            # of a corner the human stands off share their nearest point, hence their force,
            # computed once (added twice, in the order of the plain loop)
            seen = 0
            ra = radius[a]
            for k in range(cell_start[c], cell_start[c + 1]):
                p = cell_items[k]
                near, qx, qy = wall_nearest_point_of(px, py, ra, geom, p, wall_cut)
                fx = fy = 0.0
                if near:
                    pr = geom[p, G_R]
                    found = False
                    for j in range(min(seen, WALL_MEMO)):
                        if memo[j, 0] == qx and memo[j, 1] == qy and memo[j, 2] == pr:
                            fx, fy = memo[j, 3], memo[j, 4]
                            found = True
                            break
                    if not found:
                        fx, fy = wall_force_from(px, py, ra, qx, qy, pr, u0, wall_r, wall_cut)
                        j = seen % WALL_MEMO
                        memo[j, 0], memo[j, 1], memo[j, 2] = qx, qy, pr
                        memo[j, 3], memo[j, 4] = fx, fy
                        seen += 1
                ax += fx
                ay += fy
        if g >= 0:
            cx = cy = 0.0
            m = 0
            for b in range(n):
                if group[b] == g:
                    cx += pos[b, 0]
                    cy += pos[b, 1]
                    m += 1
                    if b != a:
                        dx, dy = px - pos[b, 0], py - pos[b, 1]
                        d = math.hypot(dx, dy)
                        if 0.0 < d < params[P_GROUP_REP_D]:
                            ax += params[P_GROUP_REP] * dx / d
                            ay += params[P_GROUP_REP] * dy / d
            if m > 1:
                dx, dy = cx / m - px, cy / m - py
                d = math.hypot(dx, dy)
                if d > 0.5 * (m - 1):
                    ax += params[P_GROUP_COH] * dx / d
                    ay += params[P_GROUP_COH] * dy / d
        out[a, 0] = ax
        out[a, 1] = ay


@numba.njit(cache=True, nogil=True)
def advance_waypoint(h, route_start, route_n, mode, wp, step_dir):
    """Index of the next waypoint after human h reached waypoint wp[h] (loop: wrap around;
    pingpong: turn at the ends); updates wp and step_dir in place."""
    n = route_n[h]
    if n < 2 or mode[h] == MODE_STILL:
        return
    if mode[h] == MODE_LOOP:
        wp[h] = (wp[h] + 1) % n
        return
    nxt = wp[h] + step_dir[h]
    if nxt >= n or nxt < 0:
        step_dir[h] = -step_dir[h]
        nxt = wp[h] + step_dir[h]
    wp[h] = nxt


@numba.njit(cache=True, nogil=True)
def crowd_substeps(pos, vel, wp, step_dir, leg_done_m, path_m, speed, discs, centres,
                   humans_f, humans_b, humans_i, robot, geom, grid_start, grid_items, params,
                   route_pts, walker_pos1, n_sub, sub_s):
    """Integrate the social humans over n_sub sub-steps of sub_s seconds (semi-implicit Euler:
    v += a dt, |v| <= vmax, x += v dt; then bodies separated, the step's displacement at most
    vmax dt), in place on pos, vel, wp, step_dir, leg_done_m (route length of the legs
    completed), path_m (distance walked). The path humans (social False) move linearly from
    pos to walker_pos1 over the period at the velocity in vel; the robot moves at its velocity
    from robot[0:2]. speed (H,): set to each human's speed at the end [m/s] (a social human's
    |v|, a path human's v0), what the PIR compares with its motion threshold; discs (H, 3):
    set to the bodies [x, y, r] at the end, a path human at walker_pos1 (`crowd_discs_at` at
    the period's end); centres (H, 2): their [x, y] again, contiguous (what
    `Crowd.positions_at` copies at the period's end).

    The crowd's constant arrays come packed, so one call converts few arguments:
    humans_f (3, H) rows radius [m], v0 [m/s], vmax [m/s]; humans_b (2, H) rows social,
    still; humans_i (4, H) rows group, mode, route_start, route_n (the route of human h is
    route_pts[route_start[h]:route_start[h] + route_n[h]]); geom: the obstacle primitives'
    `prim_geometry`; params: the SocialForceParams
    vector (P_*) followed by the obstacle grid [x0, y0, cell_m, nx, ny] (GRID_*); the grid's
    two CSR tables over one grid_items: row 0 of grid_start lists the primitives within the
    wall cutoff of each cell (the wall forces), row 1 only those a body can touch (the
    overlap pass)."""
    n = pos.shape[0]
    radius, v0, vmax = humans_f[0], humans_f[1], humans_f[2]
    social, still = humans_b[0], humans_b[1]
    group, mode, route_start, route_n = humans_i[0], humans_i[1], humans_i[2], humans_i[3]
    grid = params[GRID_X0:GRID_X0 + 5]
    cell_start, touch_start = grid_start[0], grid_start[1]
    rob = robot.copy()
    tol = params[P_WP_TOL]
    # a waypoint is farther than tol when the squared distance says so with a margin: hypot
    # only for the few near one (the same comparisons: hypot < tol cannot hold beyond it)
    tol_far2 = (tol * (1.0 + 1e-9)) * (tol * (1.0 + 1e-9))
    start = np.empty((n, 2))
    target = np.empty((n, 2))
    acc = np.empty((n, 2))
    # one neighbour list per sub-step serves both passes: reach the pedestrian cutoff, and
    # at least what two bodies that touch after the sub-step can have been apart before it
    # (their radii, both moves, and SEPARATION_SLACK_M for the pass's pushes)
    fastest = 0.0
    widest = 0.0
    for h in range(n):
        fastest = max(fastest, vmax[h], abs(vel[h, 0]) + abs(vel[h, 1]))
        widest = max(widest, radius[h])
    reach = max(params[P_PED_CUTOFF], 2.0 * widest + 2.0 * fastest * sub_s + SEPARATION_SLACK_M)
    nb_count = np.empty(n, dtype=np.int64)
    # int32: the list rows span half the cache lines (the step runs with cold caches)
    nb = np.empty((n, max(n - 1, 1)), dtype=np.int32)
    for k in range(n_sub):
        start[:, :] = pos
        neighbour_lists(pos, reach, nb_count, nb)
        for h in range(n):
            if social[h]:
                i = route_start[h] + wp[h]
                target[h, 0] = route_pts[i, 0]
                target[h, 1] = route_pts[i, 1]
        social_accelerations_listed(pos, vel, radius, social, target, v0, still, group, rob,
                                    geom, cell_start, grid_items, grid, params, nb_count, nb,
                                    acc)
        for h in range(n):
            if not social[h]:
                f = (k + 1.0) / n_sub
                px0 = walker_pos1[h, 0] - vel[h, 0] * sub_s * n_sub
                py0 = walker_pos1[h, 1] - vel[h, 1] * sub_s * n_sub
                pos[h, 0] = px0 + f * (walker_pos1[h, 0] - px0)
                pos[h, 1] = py0 + f * (walker_pos1[h, 1] - py0)
                continue
            vx = vel[h, 0] + acc[h, 0] * sub_s
            vy = vel[h, 1] + acc[h, 1] * sub_s
            sp = math.hypot(vx, vy)
            if sp > vmax[h]:
                vx, vy = vx * vmax[h] / sp, vy * vmax[h] / sp
                sp = math.hypot(vx, vy)  # the capped speed (uncapped: the same hypot)
            vel[h, 0], vel[h, 1] = vx, vy
            pos[h, 0] += vx * sub_s
            pos[h, 1] += vy * sub_s
            path_m[h] += sp * sub_s
            if not still[h]:
                i = route_start[h] + wp[h]
                dx, dy = route_pts[i, 0] - pos[h, 0], route_pts[i, 1] - pos[h, 1]
                if dx * dx + dy * dy <= tol_far2 and math.hypot(dx, dy) < tol:
                    prev = wp[h]
                    advance_waypoint(h, route_start, route_n, mode, wp, step_dir)
                    j = route_start[h] + wp[h]
                    p = route_start[h] + prev
                    leg_done_m[h] += math.hypot(route_pts[j, 0] - route_pts[p, 0],
                                                route_pts[j, 1] - route_pts[p, 1])
        rob[0] += rob[2] * sub_s
        rob[1] += rob[3] * sub_s
        separate_bodies_listed(pos, vel, radius, social, rob, geom, touch_start, grid_items,
                               grid, nb_count, nb)
        # no body moves farther than vmax * dt in a step, pushes included: the robot's
        # clearance bound (sim/robot.py) counts on it
        for h in range(n):
            if social[h]:
                dx, dy = pos[h, 0] - start[h, 0], pos[h, 1] - start[h, 1]
                moved = math.sqrt(dx * dx + dy * dy)
                limit = vmax[h] * sub_s
                if moved > limit:
                    pos[h, 0] = start[h, 0] + dx * limit / moved
                    pos[h, 1] = start[h, 1] + dy * limit / moved
    for h in range(n):
        speed[h] = math.hypot(vel[h, 0], vel[h, 1]) if social[h] else v0[h]
        if social[h]:
            x, y = pos[h, 0], pos[h, 1]
        else:
            x, y = walker_pos1[h, 0], walker_pos1[h, 1]
        discs[h, 0], discs[h, 1], discs[h, 2] = x, y, radius[h]
        centres[h, 0], centres[h, 1] = x, y


@numba.njit(cache=True, nogil=True)
def crowd_discs_at(pos0, pos1, radius, t0, t1, time_s, walk_pts, walk_cum, walk_start,
                   walk_count, walk_speed, walk_loop, walk_still, path_ids, out):
    """The bodies (H, 3) [x, y, r] at time_s into out, as `Crowd.positions_at` places them:
    pos1 from t1 on (or when the period is empty, t1 <= t0), pos0 up to t0, in between
    pos0 + f (pos1 - pos0), f = (time_s - t0) / (t1 - t0); then the path humans path_ids at
    their walks' exact positions (`walk_positions`)."""
    n = pos0.shape[0]
    if time_s >= t1 or t1 <= t0:
        for h in range(n):
            out[h, 0], out[h, 1] = pos1[h, 0], pos1[h, 1]
    elif time_s <= t0:
        for h in range(n):
            out[h, 0], out[h, 1] = pos0[h, 0], pos0[h, 1]
    else:
        f = (time_s - t0) / (t1 - t0)
        for h in range(n):
            out[h, 0] = pos0[h, 0] + f * (pos1[h, 0] - pos0[h, 0])
            out[h, 1] = pos0[h, 1] + f * (pos1[h, 1] - pos0[h, 1])
    for h in range(n):
        out[h, 2] = radius[h]
    walk_positions(walk_pts, walk_cum, walk_start, walk_count, walk_speed, walk_loop,
                   walk_still, path_ids, time_s, out)


@numba.njit(cache=True, nogil=True)
def push_out(pos, vel, h, nx, ny, depth):
    """Move human h by depth along the unit normal (nx, ny) and drop its velocity into it."""
    pos[h, 0] += depth * nx
    pos[h, 1] += depth * ny
    vn = vel[h, 0] * nx + vel[h, 1] * ny
    if vn < 0.0:
        vel[h, 0] -= vn * nx
        vel[h, 1] -= vn * ny


@numba.njit(cache=True, nogil=True)
def separate_bodies(pos, vel, radius, social, robot, prims, cell_start, cell_items, grid):
    """`separate_bodies_listed` with every other human listed."""
    n = pos.shape[0]
    nb_count = np.empty(n, dtype=np.int64)
    nb = np.empty((n, max(n - 1, 1)), dtype=np.int64)
    neighbour_lists(pos, np.inf, nb_count, nb)
    separate_bodies_listed(pos, vel, radius, social, robot, prim_geometry(prims), cell_start,
                           cell_items, grid, nb_count, nb)


@numba.njit(cache=True, nogil=True)
def separate_bodies_listed(pos, vel, radius, social, robot, geom, cell_start, cell_items,
                           grid, nb_count, nb):
    """Bodies do not interpenetrate (beyond HM95, whose soft potentials let a pressed walker
    overlap): after a step each social human that overlaps a wall, the robot or another human
    is moved out along the contact normal (half the overlap each between two social humans)
    and loses its velocity into the contact. One pass, in index order. geom: the obstacle
    primitives' `prim_geometry`; (nb_count, nb): `neighbour_lists` holding every pair that
    can touch during the pass."""
    n = pos.shape[0]
    gx0, gy0, cell_m = grid[0], grid[1], grid[2]
    gnx, gny = int(grid[3]), int(grid[4])
    for a in range(n):
        if not social[a]:
            continue
        for j in range(nb_count[a]):
            b = nb[a, j]
            dx, dy = pos[a, 0] - pos[b, 0], pos[a, 1] - pos[b, 1]
            reach = radius[a] + radius[b]
            d2 = dx * dx + dy * dy
            if d2 >= reach * reach or d2 <= 0.0:
                continue
            d = math.sqrt(d2)
            share = 0.5 if social[b] else 1.0
            push_out(pos, vel, a, dx / d, dy / d, share * (reach - d))
            if social[b]:
                push_out(pos, vel, b, -dx / d, -dy / d, share * (reach - d))
        if robot[5] > 0.0:
            dx, dy = pos[a, 0] - robot[0], pos[a, 1] - robot[1]
            reach = radius[a] + robot[4]
            d2 = dx * dx + dy * dy
            if 0.0 < d2 < reach * reach:
                d = math.sqrt(d2)
                push_out(pos, vel, a, dx / d, dy / d, reach - d)
        if cell_start.shape[0] > 1:
            ci = int(math.floor((pos[a, 0] - gx0) / cell_m))
            cj = int(math.floor((pos[a, 1] - gy0) / cell_m))
            ci = 0 if ci < 0 else gnx - 1 if ci >= gnx else ci
            cj = 0 if cj < 0 else gny - 1 if cj >= gny else cj
            c = cj * gnx + ci
            for k in range(cell_start[c], cell_start[c + 1]):
                p = cell_items[k]
                x0, y0 = geom[p, G_X0], geom[p, G_Y0]
                ex, ey, l2 = geom[p, G_EX], geom[p, G_EY], geom[p, G_L2]
                u = 0.0
                if l2 > 0.0:
                    u = ((pos[a, 0] - x0) * ex + (pos[a, 1] - y0) * ey) / l2
                    u = 0.0 if u < 0.0 else 1.0 if u > 1.0 else u
                dx, dy = pos[a, 0] - (x0 + u * ex), pos[a, 1] - (y0 + u * ey)
                d2 = dx * dx + dy * dy
                reach = radius[a] + geom[p, G_R]
                # clear of it by the squared distance (with a margin): no square root, and
                # no push the exact test below would give is skipped
                if d2 > (reach * (1.0 + 1e-9)) * (reach * (1.0 + 1e-9)):
                    continue
                d = math.sqrt(d2)
                depth = reach - d
                if depth > 0.0 and d > 0.0:
                    push_out(pos, vel, a, dx / d, dy / d, depth)


@numba.njit(cache=True, nogil=True)
def build_obstacle_grid(prims, x0, y0, cell_m, nx, ny, reach_m):
    """CSR grid: each primitive is listed in every cell its box grown by reach_m (+ its own
    radius) touches. Returns (cell_start (nx*ny + 1,), cell_items)."""
    counts = np.zeros(nx * ny + 1, dtype=np.int64)
    m = prims.shape[0]
    boxes = np.empty((m, 4), dtype=np.int64)
    for p in range(m):
        grow = reach_m + prims[p, 4]
        lo_x = min(prims[p, 0], prims[p, 2]) - grow
        hi_x = max(prims[p, 0], prims[p, 2]) + grow
        lo_y = min(prims[p, 1], prims[p, 3]) - grow
        hi_y = max(prims[p, 1], prims[p, 3]) + grow
        i0 = max(int(math.floor((lo_x - x0) / cell_m)), 0)
        i1 = min(int(math.floor((hi_x - x0) / cell_m)), nx - 1)
        j0 = max(int(math.floor((lo_y - y0) / cell_m)), 0)
        j1 = min(int(math.floor((hi_y - y0) / cell_m)), ny - 1)
        boxes[p, 0], boxes[p, 1], boxes[p, 2], boxes[p, 3] = i0, i1, j0, j1
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                counts[j * nx + i + 1] += 1
    start = np.cumsum(counts)
    items = np.empty(start[-1], dtype=np.int64)
    fill = start[:-1].copy()
    for p in range(m):
        for j in range(boxes[p, 2], boxes[p, 3] + 1):
            for i in range(boxes[p, 0], boxes[p, 1] + 1):
                c = j * nx + i
                items[fill[c]] = p
                fill[c] += 1
    return start, items


@numba.njit(cache=True, nogil=True)
def walk_positions_packed(floats, ints, ids, time_s, out):
    """`walk_positions` of a walk table packed into two arrays (`WalkTable`: 5 arguments for a
    call from Python to convert instead of 10): floats = [pts (N rows of 2) | cum (N) |
    speed (H)], ints = [N, H | start (H) | count (H) | loop (H) | still (H)] (int64, loop and
    still 0 or 1); the parts are views."""
    n_pts, n = ints[0], ints[1]
    pts = floats[:2 * n_pts].reshape((n_pts, 2))
    cum = floats[2 * n_pts:3 * n_pts]
    speed = floats[3 * n_pts:3 * n_pts + n]
    start, count = ints[2:2 + n], ints[2 + n:2 + 2 * n]
    loop, still = ints[2 + 2 * n:2 + 3 * n], ints[2 + 3 * n:2 + 4 * n]
    walk_positions(pts, cum, start, count, speed, loop, still, ids, time_s, out)


@numba.njit(cache=True, nogil=True)
def walk_positions(pts, cum, start, count, speed, loop, still, ids, time_s, out):
    """Centres of the blind walkers ids at time_s into out[ids] (HumanWalk.position_at, the
    same arithmetic): human h's walk is pts[start[h]:start[h] + count[h]] (a loop closed by
    its first point repeated) with cumulative lengths cum[...]; still: it stays at its first
    point; loop: the walk repeats, else it goes out and back (period 2 x its length)."""
    for k in range(ids.shape[0]):
        h = ids[k]
        s0, n = start[h], count[h]
        if still[h]:
            out[h, 0], out[h, 1] = pts[s0, 0], pts[s0, 1]
            continue
        total = cum[s0 + n - 1]
        s = speed[h] * max(time_s, 0.0)
        if loop[h]:
            s = s % total
        else:
            s = s % (2.0 * total)
            if s > total:
                s = 2.0 * total - s
        # bisect_right(cum, s) - 1, clamped to [0, n - 2]
        lo, hi = 0, n
        while lo < hi:
            mid = (lo + hi) // 2
            if s < cum[s0 + mid]:
                hi = mid
            else:
                lo = mid + 1
        i = min(max(lo - 1, 0), n - 2)
        seg = cum[s0 + i + 1] - cum[s0 + i]
        f = 0.0 if seg <= 0.0 else (s - cum[s0 + i]) / seg
        xa, ya = pts[s0 + i, 0], pts[s0 + i, 1]
        xb, yb = pts[s0 + i + 1, 0], pts[s0 + i + 1, 1]
        out[h, 0] = xa + f * (xb - xa)
        out[h, 1] = ya + f * (yb - ya)
