"""The compiled loop of `paper*`'s human-aware speed cap (nav/methods/human_speed.py).

`side_gaps_kernel` finds, on the robot's own grid, the nearest certain cell on each side of
the front: the one search of the rule, run every step while a PIR holds a human (with numpy
it cost ~40 us a step: a nonzero, hypot, arctan2, remainder and two masked argmins over the
patch around the robot). Checked against that numpy form in tests/nav/test_human_speed.py,
bit for bit.

`human_speed_cap_kernel` is the rest of a held step in the same call: each side's approach
rate over its recent gaps (the history in small fixed arrays instead of a deque of tuples) and
the stopping-distance cap (`stop_speed_cap_kernel`, the public human_stop_speed_cap_m_s without
its argument check). In Python these cost `paper`'s brake ~15 us a step in a crowd. Checked
against the Python form (HumanSpeedRule's deques and human_stop_speed_cap_m_s, kept in the
test) bit for bit: the same float operations in the same order.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from nav.geometry import TWO_PI

# a cell is skipped unseen when its distance surely exceeds its side's nearest (or both
# sides' nearest): when an estimate of it (|dy|, |dx|, dx^2 + dy^2: a few ulp from hypot)
# exceeds that distance by this relative margin, far more than their rounding
PRUNE_MARGIN = 1e-9
# a cell's side is told without atan2 when its direction lies farther than about this [rad]
# from the sides' borders (ahead, abeam): the bearing's rounding is ~1e-13 rad for headings
# up to SIDE_HEADING_MAX_RAD; other cells (and other headings) take atan2
SIDE_MARGIN = 1e-9
SIDE_HEADING_MAX_RAD = 1e3


@numba.njit(cache=True, nogil=True)
def side_gaps_kernel(grid: np.ndarray, origin_col: int, origin_row: int, cell_m: float,
                     x_m: float, y_m: float, heading_rad: float, reach_cells: int,
                     min_certainty: int) -> tuple[float, float, float, float]:
    """(distance [m], bearing [rad]) of the nearest cell on the right, then the same on the
    left, as four floats: see nav.methods.human_speed.side_gaps (its arguments).

    The cells of certainty >= min_certainty in the patch of reach_cells around the robot's
    cell; a cell's distance is hypot(dx, dy) to its centre, its bearing
    (atan2(dy, dx) - heading + pi) % 2 pi - pi (numpy's remainder is Python's %; libm's hypot
    and atan2 as numpy's float64 loops on this machine); per side the first cell in row-major
    order (numpy's nonzero) of the smallest distance (numpy's argmin). (inf, 0) for a side
    without.

    The rows are visited from the robot's outward, so the nearest cells come first and the
    rest are mostly skipped before their hypot and atan2 (PRUNE_MARGIN); a cell that ties a
    side's nearest distance wins if it comes first in row-major order, which is what the
    row-major scan chose. A cell surely behind the robot is skipped, and one surely on a side
    (its components along and across the heading, SIDE_MARGIN) takes atan2 only if it is the
    side's nearest so far."""
    n_rows, n_cols = grid.shape
    col0 = int(math.floor(x_m / cell_m)) - origin_col
    row0 = int(math.floor(y_m / cell_m)) - origin_row
    r_lo, c_lo = max(row0 - reach_cells, 0), max(col0 - reach_cells, 0)
    r_hi = min(max(row0 + reach_cells + 1, 0), n_rows)
    c_hi = min(max(col0 + reach_cells + 1, 0), n_cols)
    right_m, right_rad, left_m, left_rad = math.inf, 0.0, math.inf, 0.0
    right_at, left_at = -1, -1  # the row-major index of each side's nearest cell
    # (1 + PRUNE_MARGIN) right_m, the same of left_m, and the larger of the two
    right_bound, left_bound, bound = math.inf, math.inf, math.inf
    if r_lo >= r_hi or c_lo >= c_hi:
        return right_m, right_rad, left_m, left_rad
    tell_sides = abs(heading_rad) <= SIDE_HEADING_MAX_RAD
    along_x, along_y = math.cos(heading_rad), math.sin(heading_rad)
    # rows row0, row0 - 1, row0 + 1, row0 - 2, ... within [r_lo, r_hi)
    reach = max(row0 - r_lo, r_hi - 1 - row0)
    for k in range(2 * reach + 1):
        r = row0 - (k + 1) // 2 if k % 2 else row0 + k // 2
        if r < r_lo or r >= r_hi:
            continue
        dy = (origin_row + r + 0.5) * cell_m - y_m
        if abs(dy) > bound:
            continue
        lo, hi = c_lo, c_hi
        if bound < math.inf:  # a cell skipped here is over a cell farther than bound in x
            lo = max(c_lo, int(math.floor((x_m - bound) / cell_m)) - origin_col - 1)
            hi = min(c_hi, int(math.floor((x_m + bound) / cell_m)) - origin_col + 2)
        for c in range(lo, hi):
            if not grid[r, c] >= min_certainty:
                continue
            dx = (origin_col + c + 0.5) * cell_m - x_m
            side = -1  # not told: atan2 decides
            if tell_sides:
                ahead = along_x * dx + along_y * dy
                across = along_x * dy - along_y * dx
                slack = SIDE_MARGIN * (abs(dx) + abs(dy))
                if ahead < -slack:
                    continue  # surely behind: on neither side
                if ahead > slack:
                    if across < -slack:
                        side = 0
                    elif across > slack:
                        side = 1
            at = r * n_cols + c
            if side == 0:
                if abs(dx) > right_bound or abs(dy) > right_bound \
                        or dx * dx + dy * dy > right_bound * right_bound:
                    continue
                distance = math.hypot(dx, dy)
                if not (distance < right_m or (distance == right_m and at < right_at)):
                    continue
                right_m, right_at = distance, at
                right_rad = (math.atan2(dy, dx) - heading_rad + math.pi) % TWO_PI - math.pi
            elif side == 1:
                if abs(dx) > left_bound or abs(dy) > left_bound \
                        or dx * dx + dy * dy > left_bound * left_bound:
                    continue
                distance = math.hypot(dx, dy)
                if not (distance < left_m or (distance == left_m and at < left_at)):
                    continue
                left_m, left_at = distance, at
                left_rad = (math.atan2(dy, dx) - heading_rad + math.pi) % TWO_PI - math.pi
            else:
                if abs(dx) > bound or dx * dx + dy * dy > bound * bound:
                    continue
                distance = math.hypot(dx, dy)
                bearing = (math.atan2(dy, dx) - heading_rad + math.pi) % TWO_PI - math.pi
                if -0.5 * math.pi <= bearing < 0.0:
                    if distance < right_m or (distance == right_m and at < right_at):
                        right_m, right_rad, right_at = distance, bearing, at
                    else:
                        continue
                elif 0.0 <= bearing <= 0.5 * math.pi:
                    if distance < left_m or (distance == left_m and at < left_at):
                        left_m, left_rad, left_at = distance, bearing, at
                    else:
                        continue
                else:
                    continue
            right_bound = right_m * (1.0 + PRUNE_MARGIN)
            left_bound = left_m * (1.0 + PRUNE_MARGIN)
            bound = max(right_bound, left_bound)
    return right_m, right_rad, left_m, left_rad


# HumanSpeedRule's fixed numbers, packed into one float64 array for human_speed_cap_kernel
# (numba's dispatch costs about 0.13 us per array argument, and a few tens of ns per scalar)
RULE_CELL_M = 0        # the grid's cell size [m]
RULE_BODY_M = 1        # robot radius + a cell's extent [m] (a gap is distance - this)
RULE_MARGIN_M = 2      # human_speed.margin_m
RULE_ACCEL_M_S2 = 3    # the robot's braking, max_accel_m_s2 (> 0, checked by the caller)
RULE_APPROACH_ACCEL_M_S2 = 4  # human_speed.approach_accel_m_s2
RULE_APPROACH_M_S = 5  # human_speed.approach_m_s (h before a rate is known, and its ceiling)
RULE_WINDOW_S = 6      # human_speed.rate_window_s
RULE_CONSTANTS = 7     # the array's length

# the fields of one history entry: history[side, k] = (time [s], gap [m], own closing [m/s])
ENTRY_TIME, ENTRY_GAP, ENTRY_OWN = 0, 1, 2


@numba.njit(cache=True, nogil=True)
def stop_speed_cap_kernel(gap_m: float, accel_m_s2: float, latency_s: float,
                          approach_m_s: float, approach_accel_m_s2: float) -> float:
    """nav.methods.human_speed.human_stop_speed_cap_m_s without its check of accel_m_s2 (the
    caller's): the same operations in the same order. Python's max(v, 0.0) is v unless
    0.0 > v (so a NaN stays NaN), written out so."""
    if gap_m == math.inf:
        return math.inf
    a, b, h, lat = accel_m_s2, approach_accel_m_s2, approach_m_s, latency_s
    if not gap_m > h * lat + 0.5 * b * lat * lat:
        return 0.0
    k = 0.5 * (a + b)
    stand_s = (math.sqrt(h * h + 4.0 * k * (gap_m + 0.5 * a * lat * lat)) - h) / (2.0 * k)
    speed = a * (stand_s - lat)
    if 0.0 > speed:
        return 0.0
    return speed


@numba.njit(cache=True, nogil=True)
def approach_rate_kernel(history: np.ndarray, counts: np.ndarray, side: int, t_s: float,
                         gap_m: float, own_m_s: float, window_s: float,
                         approach_m_s: float) -> float:
    """h of one side (HumanSpeedRule.approach_rate's deque in history[side, :counts[side]],
    oldest first; the caller leaves room for one more entry): drop the entries older than
    window_s (popleft), start over at a time stamp not later than the last one, then the
    gap's shrinking from the oldest entry less the mean of the robot's own closing speeds,
    clamped to [0, approach_m_s] (approach_m_s with no entry left), and append this step's.
    The mean is Python 3.11's sum() of the deque's floats, 0 + o_0 + o_1 + ... left to right,
    over the count; the clamp is min(max(rate, 0.0), approach_m_s) written out."""
    n = counts[side]
    dropped = 0
    while dropped < n and t_s - history[side, dropped, ENTRY_TIME] > window_s + 1e-9:
        dropped += 1
    if dropped:
        for k in range(n - dropped):
            for f in range(3):
                history[side, k, f] = history[side, k + dropped, f]
        n -= dropped
    if n and history[side, n - 1, ENTRY_TIME] >= t_s:
        n = 0  # not a later step (a repeated stamp): start over
    if n:
        own_sum = 0.0
        for k in range(n):
            own_sum += history[side, k, ENTRY_OWN]
        own = own_sum / n
        rate = (history[side, 0, ENTRY_GAP] - gap_m) / (t_s - history[side, 0, ENTRY_TIME]) \
            - own
        if 0.0 > rate:
            rate = 0.0
        h = approach_m_s if approach_m_s < rate else rate
    else:
        h = approach_m_s
    history[side, n, ENTRY_TIME] = t_s
    history[side, n, ENTRY_GAP] = gap_m
    history[side, n, ENTRY_OWN] = own_m_s
    counts[side] = n + 1
    return h


@numba.njit(cache=True, nogil=True)
def human_speed_cap_kernel(grid: np.ndarray, origin_col: int, origin_row: int, x_m: float,
                           y_m: float, heading_rad: float, reach_cells: int,
                           min_certainty: int, held_right: bool, held_left: bool, t_s: float,
                           v_m_s: float, latency_s: float, constants: np.ndarray,
                           history: np.ndarray, counts: np.ndarray
                           ) -> tuple[float, float, float, int]:
    """One step of HumanSpeedRule.cap once a side holds a human, in one call: the side gaps
    (side_gaps_kernel), each held side's approach rate (approach_rate_kernel, a side not held
    or without a cell forgets its history) and the smallest cap over them
    (stop_speed_cap_kernel of gap - margin). constants: the RULE_* values; v_m_s: the last
    command's speed, >= 0. Returns (cap [m/s], inf if no held side has a cell; h right, h left
    [m/s], NaN for a side not held or without a cell; the most entries a side now keeps, for
    the caller to grow history before the next call when it is full)."""
    right_m, right_rad, left_m, left_rad = side_gaps_kernel(
        grid, origin_col, origin_row, constants[RULE_CELL_M], x_m, y_m, heading_rad,
        reach_cells, min_certainty)
    cap = math.inf
    rates = (math.nan, math.nan)
    for side in range(2):
        held = held_right if side == 0 else held_left
        distance = right_m if side == 0 else left_m
        if not held or distance == math.inf:
            counts[side] = 0
            continue
        bearing = right_rad if side == 0 else left_rad
        gap = distance - constants[RULE_BODY_M]
        h = approach_rate_kernel(history, counts, side, t_s, gap, v_m_s * math.cos(bearing),
                                 constants[RULE_WINDOW_S], constants[RULE_APPROACH_M_S])
        rates = (h, rates[1]) if side == 0 else (rates[0], h)
        side_cap = stop_speed_cap_kernel(gap - constants[RULE_MARGIN_M],
                                         constants[RULE_ACCEL_M_S2], latency_s, h,
                                         constants[RULE_APPROACH_ACCEL_M_S2])
        if side_cap < cap:  # Python's min(cap, side_cap)
            cap = side_cap
    return cap, rates[0], rates[1], max(counts[0], counts[1])
