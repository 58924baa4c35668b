"""DWA (nav/methods/dwa.py): the dynamic window, one trajectory's score and admissibility by
hand, and the kernels against plain loops."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.methods.dwa import Dwa, DwaParams, dynamic_window, window_samples
from nav.methods.dwa_kernels import distance_field, field_bilinear, rollout_scores

CELL = 0.1


def test_dynamic_window_is_what_the_accelerations_reach_in_one_period():
    # v = 0.3 m/s, w = 0.5 rad/s, dt 0.1 s, a = 1 m/s^2, a_w = 2 a / W = 6.667 rad/s^2
    v_lo, v_hi, w_lo, w_hi = dynamic_window(0.3, 0.5, 0.1, 1.0, 2.0 / 0.3, 0.6, 2.5)
    assert (v_lo, v_hi) == pytest.approx((0.2, 0.4))
    assert (w_lo, w_hi) == pytest.approx((0.5 - 0.6667, 0.5 + 0.6667), abs=1e-4)
    # cut to 0 <= v <= v_max and |w| <= w_max
    assert dynamic_window(0.05, 2.3, 0.1, 1.0, 6.0, 0.6, 2.5) == pytest.approx(
        (0.0, 0.15, 1.7, 2.5))
    assert dynamic_window(0.58, -2.4, 0.1, 1.0, 6.0, 0.6, 2.5) == pytest.approx(
        (0.48, 0.6, -2.5, -1.8))


def test_window_samples_leave_out_what_a_wheel_cannot_drive():
    # |v| + |w| W/2 <= 0.6 with W/2 = 0.15: (0.6, 1.0) needs 0.75 -> left out, (0.45, 1.0) kept
    samples = window_samples((0.45, 0.6, -1.0, 1.0), 2, 3, 0.6, 0.15)
    assert samples.tolist() == [[0.45, -1.0], [0.45, 0.0], [0.45, 1.0], [0.6, 0.0]]


def one_obstacle_field(size: int = 41) -> tuple[np.ndarray, np.ndarray]:
    """A grid with one certain cell 10 cells east of cell (20, 20), and its distance field."""
    grid = np.zeros((size, size), dtype=np.int16)
    grid[20, 30] = 15
    field = np.empty((size, size))
    distance_field(grid, 0, 0, 3, CELL, 0.8, field)
    return grid, field


def settings(brake_m_s2: float = 1.0, w_path: float = 0.0) -> np.ndarray:
    # 20 steps of 0.1 s, body 0.25 + 0.05 + 0.02, cap 0.5 m, v_max 0.6, brakes, weights 0.8 1
    # 0.5 0.2, standing below 0.05 m/s and 0.2 rad/s, path weight, path cap 0.5 m
    return np.array([20, 0.1, 0.32, 0.5, 0.6, brake_m_s2, 6.0, 0.8, 1.0, 0.5, 0.2, 0.05, 0.2,
                     w_path, 0.5])


def score(samples, brake_m_s2=1.0, goal=(5.05, 2.05), path=(), w_path=0.0):
    _, field = one_obstacle_field()
    n = len(samples)
    traj = np.empty((n, 21, 2))
    terms = np.empty((n, 5))
    scores = np.empty(n)
    admissible = np.empty(n, dtype=np.bool_)
    # the robot at the centre of cell (20, 20) = (2.05, 2.05), heading east
    best = rollout_scores(field, 0.0, 0.0, 1.0 / CELL, np.array([2.05, 2.05, 0.0]),
                          np.array(goal), np.array(path, dtype=float).reshape(-1, 2),
                          np.array(samples, dtype=float), settings(brake_m_s2, w_path), traj,
                          terms, scores, admissible)
    return best, traj, terms, scores, admissible


def test_a_trajectory_clear_of_obstacles_scores_by_hand():
    # v = 0.2 m/s straight east for 2 s: end (2.45, 2.05), heading 0, goal due east
    best, traj, terms, scores, admissible = score([[0.2, 0.0]])
    assert traj[0, -1] == pytest.approx([2.45, 2.05])
    # nearest obstacle cell (3.05, 2.05) from the end point, a cell centre (2.45): 0.6 m; body
    # 0.32
    heading, progress, clearance, velocity, path = terms[0]
    assert heading == pytest.approx(1.0)
    assert progress == pytest.approx(0.4 / (0.6 * 2.0))  # 3.0 -> 2.6 m to the goal
    assert clearance == pytest.approx((0.6 - 0.32) / 0.5)
    assert velocity == pytest.approx(0.2 / 0.6)
    assert path == 0.0  # no path
    assert scores[0] == pytest.approx(0.8 * 1.0 + 1.0 / 3.0 + 0.5 * 0.56 + 0.2 / 3.0)
    assert admissible[0] and best == 0


def test_the_path_term_is_the_end_points_distance_to_the_nearest_path_point():
    # end (2.45, 2.05); path points (2.45, 2.35) (0.3 m away) and (1.0, 1.0): 1 - 0.3 / 0.5
    best, _, terms, scores, _ = score([[0.2, 0.0]], path=[(1.0, 1.0), (2.45, 2.35)],
                                      w_path=0.6)
    assert terms[0, 4] == pytest.approx(1.0 - 0.3 / 0.5)
    assert scores[0] == pytest.approx(0.8 + 1.0 / 3.0 + 0.5 * 0.56 + 0.2 / 3.0 + 0.6 * 0.4)


def test_clearance_is_interpolated_between_cell_centres():
    # along row 20 the field is (30 - j) 0.1 at the cell centres, so at x between them the
    # bilinear value is 3.05 - x: at x = 2.60 (half way from centre 2.55 to 2.65) 0.45
    _, field = one_obstacle_field()
    assert field_bilinear(field, 0.0, 0.0, 1.0 / CELL, 0.8, 2.60, 2.05) == pytest.approx(0.45)
    # at (2.60, 2.10) the mean of the four centres around it: cells (20, 25) 0.5 m, (20, 26)
    # 0.4 m, (21, 25) octile (4 + sqrt 2) 0.1 m, (21, 26) (3 + sqrt 2) 0.1 m from cell (20, 30)
    want = (0.5 + 0.4 + (0.4 + 0.1 * math.sqrt(2)) + (0.3 + 0.1 * math.sqrt(2))) / 4
    assert field_bilinear(field, 0.0, 0.0, 1.0 / CELL, 0.8, 2.60, 2.10) == pytest.approx(want)
    # outside the patch: the cap
    assert field_bilinear(field, 0.0, 0.0, 1.0 / CELL, 0.8, -1.0, 2.0) == 0.8


def test_samples_that_stand_are_driven_only_when_nothing_else_is_admissible():
    # facing the goal, turning at 1e-15 rad/s scores the best heading, but it stands (below
    # 0.05 m/s and 0.2 rad/s): the slow forward turn away from the goal is driven instead
    best, _, _, scores, admissible = score([[0.0, 1e-15], [0.1, 1.0]])
    assert admissible.all() and scores[0] > scores[1] and best == 1
    best, *_ = score([[0.0, 1e-15]])
    assert best == 0  # alone, it is the answer (braking)


def test_a_trajectory_into_the_obstacle_is_admissible_only_if_it_can_stop_before_it():
    # v = 0.5 m/s east: the points lie 0.05 k m ahead, where the interpolated field is
    # 3.05 - x; the first in contact (3.05 - x - 0.32 <= 0, x >= 2.73) is k = 14 (x = 2.75): it
    # travels 13 steps = 0.65 m before it. Braking at 1 m/s^2 stops from sqrt(2 * 1 * 0.65) =
    # 1.14 m/s: admissible.
    best, _, terms, scores, admissible = score([[0.5, 0.0]])
    assert admissible[0] and terms[0, 2] == 0.0  # in contact: clearance term 0
    # at 0.1 m/s^2 only sqrt(2 * 0.1 * 0.65) = 0.36 m/s can stop: 0.5 is not admissible
    best, _, _, scores, admissible = score([[0.5, 0.0], [0.0, 1.0]], brake_m_s2=0.1)
    assert not admissible[0] and math.isnan(scores[0])
    assert admissible[1] and best == 1  # turning on the spot stays admissible


def test_distance_field_is_the_octile_distance_to_the_nearest_obstacle():
    rng = np.random.default_rng(3)
    grid = np.where(rng.random((23, 29)) < 0.05, 15, 0).astype(np.int16)
    grid[5, 7] = 2  # below the certainty threshold: not an obstacle
    field = np.empty((23, 29))
    distance_field(grid, 0, 0, 3, CELL, 1.5, field)
    occupied = np.argwhere(grid >= 3)
    for i in range(23):
        for j in range(29):
            best = 1.5
            for r, c in occupied:
                dr, dc = abs(r - i), abs(c - j)
                best = min(best, (max(dr, dc) - min(dr, dc) + math.sqrt(2) * min(dr, dc)) * CELL)
            assert field[i, j] == pytest.approx(best, abs=1e-9)


def octile_reference(grid, row0, col0, shape, min_certainty, cap_m):
    """Plain loop: the capped octile distance to the nearest obstacle cell inside the patch."""
    size_r, size_c = shape
    obstacles = [(i, j) for i in range(size_r) for j in range(size_c)
                 if 0 <= row0 + i < grid.shape[0] and 0 <= col0 + j < grid.shape[1]
                 and grid[row0 + i, col0 + j] >= min_certainty]
    out = np.full(shape, cap_m)
    for i in range(size_r):
        for j in range(size_c):
            for r, c in obstacles:
                dr, dc = abs(r - i), abs(c - j)
                d = (max(dr, dc) - min(dr, dc) + math.sqrt(2) * min(dr, dc)) * CELL
                out[i, j] = min(out[i, j], d)
    return out


@pytest.mark.parametrize("row0, col0, shape", [
    (-4, -3, (12, 9)),  # over the grid's lower-left corner: outside cells are free
    (15, 20, (12, 14)),  # over its upper-right corner
    (3, 5, (1, 9)), (3, 5, (9, 1)), (3, 5, (1, 1)),  # one row, one column, one cell
    (40, 40, (6, 6)),  # wholly outside: no obstacle, cap everywhere
])
def test_distance_field_at_the_grid_edges_and_on_thin_patches(row0, col0, shape):
    rng = np.random.default_rng(11)
    grid = np.where(rng.random((23, 29)) < 0.12, 15, 0).astype(np.int16)
    field = np.empty(shape)
    distance_field(grid, row0, col0, 3, CELL, 0.9, field)
    np.testing.assert_allclose(field, octile_reference(grid, row0, col0, shape, 3, 0.9),
                               atol=1e-9)


def two_pass_chamfer(grid, row0, col0, shape, min_certainty, cap_m):
    """Plain loop: the forward and backward passes over every cell (no rows skipped), the
    same expressions in the same order as distance_field."""
    size_r, size_c = shape
    diag = math.sqrt(2.0) * CELL
    out = [[0.0 if (0 <= row0 + i < grid.shape[0] and 0 <= col0 + j < grid.shape[1]
                    and grid[row0 + i, col0 + j] >= min_certainty) else cap_m
            for j in range(size_c)] for i in range(size_r)]
    for i in range(size_r):
        for j in range(size_c):
            candidates = [out[i][j]]
            if i > 0:
                candidates.append(out[i - 1][j] + CELL)
                if j > 0:
                    candidates.append(out[i - 1][j - 1] + diag)
                if j < size_c - 1:
                    candidates.append(out[i - 1][j + 1] + diag)
            if j > 0:
                candidates.append(out[i][j - 1] + CELL)
            out[i][j] = min(candidates)
    for i in range(size_r - 1, -1, -1):
        for j in range(size_c - 1, -1, -1):
            candidates = [out[i][j]]
            if i < size_r - 1:
                candidates.append(out[i + 1][j] + CELL)
                if j > 0:
                    candidates.append(out[i + 1][j - 1] + diag)
                if j < size_c - 1:
                    candidates.append(out[i + 1][j + 1] + diag)
            if j < size_c - 1:
                candidates.append(out[i][j + 1] + CELL)
            out[i][j] = min(candidates)
    return np.array(out)


@pytest.mark.parametrize("cap_m", [0.5, 0.55, 0.25, 1.0, 3.0])
def test_distance_field_skips_only_rows_the_passes_leave_at_the_cap(cap_m):
    """Sparse grids (a few obstacle rows, so most rows lie beyond the cap and are skipped),
    patches inside and over the edges: the very numbers of the full two passes."""
    rng = np.random.default_rng(int(cap_m * 100))
    for trial in range(12):
        grid = np.zeros((70, 45), dtype=np.int16)
        for _ in range(int(rng.integers(1, 6))):
            r, c = int(rng.integers(70)), int(rng.integers(45))
            grid[r, c:c + int(rng.integers(1, 8))] = 15
        row0, col0 = (0, 0) if trial % 2 else (int(rng.integers(-10, 30)),
                                               int(rng.integers(-10, 20)))
        shape = grid.shape if trial % 2 else (int(rng.integers(1, 50)),
                                              int(rng.integers(1, 40)))
        field = np.empty(shape)
        distance_field(grid, row0, col0, 3, CELL, cap_m, field)
        want = two_pass_chamfer(grid, row0, col0, shape, 3, cap_m)
        assert field.tobytes() == want.tobytes()  # bit for bit


def rollout_reference(field, pose, goal, v, w, s, path):
    """One sample, as a plain loop from the docstring of rollout_scores."""
    n_steps, step_s, body, cap, v_max, brake_v, brake_w = s[:7]
    path_cap = s[14]
    x, y, h = pose
    clear0 = lookup(field, x, y, cap) - body
    min_clear, contact = cap, -1
    for k in range(1, int(n_steps) + 1):
        if w != 0.0:
            x += v / w * (math.sin(h + w * step_s) - math.sin(h))
            y -= v / w * (math.cos(h + w * step_s) - math.cos(h))
            h += w * step_s
        else:
            x += v * step_s * math.cos(h)
            y += v * step_s * math.sin(h)
        clear = lookup(field, x, y, cap) - body
        min_clear = min(min_clear, clear)
        if contact < 0 and clear <= 0 and (clear0 > 0 or (clear < clear0 - 1e-9 and v > 0)):
            contact = k
    ok = True
    if contact >= 0:
        t = (contact - 1) * step_s
        ok = v <= math.sqrt(2 * brake_v * v * t) and abs(w) <= math.sqrt(2 * brake_w * abs(w) * t)
        min_clear = 0.0
    d0 = math.hypot(goal[0] - pose[0], goal[1] - pose[1])
    heading = 1 - abs(math.remainder(math.atan2(goal[1] - y, goal[0] - x) - h, 2 * math.pi)) / math.pi
    progress = min(max((d0 - math.hypot(goal[0] - x, goal[1] - y)) / (v_max * n_steps * step_s),
                       -1), 1)
    d_path = min((math.hypot(px - x, py - y) for px, py in path), default=None)
    path_term = 0.0 if d_path is None else 1 - min(d_path, path_cap) / path_cap
    terms = [heading, progress, min(max(min_clear, 0), cap) / cap, v / v_max, path_term]
    return ok, terms


def lookup(field, x, y, cap):
    """Bilinear between the four cell centres around (x, y); outside: cap."""
    u, t = x / CELL - 0.5, y / CELL - 0.5
    j, i = math.floor(u), math.floor(t)
    if not (0 <= i and 0 <= j and i + 1 < field.shape[0] and j + 1 < field.shape[1]):
        return cap
    fu, ft = u - j, t - i
    low = field[i, j] * (1 - fu) + field[i, j + 1] * fu
    high = field[i + 1, j] * (1 - fu) + field[i + 1, j + 1] * fu
    return low * (1 - ft) + high * ft


def test_rollout_kernel_matches_a_plain_loop():
    rng = np.random.default_rng(8)
    grid = np.where(rng.random((41, 41)) < 0.04, 15, 0).astype(np.int16)
    grid[18:23, 18:23] = 0
    field = np.empty((41, 41))
    distance_field(grid, 0, 0, 3, CELL, 0.8, field)
    samples = window_samples((0.0, 0.6, -2.0, 2.0), 5, 9, 0.6, 0.15)
    n = len(samples)
    traj, terms = np.empty((n, 21, 2)), np.empty((n, 5))
    scores, admissible = np.empty(n), np.empty(n, dtype=np.bool_)
    pose, goal = (2.05, 2.02, 0.7), (3.5, 3.9)
    path = np.array([(2.1, 2.1), (2.4, 2.5), (2.8, 2.9), (3.1, 3.4)])
    s = settings(w_path=0.6)
    rollout_scores(field, 0.0, 0.0, 1.0 / CELL, np.array(pose), np.array(goal), path, samples,
                   s, traj, terms, scores, admissible)
    for k, (v, w) in enumerate(samples):
        ok, want = rollout_reference(field, pose, goal, v, w, s, path)
        assert admissible[k] == ok
        assert terms[k] == pytest.approx(want, abs=1e-9)


def test_params_are_validated():
    with pytest.raises(ValueError, match="v_samples"):
        DwaParams(v_samples=0).validate()
    with pytest.raises(ValueError, match="sim_step_s"):
        DwaParams(horizon_s=0.1, sim_step_s=0.2).validate()
    with pytest.raises(ValueError, match="brake_m_s2"):
        DwaParams(brake_m_s2=-1.0).validate()
    from nav.params import NavParams

    with pytest.raises(ValueError, match="method_params: dwa takes DwaParams"):
        Dwa(NavParams(), None, object())


def test_the_navigator_passes_the_method_its_own_parameters():
    from nav.navigator import Navigator
    from nav.types import Pose2D, SensorFrame

    nav = Navigator(method="dwa", fusion="odometry",
                    method_params=DwaParams(v_samples=3, w_samples=5, plan=None))
    nav.reset(Pose2D(0.0, 0.0, 0.0), (5.0, 0.0))
    _, tel = nav.step(SensorFrame(time_s=0.0, ticks_left=0, ticks_right=0,
                                  sonar_range_m=(math.inf,) * 8, ir_range_m=(math.inf,) * 8))
    view = tel.method_view
    assert len(view.samples) == 3 * 5  # standing: v in [0, 0.1], w in [-0.67, 0.67]
    assert view.local_goal_xy == (5.0, 0.0) and len(view.path_xy) == 0  # plan=None: the goal
    with pytest.raises(ValueError, match="method_params: vfh-nn has no parameters of its own"):
        Navigator(method="vfh-nn", method_params=DwaParams())
    with pytest.raises(ValueError, match="method_params: paper takes PaperParams, got DwaParams"):
        Navigator(method="paper", method_params=DwaParams())
