"""The optimised hot paths against plain reference implementations written here.

Navigator.step runs through vectorised and unchecked fast paths (nav/vfh.py, nav/steering.py,
the batch training loop in nav/neural.py). Each test below recomputes the same quantity the
slow, obvious way (a per-cell or per-sample loop straight from the equations) and compares.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.neural import SteeringNetwork, train
from nav.params import NetworkParams, RobotParams, SteeringParams, VfhParams
from nav.steering import (
    density_ahead,
    nearest_obstacle_bits,
    proximity_factor,
)
from nav.teacher import DEFAULT_TRAINING_SET, load_training_set, make_training_set
from nav.types import Pose2D
from nav.vfh import CELL_EPS, HistogramGrid, PolarHistogram, select_valley

VFH = VfhParams()
ROBOT = RobotParams()


# ------------------------------------------------------------------ HIMM grid update
def reference_himm(grid: HistogramGrid, before: np.ndarray, pose: Pose2D,
                   ranges: list[float], valid: list[bool], robot: RobotParams = ROBOT,
                   vfh: VfhParams = VFH) -> np.ndarray:
    """The HIMM update of HistogramGrid's docstring, one sensor and one sample at a time.

    before: (n, n) int grid, same origin as `grid`. Returns the expected (n, n) grid.
    """
    ROBOT, VFH = robot, vfh  # noqa: N806 (the module defaults, or the test's own)
    cell = grid.cell_m
    ox, oy = grid.origin_cell
    axes = list(ROBOT.sonar_angles_rad) + list(ROBOT.ir_angles_rad)
    max_range = [ROBOT.sonar_max_range_m] * 8 + [ROBOT.ir_max_range_m] * 8
    inc = [VFH.sonar_increment] * 8 + [VFH.ir_increment] * 8
    dec = [VFH.sonar_decrement] * 8 + [VFH.ir_decrement] * 8
    delta = np.zeros_like(before, dtype=np.int64)
    for i in range(16):
        r = ranges[i]
        if not valid[i] or math.isnan(r) or r < 0:
            continue
        hit = r <= max_range[i]
        reach_cells = (r if hit else max_range[i]) / cell
        angle = pose.heading_rad + axes[i]
        sx = pose.x_m / cell + ROBOT.sensor_offset_m / cell * math.cos(angle)
        sy = pose.y_m / cell + ROBOT.sensor_offset_m / cell * math.sin(angle)
        previous = None
        j = 0
        while reach_cells - 0.5 * j >= -1e-9:  # walk back from the far end to the sensor
            dist = reach_cells - 0.5 * j
            col = math.floor(sx + dist * math.cos(angle) + CELL_EPS) - ox
            row = math.floor(sy + dist * math.sin(angle) + CELL_EPS) - oy
            if (row, col) != previous:
                delta[row, col] += (inc[i] if hit else -dec[i]) if j == 0 else -dec[i]
                previous = (row, col)
            j += 1
    return np.clip(before + delta, 0, VFH.certainty_max)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_grid_update_matches_per_sample_loop(seed: int) -> None:
    rng = np.random.default_rng(seed)
    grid = HistogramGrid(VFH, ROBOT)
    grid.reset((0.0, 0.0))
    for _ in range(30):
        pose = Pose2D(float(rng.uniform(-1.0, 1.0)), float(rng.uniform(-1.0, 1.0)),
                      float(rng.uniform(-math.pi, math.pi)))
        ranges = rng.uniform(0.1, 3.5, 16)
        ranges[rng.random(16) < 0.2] = math.inf  # no echo
        valid = (rng.random(16) > 0.1).tolist()
        before = grid.grid.astype(np.int64)
        origin = grid.origin_cell
        grid.update(pose, tuple(ranges[:8]), tuple(valid[:8]), tuple(ranges[8:]),
                    tuple(valid[8:]))
        assert grid.origin_cell == origin  # the robot stays central: no scroll here
        expected = reference_himm(grid, before, pose, ranges.tolist(), valid)
        np.testing.assert_array_equal(grid.grid, expected)


@pytest.mark.parametrize(("sonar_max_m", "ir_max_m", "cell_m"),
                         [(1.2, 2.0, 0.07), (3.0, 0.8, 0.13), (0.95, 0.95, 0.1)])
def test_grid_update_per_sensor_sample_runs_match_loop(sonar_max_m: float, ir_max_m: float,
                                                       cell_m: float) -> None:
    """The update samples each ray only as far as its own sensor's maximum range (a ragged run
    per ray): with IR reaching farther than sonar, cells that do not divide the ranges, and
    readings exactly at, just inside and just beyond the maximum, it still equals the loop."""
    robot = RobotParams(sonar_max_range_m=sonar_max_m, ir_max_range_m=ir_max_m,
                        sonar_min_range_m=0.05, ir_min_range_m=0.05)
    vfh = VfhParams(cell_m=cell_m, window_cells=33, grid_cells=161)
    rng = np.random.default_rng(11)
    grid = HistogramGrid(vfh, robot)
    grid.reset((0.0, 0.0))
    limits = np.array([sonar_max_m] * 8 + [ir_max_m] * 8)
    for k in range(25):
        pose = Pose2D(float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-0.5, 0.5)),
                      float(rng.uniform(-math.pi, math.pi)))
        ranges = rng.uniform(0.05, 1.2, 16) * limits
        edge = rng.integers(0, 4, 16)  # 0: random, 1: at the limit, 2: just inside, 3: beyond
        ranges = np.where(edge == 1, limits, ranges)
        ranges = np.where(edge == 2, limits - 1e-12, ranges)
        ranges = np.where(edge == 3, limits + 1e-12, ranges)
        if k % 5 == 0:
            ranges[:] = math.inf  # no echo anywhere: every ray at full length
        valid = (rng.random(16) > 0.1).tolist()
        before = grid.grid.astype(np.int64)
        grid.update(pose, tuple(ranges[:8]), tuple(valid[:8]), tuple(ranges[8:]),
                    tuple(valid[8:]))
        expected = reference_himm(grid, before, pose, ranges.tolist(), valid, robot, vfh)
        np.testing.assert_array_equal(grid.grid, expected)


def test_update_ranges_equals_checked_update() -> None:
    """The navigator's unchecked entry point gives the same grid as the checked one."""
    rng = np.random.default_rng(5)
    checked, fast = HistogramGrid(VFH, ROBOT), HistogramGrid(VFH, ROBOT)
    for k in range(40):  # drives 6 m: both grids scroll
        pose = Pose2D(0.15 * k, 0.05 * k, float(rng.uniform(-math.pi, math.pi)))
        ranges = rng.uniform(0.1, 3.5, 16)
        valid = (rng.random(16) > 0.1).tolist()
        checked.update(pose, tuple(ranges[:8]), tuple(valid[:8]), tuple(ranges[8:]),
                       tuple(valid[8:]))
        fast.update_ranges(pose.x_m, pose.y_m, pose.heading_rad,
                           [r if ok else math.nan for r, ok in zip(ranges, valid, strict=True)])
    assert checked.origin_cell == fast.origin_cell != (-80, -80)
    np.testing.assert_array_equal(checked.grid, fast.grid)


# ------------------------------------------------------------------ polar histogram
def random_window(rng: np.random.Generator, fill: float = 0.15) -> np.ndarray:
    ws = VFH.window_cells
    window = rng.integers(1, VFH.certainty_max + 1, (ws, ws)).astype(np.uint8)
    window[rng.random((ws, ws)) > fill] = 0
    return window


def test_pod_matches_direct_sum_over_cells() -> None:
    polar = PolarHistogram(VFH)
    window = random_window(np.random.default_rng(3), fill=0.4)
    ws, h = VFH.window_cells, VFH.window_cells // 2
    a, b = 10.0, 10.0 / VFH.d_max_m
    expected = np.zeros(VFH.n_sectors)
    for row in range(ws):
        for col in range(ws):
            if (row, col) == (h, h):
                continue  # the VCP: where the robot stands
            dx, dy = (col - h) * VFH.cell_m, (row - h) * VFH.cell_m
            beta = math.atan2(dy, dx) % (2 * math.pi)
            k = int(beta / math.radians(VFH.sector_deg))
            d = math.hypot(dx, dy)
            expected[k] += float(window[row, col]) ** 2 * max(a - b * d, 0.0)
    np.testing.assert_allclose(polar.pod(window), expected, rtol=1e-12)
    # with a cut-off only cells within 0.7 m count
    cut = np.zeros(VFH.n_sectors)
    for row in range(ws):
        for col in range(ws):
            dx, dy = (col - h) * VFH.cell_m, (row - h) * VFH.cell_m
            if (row, col) != (h, h) and math.hypot(dx, dy) <= 0.7:
                k = int((math.atan2(dy, dx) % (2 * math.pi)) / math.radians(VFH.sector_deg))
                cut[k] += float(window[row, col]) ** 2 * (a - b * math.hypot(dx, dy))
    np.testing.assert_allclose(polar.pod(window, 0.7), cut, rtol=1e-12)


# (headings off multiples of 45 deg: a diagonal cell on a wedge border falls on either side
# depending on rounding, in both implementations)
@pytest.mark.parametrize("heading_deg", [3.0, 37.0, 91.0, -133.0, 179.0])
def test_wedges_match_per_cell_loop(heading_deg: float) -> None:
    polar = PolarHistogram(VFH)
    window = random_window(np.random.default_rng(int(heading_deg) % 7), fill=0.2)
    heading = math.radians(heading_deg)
    radius = 0.8
    ws, h = VFH.window_cells, VFH.window_cells // 2
    a, b = 10.0, 10.0 / VFH.d_max_m
    density, nearest = np.zeros(8), np.full(8, math.inf)
    for row in range(ws):
        for col in range(ws):
            c = float(window[row, col])
            dx, dy = (col - h) * VFH.cell_m, (row - h) * VFH.cell_m
            d = math.hypot(dx, dy)
            if c == 0 or (row, col) == (h, h) or d > radius:
                continue
            relative = (math.atan2(dy, dx) - heading + math.pi) % (2 * math.pi) - math.pi
            wedge = math.floor((relative + math.pi / 2) / (math.pi / 8))
            if 0 <= wedge < 8:
                density[wedge] += c * c * (a - b * d)
                nearest[wedge] = min(nearest[wedge], d)
    occupancy = polar.sector_occupancy(window, heading, radius)
    np.testing.assert_allclose(occupancy.density, density, rtol=1e-12)
    np.testing.assert_array_equal(occupancy.nearest_m, nearest)
    np.testing.assert_array_equal(occupancy.bits, (density > occupancy.threshold).astype(int))
    assert density.sum() > 0  # the window does put cells inside the radius
    fast_density, fast_nearest, _ = polar.wedges(window.ravel(), heading, radius)
    np.testing.assert_array_equal(fast_density, occupancy.density)
    np.testing.assert_array_equal(fast_nearest, occupancy.nearest_m)


@pytest.mark.parametrize("heading_deg", [0.0, 12.0, 90.0, -100.0])
def test_free_path_matches_per_cell_loop(heading_deg: float) -> None:
    polar = PolarHistogram(VFH)
    window = random_window(np.random.default_rng(11), fill=0.05)
    heading, half_width, min_c = math.radians(heading_deg), 0.291, 5
    ws, h = VFH.window_cells, VFH.window_cells // 2
    best = math.inf
    for row in range(ws):
        for col in range(ws):
            if window[row, col] < min_c:
                continue
            dx, dy = (col - h) * VFH.cell_m, (row - h) * VFH.cell_m
            forward = dx * math.cos(heading) + dy * math.sin(heading)
            lateral = -dx * math.sin(heading) + dy * math.cos(heading)
            if abs(lateral) < half_width and forward > 0:
                best = min(best, forward - math.sqrt(half_width ** 2 - lateral ** 2))
    got = polar.free_path_m(window, heading, half_width, min_c)
    assert math.isfinite(best)
    assert got == pytest.approx(max(best, 0.0), abs=1e-12)


def reference_valley(occupied: list[bool], target: int, s_max: int) -> int | None:
    """Classic VFH valley choice by a search over every free sector (circular distance)."""
    n = len(occupied)
    free = [k for k in range(n) if not occupied[k]]
    if not free:
        return None
    if not occupied[target]:
        return target
    best = min(min((k - target) % n, (target - k) % n) for k in free)
    ccw = [k for k in free if (k - target) % n == best]
    near, direction = (ccw[0], 1) if ccw else ([k for k in free
                                               if (target - k) % n == best][0], -1)
    width = 0
    while width < n and not occupied[(near + direction * width) % n]:
        width += 1
    if width > s_max:
        return (near + direction * (s_max // 2)) % n
    return (near + direction * ((width - 1) // 2)) % n


def test_select_valley_matches_search_over_all_free_sectors() -> None:
    rng = np.random.default_rng(8)
    for trial in range(400):
        fill = (0.3, 0.7, 0.95, 1.0)[trial % 4]
        occupied = (rng.random(VFH.n_sectors) < fill).tolist()
        target = int(rng.integers(VFH.n_sectors))
        assert select_valley(np.array(occupied), target, VFH) == reference_valley(
            occupied, target, VFH.valley_wide_sectors)


# ------------------------------------------------------------------ steering helpers
def test_steering_list_forms_match_hand_values() -> None:
    # wedges 2, 3 and 6 set at 0.5, 0.7 and 0.9 m: 0.9 is more than 0.3 m beyond the nearest
    bits = np.array([0, 0, 1, 1, 0, 0, 1, 0])
    nearest = np.array([math.inf, math.inf, 0.5, 0.7, math.inf, math.inf, 0.9, math.inf])
    np.testing.assert_array_equal(nearest_obstacle_bits(bits, nearest), [0, 0, 1, 1, 0, 0, 0, 0])
    steering = SteeringParams()
    # r0 = 0.2 + 0.02 = 0.22, span = 0.8 - 0.22 = 0.58; ahead (wedges 2..5) nearest 0.5 m:
    # 0.2 + 0.8 * (0.5 - 0.22) / 0.58; beside (0, 1, 6, 7) nearest 0.9 m: outside the radius
    expected = 0.2 + 0.8 * (0.5 - 0.22) / 0.58
    assert proximity_factor(nearest, ROBOT, 0.8, steering) == pytest.approx(expected, rel=1e-12)
    spod = np.arange(72, dtype=float)
    # heading 2 deg: sectors whose centre is within 22.5 deg: centres 2.5..22.5 and 357.5..
    # 342.5 wrap around; the largest is sector 71 (centre 357.5)
    assert density_ahead(spod, math.radians(2.0)) == 71.0
    # heading 100 deg: sectors 15 (77.5) .. 24 (122.5): the largest is 24
    assert density_ahead(spod, math.radians(100.0)) == 24.0


# ------------------------------------------------------------------ batch training
def reference_train(net: SteeringNetwork, x: np.ndarray, t: np.ndarray, epochs: int,
                    lr: float, mom: float) -> tuple[list[np.ndarray], float]:
    """Plain float64 batch backprop with momentum on the logistic network (module docstring
    of nav/neural.py): each step descends the pattern-averaged 0.5 * sum (o - t)^2. Returns
    the weights and the MSE of the last epoch before its update."""
    w1, b1, w2, b2 = (a.copy() for a in (net.w_hidden, net.b_hidden, net.w_out, net.b_out))
    velocities = [np.zeros_like(a) for a in (w1, b1, w2, b2)]
    n = x.shape[0]
    last_mse = np.nan
    for _ in range(epochs):
        h = 1.0 / (1.0 + np.exp(-(x @ w1.T + b1)))
        o = 1.0 / (1.0 + np.exp(-(h @ w2.T + b2)))
        last_mse = float(np.mean((o - t) ** 2))
        delta2 = (o - t) * o * (1.0 - o)
        delta1 = (delta2 @ w2) * h * (1.0 - h)
        grads = (delta1.T @ x / n, delta1.mean(axis=0), delta2.T @ h / n, delta2.mean(axis=0))
        for params, velocity, grad in zip((w1, b1, w2, b2), velocities, grads, strict=True):
            velocity *= mom
            velocity -= lr * grad
            params += velocity
    return [w1, b1, w2, b2], last_mse


@pytest.mark.parametrize("patterns, seed, epochs, lr, mom, every, recorded", [
    # 200 patterns, momentum building up over 40 epochs
    ("first 200", 4, 40, 2.0, 0.9, 7, [6, 13, 20, 27, 34, 39]),
    # all 819 training patterns with the shipped parameters: the shape the benchmark times
    ("training split", 11, 60, NetworkParams().learning_rate, NetworkParams().momentum, 25,
     [24, 49, 59]),
])
def test_batch_training_matches_float64_reference_with_momentum(patterns, seed, epochs, lr, mom,
                                                                every, recorded) -> None:
    if patterns == "first 200":
        ts = make_training_set()
        x, t = ts.inputs[:200], ts.targets[:200]
    else:
        ts = load_training_set(DEFAULT_TRAINING_SET)
        x, t = ts.train_inputs, ts.train_targets
    net = SteeringNetwork.initial(np.random.default_rng(seed))
    result = train(net, x, t, epochs, lr, mom, callback_every=every)
    expected, last_mse = reference_train(net, x, t, epochs, lr, mom)
    got = (result.network.w_hidden, result.network.b_hidden, result.network.w_out,
           result.network.b_out)
    for name, a, e, start in zip(("w_hidden", "b_hidden", "w_out", "b_out"), got, expected,
                                 net.weights().values(), strict=True):
        assert np.abs(e - start).max() > 0.05, name  # the weights did move
        # float32 inside: agreement to ~1e-5 on moves of ~0.1-1
        np.testing.assert_allclose(a, e, atol=2e-5, rtol=1e-4, err_msg=name)
    assert result.epochs_run == epochs
    np.testing.assert_array_equal(result.history_epochs, recorded)
    # the last recorded MSE is that of the last epoch, before its update
    assert abs(result.mse_history[-1] - last_mse) < 1e-6


def test_grid_update_single_axis_by_hand() -> None:
    # Robot at (0.05, 0.05) [m], heading -a so sonar 3 and IR 3 (both at body angle a) point
    # exactly along world +x (heading + a == 0.0 in floating point). The sensors sit 0.2 m out,
    # at x = 0.25 (cell 2). Only that one sonar / IR pair is valid in each update.
    grid = HistogramGrid(VFH, ROBOT)
    grid.reset((0.0, 0.0))
    a = ROBOT.sonar_angles_rad[3]
    assert ROBOT.ir_angles_rad[3] == a
    pose = Pose2D(0.05, 0.05, -a)
    only = [k == 3 for k in range(8)]
    off = [False] * 8
    inf8 = [math.inf] * 8

    def row0(cols: range) -> list[int]:
        return [grid.certainty_at(0.1 * c + 0.05, 0.05) for c in cols]

    # 1) sonar echo at 0.5 m: x = 0.75, cell 7 gets +3; cells 2..6 are decremented (stay 0).
    grid.update(pose, [0.5] * 8, only, inf8, off)
    assert row0(range(0, 12)) == [0, 0, 0, 0, 0, 0, 0, 3, 0, 0, 0, 0]
    # 2) sonar echo at 0.8 m: x = 1.05, cell 10 gets +3; cell 7 lies before it: 3 - 1 = 2.
    grid.update(pose, [0.8] * 8, only, inf8, off)
    assert row0(range(0, 12)) == [0, 0, 0, 0, 0, 0, 0, 2, 0, 0, 3, 0]
    # 3) sonar miss: every cell up to 0.25 + 3.0 = 3.25 m (cell 32) loses 1: cells 7, 10 -> 1, 2.
    grid.update(pose, inf8, only, inf8, off)
    assert row0(range(0, 12)) == [0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 2, 0]
    # 4) sonar miss + IR echo at 0.5 m in one update: cell 7 nets +3 - 1 (1 -> 3) before the
    #    clamp; cell 10 only sees the sonar miss (2 -> 1): the IR beam stops at its echo.
    grid.update(pose, inf8, only, [0.5] * 8, only)
    assert row0(range(0, 12)) == [0, 0, 0, 0, 0, 0, 0, 3, 0, 0, 1, 0]
    # 5) repeated echoes saturate at certainty_max (15), they do not wrap.
    for _ in range(10):
        grid.update(pose, [0.5] * 8, only, inf8, off)
    assert grid.certainty_at(0.75, 0.05) == VFH.certainty_max == 15
