"""paper* (nav/methods/paper_star.py): the A* on the robot's grid against a plain Dijkstra, and
the path around a wall drawn as an array literal."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest

from nav.methods.dwa_kernels import distance_field
from nav.methods.grid_plan import GridPlanParams
from nav.methods.grid_plan_kernels import MOVES_C, MOVES_LEN, MOVES_R, grid_astar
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
