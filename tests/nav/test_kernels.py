"""The numba kernels of nav/vfh.py and nav/steering.py against the code they replaced.

Polar density, wedge sums, valley selection and the wedge steering inputs must be
bit-identical to the numpy / list forms written out here (same operations, same order). Two
kernels replace a BLAS call and differ from it in the last bits only, which the tests bound:
the free path (numpy's 2 x 2 rotation matmul rounds c dx + s dy with a fused multiply-add,
the kernel rounds each product: the plain equation) and the smoothing (the kernel is exactly
the dense row-by-row dot product; BLAS sums a row in another order).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.geometry import TWO_PI
from nav.params import RobotParams, SteeringParams, VfhParams
from nav.steering import (
    NEAREST_OBSTACLE_DEPTH_M,
    nearest_obstacle_bits_list,
    proximity_factor_list,
    speed_law_constants,
    speed_law_kernel,
    speed_law_unchecked,
    wedge_steering_inputs,
)
from nav.vfh import N_WEDGES, HistogramGrid, PolarHistogram, select_valley
from nav.vfh_kernels import WEDGE_RAD

VFH = VfhParams()


def select_valley_list(occupied: list[bool], target: int, wide_sectors: int) -> int | None:
    """The list walk the valley kernel replaced (nav/vfh.py before the kernels), kept here as
    its reference: select_valley's rule on a plain list of n occupied flags."""
    n = len(occupied)
    if not occupied[target]:
        return target
    for step in range(1, n // 2 + 1):
        if not occupied[(target + step) % n]:
            near, direction = (target + step) % n, 1  # valley extends counter-clockwise
            break
        if not occupied[(target - step) % n]:
            near, direction = (target - step) % n, -1
            break
    else:
        return None  # every sector occupied
    width = 0  # free sectors from the near border onward in `direction`
    while width < n and not occupied[(near + direction * width) % n]:
        width += 1
    if width > wide_sectors:
        return (near + direction * (wide_sectors // 2)) % n
    return (near + direction * ((width - 1) // 2)) % n


def random_window(rng: np.random.Generator, fill: float) -> np.ndarray:
    ws = VFH.window_cells
    window = rng.integers(1, VFH.certainty_max + 1, (ws, ws)).astype(np.uint8)
    window[rng.random((ws, ws)) > fill] = 0
    return window


# ------------------------------------------------------------------ the numpy references
def numpy_pod(polar: PolarHistogram, window: np.ndarray, max_distance_m: float | None) -> np.ndarray:
    """The bincount form: weights c^2 (a - b d), masked by the cut-off, summed per sector."""
    flat = window.ravel()
    weights = (np.arange(256, dtype=float) ** 2).take(flat)
    weights *= polar.weight.ravel()
    if max_distance_m is not None and max_distance_m < polar.d_m.max():
        weights *= polar.d_m.ravel() <= max_distance_m
    return np.bincount(polar.sector.ravel(), weights=weights, minlength=polar.n_sectors)


def numpy_wedges(polar: PolarHistogram, window: np.ndarray, heading_rad: float,
                 radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Cells by distance inside the radius, binned into 16 folded 22.5-deg bins (4..11 front)."""
    radius = radius_m + VFH.collision_margin_m
    order = np.argsort(polar.d_m.ravel(), kind="stable")[1:]
    by_d = polar.d_m.ravel()[order]
    inside = order[:int(np.searchsorted(by_d, radius, side="right"))]
    c = window.ravel().take(inside)
    occupied = c.nonzero()[0]
    cells = inside[occupied]
    beta, weight, d = (polar.beta_rad.ravel()[cells], polar.weight.ravel()[cells],
                       polar.d_m.ravel()[cells])
    heading = (heading_rad + math.pi) % TWO_PI - math.pi
    bins = ((beta - (heading - math.pi)) / WEDGE_RAD).astype(np.intp) & 15
    m = (np.arange(256, dtype=float) ** 2).take(c.take(occupied)) * weight
    density = np.bincount(bins, weights=m, minlength=16)[4:4 + N_WEDGES]
    nearest = np.full(16, math.inf)
    np.minimum.at(nearest, bins, d)
    return density, nearest[4:4 + N_WEDGES]


def numpy_free_path(polar: PolarHistogram, window: np.ndarray, heading_rad: float,
                    half_width_m: float, min_certainty: int) -> float:
    """The rotation of every occupied cell's offset by one (2, 2) @ (2, M) matmul."""
    occupied = (window.ravel() >= min_certainty).nonzero()[0]
    h = polar.ws // 2
    offsets = (np.arange(polar.ws) - h) * VFH.cell_m
    dxy = np.stack([np.broadcast_to(offsets[None, :], window.shape).ravel(),
                    np.broadcast_to(offsets[:, None], window.shape).ravel()])
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    forward, lateral = np.array(((c, s), (-s, c))) @ dxy.take(occupied, axis=1)
    inside = (np.abs(lateral) < half_width_m) & (forward > 0.0)
    if not inside.any():
        return math.inf
    touch = forward[inside] - np.sqrt(half_width_m ** 2 - lateral[inside] ** 2)
    return max(float(touch.min()), 0.0)


# ------------------------------------------------------------------ kernels vs references
@pytest.mark.parametrize("fill", [0.0, 0.03, 0.2, 0.9])
def test_pod_kernel_is_bit_identical_to_bincount(fill: float) -> None:
    polar = PolarHistogram(VFH)
    rng = np.random.default_rng(int(fill * 100))
    for _ in range(20):
        window = random_window(rng, fill)
        # cut-offs between cells, beyond the window, and exactly at cell distances (counted)
        exact = [float(polar.d_m.ravel()[k]) for k in rng.integers(0, polar.d_m.size, 3)]
        for cutoff in (None, 0.35, float(rng.uniform(0.0, 2.5)), 10.0, *exact):
            got = polar.pod(window, cutoff)
            np.testing.assert_array_equal(got, numpy_pod(polar, window, cutoff))
    assert fill == 0.0 or got.sum() > 0


def test_pod_kernel_by_hand_and_on_float_windows() -> None:
    polar = PolarHistogram(VFH)
    ws, h = VFH.window_cells, VFH.window_cells // 2
    window = np.zeros((ws, ws), dtype=np.uint8)
    window[h, h + 3] = 15  # 0.3 m straight along +x: sector 0, 225 (10 - 10 / d_max 0.3)
    window[h, h] = 15  # the VCP's own cell weighs 0
    expected = 225.0 * (10.0 - 10.0 / VFH.d_max_m * 0.3)
    got = polar.pod(window)
    assert got[0] == pytest.approx(expected, rel=1e-12) and got[1:].sum() == 0.0
    assert polar.pod(window, 0.29).sum() == 0.0  # cut off before the cell
    # other dtypes go through the float kernel and give the same numbers; NaN is refused
    np.testing.assert_array_equal(polar.pod(window.astype(np.int64)), got)
    np.testing.assert_array_equal(polar.pod(window.astype(float)), got)
    bad = window.astype(float)
    bad[0, 0] = math.nan
    with pytest.raises(ValueError, match="finite"):
        polar.pod(bad)


@pytest.mark.parametrize("radius_m", [0.3, 0.8, 1.04, 3.0])
def test_wedge_kernel_is_bit_identical_to_numpy_bins(radius_m: float) -> None:
    polar = PolarHistogram(VFH)
    rng = np.random.default_rng(int(radius_m * 10))
    for _ in range(40):
        window = random_window(rng, float(rng.choice([0.02, 0.2, 0.8])))
        # headings over several turns, and exact multiples of the wedge width
        heading = float(rng.choice([rng.uniform(-7.0, 7.0), rng.integers(-16, 16) * WEDGE_RAD]))
        density, nearest, _ = polar.wedges(window.ravel(), heading, radius_m)
        want_density, want_nearest = numpy_wedges(polar, window, heading, radius_m)
        np.testing.assert_array_equal(density, want_density)
        np.testing.assert_array_equal(nearest, want_nearest)


def test_wedge_kernel_outputs_are_fresh_arrays() -> None:
    polar = PolarHistogram(VFH)
    window = random_window(np.random.default_rng(1), 0.3)
    first = polar.wedges(window.ravel(), 0.0, 0.8)
    kept = first[0].copy(), first[1].copy()
    polar.wedges(np.zeros_like(window).ravel(), 1.0, 0.8)
    np.testing.assert_array_equal(first[0], kept[0])
    np.testing.assert_array_equal(first[1], kept[1])


def test_free_path_kernel_within_an_ulp_of_the_matmul_form() -> None:
    polar = PolarHistogram(VFH)
    rng = np.random.default_rng(21)
    worst, finite = 0.0, 0
    for _ in range(400):
        window = random_window(rng, float(rng.choice([0.005, 0.05, 0.3])))
        heading = float(rng.uniform(-4.0, 4.0))
        half_width = float(rng.uniform(0.1, 0.5))
        got = polar.free_path_m(window, heading, half_width, 5)
        want = numpy_free_path(polar, window, heading, half_width, 5)
        if math.isinf(want):
            assert got == want
            continue
        finite += 1
        worst = max(worst, abs(got - want))
    assert finite > 100
    assert worst < 1e-12


def test_free_path_kernel_by_hand() -> None:
    polar = PolarHistogram(VFH)
    ws, h = VFH.window_cells, VFH.window_cells // 2
    window = np.zeros((ws, ws), dtype=np.uint8)
    window[h + 1, h + 5] = 9  # (0.5, 0.1) m from the VCP
    # heading +x, half width 0.2: lateral 0.1, so the body touches at 0.5 - sqrt(0.04 - 0.01)
    assert polar.free_path_m(window, 0.0, 0.2, 5) == pytest.approx(0.5 - math.sqrt(0.03),
                                                                   abs=1e-12)
    assert polar.free_path_m(window, 0.0, 0.2, 10) == math.inf  # certainty below the minimum
    assert polar.free_path_m(window, 0.0, 0.09, 5) == math.inf  # outside the corridor
    assert polar.free_path_m(window, math.pi, 0.2, 5) == math.inf  # behind the robot
    window[h, h + 1] = 15  # a cell 0.1 m ahead: the body already overlaps it
    assert polar.free_path_m(window, 0.0, 0.2, 5) == 0.0
    floats = window.astype(float)
    floats[h, h + 1] = math.nan  # a NaN cell counts as free (the numpy comparison did so)
    assert polar.free_path_m(floats, 0.0, 0.2, 5) == pytest.approx(0.5 - math.sqrt(0.03),
                                                                   abs=1e-12)


def test_valley_kernel_matches_the_list_walk() -> None:
    rng = np.random.default_rng(8)
    seen_none = seen_other = 0
    for trial in range(600):
        fill = (0.3, 0.7, 0.95, 1.0)[trial % 4]
        occupied = rng.random(VFH.n_sectors) < fill
        target = int(rng.integers(VFH.n_sectors))
        wide = int(rng.integers(1, 20))
        want = select_valley_list(occupied.tolist(), target, wide)
        got = select_valley(occupied, target, VfhParams(valley_wide_sectors=wide))
        assert got == want
        seen_none += want is None
        seen_other += want is not None and want != target
    assert seen_none > 0 and seen_other > 0


def test_wedges_and_free_path_equal_the_separate_calls() -> None:
    polar = PolarHistogram(VFH)
    rng = np.random.default_rng(5)
    for _ in range(50):
        window = random_window(rng, float(rng.choice([0.01, 0.1, 0.4]))).ravel()
        heading, radius = float(rng.uniform(-4.0, 4.0)), float(rng.uniform(0.3, 1.5))
        density, nearest, threshold, free_m = polar.wedges_and_free_path(
            window, heading, radius, 0.291, 5)
        want = polar.wedges(window, heading, radius)
        np.testing.assert_array_equal(density, want[0])
        np.testing.assert_array_equal(nearest, want[1])
        assert threshold == want[2]
        assert free_m == polar.free_path_flat(window, heading, 0.291, 5)


def test_update_and_window_equals_update_then_window() -> None:
    rng = np.random.default_rng(6)
    one, two = HistogramGrid(VFH, RobotParams()), HistogramGrid(VFH, RobotParams())
    for k in range(60):  # drives 9 m: both grids scroll
        x, y, heading = 0.15 * k, -0.05 * k, float(rng.uniform(-math.pi, math.pi))
        ranges = rng.uniform(0.1, 3.5, 16)
        ranges[rng.random(16) < 0.2] = math.nan
        window, origin = one.update_and_window(x, y, heading, ranges.tolist())
        two.update_ranges(x, y, heading, ranges.tolist())
        want_window, want_origin = two.window_unchecked(x, y)
        np.testing.assert_array_equal(window, want_window)
        assert origin == want_origin and one.origin_cell == two.origin_cell
        assert window.dtype == np.uint8
    np.testing.assert_array_equal(one.grid, two.grid)
    assert one.origin_cell != (-80, -80) and one.grid.sum() > 0


# ------------------------------------------------------------------ steering kernel
def test_wedge_steering_inputs_match_the_list_forms() -> None:
    robot, steering = RobotParams(), SteeringParams()
    r0 = robot.radius_m + steering.stop_margin_m
    rng = np.random.default_rng(9)
    kept_some = 0
    for trial in range(2000):
        density = rng.uniform(0.0, 2000.0, 8) * (rng.random(8) < 0.5)
        nearest = np.where(density > 0, rng.uniform(0.1, 1.2, 8), math.inf)
        if trial % 50 == 0:
            nearest[:] = math.inf  # set wedges with no distance known: all kept
        nearest = np.round(nearest, 1)  # ties between wedges, distances exactly at the limit
        threshold, radius = float(rng.choice([0.0, 300.0, 900.0])), float(rng.uniform(0.3, 1.3))
        human = [float(rng.integers(0, 2)), float(rng.integers(0, 2))]
        inputs, bits_out = np.full(10, -1.0), np.full(8, -1.0)
        raw_mask, kept_mask, factor = wedge_steering_inputs(
            density, nearest, threshold, NEAREST_OBSTACLE_DEPTH_M, human[0], human[1], radius,
            r0, steering.ahead_speed_factor, steering.side_speed_factor, inputs, bits_out)
        raw = [1 if h > threshold else 0 for h in density.tolist()]
        kept = nearest_obstacle_bits_list(raw, nearest.tolist())
        assert raw_mask == sum(b << i for i, b in enumerate(raw))
        assert kept_mask == sum(b << i for i, b in enumerate(kept))
        np.testing.assert_array_equal(bits_out, kept)
        np.testing.assert_array_equal(inputs, kept + human)
        assert factor == proximity_factor_list(nearest.tolist(), robot, radius, steering)
        kept_some += 0 < sum(kept) < sum(raw)
    assert kept_some > 50  # the nearest-obstacle rule did drop farther wedges


def test_wedge_steering_inputs_by_hand() -> None:
    robot, steering = RobotParams(), SteeringParams()
    r0 = robot.radius_m + steering.stop_margin_m  # 0.22
    density = np.array([0.0, 0.0, 600.0, 700.0, 0.0, 0.0, 900.0, 100.0])
    nearest = np.array([math.inf, math.inf, 0.5, 0.7, math.inf, math.inf, 0.9, 0.4])
    inputs, bits = np.empty(10), np.empty(8)
    raw_mask, kept_mask, factor = wedge_steering_inputs(
        density, nearest, 500.0, 0.3, 0.0, 1.0, 0.8, r0, steering.ahead_speed_factor,
        steering.side_speed_factor, inputs, bits)
    # above 500: wedges 2, 3, 6; 6 (0.9 m) is more than 0.3 m beyond the nearest (0.5 m)
    assert raw_mask == 0b01001100 and kept_mask == 0b00001100
    np.testing.assert_array_equal(inputs, [0, 0, 1, 1, 0, 0, 0, 0, 0, 1])
    # ahead (2..5) nearest 0.5 m, beside nearest 0.4 m (wedge 7), radius 0.8, span 0.58
    ahead = steering.ahead_speed_factor + (1 - steering.ahead_speed_factor) * (0.5 - r0) / 0.58
    side = steering.side_speed_factor + (1 - steering.side_speed_factor) * (0.4 - r0) / 0.58
    assert factor == pytest.approx(min(ahead, side), rel=1e-12)


def test_wedge_inputs_equal_the_two_kernels_in_turn() -> None:
    polar, robot, steering = PolarHistogram(VFH), RobotParams(), SteeringParams()
    r0 = robot.radius_m + steering.stop_margin_m
    rng = np.random.default_rng(12)
    for _ in range(200):
        window = random_window(rng, float(rng.choice([0.01, 0.05, 0.3]))).ravel()
        heading, radius = float(rng.uniform(-4.0, 4.0)), float(rng.uniform(0.3, 1.5))
        human = (float(rng.integers(0, 2)), float(rng.integers(0, 2)))
        args = (NEAREST_OBSTACLE_DEPTH_M, *human, radius, r0, steering.ahead_speed_factor,
                steering.side_speed_factor)
        inputs, bits = np.full(10, -1.0), np.full(8, -1.0)
        got = polar.wedge_inputs(window, heading, radius, 0.291, 5, NEAREST_OBSTACLE_DEPTH_M,
                                 *human, r0, steering.ahead_speed_factor,
                                 steering.side_speed_factor, inputs, bits)
        density, nearest, threshold, free_m = polar.wedges_and_free_path(window, heading,
                                                                         radius, 0.291, 5)
        want_inputs, want_bits = np.empty(10), np.empty(8)
        want = wedge_steering_inputs(density, nearest, threshold, *args, want_inputs,
                                     want_bits)
        assert got == (*want, free_m)
        np.testing.assert_array_equal(inputs, want_inputs)
        np.testing.assert_array_equal(bits, want_bits)



def test_wedge_inputs_valley_equals_wedge_inputs_then_the_valley() -> None:
    """The paper method's one call: the wedges' answer and the plain valley rule's centre."""
    polar, robot, steering = PolarHistogram(VFH), RobotParams(), SteeringParams()
    r0 = robot.radius_m + steering.stop_margin_m
    rng = np.random.default_rng(21)
    free_found = none_free = 0
    for trial in range(300):
        window = random_window(rng, float(rng.choice([0.01, 0.05, 0.3]))).ravel()
        heading, radius = float(rng.uniform(-4.0, 4.0)), float(rng.uniform(0.3, 1.5))
        human = (float(rng.integers(0, 2)), float(rng.integers(0, 2)))
        occupied = rng.random(VFH.n_sectors) < (0.3, 0.8, 1.0)[trial % 3]
        angle, wide = float(rng.uniform(-7.0, 7.0)), int(rng.integers(1, 20))
        args = (window, heading, radius, 0.291, 5, NEAREST_OBSTACLE_DEPTH_M, *human, r0,
                steering.ahead_speed_factor, steering.side_speed_factor)
        inputs, bits = np.full(10, -1.0), np.full(8, -1.0)
        got = polar.wedge_inputs_valley(*args, inputs, bits, occupied, angle, wide)
        want_inputs, want_bits = np.full(10, -1.0), np.full(8, -1.0)
        want = polar.wedge_inputs(*args, want_inputs, want_bits)
        chosen = select_valley_list(occupied.tolist(), polar.sector_of(angle), wide)
        centre = None if chosen is None else (chosen + 0.5) * polar.alpha_rad
        assert got == (*want, centre), trial
        np.testing.assert_array_equal(inputs, want_inputs)
        np.testing.assert_array_equal(bits, want_bits)
        free_found += centre is not None
        none_free += centre is None
    assert free_found > 100 and none_free > 50  # both answers were exercised

# ------------------------------------------------------------------ smoothing
@pytest.mark.parametrize(("n_sectors", "l_", "normalise"),
                         [(72, 5, True), (72, 3, False), (36, 5, True), (8, 5, True)])
def test_smoothing_kernel_is_the_dense_row_by_row_dot_product(n_sectors: int, l_: int,
                                                                normalise: bool) -> None:
    vfh = VfhParams(sector_deg=360.0 / n_sectors, smoothing_l=l_, smoothing_normalise=normalise)
    polar = PolarHistogram(vfh)
    matrix = polar._smoother
    rng = np.random.default_rng(n_sectors + l_)
    worst = 0.0
    for _ in range(200):
        pod = rng.uniform(0.0, 3000.0, n_sectors) * (rng.random(n_sectors) < 0.4)
        got = polar.smooth(pod)
        # the obvious form: each row of (2.24)'s matrix times pod, column after column
        dense = np.array([sum(matrix[k, j] * pod[j] for j in range(n_sectors))
                          for k in range(n_sectors)])
        np.testing.assert_array_equal(got, dense)
        np.testing.assert_array_equal(polar.smooth_unchecked(pod), got)
        # and the BLAS matmul it replaced, which sums in another order: last bits only
        blas = matrix @ pod
        worst = max(worst, float(np.max(np.abs(got - blas) / np.maximum(np.abs(blas), 1.0))))
    assert worst < 1e-14


def test_update_window_density_gives_the_polar_stages_of_its_window() -> None:
    rng = np.random.default_rng(7)
    grid, polar = HistogramGrid(VFH, RobotParams()), PolarHistogram(VFH)
    twin = HistogramGrid(VFH, RobotParams())
    occupied = 0
    walls = np.round(rng.uniform(0.3, 1.5, 16), 2)  # the same echoes build up certainty
    for k in range(60):
        # creeping along, then a jump that scrolls the grid
        x, y, heading = 0.01 * k + 9.0 * (k >= 40), 0.005 * k, 0.3 + 0.01 * k
        ranges = walls + rng.normal(0.0, 0.02, 16)
        ranges[rng.random(16) < 0.1] = math.inf
        cutoff = None if k % 3 else float(rng.uniform(0.2, 2.0))
        window, origin, pod, spod, binary = grid.update_window_density(
            x, y, heading, ranges.tolist(), polar, cutoff)
        want_window, want_origin = twin.update_and_window(x, y, heading, ranges.tolist())
        np.testing.assert_array_equal(window, want_window)
        assert origin == want_origin
        np.testing.assert_array_equal(pod, polar.pod(want_window, cutoff))
        np.testing.assert_array_equal(spod, polar.smooth(pod))
        np.testing.assert_array_equal(binary, polar.binary(spod))
        assert binary.dtype == bool and window.dtype == np.uint8
        occupied += int(binary.any())
    assert occupied > 10


def test_speed_law_kernel_is_bit_identical_to_the_python_form() -> None:
    rng = np.random.default_rng(13)
    robot, steering = RobotParams(), SteeringParams()
    moving = 0
    for trial in range(5000):
        n = int(rng.choice([72, 36, 8, 4]))
        vfh = VfhParams(sector_deg=360.0 / n, threshold=float(rng.choice([100.0, 500.0])))
        spod = rng.uniform(0.0, 3000.0, n) * (rng.random(n) < 0.5)
        heading = float(rng.uniform(-2 * math.pi, 2 * math.pi))
        steer = heading + float(rng.normal(0.0, 0.6))
        if trial % 7 == 0:
            heading = int(rng.integers(-n, n)) * 2 * math.pi / n  # on a sector border
        want = speed_law_unchecked(spod, heading, steer, robot, vfh, steering)
        got = speed_law_kernel(spod, heading, steer, *speed_law_constants(robot, vfh, steering))
        assert got == want, (trial, got, want)
        moving += want > 0.0
    assert moving > 1000


def test_valley_centre_is_sector_of_valley_and_centre_in_turn() -> None:
    polar = PolarHistogram(VFH)
    rng = np.random.default_rng(14)
    for trial in range(2000):
        occupied = rng.random(VFH.n_sectors) < (0.3, 0.7, 0.95, 1.0)[trial % 4]
        angle = float(rng.uniform(-7.0, 7.0))
        if trial % 9 == 0:
            angle = int(rng.integers(-80, 80)) * polar.alpha_rad  # on a sector border
        wide = int(rng.integers(1, 20))
        chosen = select_valley_list(occupied.tolist(), polar.sector_of(angle), wide)
        want = None if chosen is None else polar.sector_centre_rad(chosen)
        assert polar.valley_centre_rad(occupied, angle, wide) == want
