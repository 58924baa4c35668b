"""The compiled check of `paper*`'s path following (nav/methods/paper_star.py): is the path
ahead still clear on the robot's grid, as it is now?"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def first_blocked_point(grid, origin_col: int, origin_row: int, cell_m: float, path_xy,
                        start: int, stop: int, clearance_m: float, min_certainty: int) -> int:
    """Index in start..stop-1 of the first path point [m, world] that has a grid cell of
    certainty >= min_certainty whose centre lies within clearance_m of it; -1 if none has.

    grid[row, col] is the cell (origin_col + col, origin_row + row) of cell_m side, its centre
    at ((origin_col + col + 0.5) cell_m, (origin_row + row + 0.5) cell_m); cells outside the
    grid count as free.
    """
    n_rows, n_cols = grid.shape
    reach = int(math.ceil(clearance_m / cell_m))
    limit2 = clearance_m * clearance_m
    for k in range(start, min(stop, path_xy.shape[0])):
        x, y = path_xy[k, 0], path_xy[k, 1]
        col0 = int(math.floor(x / cell_m)) - origin_col
        row0 = int(math.floor(y / cell_m)) - origin_row
        for r in range(row0 - reach, row0 + reach + 1):
            if r < 0 or r >= n_rows:
                continue
            dy = (origin_row + r + 0.5) * cell_m - y
            for c in range(col0 - reach, col0 + reach + 1):
                if c < 0 or c >= n_cols or grid[r, c] < min_certainty:
                    continue
                dx = (origin_col + c + 0.5) * cell_m - x
                if dx * dx + dy * dy <= limit2:
                    return k
    return -1


@numba.njit(cache=True, nogil=True)
def _cells_near(grid, origin_col: int, origin_row: int, cell_m: float, x_m: float, y_m: float,
                reach_m: float, min_certainty: int, dx_out, dy_out) -> int:
    """Offsets [m] from (x_m, y_m) of the centres of the cells of certainty >= min_certainty
    in the square of reach_m around it, written to dx_out / dy_out; returns their count."""
    n_rows, n_cols = grid.shape
    reach = int(math.ceil(reach_m / cell_m))
    col0 = int(math.floor(x_m / cell_m)) - origin_col
    row0 = int(math.floor(y_m / cell_m)) - origin_row
    count = 0
    for r in range(max(row0 - reach, 0), min(row0 + reach + 1, n_rows)):
        for c in range(max(col0 - reach, 0), min(col0 + reach + 1, n_cols)):
            if grid[r, c] >= min_certainty:
                dx_out[count] = (origin_col + c + 0.5) * cell_m - x_m
                dy_out[count] = (origin_row + r + 0.5) * cell_m - y_m
                count += 1
    return count


@numba.njit(cache=True, nogil=True)
def _free_along(dx, dy, count: int, heading_rad: float, half_width_m: float) -> float:
    """`body_free_path` over the first `count` cell offsets dx, dy [m].

    The touch distance is nav/vfh_kernels.py's free-path formula (the network's free path),
    written again here rather than imported: kernels that call each other stay in one file,
    as numba's on-disk cache does not see a change in another file (docs/architecture.md)."""
    cos_h, sin_h = math.cos(heading_rad), math.sin(heading_rad)
    hw2 = half_width_m * half_width_m
    best = math.inf
    for i in range(count):
        forward = cos_h * dx[i] + sin_h * dy[i]
        lateral = -sin_h * dx[i] + cos_h * dy[i]
        if abs(lateral) < half_width_m and forward > 0.0:
            touch = forward - math.sqrt(hw2 - lateral * lateral)
            if touch < best:
                best = touch
    return max(best, 0.0)


@numba.njit(cache=True, nogil=True)
def _square_cells(cell_m: float, reach_m: float) -> int:
    side = 2 * int(math.ceil(reach_m / cell_m)) + 1
    return side * side


@numba.njit(cache=True, nogil=True)
def body_free_path(grid, origin_col: int, origin_row: int, cell_m: float, x_m: float,
                   y_m: float, heading_rad: float, half_width_m: float, reach_m: float,
                   min_certainty: int) -> float:
    """Free straight path [m] of a body of radius half_width_m at (x_m, y_m) along heading_rad,
    from the exact position (not the window's centre cell), over the cells within reach_m.

    Every cell of certainty >= min_certainty whose centre lies at (forward, lateral) from the
    position with |lateral| < half_width_m and forward > 0 stops the body at
    forward - sqrt(half_width^2 - lateral^2); the nearest such stop, floored at 0, or inf when
    there is none (as nav/vfh_kernels._free_path computes it from the window's centre).
    """
    n = _square_cells(cell_m, reach_m)
    dx, dy = np.empty(n), np.empty(n)
    count = _cells_near(grid, origin_col, origin_row, cell_m, x_m, y_m, reach_m, min_certainty,
                        dx, dy)
    return _free_along(dx, dy, count, heading_rad, half_width_m)


@numba.njit(cache=True, nogil=True)
def free_heading(grid, origin_col: int, origin_row: int, cell_m: float, x_m: float, y_m: float,
                 toward_rad: float, step_rad: float, max_turn_rad: float, half_width_m: float,
                 reach_m: float, min_free_m: float, min_certainty: int) -> float:
    """The heading nearest toward_rad (tried as toward, toward + step, toward - step, toward +
    2 step, ... up to max_turn_rad either side) along which `body_free_path` is at least
    min_free_m; NaN when none is."""
    return follow_heading(grid, origin_col, origin_row, cell_m, x_m, y_m, toward_rad,
                          toward_rad, step_rad, max_turn_rad, half_width_m, reach_m,
                          min_free_m, min_certainty)[0]


@numba.njit(cache=True, nogil=True)
def follow_heading(grid, origin_col: int, origin_row: int, cell_m: float, x_m: float,
                   y_m: float, heading_rad: float, toward_rad: float, step_rad: float,
                   max_turn_rad: float, half_width_m: float, reach_m: float, min_free_m: float,
                   min_certainty: int) -> tuple[float, float]:
    """(`free_heading` toward toward_rad, `body_free_path` along heading_rad) from one pass
    over the grid (what paper*'s path following needs each step)."""
    n = _square_cells(cell_m, reach_m)
    dx, dy = np.empty(n), np.empty(n)
    count = _cells_near(grid, origin_col, origin_row, cell_m, x_m, y_m, reach_m, min_certainty,
                        dx, dy)
    free_now = _free_along(dx, dy, count, heading_rad, half_width_m)
    n_steps = int(max_turn_rad / step_rad + 1e-9)
    for k in range(2 * n_steps + 1):
        offset = ((k + 1) // 2) * step_rad * (1.0 if k % 2 == 1 else -1.0)
        heading = toward_rad + offset
        if _free_along(dx, dy, count, heading, half_width_m) >= min_free_m:
            return math.atan2(math.sin(heading), math.cos(heading)), free_now
    return math.nan, free_now


@numba.njit(cache=True, nogil=True)
def carrot_point(path_xy, start: int, lookahead_m: float) -> tuple[float, float]:
    """The point lookahead_m [m] along the polyline path_xy (p, 2) from its point `start`
    (the path's last point if the rest is shorter)."""
    k = start
    remaining = lookahead_m
    n = path_xy.shape[0]
    while k + 1 < n:
        ex = path_xy[k + 1, 0] - path_xy[k, 0]
        ey = path_xy[k + 1, 1] - path_xy[k, 1]
        step = math.sqrt(ex * ex + ey * ey)
        if step >= remaining:
            f = remaining / step
            return path_xy[k, 0] + f * ex, path_xy[k, 1] + f * ey
        remaining -= step
        k += 1
    return path_xy[n - 1, 0], path_xy[n - 1, 1]


@numba.njit(cache=True, nogil=True)
def follow_step(grid, origin_col: int, origin_row: int, cell_m: float, path_xy, start: int,
                check_points: int, clearance_m: float, path_min_certainty: int, x_m: float,
                y_m: float, heading_rad: float, lookahead_m: float, step_rad: float,
                max_turn_rad: float, half_width_m: float, reach_m: float, min_free_m: float,
                min_certainty: int) -> tuple[bool, float, float, float]:
    """One step of paper*'s path following in one call: (the path blocked (`first_blocked_point`
    over check_points points from start), the bearing toward the carrot (`carrot_point`), the
    heading nearest it with room (`follow_heading`, NaN: none), the body's free path along
    heading_rad); the last three are NaN when the path is blocked."""
    if first_blocked_point(grid, origin_col, origin_row, cell_m, path_xy, start,
                           start + check_points, clearance_m, path_min_certainty) >= 0:
        return True, math.nan, math.nan, math.nan
    cx, cy = carrot_point(path_xy, start, lookahead_m)
    toward = math.atan2(cy - y_m, cx - x_m)
    theta, free_now = follow_heading(grid, origin_col, origin_row, cell_m, x_m, y_m,
                                     heading_rad, toward, step_rad, max_turn_rad, half_width_m,
                                     reach_m, min_free_m, min_certainty)
    return False, toward, theta, free_now
