"""The compiled loop of `paper*`'s human-aware speed cap (nav/methods/human_speed.py).

`side_gaps_kernel` finds, on the robot's own grid, the nearest certain cell on each side of
the front: the one search of the rule, run every step while a PIR holds a human (with numpy
it cost ~40 us a step: a nonzero, hypot, arctan2, remainder and two masked argmins over the
patch around the robot). Checked against that numpy form in tests/nav/test_human_speed.py,
bit for bit.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from nav.geometry import TWO_PI


@numba.njit(cache=True, nogil=True)
def side_gaps_kernel(grid: np.ndarray, origin_col: int, origin_row: int, cell_m: float,
                     x_m: float, y_m: float, heading_rad: float, reach_cells: int,
                     min_certainty: int) -> tuple[float, float, float, float]:
    """(distance [m], bearing [rad]) of the nearest cell on the right, then the same on the
    left, as four floats: see nav.methods.human_speed.side_gaps (its arguments).

    The cells of certainty >= min_certainty in the patch of reach_cells around the robot's
    cell, in row-major order (numpy's nonzero); a cell's distance is hypot(dx, dy) to its
    centre, its bearing (atan2(dy, dx) - heading + pi) % 2 pi - pi (numpy's remainder is
    Python's %; libm's hypot and atan2 as numpy's float64 loops on this machine); per side
    the first cell of the smallest distance (numpy's argmin). (inf, 0) for a side without."""
    n_rows, n_cols = grid.shape
    col0 = int(math.floor(x_m / cell_m)) - origin_col
    row0 = int(math.floor(y_m / cell_m)) - origin_row
    r_lo, c_lo = max(row0 - reach_cells, 0), max(col0 - reach_cells, 0)
    r_hi = min(max(row0 + reach_cells + 1, 0), n_rows)
    c_hi = min(max(col0 + reach_cells + 1, 0), n_cols)
    right_m, right_rad, left_m, left_rad = math.inf, 0.0, math.inf, 0.0
    for r in range(r_lo, r_hi):
        dy = (origin_row + r + 0.5) * cell_m - y_m
        for c in range(c_lo, c_hi):
            if not grid[r, c] >= min_certainty:
                continue
            dx = (origin_col + c + 0.5) * cell_m - x_m
            distance = math.hypot(dx, dy)
            bearing = (math.atan2(dy, dx) - heading_rad + math.pi) % TWO_PI - math.pi
            if -0.5 * math.pi <= bearing < 0.0:
                if distance < right_m:
                    right_m, right_rad = distance, bearing
            elif 0.0 <= bearing <= 0.5 * math.pi:
                if distance < left_m:
                    left_m, left_rad = distance, bearing
    return right_m, right_rad, left_m, left_rad
