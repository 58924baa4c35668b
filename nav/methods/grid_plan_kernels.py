"""The compiled A* of `paper*` (nav/methods/paper_star.py) over the robot's own certainty grid.

The grid's distance field (nav/methods/dwa_kernels.distance_field over the whole grid) gives
each cell's distance to the nearest sensed obstacle; cells nearer than lethal_m cannot be
entered, cells nearer than comfort_m cost more, and cells the robot has not sensed are free
(optimistic: the plan changes as the grid fills).
"""

from __future__ import annotations

import math

import numba
import numpy as np

DIAGONAL = math.sqrt(2.0)
# 8-connected moves (row, col) and their lengths in cells
MOVES_R = np.array([0, 0, 1, -1, 1, 1, -1, -1], dtype=np.int64)
MOVES_C = np.array([1, -1, 0, 0, 1, -1, 1, -1], dtype=np.int64)
MOVES_LEN = np.array([1.0, 1.0, 1.0, 1.0, DIAGONAL, DIAGONAL, DIAGONAL, DIAGONAL])


@numba.njit(cache=True, nogil=True)
def _heap_push(heap_f, heap_i, size: int, f: float, i: int) -> int:
    k = size
    heap_f[k] = f
    heap_i[k] = i
    while k > 0:
        parent = (k - 1) // 2
        if heap_f[parent] <= heap_f[k]:
            break
        heap_f[parent], heap_f[k] = heap_f[k], heap_f[parent]
        heap_i[parent], heap_i[k] = heap_i[k], heap_i[parent]
        k = parent
    return size + 1


@numba.njit(cache=True, nogil=True)
def _heap_pop(heap_f, heap_i, size: int) -> tuple[int, int]:
    top = heap_i[0]
    size -= 1
    heap_f[0] = heap_f[size]
    heap_i[0] = heap_i[size]
    k = 0
    while True:
        left = 2 * k + 1
        if left >= size:
            break
        child = left
        if left + 1 < size and heap_f[left + 1] < heap_f[left]:
            child = left + 1
        if heap_f[k] <= heap_f[child]:
            break
        heap_f[child], heap_f[k] = heap_f[k], heap_f[child]
        heap_i[child], heap_i[k] = heap_i[k], heap_i[child]
        k = child
    return top, size


@numba.njit(cache=True, nogil=True)
def grid_astar(field, start_r: int, start_c: int, goal_r: int, goal_c: int, cell_m: float,
               lethal_m: float, lethal_factor: float, comfort_m: float, penalty: float,
               moves_r, moves_c, moves_len, path_out, decay_per_m: float = 0.0
               ) -> tuple[int, float]:
    """Cheapest 8-connected path from the start cell to the goal cell; returns (cells written
    to path_out as (row, col) from start to goal, cost [m]); (0, inf) when there is none.

    Entering a cell costs the move's length [m] times 1 + penalty (comfort - d) / comfort for
    cells nearer than comfort_m to an obstacle (d from field), and cells nearer than lethal_m
    cost lethal_factor times more again, or cannot be entered when lethal_factor is inf (the
    goal cell always can). With decay_per_m > 0 the factor of cells from lethal_m out to
    comfort_m is costmap_2d's inflation instead: 1 + penalty exp(-decay_per_m (d - lethal_m))
    (nearer than lethal_m: 1 + penalty before the lethal factor). The heuristic is the octile
    distance (never above the cost: every cell costs at least its length).
    """
    n_rows, n_cols = field.shape
    n = n_rows * n_cols
    g = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    closed = np.zeros(n, dtype=np.bool_)
    heap_f = np.empty(8 * n + 1)
    heap_i = np.empty(8 * n + 1, dtype=np.int64)
    start = start_r * n_cols + start_c
    goal = goal_r * n_cols + goal_c
    g[start] = 0.0
    size = _heap_push(heap_f, heap_i, 0, 0.0, start)
    found = False
    while size > 0:
        i, size = _heap_pop(heap_f, heap_i, size)
        if closed[i]:
            continue
        closed[i] = True
        if i == goal:
            found = True
            break
        r, c = i // n_cols, i % n_cols
        for m in range(8):
            rr, cc = r + moves_r[m], c + moves_c[m]
            if rr < 0 or cc < 0 or rr >= n_rows or cc >= n_cols:
                continue
            j = rr * n_cols + cc
            if closed[j]:
                continue
            d = field[rr, cc]
            factor = 1.0
            if d < comfort_m:
                if decay_per_m > 0.0:
                    factor += penalty * math.exp(-decay_per_m * max(d - lethal_m, 0.0))
                else:
                    factor += penalty * (comfort_m - d) / comfort_m
            if d < lethal_m and j != goal:
                if lethal_factor == math.inf:
                    continue
                factor *= lethal_factor
            cost = g[i] + moves_len[m] * cell_m * factor
            if cost < g[j]:
                g[j] = cost
                parent[j] = i
                dr, dc = abs(goal_r - rr), abs(goal_c - cc)
                h = (max(dr, dc) + (DIAGONAL - 1.0) * min(dr, dc)) * cell_m
                size = _heap_push(heap_f, heap_i, size, cost + h, j)
    if not found:
        return 0, math.inf
    count = 0
    i = goal
    while i >= 0:
        count += 1
        i = parent[i]
    if count > path_out.shape[0]:
        return 0, math.inf
    i = goal
    k = count - 1
    while i >= 0:
        path_out[k, 0] = i // n_cols
        path_out[k, 1] = i % n_cols
        k -= 1
        i = parent[i]
    return count, g[goal]


@numba.njit(cache=True, nogil=True)
def nearest_path_point(path_xy, start: int, x_m: float, y_m: float) -> tuple[int, float]:
    """(index >= start of the path point nearest (x_m, y_m), its squared distance [m^2])."""
    best, best_d2 = start, math.inf
    for i in range(start, path_xy.shape[0]):
        d2 = (path_xy[i, 0] - x_m) ** 2 + (path_xy[i, 1] - y_m) ** 2
        if d2 < best_d2:
            best, best_d2 = i, d2
    return best, best_d2
