"""DWA's recovery (nav/methods/dwa.py, DwaRecoveryParams) and the inflated plan cost
(nav/methods/grid_plan_kernels.grid_astar with inflation_decay_per_m), by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.methods.base import MethodContext
from nav.methods.dwa import Dwa, DwaParams, DwaRecoveryParams
from nav.methods.dwa_kernels import distance_field
from nav.methods.grid_plan_kernels import MOVES_C, MOVES_LEN, MOVES_R, grid_astar
from nav.params import NavParams
from nav.types import Pose2D

CELL = 0.1
N = 161  # NavParams().vfh.grid_cells


def context(x, y, heading, t, grid, command=None):
    zeros = np.zeros(8)
    return MethodContext(pose=Pose2D(x, y, heading), goal_xy=(12.05, 8.05), window=zeros,
                         pod=zeros, spod=zeros, binary=zeros, human_bits=np.zeros(2),
                         polar=None, dt_s=0.1, time_s=t, grid=grid, grid_origin_cell=(0, 0),
                         previous_command=command)


def walled_grid():
    """A wall of certain cells across column 83 (x 8.30-8.40 m), rows 60-100."""
    grid = np.zeros((N, N), dtype=np.int16)
    grid[60:101, 83] = 15
    return grid


def dwa(min_rot_rad_s=0.2, **recovery):
    return Dwa(NavParams(), None, DwaParams(plan=None, min_rot_rad_s=min_rot_rad_s,
                                            recovery=DwaRecoveryParams(**recovery)))


def test_recovery_starts_after_no_progress_backs_up_then_rotates_toward_the_goal_side():
    # the robot (radius 0.20 m, body 0.35 m with the sonar margin) at (8.05, 8.05) facing the
    # wall 0.30 m ahead
    # (cell centre 8.35): every forward sample is nearer, so only turns on the spot are
    # admissible; it makes no progress (progress_m 0.3 in progress_window_s 8 s)
    method = dwa(patience_s=50.0, progress_m=0.3, progress_window_s=8.0, backup_speed_m_s=0.2,
                 backup_distance_m=0.2, rotate_rad=math.pi, rotate_speed_rad_s=1.0)
    grid = walled_grid()
    gain = NavParams().steering.heading_gain_per_s
    for k in range(80):  # t = 0.0 .. 7.9 s: no recovery yet
        d = method.decide(context(8.05, 8.05, 0.0, k * 0.1, grid))
        assert d.speed_m_s >= 0.0 and method.recoveries == 0
    assert not d.method_view.admissible[d.method_view.samples[:, 0] > 0.05].any()
    d = method.decide(context(8.05, 8.05, 0.0, 8.0, grid))  # 8 s without 0.3 m of progress
    assert method.recoveries == 1
    assert d.speed_m_s == pytest.approx(-0.2) and d.theta_steer_rad == pytest.approx(0.0)
    # backed up 0.2 m: the rotate stage, toward the goal's side (the goal (12.05, 8.05) is
    # dead ahead: angle 0 counts as the left side), w = +1 rad/s
    d = method.decide(context(7.85, 8.05, 0.0, 9.0, grid))
    assert d.speed_m_s == 0.0
    assert d.theta_steer_rad == pytest.approx(1.0 / gain)
    d = method.decide(context(7.85, 8.05, 2.0, 11.0, grid))  # turned 2 rad of pi
    assert d.speed_m_s == 0.0 and d.theta_steer_rad == pytest.approx(2.0 + 1.0 / gain)
    d = method.decide(context(7.85, 8.05, math.pi, 12.2, grid))  # turned pi: DWA again
    assert method._recovery is None and d.speed_m_s >= 0.0 and method.recoveries == 1


def test_recovery_starts_after_patience_standing_and_skips_a_blocked_backup():
    # facing north between walls ahead and behind (rows 83 and 77, 0.30 m from the centre):
    # nothing translates, and with min_rot_rad_s 1 rad/s the window's turns (|w| <= 0.67 from
    # rest) stand too, so the best sample stands; after patience_s 1 s of that the robot
    # cannot back up either, so it rotates at once, clockwise (the goal (12.05, 8.05) is to
    # its right)
    grid = np.zeros((N, N), dtype=np.int16)
    grid[83, 60:101] = 15
    grid[77, 60:101] = 15
    method = dwa(min_rot_rad_s=1.0, patience_s=1.0, progress_window_s=50.0,
                 rotate_speed_rad_s=0.8)
    for k in range(10):  # blocked from t = 0; t = 0.0 .. 0.9 s: waiting
        method.decide(context(8.05, 8.05, math.pi / 2, k * 0.1, grid))
        assert method.recoveries == 0
    d = method.decide(context(8.05, 8.05, math.pi / 2, 1.0, grid))
    gain = NavParams().steering.heading_gain_per_s
    assert method.recoveries == 1 and d.speed_m_s == 0.0
    assert d.theta_steer_rad == pytest.approx(math.pi / 2 - 0.8 / gain)


def test_no_recovery_when_it_is_switched_off():
    method = Dwa(NavParams(), None, DwaParams(plan=None, recovery=None))
    grid = walled_grid()
    for k in range(120):
        d = method.decide(context(8.05, 8.05, 0.0, k * 0.1, grid))
        assert d.speed_m_s >= 0.0
    assert method.recoveries == 0


def test_recovery_params_are_validated():
    with pytest.raises(ValueError, match="recovery.patience_s"):
        DwaParams(recovery=DwaRecoveryParams(patience_s=0.0)).validate()
    with pytest.raises(ValueError, match="recovery.rotate_rad"):
        DwaRecoveryParams(rotate_rad=-1.0).validate()


def test_inflated_cell_cost_is_costmap_2ds_exponential_by_hand():
    # one obstacle cell at (5, 10); a straight path along row 0 from (0, 0) to (0, 20), with
    # lethal 0.2 m, inflation radius (comfort) 0.8 m, penalty 4, decay 5 / m: each entered
    # cell costs 0.1 m x (1 + 4 exp(-5 (d - 0.2))) where d < 0.8
    grid = np.zeros((11, 21), dtype=np.int16)
    grid[5, 10] = 15
    field = np.empty(grid.shape)
    distance_field(grid, 0, 0, 3, CELL, 0.8, field)
    path = np.empty((grid.size, 2), dtype=np.int64)
    count, cost = grid_astar(field, 0, 0, 0, 20, CELL, 0.2, math.inf, 0.8, 4.0, MOVES_R,
                             MOVES_C, MOVES_LEN, path, 5.0)
    assert count == 21 and (path[:count, 0] == 0).all()  # row 0 stays 0.5 m or more away
    want = 0.0
    for c in range(1, 21):
        dc = abs(c - 10)
        d = (max(5, dc) - min(5, dc) + math.sqrt(2) * min(5, dc)) * CELL  # octile distance
        want += CELL * (1 + 4 * math.exp(-5 * (d - 0.2)) if d < 0.8 else 1.0)
    assert cost == pytest.approx(want)
    # the cell (0, 10) alone, 0.5 m from the obstacle: 1 + 4 exp(-1.5) = 1.8925
    assert 1 + 4 * math.exp(-5 * (0.5 - 0.2)) == pytest.approx(1.8925, abs=1e-4)


def test_dwa_plans_with_its_body_as_the_lethal_distance():
    params = NavParams()
    method = Dwa(params, None, DwaParams())
    body = params.robot.radius_m + 0.05 + 0.0 + 0.1  # radius + extent + margin + sonar
    assert method.body_m == pytest.approx(body)
    assert method.planner.method_params.lethal_m == pytest.approx(body)
    assert method.planner.method_params.inflation_decay_per_m == 5.0
