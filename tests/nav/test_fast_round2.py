"""Round 2 of the navigator's speed work against plain references written out here.

- HistogramGrid.update_window_density (one kernel: HIMM, window, POD, smoothing, binary) with
  its packed tables, the HIMM walk that stops at the first sample behind the sensor and the
  window pass that skips empty rows: bit-identical to the per-sample HIMM loop of
  test_equivalence.reference_himm, the window cut from that grid, the bincount POD and the
  dense smoothing matrix.
- SteeringNetwork.forward_pattern (the navigator's network call, memoised per input pattern):
  bit-identical to forward, which itself matches the sigmoid equations to rounding.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.neural import MAX_MEMO_PATTERNS, SteeringNetwork
from nav.params import RobotParams, VfhParams
from nav.types import Pose2D
from nav.vfh import HistogramGrid, PolarHistogram
from tests.nav.test_equivalence import reference_himm
from tests.nav.test_kernels import numpy_pod

VFH = VfhParams()
ROBOT = RobotParams()


def dense_smooth(polar: PolarHistogram, pod: np.ndarray) -> np.ndarray:
    """(2.24) as the dense circulant matrix, row by row, column after column."""
    matrix = polar._smoother
    n = polar.n_sectors
    return np.array([sum(matrix[k, j] * pod[j] for j in range(n)) for k in range(n)])


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_update_window_density_matches_the_plain_references(seed: int) -> None:
    rng = np.random.default_rng(seed)
    grid, polar = HistogramGrid(VFH, ROBOT), PolarHistogram(VFH)
    grid.reset((0.0, 0.0))
    ws, h = VFH.window_cells, VFH.window_cells // 2
    walls = rng.uniform(0.0, 1.5, 16)  # echoes that come back build up certainty
    occupied = short = 0
    for k in range(40):
        # creeping about one spot: the same walls are seen again and build up certainty
        pose = Pose2D(float(rng.uniform(-0.05, 0.05)), float(rng.uniform(-0.05, 0.05)),
                      float(0.3 * seed + rng.normal(0.0, 0.05)))
        ranges = walls + rng.normal(0.0, 0.03, 16)
        ranges[rng.random(16) < 0.15] = math.inf  # no echo
        ranges[rng.random(16) < 0.05] = math.nan  # an invalid reading: skipped
        ranges[rng.random(16) < 0.1] = rng.uniform(0.0, 0.05)  # at the sensor (short walk)
        ranges[rng.random(16) < 0.05] = 0.0
        ranges = np.where(ranges < 0.0, -ranges, ranges)  # noise kept the sign: ranges >= 0
        short += int(np.sum(ranges < 0.1))
        valid = [not math.isnan(r) for r in ranges]
        before = grid.grid.astype(np.int64)
        origin = grid.origin_cell
        cutoff = None if k % 3 else float(rng.uniform(0.2, 2.0))
        window, window_origin, pod, spod, binary = grid.update_window_density(
            pose.x_m, pose.y_m, pose.heading_rad, ranges.tolist(), polar, cutoff)
        assert grid.origin_cell == origin  # no scroll here: the reference has no scroll
        expected_grid = reference_himm(grid, before, pose, ranges.tolist(), valid)
        np.testing.assert_array_equal(grid.grid, expected_grid)
        ix, iy = grid.world_cell(pose.x_m, pose.y_m)
        row, col = iy - origin[1], ix - origin[0]
        expected_window = expected_grid[row - h:row + h + 1, col - h:col + h + 1]
        np.testing.assert_array_equal(window, expected_window)
        assert window.dtype == np.uint8 and window.shape == (ws, ws)
        assert window_origin == ((ix - h) * VFH.cell_m, (iy - h) * VFH.cell_m)
        expected_pod = numpy_pod(polar, expected_window.astype(np.uint8), cutoff)
        np.testing.assert_array_equal(pod, expected_pod)
        np.testing.assert_array_equal(spod, dense_smooth(polar, expected_pod))
        np.testing.assert_array_equal(binary, dense_smooth(polar, expected_pod) > VFH.threshold)
        occupied += int(binary.any())
    assert occupied > 10 and short > 20  # the test sees obstacles and short walks


def test_update_window_density_by_hand_one_echo_straight_ahead() -> None:
    """One sonar echo at 0.5 m with the sensor's axis along +x (the robot turned so), every
    other reading invalid: the echo cell gets +increment, the cells back to the sensor
    -decrement (clamped at 0), so only that cell shows in the window and the POD."""
    robot = RobotParams()
    grid, polar = HistogramGrid(VFH, robot), PolarHistogram(VFH)
    grid.reset((0.0, 0.0))
    ranges = [math.nan] * 16
    ranges[0] = 0.5
    heading = -robot.sonar_angles_rad[0]  # sonar 0 looks along +x
    window, _, pod, spod, binary = grid.update_window_density(0.05, 0.05, heading, ranges,
                                                              polar, None)
    x_echo = 0.05 + robot.sensor_offset_m + 0.5
    col = math.floor(x_echo / VFH.cell_m + 1e-9)  # the echo's world cell (row 0: y = 0.05)
    h = VFH.window_cells // 2
    expected = np.zeros((VFH.window_cells, VFH.window_cells), dtype=np.uint8)
    expected[h, h + col] = VFH.sonar_increment
    np.testing.assert_array_equal(window, expected)
    d_m = col * VFH.cell_m
    weight = polar.a - polar.b_per_m * d_m
    want = np.zeros(VFH.n_sectors)
    want[0] = VFH.sonar_increment ** 2 * weight  # straight along +x: sector 0
    np.testing.assert_allclose(pod, want, rtol=1e-12)
    assert spod.shape == (VFH.n_sectors,) and binary.dtype == bool


# ------------------------------------------------------------------ memoised network forward
def plain_forward(net, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The 10-5-8 sigmoid network as the equations read, sigma(z) = 1 / (1 + e^-z)."""
    hidden = 1.0 / (1.0 + np.exp(-(net.w_hidden @ x + net.b_hidden)))
    out = 1.0 / (1.0 + np.exp(-(net.w_out @ hidden + net.b_out)))
    return hidden, out


def all_navigator_patterns() -> list[np.ndarray]:
    """Every input the navigator can feed: 8 sector bits and 2 human bits, 0.0 or 1.0."""
    return [np.array([float(k >> i & 1) for i in range(10)]) for k in range(1 << 10)]


def test_forward_pattern_is_forward_on_every_navigator_pattern() -> None:
    net = SteeringNetwork.initial(np.random.default_rng(4))
    for rounds in range(2):  # the first round fills the memo, the second reads it
        for x in all_navigator_patterns():
            hidden, out = net.forward_pattern(x)
            want_hidden, want_out = net.forward(x)
            np.testing.assert_array_equal(hidden, want_hidden)
            np.testing.assert_array_equal(out, want_out)
            plain_hidden, plain_out = plain_forward(net, x)
            np.testing.assert_allclose(out, plain_out, rtol=1e-12)
            np.testing.assert_allclose(hidden, plain_hidden, rtol=1e-12)
    assert len(net._patterns) == 1 << 10


def test_forward_does_not_depend_on_where_the_pattern_lies_in_memory() -> None:
    """What makes the memo exact: forward of the same values at another address (another
    alignment, a view, a fresh array) gives the same bits, so a remembered answer is the one
    forward would give now."""
    net = SteeringNetwork.initial(np.random.default_rng(5))
    buffer = np.zeros(64)
    for x in all_navigator_patterns()[::7]:
        want_hidden, want_out = net.forward(x)
        for offset in (1, 3, 8, 13):
            buffer[offset:offset + 10] = x
            hidden, out = net.forward(buffer[offset:offset + 10])
            np.testing.assert_array_equal(hidden, want_hidden)
            np.testing.assert_array_equal(out, want_out)


def test_forward_pattern_hands_out_fresh_arrays_and_skips_other_inputs() -> None:
    net = SteeringNetwork.initial(np.random.default_rng(6))
    x = all_navigator_patterns()[0b1100110011]
    hidden, out = net.forward_pattern(x)
    hidden[:] = -1.0  # the caller may modify what it got
    out[:] = -1.0
    again_hidden, again_out = net.forward_pattern(x)
    np.testing.assert_array_equal(again_hidden, net.forward(x)[0])
    np.testing.assert_array_equal(again_out, net.forward(x)[1])
    assert again_out is not net.forward_pattern(x)[1]
    # not a (10,) float64 pattern: the plain forward, nothing remembered
    before = len(net._patterns)
    ints = x.astype(np.int64)
    np.testing.assert_array_equal(net.forward_pattern(ints)[1], net.forward(ints)[1])
    batch = np.stack([x, x])
    np.testing.assert_array_equal(net.forward_pattern(batch)[1], net.forward(batch)[1])
    assert len(net._patterns) == before


def test_forward_pattern_memo_stays_bounded() -> None:
    net = SteeringNetwork.initial(np.random.default_rng(7))
    rng = np.random.default_rng(8)
    for _ in range(MAX_MEMO_PATTERNS + 10):
        x = rng.uniform(0.0, 1.0, 10)
        np.testing.assert_array_equal(net.forward_pattern(x)[1], net.forward(x)[1])
    assert len(net._patterns) <= MAX_MEMO_PATTERNS
