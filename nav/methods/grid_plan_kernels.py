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
# grid_astar with lethal cells forbidden checks goal_reachable after n / this many closed cells
# (on paper*'s plans of default.json and a crowd: asked sooner, it costs short searches with a
# path a walk; later, it costs the searches without one more of their futile closing)
REACHABLE_CHECK_DIVISOR = 32


@numba.njit(cache=True, nogil=True)
def _heap_push(heap, size: int, f: float, i: int) -> int:
    """Push (f, i) on the binary min-heap heap (2 * capacity,) of interleaved (f, i) pairs
    holding `size` entries; returns the new size. The new entry rises past every parent of
    larger f (a parent of equal f stays above it)."""
    k = size
    while k > 0:
        parent = (k - 1) // 2
        parent_f = heap[2 * parent]
        if parent_f <= f:
            break
        heap[2 * k] = parent_f
        heap[2 * k + 1] = heap[2 * parent + 1]
        k = parent
    heap[2 * k] = f
    heap[2 * k + 1] = i  # a cell number: exact as a float64 (< 2^53)
    return size + 1


@numba.njit(cache=True, nogil=True)
def _heap_pop(heap, size: int) -> tuple[int, int]:
    """(the cell number of the heap's top entry, the new size): the last entry takes the top's
    place and sinks below every child of smaller f (the right child when it is smaller than
    the left)."""
    top = int(heap[1])
    size -= 1
    f = heap[2 * size]
    i = heap[2 * size + 1]
    k = 0
    while True:
        left = 2 * k + 1
        if left >= size:
            break
        child = left
        if left + 1 < size and heap[2 * left + 2] < heap[2 * left]:
            child = left + 1
        child_f = heap[2 * child]
        if f <= child_f:
            break
        heap[2 * k] = child_f
        heap[2 * k + 1] = heap[2 * child + 1]
        k = child
    heap[2 * k] = f
    heap[2 * k + 1] = i
    return top, size


@numba.njit(cache=True, nogil=True)
def goal_reachable(field, start: int, goal: int, lethal_m: float, stack, seen) -> bool:
    """Whether the goal cell can be reached from the start cell by 8-connected moves through
    cells of field >= lethal_m (the goal cell itself always counts): the cells `grid_astar`
    may enter with lethal_factor inf, so it finds a path exactly when this is True. stack (n,)
    int64 and seen (n,) bool are scratch (n = field.size), overwritten. A depth-first walk
    that tries the moves most toward the goal first: a free way there is found after about
    its own length, while no way at all costs one visit of each reachable cell (far cheaper
    than A*'s heap, which visits them all too before it gives up)."""
    n_rows, n_cols = field.shape
    if start == goal:
        return True
    seen[:] = False
    seen[start] = True
    stack[0] = start
    top = 1
    # the 8 moves by ascending component toward the goal (insertion sort): the last one
    # pushed, popped first, is the one most toward it
    goal_dr, goal_dc = goal // n_cols - start // n_cols, goal % n_cols - start % n_cols
    order_r = np.empty(8, dtype=np.int64)
    order_c = np.empty(8, dtype=np.int64)
    score = np.empty(8)
    count = 0
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr == 0 and dc == 0:
                continue
            toward = float(dr * goal_dr + dc * goal_dc) / math.sqrt(float(dr * dr + dc * dc))
            k = count
            while k > 0 and score[k - 1] > toward:
                score[k], order_r[k], order_c[k] = score[k - 1], order_r[k - 1], order_c[k - 1]
                k -= 1
            score[k], order_r[k], order_c[k] = toward, dr, dc
            count += 1
    while top > 0:
        top -= 1
        i = stack[top]
        r, c = i // n_cols, i % n_cols
        for m in range(8):
            rr, cc = r + order_r[m], c + order_c[m]
            if rr < 0 or cc < 0 or rr >= n_rows or cc >= n_cols:
                continue
            j = rr * n_cols + cc
            if seen[j]:
                continue
            if j == goal:
                return True
            if field[rr, cc] < lethal_m:
                continue
            seen[j] = True  # each cell pushed once: the stack never holds more than n
            stack[top] = j
            top += 1
    return False


@numba.njit(cache=True, nogil=True)
def _cell_factor(d: float, is_goal: bool, lethal_m: float, lethal_factor: float,
                 comfort_m: float, penalty: float, decay_per_m: float) -> float:
    """grid_astar's cost factor of a cell at distance d [m] from the nearest obstacle (see
    there); -1 for a cell it may not enter."""
    factor = 1.0
    if d < comfort_m:
        if decay_per_m > 0.0:
            factor += penalty * math.exp(-decay_per_m * max(d - lethal_m, 0.0))
        else:
            factor += penalty * (comfort_m - d) / comfort_m
    if d < lethal_m and not is_goal:
        if lethal_factor == math.inf:
            return -1.0
        factor *= lethal_factor
    return factor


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

    With lethal_factor inf, a search that has closed n / REACHABLE_CHECK_DIVISOR cells asks
    `goal_reachable` whether there is a path at all (an A* without one closes every reachable
    cell through its heap before it gives up), and goes on, unchanged, if there is; a short
    search never asks. Each cell's factor (`_cell_factor`: the expressions the search used
    per move) is computed once; the heap holds (f, cell) pairs side by side
    (`_heap_push`, `_heap_pop`). The same pushes, pops and ties as before, so the same path
    and cost to the bit (tests/nav/test_paper_star.py keeps the former kernel as a plain loop).
    """
    n_rows, n_cols = field.shape
    n = n_rows * n_cols
    start = start_r * n_cols + start_c
    goal = goal_r * n_cols + goal_c
    g = np.full(n, np.inf)
    # parent[j] is written when g[j] is, so the path from the goal back to the start reads
    # only this search's entries: no reset but the start's
    parent = np.empty(n, dtype=np.int64)
    parent[start] = -1
    closed = np.zeros(n, dtype=np.bool_)
    # with lethal cells forbidden, a search still going after this many cells asks
    # goal_reachable whether it can end at all (one without a path closes every reachable
    # cell through its heap); the search goes on unchanged if it can
    check_at = max(n // REACHABLE_CHECK_DIVISOR, 1) if lethal_factor == math.inf else -1
    expanded = 0
    # factors[j]: cell j's cost factor, by the expressions the search used for every move.
    # Lethal cells allowed (at a price), a search goes far (a path that must cross what the
    # first search could not): all of them first, in one pass. Else at the first move into
    # a cell (g[j] still inf; the moves after it find it there): a short search reads few.
    field_flat = field.ravel()
    factors = np.empty(n)
    tabled = lethal_factor != math.inf
    if tabled:
        for j in range(n):
            factors[j] = _cell_factor(field_flat[j], j == goal, lethal_m, lethal_factor,
                                      comfort_m, penalty, decay_per_m)
    step_m = np.empty(8)  # moves_len[m] * cell_m: the first product of each move's cost
    for m in range(8):
        step_m[m] = moves_len[m] * cell_m
    heap = np.empty(2 * (8 * n + 1))
    g[start] = 0.0
    size = _heap_push(heap, 0, 0.0, start)
    found = False
    while size > 0:
        i, size = _heap_pop(heap, size)
        if closed[i]:
            continue
        closed[i] = True
        if i == goal:
            found = True
            break
        expanded += 1
        if expanded == check_at and not goal_reachable(
                field, start, goal, lethal_m, np.empty(n, dtype=np.int64),
                np.empty(n, dtype=np.bool_)):
            return 0, math.inf
        r, c = i // n_cols, i % n_cols
        g_i = g[i]
        for m in range(8):
            rr, cc = r + moves_r[m], c + moves_c[m]
            if rr < 0 or cc < 0 or rr >= n_rows or cc >= n_cols:
                continue
            j = rr * n_cols + cc
            if closed[j]:
                continue
            g_j = g[j]
            if g_j == math.inf and not tabled:  # not reached yet (or it cannot be entered)
                factor = _cell_factor(field_flat[j], j == goal, lethal_m, lethal_factor,
                                      comfort_m, penalty, decay_per_m)
                if factor < 0.0:
                    continue
                factors[j] = factor
            else:
                factor = factors[j]
            cost = g_i + step_m[m] * factor
            if cost < g_j:
                g[j] = cost
                parent[j] = i
                dr, dc = abs(goal_r - rr), abs(goal_c - cc)
                h = (max(dr, dc) + (DIAGONAL - 1.0) * min(dr, dc)) * cell_m
                size = _heap_push(heap, size, cost + h, j)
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
