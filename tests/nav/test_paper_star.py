"""paper* (nav/methods/paper_star.py): the A* on the robot's grid against a plain Dijkstra, and
the path around a wall drawn as an array literal."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest

from nav.methods.dwa_kernels import distance_field
from nav.methods.grid_plan import GridPlanParams
from nav.methods.grid_plan_kernels import MOVES_C, MOVES_LEN, MOVES_R, goal_reachable, grid_astar
from nav.methods.paper_star import PaperStarParams

CELL = 0.1
# 'S' start, 'G' goal, '#' a certain cell; the wall has one gap, at its right end
WALL = """
..........G.........
....................
....................
####################
####################
.................#..
.................#..
....................
....................
..........S.........
"""


def parse(drawing: str):
    lines = drawing.strip("\n").splitlines()
    rows = len(lines)
    grid = np.zeros((rows, len(lines[0])), dtype=np.int16)
    marks = {}
    for i, line in enumerate(lines):
        for c, ch in enumerate(line):
            r = rows - 1 - i
            if ch == "#":
                grid[r, c] = 15
            elif ch in "SG":
                marks[ch] = (r, c)
    return grid, marks["S"], marks["G"]


def dijkstra_reference(field, start, goal, lethal, lethal_factor, comfort, penalty):
    rows, cols = field.shape
    best = {start: 0.0}
    queue = [(0.0, start)]
    done = set()
    while queue:
        g, (r, c) = heapq.heappop(queue)
        if (r, c) in done:
            continue
        done.add((r, c))
        if (r, c) == goal:
            return g
        for dr, dc in ((0, 1), (0, -1), (1, 0), (-1, 0), (1, 1), (1, -1), (-1, 1), (-1, -1)):
            rr, cc = r + dr, c + dc
            if not (0 <= rr < rows and 0 <= cc < cols):
                continue
            d = field[rr, cc]
            factor = 1.0 + (penalty * (comfort - d) / comfort if d < comfort else 0.0)
            if d < lethal and (rr, cc) != goal:
                if lethal_factor == math.inf:
                    continue
                factor *= lethal_factor
            cost = g + math.hypot(dr, dc) * CELL * factor
            if cost < best.get((rr, cc), math.inf):
                best[(rr, cc)] = cost
                heapq.heappush(queue, (cost, (rr, cc)))
    return math.inf


def plan(grid, start, goal, lethal=0.2, lethal_factor=math.inf, comfort=0.5, penalty=2.0):
    field = np.empty(grid.shape)
    distance_field(grid, 0, 0, 3, CELL, comfort, field)
    path = np.empty((grid.size, 2), dtype=np.int64)
    count, cost = grid_astar(field, *start, *goal, CELL, lethal, lethal_factor, comfort,
                             penalty, MOVES_R, MOVES_C, MOVES_LEN, path)
    return field, path[:count], cost


def test_the_path_goes_round_the_wall_through_its_gap():
    grid, start, goal = parse(WALL)
    grid[5:7, 18:] = 0  # open the wall's right end: a 2-cell gap beyond column 17
    grid[5:7, 17] = 15
    field, path, cost = plan(grid, start, goal, lethal=0.05)
    assert path[0].tolist() == list(start) and path[-1].tolist() == list(goal)
    # consecutive cells are 8-neighbours, and every cell keeps lethal_m from the wall
    assert (np.abs(np.diff(path, axis=0)) <= 1).all()
    assert all(field[r, c] >= 0.05 for r, c in path[1:-1])
    assert path[:, 1].max() >= 18  # it passes through the gap at columns 18-19
    assert cost == pytest.approx(dijkstra_reference(field, start, goal, 0.05, math.inf, 0.5,
                                                    2.0))


def test_no_path_through_a_closed_wall_unless_crossing_it_may_be_paid_for():
    grid, start, goal = parse(WALL)
    _, path, cost = plan(grid, start, goal)
    assert len(path) == 0 and cost == math.inf
    field, path, cost = plan(grid, start, goal, lethal_factor=20.0)
    assert len(path) > 0
    assert cost == pytest.approx(dijkstra_reference(field, start, goal, 0.2, 20.0, 0.5, 2.0))


def test_astar_cost_equals_dijkstra_on_random_grids():
    rng = np.random.default_rng(11)
    for _ in range(5):
        grid = np.where(rng.random((25, 31)) < 0.12, 15, 0).astype(np.int16)
        start, goal = (1, 1), (23, 29)
        grid[start], grid[goal] = 0, 0
        field, path, cost = plan(grid, start, goal, lethal=0.1)
        want = dijkstra_reference(field, start, goal, 0.1, math.inf, 0.5, 2.0)
        assert cost == pytest.approx(want) if want < math.inf else len(path) == 0


def test_params_are_validated():
    with pytest.raises(ValueError, match="lookahead_m"):
        PaperStarParams(plan=GridPlanParams(lookahead_m=0.0)).validate()
    with pytest.raises(ValueError, match="lethal_factor"):
        GridPlanParams(lethal_factor=0.5).validate()
    with pytest.raises(ValueError, match="agpm_virtual_goals"):
        PaperStarParams(agpm_virtual_goals="yes").validate()


def former_astar(field, start, goal, lethal, lethal_factor, comfort, penalty, decay=0.0):
    """The A* kernel as it was before goal_reachable, the factor table and the interleaved
    heap, as a plain loop: separate heap arrays swapped entry by entry, each move's factor
    computed where it is used. Returns (path cells, cost)."""
    n_rows, n_cols = field.shape
    n = n_rows * n_cols
    g = [math.inf] * n
    parent = [-1] * n
    closed = [False] * n
    heap_f, heap_i = [], []

    def push(f, i):
        heap_f.append(f)
        heap_i.append(i)
        k = len(heap_f) - 1
        while k > 0:
            up = (k - 1) // 2
            if heap_f[up] <= heap_f[k]:
                break
            heap_f[up], heap_f[k] = heap_f[k], heap_f[up]
            heap_i[up], heap_i[k] = heap_i[k], heap_i[up]
            k = up

    def pop():
        top = heap_i[0]
        heap_f[0], heap_i[0] = heap_f[-1], heap_i[-1]
        heap_f.pop()
        heap_i.pop()
        size, k = len(heap_f), 0
        while True:
            left = 2 * k + 1
            if left >= size:
                break
            child = left + 1 if left + 1 < size and heap_f[left + 1] < heap_f[left] else left
            if heap_f[k] <= heap_f[child]:
                break
            heap_f[child], heap_f[k] = heap_f[k], heap_f[child]
            heap_i[child], heap_i[k] = heap_i[k], heap_i[child]
            k = child
        return top

    s, t = start[0] * n_cols + start[1], goal[0] * n_cols + goal[1]
    g[s] = 0.0
    push(0.0, s)
    while heap_f:
        i = pop()
        if closed[i]:
            continue
        closed[i] = True
        if i == t:
            path = []
            while i >= 0:
                path.append((i // n_cols, i % n_cols))
                i = parent[i]
            return path[::-1], g[t]
        r, c = divmod(i, n_cols)
        for m in range(8):
            rr, cc = r + int(MOVES_R[m]), c + int(MOVES_C[m])
            if rr < 0 or cc < 0 or rr >= n_rows or cc >= n_cols:
                continue
            j = rr * n_cols + cc
            if closed[j]:
                continue
            d = float(field[rr, cc])
            factor = 1.0
            if d < comfort:
                if decay > 0.0:
                    factor += penalty * math.exp(-decay * max(d - lethal, 0.0))
                else:
                    factor += penalty * (comfort - d) / comfort
            if d < lethal and j != t:
                if lethal_factor == math.inf:
                    continue
                factor *= lethal_factor
            cost = g[i] + float(MOVES_LEN[m]) * CELL * factor
            if cost < g[j]:
                g[j] = cost
                parent[j] = i
                dr, dc = abs(goal[0] - rr), abs(goal[1] - cc)
                push(cost + (max(dr, dc) + (math.sqrt(2.0) - 1.0) * min(dr, dc)) * CELL, j)
    return [], math.inf


def test_astar_equals_the_former_kernel_to_the_bit():
    """The same path and cost, bit for bit, as the former kernel (plain loop above), with and
    without a path, lethal cells forbidden or paid for, linear or exponential inflation; the
    density of random walls makes about half the forbidden cases unreachable."""
    rng = np.random.default_rng(5)
    unreachable = 0
    for trial in range(24):
        density = (0.08, 0.2, 0.3)[trial % 3]
        grid = np.where(rng.random((23, 29)) < density, 15, 0).astype(np.int16)
        start = (int(rng.integers(23)), int(rng.integers(29)))
        goal = (int(rng.integers(23)), int(rng.integers(29)))
        field = np.empty(grid.shape)
        distance_field(grid, 0, 0, 3, CELL, 0.5, field)
        for lethal_factor, decay in ((math.inf, 0.0), (20.0, 0.0), (math.inf, 5.0),
                                     (20.0, 5.0)):
            path = np.empty((grid.size, 2), dtype=np.int64)
            count, cost = grid_astar(field, *start, *goal, CELL, 0.2, lethal_factor, 0.5, 2.0,
                                     MOVES_R, MOVES_C, MOVES_LEN, path, decay)
            want_path, want_cost = former_astar(field, start, goal, 0.2, lethal_factor, 0.5,
                                                2.0, decay)
            assert path[:count].tolist() == [list(p) for p in want_path]
            assert cost == want_cost  # exactly
            unreachable += count == 0
    assert unreachable >= 6  # the reachability test answered "no path" often enough


def test_goal_reachable_equals_a_breadth_first_search():
    """goal_reachable against a plain breadth-first search over the cells of field >=
    lethal_m (the goal always enterable), on random grids and start / goal pairs."""
    rng = np.random.default_rng(8)
    answers = set()
    for _ in range(60):
        field = rng.random((13, 17))
        rows, cols = field.shape
        start, goal = int(rng.integers(field.size)), int(rng.integers(field.size))
        seen, queue = {start}, [start]
        while queue:
            i = queue.pop(0)
            r, c = divmod(i, cols)
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    rr, cc = r + dr, c + dc
                    j = rr * cols + cc
                    if (0 <= rr < rows and 0 <= cc < cols and j not in seen
                            and (field[rr, cc] >= 0.45 or j == goal)):
                        seen.add(j)
                        queue.append(j)
        want = goal in seen
        got = goal_reachable(field, start, goal, 0.45, np.empty(field.size, dtype=np.int64),
                             np.empty(field.size, dtype=np.bool_))
        assert got == want
        answers.add(want)
    assert answers == {True, False}
