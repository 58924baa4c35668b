"""VFH* (nav/methods/vfh_star.py): the look-ahead turns away from a dead end the grid shows
beyond the active window, where VFH+ alone drives straight in."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.methods.base import MethodContext
from nav.methods.vfh_plus import VfhPlus
from nav.methods.vfh_star import VfhStar, VfhStarParams
from nav.params import NavParams
from nav.types import MotionCommand, Pose2D, frozen_from_fields
from nav.vfh import PolarHistogram

# 0.2 m cells, a 17 x 17 active window (disc radius 8 cells = 1.6 m). Row 0 is the top (north)
# of the drawing; 'R' is the robot (facing north, the goal far north), '#' a certain cell (15).
# A wall 1.0 m ahead has two gaps: gap A straight ahead opens into a box closed 2.6 m ahead
# (beyond the window), gap B up-left leads on.
DEAD_END = """
.......................
.......................
.......................
.........######........
.........#....#........
.........#....#........
.........#....#........
.........#....#........
.........#....#........
.........#....#........
.........#....#........
###....###....#########
.......................
.......................
.......................
.......................
...........R...........
.......................
"""
CELL_M = 0.2


def parse(drawing: str) -> tuple[np.ndarray, tuple[float, float]]:
    """The drawing as a grid [row = y (south first), col = x] and the robot cell's centre."""
    lines = [line for line in drawing.strip("\n").splitlines()]
    rows = len(lines)
    grid = np.zeros((rows, len(lines[0])), dtype=np.int16)
    robot = (0.0, 0.0)
    for i, line in enumerate(lines):
        r = rows - 1 - i
        for c, ch in enumerate(line):
            if ch == "#":
                grid[r, c] = 15
            elif ch == "R":
                robot = ((c + 0.5) * CELL_M, (r + 0.5) * CELL_M)
    return grid, robot


def params() -> NavParams:
    return NavParams().replace_in("vfh", cell_m=CELL_M, window_cells=17, grid_cells=34)


def context(grid: np.ndarray, pose: Pose2D, goal: tuple[float, float], nav: NavParams,
            v_m_s: float = 0.0) -> MethodContext:
    polar = PolarHistogram(nav.vfh)
    h = nav.vfh.window_cells // 2
    padded = np.pad(grid, h)
    col = math.floor(pose.x_m / CELL_M) + h
    row = math.floor(pose.y_m / CELL_M) + h
    window = padded[row - h:row + h + 1, col - h:col + h + 1].astype(np.uint8)
    pod = polar.pod(window)
    spod = polar.smooth(pod)
    return frozen_from_fields(MethodContext, pose=pose, goal_xy=goal, window=window, pod=pod,
                              spod=spod, binary=polar.binary(spod), human_bits=np.zeros(2),
                              polar=polar, dt_s=0.1, time_s=0.0, grid=grid,
                              grid_origin_cell=(0, 0),
                              previous_command=MotionCommand(v_m_s, v_m_s, v_m_s, 0.0))


def test_vfh_star_turns_away_from_a_dead_end_it_can_foresee():
    grid, (x, y) = parse(DEAD_END)
    nav = params()
    pose = Pose2D(x, y, math.pi / 2)
    goal = (x, y + 8.0)  # due north, far beyond the pocket
    # driving at 0.6 m/s: the minimum turning radius 0.6 / 2.5 = 0.24 m masks a U-turn inside
    # the 0.8 m wide box (its walls lie within 0.24 + 0.25 m of either turning centre)
    ctx = context(grid, pose, goal, nav, v_m_s=0.6)
    plus = VfhPlus(nav, None).decide(ctx)
    # VFH+ sees only the window: the box's far wall is 2.6 m away, so it takes gap A, the one
    # toward the goal (centre 0.1 m right of the robot, 1.0 m ahead: about north)
    assert math.radians(80.0) < plus.method_view.chosen_rad < math.radians(100.0)
    star_params = VfhStarParams(step_m=0.4, goal_depth=7)
    view = VfhStar(nav, None, star_params).decide(ctx).method_view
    # the look-ahead (7 steps of 0.4 m) finds the box closed: the chosen branch reaches full
    # depth through gap B (x 0.6..1.4 m, the wall at y 1.2..1.4 m), not in the box (x 1.9..2.9)
    end = view.nodes_xy[view.branch[-1]]
    assert view.depths[view.branch[-1]] == 7
    assert end[1] > 1.4 and end[0] < 1.4
    in_box = [(nx, ny) for (nx, ny), d in zip(view.nodes_xy, view.depths, strict=True)
              if d == 7 and 1.9 < nx < 2.9 and ny > 1.4]
    assert not in_box
    # the same world with the box open at the top: the branch runs straight through it
    grid[-4, 10:14] = 0
    view = VfhStar(nav, None, star_params).decide(context(grid, pose, goal, nav, 0.6)).method_view
    end = view.nodes_xy[view.branch[-1]]
    assert 1.9 < end[0] < 2.9 and end[1] > 2.6
    assert view.root.chosen_rad == pytest.approx(plus.method_view.chosen_rad)
    assert view.branch[0] == 0 and view.parents[0] == -1
    # every node of the branch is a child of the one before
    for parent, child in zip(view.branch[:-1], view.branch[1:], strict=True):
        assert view.parents[child] == parent


def test_vfh_star_goes_straight_where_nothing_blocks():
    grid = np.zeros((34, 34), dtype=np.int16)
    nav = params()
    pose = Pose2D(3.3, 3.3, 0.0)
    ctx = context(grid, pose, (10.0, 3.3), nav)
    view = VfhStar(nav, None).decide(ctx).method_view
    assert view.root.chosen_rad == pytest.approx(0.0, abs=1e-12)
    # one candidate (the target direction): nothing to choose, so no look-ahead; the tree is
    # the robot and the node one step east
    assert view.root.candidates_rad.tolist() == [0.0]
    assert view.nodes_xy.tolist() == [[3.3, 3.3], [pytest.approx(3.7), 3.3]]
    assert view.branch.tolist() == [0, 1] and view.depths.tolist() == [0, 1]


def test_vfh_star_looks_ahead_goal_depth_steps_where_it_has_a_choice():
    grid = np.zeros((34, 34), dtype=np.int16)
    grid[20, 17] = 15  # one cell 0.3 m ahead and to the left: two openings, two candidates
    nav = params()
    pose = Pose2D(3.3, 3.3, math.pi / 2)
    view = VfhStar(nav, None).decide(context(grid, pose, (3.3, 10.0), nav)).method_view
    assert len(view.root.candidates_rad) >= 2
    assert view.depths[view.branch[-1]] == VfhStarParams().goal_depth
    assert len(view.branch) == 1 + VfhStarParams().goal_depth


# -- the search kernel against a plain loop ----------------------------------------------------


def search_reference(grid, x0, y0, heading0, goal, previous_rad, t, settings, previous_binary):
    """VFH* as a plain Python A* (the kernel's docstring), each node's VFH+ by vfh_plus_at
    (checked against the stage kernels in test_vfh_plus.py). Returns (nodes as (x, y, parent,
    depth, f) tuples, n_root, chosen, branch)."""
    from nav.methods.vfh_plus_kernels import direction_cost, sector_distance, vfh_plus_at

    (alpha, tau_low, tau_high, tau_proj, turn_r, enlarged_r, min_cert, s_max, mu1, mu2, mu3,
     lam, step, goal_depth, max_nodes) = settings.tolist()
    min_cert, s_max, goal_depth, max_nodes = int(min_cert), int(s_max), int(goal_depth),         int(max_nodes)
    n = 72

    def vfh_plus(x, y, heading, target, lo, hi, prev):
        out = [np.empty(n), np.empty(n, dtype=np.int8), np.empty(n, dtype=np.int8),
               np.empty(64)]
        count, _, _ = vfh_plus_at(grid, 0, 0, 1.0 / CELL_M, x, y, heading, target, t.table,
                                  t.k_lo, t.k_count, t.spans, alpha, lo, hi, prev, turn_r,
                                  enlarged_r, min_cert, s_max, *out)
        return out[3][:count].tolist(), out[1]

    def power(base, exp):
        # numba's float ** int: binary exponentiation (the last bit can differ from pow())
        r = 1.0
        while exp:
            if exp & 1:
                r *= base
            exp >>= 1
            base *= base
        return r

    def near_goal(x, y):
        return (goal[0] - x) ** 2 + (goal[1] - y) ** 2 <= step * step

    def h(x, y, c, depth):
        if near_goal(x, y) or depth >= goal_depth:
            return 0.0
        kt = math.atan2(goal[1] - y, goal[0] - x)
        return power(lam, depth) * (mu2 + mu3) * sector_distance(kt, c, alpha)

    target0 = math.atan2(goal[1] - y0, goal[0] - x0)
    roots, _ = vfh_plus(x0, y0, heading0, target0, tau_low, tau_high, previous_binary)
    # node: [x, y, direction, parent, depth, g, f, primary, open]
    nodes = [[x0, y0, heading0, -1, 0, 0.0, 0.0, -1, False]]
    for i, c in enumerate(roots[:max_nodes - 1]):
        x, y = x0 + step * math.cos(c), y0 + step * math.sin(c)
        g = direction_cost(c, target0, heading0, previous_rad, mu1, mu2, mu3, alpha)
        nodes.append([x, y, c, 0, 1, g, g + h(x, y, c, 1), i, True])
    if len(nodes) == 2:
        nodes[1][8] = False  # one candidate: no look-ahead
    scratch = np.zeros(n, dtype=np.int8)  # the projections' own previous binary
    end = None
    while True:
        open_nodes = [j for j in range(1, len(nodes)) if nodes[j][8]]
        if not open_nodes:
            break
        best = min(open_nodes, key=lambda j: (nodes[j][6], j))
        nodes[best][8] = False
        bx, by, arrival, _, depth, g, _, primary, _ = nodes[best]
        if depth >= goal_depth or near_goal(bx, by):
            end = best
            break
        if len(nodes) >= max_nodes:
            continue
        kt = math.atan2(goal[1] - by, goal[0] - bx)
        children, scratch = vfh_plus(bx, by, arrival, kt, tau_proj, tau_proj, scratch)
        for c in children:
            if len(nodes) >= max_nodes:
                break
            x, y = bx + step * math.cos(c), by + step * math.sin(c)
            g_c = g + power(lam, depth) * direction_cost(c, kt, arrival, arrival, mu1, mu2, mu3,
                                                    alpha)
            nodes.append([x, y, c, best, depth + 1, g_c, g_c + h(x, y, c, depth + 1),
                          primary, True])
    if end is None and len(nodes) > 1:
        deepest = max(range(1, len(nodes)), key=lambda j: (nodes[j][4], -nodes[j][6], -j))
        chosen = nodes[deepest][7]
        on_branch = [j for j in range(1, len(nodes)) if nodes[j][7] == chosen]
        end = max(on_branch, key=lambda j: (nodes[j][4], -j))
    chosen = -1 if end is None else nodes[end][7]
    branch = []
    while end is not None and end >= 0:
        branch.append(end)
        end = nodes[end][3]
    return ([(x, y, p, d, f) for x, y, _, p, d, _, f, _, _ in nodes],
            min(len(roots), max_nodes - 1), chosen, branch[::-1])


@pytest.mark.parametrize("max_nodes", [120, 9])
def test_the_search_kernel_matches_the_plain_loop(max_nodes):
    from nav.methods.vfh_plus_kernels import vfh_star_search

    nav = params()
    rng = np.random.default_rng(max_nodes)
    dead_end, (rx, ry) = parse(DEAD_END)
    cases = [(dead_end, rx, ry, math.pi / 2, (rx, ry + 8.0), 0.24)]
    for _ in range(25):
        size = int(rng.integers(20, 40))
        grid = np.where(rng.random((size, size)) < rng.uniform(0.02, 0.15),
                        rng.integers(1, 16, (size, size)), 0).astype(np.int16)
        x, y = rng.uniform(0.5, size * CELL_M - 0.5, 2)
        cases.append((grid, x, y, rng.uniform(-math.pi, math.pi),
                      tuple(rng.uniform(0.0, size * CELL_M, 2)), rng.uniform(0.0, 0.4)))
    for grid, x, y, heading, goal, turn_r in cases:
        star = VfhStar(nav, None, VfhStarParams(max_nodes=max_nodes))
        t, settings = star.tables, star._settings.copy()
        settings[4] = turn_r
        previous_binary = (rng.random(72) < 0.3).astype(np.int8)
        previous_rad = heading + 0.1
        want_nodes, want_root, want_chosen, want_branch = search_reference(
            grid, x, y, heading, goal, previous_rad, t, settings, previous_binary)
        m = max_nodes
        node_xy, node_dir, node_f = np.empty((m, 2)), np.empty(m), np.empty(m)
        parent, depth, primary_of = (np.empty(m, dtype=np.int64) for _ in range(3))
        branch = np.empty(6, dtype=np.int64)
        root = [np.empty(72), np.empty(72, dtype=np.int8), np.empty(72, dtype=np.int8),
                np.empty(64)]
        count, n_root, _, chosen, length = vfh_star_search(
            grid, 0, 0, 1.0 / CELL_M, x, y, heading, goal[0], goal[1], previous_rad, t.table,
            t.k_lo, t.k_count, t.spans, settings, previous_binary, *root, node_xy, node_dir,
            parent, depth, np.empty(m), node_f, primary_of, branch)
        got_nodes = [(node_xy[j, 0], node_xy[j, 1], parent[j], depth[j], node_f[j])
                     for j in range(count)]
        assert got_nodes == want_nodes  # bit for bit
        assert (n_root, chosen, branch[:length].tolist()) == (want_root, want_chosen,
                                                              want_branch)
def test_vfh_star_params_are_validated():
    with pytest.raises(ValueError, match="goal_depth"):
        VfhStarParams(goal_depth=0).validate()
    with pytest.raises(ValueError, match="discount"):
        VfhStarParams(discount=1.5).validate()
    with pytest.raises(ValueError, match="method_params: vfh\\* takes VfhStarParams"):
        VfhStar(params(), None, object())
