"""paper*'s path following (nav/methods/paper_star.py, path_follow_kernels.py): the kernels
against hand-computed cases and plain loops, the carrot on a given path, and the replan
trigger when a path becomes blocked."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from nav.methods.paper_star import PaperStar, PaperStarParams
from nav.methods.path_follow_kernels import (
    body_free_path,
    carrot_point,
    first_blocked_point,
    follow_heading,
    follow_step,
    free_heading,
)
from nav.types import Pose2D
from sim.engine import Simulation
from sim.scenario import Scenario

CELL = 0.1


def one_cell_grid(shape, row, col, certainty=15):
    grid = np.zeros(shape, dtype=np.uint8)
    grid[row, col] = certainty
    return grid


# ---- first_blocked_point --------------------------------------------------------------------

def test_first_blocked_point_by_hand():
    # one certain cell at column 7, row 0 of a grid whose cell (0, 0) is world cell (10, 20):
    # its centre is ((10 + 7 + 0.5) 0.1, (20 + 0.5) 0.1) = (1.75, 2.05)
    grid = one_cell_grid((5, 12), 0, 7)
    path = np.array([[1.05, 2.05], [1.55, 2.05], [2.05, 2.05]])  # 0.7, 0.2, 0.3 m from it
    assert first_blocked_point(grid, 10, 20, CELL, path, 0, 3, 0.25, 3) == 1
    assert first_blocked_point(grid, 10, 20, CELL, path, 0, 3, 0.15, 3) == -1
    assert first_blocked_point(grid, 10, 20, CELL, path, 2, 3, 0.31, 3) == 2  # from start
    assert first_blocked_point(grid, 10, 20, CELL, path, 0, 1, 0.25, 3) == -1  # up to stop
    assert first_blocked_point(one_cell_grid((5, 12), 0, 7, 2), 10, 20, CELL, path, 0, 3,
                               0.25, 3) == -1  # below min_certainty


def test_first_blocked_point_equals_a_plain_loop():
    rng = np.random.default_rng(3)
    for _ in range(20):
        grid = np.where(rng.random((30, 40)) < 0.03, 15, 0).astype(np.uint8)
        ox, oy = -17, 5
        path = np.column_stack([rng.uniform(-1.9, 2.4, 25), rng.uniform(0.4, 3.6, 25)])
        clearance = rng.uniform(0.05, 0.5)
        want = -1
        for k in range(len(path)):
            hit = any(math.hypot((ox + c + 0.5) * CELL - path[k, 0],
                                 (oy + r + 0.5) * CELL - path[k, 1]) <= clearance
                      for r, c in zip(*np.nonzero(grid >= 3), strict=True))
            if hit:
                want = k
                break
        assert first_blocked_point(grid, ox, oy, CELL, path, 0, len(path), clearance, 3) == want


# ---- body_free_path and free_heading ----------------------------------------------------------

def test_body_free_path_by_hand():
    # robot at (0.05, 0.05) facing +x; a cell centred at (1.05, 0.15): forward 1.0, lateral
    # 0.1: a body of radius 0.3 touches it after 1.0 - sqrt(0.09 - 0.01) m
    grid = one_cell_grid((20, 20), 1, 10)
    free = body_free_path(grid, 0, 0, CELL, 0.05, 0.05, 0.0, 0.3, 1.5, 3)
    assert free == pytest.approx(1.0 - math.sqrt(0.08))
    assert body_free_path(grid, 0, 0, CELL, 0.05, 0.05, 0.0, 0.09, 1.5, 3) == math.inf
    assert body_free_path(grid, 0, 0, CELL, 0.05, 0.05, math.pi, 0.3, 1.5, 3) == math.inf
    assert body_free_path(grid, 0, 0, CELL, 0.05, 0.05, 0.0, 0.3, 0.5, 3) == math.inf  # reach


def test_body_free_path_equals_a_plain_loop_from_off_centre_positions():
    rng = np.random.default_rng(5)
    for _ in range(20):
        grid = np.where(rng.random((30, 30)) < 0.05, 15, 0).astype(np.uint8)
        x, y, h = rng.uniform(1.0, 2.0), rng.uniform(1.0, 2.0), rng.uniform(-math.pi, math.pi)
        best = math.inf
        for r, c in zip(*np.nonzero(grid >= 3), strict=True):
            dx, dy = (c + 0.5) * CELL - x, (r + 0.5) * CELL - y
            if abs(c - math.floor(x / CELL)) > 10 or abs(r - math.floor(y / CELL)) > 10:
                continue  # beyond reach (10 cells)
            fwd = math.cos(h) * dx + math.sin(h) * dy
            lat = -math.sin(h) * dx + math.cos(h) * dy
            if abs(lat) < 0.33 and fwd > 0:
                best = min(best, fwd - math.sqrt(0.33 ** 2 - lat ** 2))
        want = max(best, 0.0)
        assert body_free_path(grid, 0, 0, CELL, x, y, h, 0.33, 1.0, 3) == pytest.approx(want)


def test_free_heading_turns_to_the_first_heading_with_room():
    # a cell straight ahead at 0.5 m: body radius 0.3 touches it after 0.5 cos t - sqrt(0.09 -
    # 0.25 sin^2 t) along heading t: 0.2 at 0 deg, 0.267 at 30, 0.322 at 35 (and +35 is tried
    # before -35)
    grid = one_cell_grid((20, 20), 0, 5)
    step = math.radians(5.0)
    assert free_heading(grid, 0, 0, CELL, 0.05, 0.05, 0.0, step, math.pi / 2, 0.3, 1.0, 0.2,
                        3) == pytest.approx(0.0)
    assert free_heading(grid, 0, 0, CELL, 0.05, 0.05, 0.0, step, math.pi / 2, 0.3, 1.0, 0.3,
                        3) == pytest.approx(math.radians(35.0))
    assert math.isnan(free_heading(grid, 0, 0, CELL, 0.05, 0.05, 0.0, step, math.radians(30.0),
                                   0.3, 1.0, 0.3, 3))  # none within 30 deg


def test_follow_step_is_its_parts_in_one_call():
    rng = np.random.default_rng(8)
    for _ in range(20):
        grid = np.where(rng.random((40, 40)) < 0.04, 15, 0).astype(np.uint8)
        path = np.cumsum(rng.uniform(0.0, 0.1, (30, 2)), axis=0) + 1.0
        x, y, h = path[0, 0] + 0.03, path[0, 1] - 0.02, rng.uniform(-3.0, 3.0)
        args = (math.radians(5.0), math.pi / 2, 0.33, 1.0, 0.2, 3)
        blocked, toward, theta, free = follow_step(grid, 0, 0, CELL, path, 2, 15, 0.25, 3, x,
                                                   y, h, 0.6, *args)
        assert blocked == (first_blocked_point(grid, 0, 0, CELL, path, 2, 17, 0.25, 3) >= 0)
        if blocked:
            assert math.isnan(toward) and math.isnan(theta) and math.isnan(free)
            continue
        cx, cy = carrot_point(path, 2, 0.6)
        assert toward == math.atan2(cy - y, cx - x)
        want = follow_heading(grid, 0, 0, CELL, x, y, h, toward, *args)
        assert (theta, free) == pytest.approx(want, nan_ok=True)
        assert free == pytest.approx(body_free_path(grid, 0, 0, CELL, x, y, h, 0.33, 1.0, 3))
        want_theta = free_heading(grid, 0, 0, CELL, x, y, toward, *args)
        assert theta == pytest.approx(want_theta, nan_ok=True)


# ---- the carrot ---------------------------------------------------------------------------------

def test_carrot_point_on_a_given_path():
    path = np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.0], [0.2, 0.1], [0.3, 0.2]])
    assert carrot_point(path, 0, 0.25) == pytest.approx((0.2, 0.05))
    assert carrot_point(path, 1, 0.05) == pytest.approx((0.15, 0.0))
    # the diagonal step is sqrt(2) 0.1 long: 0.2 + 0.1 + 0.5 sqrt(0.02) reaches its middle
    assert carrot_point(path, 0, 0.3 + 0.5 * math.sqrt(0.02)) == pytest.approx((0.25, 0.15))
    assert carrot_point(path, 0, 5.0) == (0.3, 0.2)  # beyond the end: the end
    assert carrot_point(path[:1], 0, 1.0) == (0.0, 0.0)


# ---- the replan trigger -------------------------------------------------------------------------

def first_context():
    """A real MethodContext and the paper* that received it (one step in an empty room)."""
    scenario = Scenario(name="room", bounds_m=(0.0, 0.0, 8.0, 8.0), start=Pose2D(1.0, 4.0, 0.0),
                        goal=(7.0, 4.0), goal_tolerance_m=0.3, time_limit_s=10.0).validate()
    sim = Simulation(scenario, method="paper*", seed=0)
    method = sim.navigator._method
    seen = []
    decide = method.decide
    method.decide = lambda ctx: seen.append(ctx) or decide(ctx)
    sim.step()
    return method, seen[0]


def test_a_blocked_path_is_planned_again_at_once():
    method, ctx = first_context()
    assert isinstance(method, PaperStar)
    path = method.planner.path_xy.copy()
    assert len(path) > 10 and np.abs(path[:, 1] - 4.05).max() < 0.11  # straight to the goal
    assert not method.path_blocked(ctx)
    # a post appears on the path 0.8 m ahead: a 3 x 3 block of certain cells round (1.85, 4.05)
    grid = ctx.grid.copy()
    ox, oy = ctx.grid_origin_cell
    c, r = math.floor(1.85 / CELL) - ox, math.floor(4.05 / CELL) - oy
    grid[r - 1:r + 2, c - 1:c + 2] = 15
    blocked = replace(ctx, grid=grid, time_s=ctx.time_s + 0.1)
    assert method.path_blocked(blocked)
    method.decide(blocked)
    new_path = method.planner.path_xy
    assert not np.array_equal(new_path, path)  # planned again, not at the next period
    # the new path keeps the planner's lethal_m from the block's cells
    centres = np.array([[(ox + cc + 0.5) * CELL, (oy + rr + 0.5) * CELL]
                        for rr in range(r - 1, r + 2) for cc in range(c - 1, c + 2)])
    gaps = np.linalg.norm(new_path[:, None, :] - centres[None], axis=2).min(axis=1)
    assert gaps.min() >= method.method_params.plan.lethal_m - 1e-9
    assert not method.path_blocked(blocked)


def test_follow_params_are_validated():
    with pytest.raises(ValueError, match="follow_side_margin_m"):
        PaperStarParams(follow_side_margin_m=-0.1).validate()
    with pytest.raises(ValueError, match="follow_lookahead_m"):
        PaperStarParams(follow_lookahead_m=0.0).validate()
    with pytest.raises(ValueError, match="follow_path"):
        PaperStarParams(follow_path=1).validate()
    with pytest.raises(ValueError, match="blocked_replan_s"):
        PaperStarParams(blocked_replan_s=math.nan).validate()


def test_in_the_open_the_robot_steers_at_the_carrot_and_the_network_is_not_asked():
    from dataclasses import fields

    from nav.methods.base import SteeringDecision

    method, ctx = first_context()
    decision = method.decide(replace(ctx, time_s=ctx.time_s + 0.1))
    assert set(vars(decision)) == {f.name for f in fields(SteeringDecision)}
    assert decision.nn_choice == -1 and decision.speed_m_s > 0.0
    cx, cy = method.carrot()
    bearing = math.atan2(cy - ctx.pose.y_m, cx - ctx.pose.x_m)
    assert decision.theta_steer_rad == pytest.approx(bearing)  # nothing near: no turn off it
    assert decision.correction_rad == pytest.approx(0.0)
    assert decision.method_view.path_xy.shape[1] == 2
