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
    # one candidate per node (the target direction): a chain of goal_depth nodes east
    assert len(view.nodes_xy) == 1 + VfhStarParams().goal_depth
    assert view.nodes_xy[-1][0] == pytest.approx(3.3 + 0.4 * 5)


def test_vfh_star_params_are_validated():
    with pytest.raises(ValueError, match="goal_depth"):
        VfhStarParams(goal_depth=0).validate()
    with pytest.raises(ValueError, match="discount"):
        VfhStarParams(discount=1.5).validate()
    with pytest.raises(ValueError, match="method_params: vfh\\* takes VfhStarParams"):
        VfhStar(params(), None, object())
