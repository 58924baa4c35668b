"""VFH: HIMM grid, polar histogram (2.20-2.24), robot-relative wedges and valley selection."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.params import RobotParams, VfhParams
from nav.types import Pose2D
from nav.vfh import (
    HistogramGrid,
    PolarHistogram,
    VfhInputError,
    sector_bits,
    sector_occupancy,
    select_valley,
)

NONE = (math.inf,) * 8
ALL = (True,) * 8
OFF = (False,) * 8


def only(index: int, value: float) -> tuple[float, ...]:
    values = list(NONE)
    values[index] = value
    return tuple(values)


def flag(index: int) -> tuple[bool, ...]:
    return tuple(i == index for i in range(8))


# Sensor 3 looks straight ahead in these tests; the others point elsewhere and are switched off.
AXES = tuple(math.radians(a) for a in (-90, -60, -30, 0, 30, 60, 90, 120))
ROBOT = RobotParams(sonar_angles_rad=AXES, ir_angles_rad=AXES)  # radius 0.2 m: sensors at 0.2 m
AT_ORIGIN = Pose2D(0.05, 0.05, 0.0)  # centre of world cell (0, 0)


# ------------------------------------------------------------------ polar histogram (2.20-2.24)
def test_pod_of_one_cell_is_c_squared_times_a_minus_b_d_in_its_sector():
    vfh = VfhParams(window_cells=5, grid_cells=10, cell_m=0.1)
    polar = PolarHistogram(vfh)
    window = np.array([[0, 0, 0, 0, 0],    # row 0: y = -0.2 m
                       [0, 0, 0, 0, 0],
                       [0, 0, 0, 0, 0],    # row 2: the VCP's row
                       [0, 0, 0, 0, 7],    # row 3: y = +0.1 m; col 4: x = +0.2 m
                       [0, 0, 0, 0, 0]], dtype=np.uint8)
    pod = polar.pod(window)
    # a = 10, b = a / d_max with d_max = sqrt(2) * (5 - 1) / 2 * 0.1 m
    d_max = math.sqrt(2.0) * 2 * 0.1
    d = math.hypot(0.2, 0.1)
    expected = 7 ** 2 * (10.0 - (10.0 / d_max) * d)  # = 102.62
    k = int(math.degrees(math.atan2(0.1, 0.2)) / 5.0)  # 26.57 deg -> sector 5
    assert k == 5
    assert pod[5] == pytest.approx(expected)
    assert pod.shape == (72,)
    assert np.count_nonzero(pod) == 1


def test_pod_sectors_follow_atan2_wrapped_to_0_2pi_and_far_corner_weighs_zero():
    vfh = VfhParams(window_cells=5, grid_cells=10, cell_m=0.1)
    polar = PolarHistogram(vfh)
    window = np.zeros((5, 5), dtype=np.uint8)
    window[1, 2] = 2   # straight below the VCP: beta = 270 deg -> sector 54
    window[4, 0] = 15  # far corner, d = d_max: weight a - b d_max = 0
    window[2, 2] = 15  # the VCP itself has no direction and is where the robot stands
    pod = polar.pod(window)
    expected = 4 * (10.0 - 10.0 / (math.sqrt(2.0) * 0.2) * 0.1)
    assert pod[54] == pytest.approx(expected)
    assert pod.sum() == pytest.approx(expected)


def test_smoothing_a_delta_gives_weights_1_to_l_to_1_over_2l_plus_1_with_wrap_around():
    polar = PolarHistogram(VfhParams())  # l = 5, 72 sectors
    pod = np.zeros(72)
    pod[1] = 1.0
    spod = polar.smooth(pod)
    expected = np.zeros(72)
    for offset, weight in zip(range(-4, 5), (1, 2, 3, 4, 5, 4, 3, 2, 1), strict=True):
        expected[(1 + offset) % 72] = weight / 11.0
    np.testing.assert_allclose(spod, expected)
    assert spod[69] == pytest.approx(1 / 11) and spod[71] == pytest.approx(3 / 11)


def test_smoothing_without_normalisation_keeps_the_raw_weights():
    polar = PolarHistogram(VfhParams(smoothing_normalise=False, smoothing_l=3))
    pod = np.zeros(72)
    pod[71] = 2.0
    spod = polar.smooth(pod)
    assert spod[71] == pytest.approx(6.0)
    assert spod[0] == pytest.approx(4.0) and spod[70] == pytest.approx(4.0)
    assert spod[1] == pytest.approx(2.0) and spod[69] == pytest.approx(2.0)
    assert spod[2] == 0.0 and spod[68] == 0.0


def test_binary_is_spod_above_threshold():
    polar = PolarHistogram(VfhParams(threshold=500.0))
    spod = np.zeros(72)
    spod[[3, 4]] = (500.0, 500.1)
    binary = polar.binary(spod)
    assert binary.dtype == bool
    assert list(np.flatnonzero(binary)) == [4]


def test_polar_histogram_rejects_a_window_of_the_wrong_shape():
    polar = PolarHistogram(VfhParams())
    with pytest.raises(VfhInputError, match="window: must have shape"):
        polar.pod(np.zeros((5, 5)))


# ------------------------------------------------------------------ HIMM grid
def test_window_is_centred_on_the_robot_cell_with_exact_origin():
    grid = HistogramGrid(VfhParams(), ROBOT)
    grid.reset((0.0, 0.0))
    cells, origin = grid.window(0.05, 0.05)
    assert cells.shape == (33, 33) and cells.dtype == np.uint8
    assert origin == pytest.approx((-1.6, -1.6))


def test_sonar_reading_straight_ahead_increments_hit_cell_by_3_and_decrements_before_it():
    grid = HistogramGrid(VfhParams(), ROBOT)
    grid.reset((0.0, 0.0))
    # Sensor 3 sits at x = 0.25 m. A first echo at 0.5 m -> x = 0.75 m: cell ix = 7.
    grid.update(AT_ORIGIN, only(3, 0.5), flag(3), NONE, OFF)
    assert grid.certainty_at(0.75, 0.05) == 3
    # An echo at 1.0 m -> x = 1.25 m: cell 12 gets +3, the cells before it (7 among them) -1.
    grid.update(AT_ORIGIN, only(3, 1.0), flag(3), NONE, OFF)
    assert grid.certainty_at(1.25, 0.05) == 3
    assert grid.certainty_at(0.75, 0.05) == 2
    grid.update(AT_ORIGIN, only(3, 1.0), flag(3), NONE, OFF)
    assert grid.certainty_at(1.25, 0.05) == 6
    assert grid.certainty_at(0.75, 0.05) == 1
    # Nothing off the axis or beyond the echo changed, and the window shows the same cells.
    cells, _ = grid.window(0.05, 0.05)
    assert cells[16, 16 + 12] == 6 and cells[16, 16 + 7] == 1
    assert np.count_nonzero(cells) == 2


def test_certainty_clamps_at_certainty_max():
    grid = HistogramGrid(VfhParams(), ROBOT)
    for _ in range(7):  # 7 x 3 = 21 > 15
        grid.update(AT_ORIGIN, only(3, 0.5), flag(3), NONE, OFF)
    assert grid.certainty_at(0.75, 0.05) == 15


def test_no_echo_decrements_along_the_axis_up_to_max_range_without_increment():
    grid = HistogramGrid(VfhParams(), ROBOT)
    grid.update(AT_ORIGIN, only(3, 2.5), flag(3), NONE, OFF)  # x = 2.75 m: cell 27
    assert grid.certainty_at(2.75, 0.05) == 3
    grid.update(AT_ORIGIN, NONE, flag(3), NONE, OFF)  # inf: nothing within 3 m
    assert grid.certainty_at(2.75, 0.05) == 2
    assert np.count_nonzero(grid.grid) == 1
    # A finite range beyond the maximum is also "no echo": it only decrements.
    grid.update(AT_ORIGIN, only(3, 3.4), flag(3), NONE, OFF)
    assert grid.certainty_at(2.75, 0.05) == 1
    assert grid.certainty_at(3.65, 0.05) == 0


def test_ir_and_sonar_update_the_same_grid():
    grid = HistogramGrid(VfhParams(), ROBOT)
    # Both hit 0.5 m on the same axis: one cell, +3 from each sensor type.
    grid.update(AT_ORIGIN, only(3, 0.5), flag(3), only(3, 0.5), flag(3))
    assert grid.certainty_at(0.75, 0.05) == 6
    # IR alone (sensor 4 at +30 deg) writes into the same grid.
    grid.update(AT_ORIGIN, NONE, OFF, only(4, 0.4), flag(4))
    x = 0.05 + 0.6 * math.cos(math.radians(30))
    y = 0.05 + 0.6 * math.sin(math.radians(30))
    assert grid.certainty_at(x, y) == 3
    # A sonar miss along an IR hit nets +3 - 1.
    grid.update(AT_ORIGIN, NONE, flag(3), only(3, 0.5), flag(3))
    assert grid.certainty_at(0.75, 0.05) == 8


def test_ir_uses_its_own_increment_and_short_range():
    grid = HistogramGrid(VfhParams(ir_increment=5, ir_decrement=2), ROBOT)
    grid.update(AT_ORIGIN, NONE, OFF, only(3, 0.5), flag(3))
    assert grid.certainty_at(0.75, 0.05) == 5
    grid.update(AT_ORIGIN, NONE, OFF, NONE, flag(3))  # IR no echo: -2 up to 0.8 m
    assert grid.certainty_at(0.75, 0.05) == 3
    grid.update(AT_ORIGIN, NONE, OFF, only(3, 0.9), flag(3))  # beyond IR max range: no echo
    assert grid.certainty_at(1.15, 0.05) == 0
    assert grid.certainty_at(0.75, 0.05) == 1


def test_nan_negative_and_flagged_invalid_readings_change_nothing():
    grid = HistogramGrid(VfhParams(), ROBOT)
    grid.update(AT_ORIGIN, only(3, 0.5), flag(3), NONE, OFF)
    before = grid.grid.copy()
    grid.update(AT_ORIGIN, only(3, math.nan), ALL, only(3, -1.0), ALL)
    grid.update(AT_ORIGIN, only(3, 1.0), OFF, only(3, 0.3), OFF)
    np.testing.assert_array_equal(grid.grid, before)


def test_bad_update_input_names_the_field():
    grid = HistogramGrid(VfhParams(), ROBOT)
    with pytest.raises(VfhInputError, match="sonar_range_m"):
        grid.update(AT_ORIGIN, (1.0,) * 7, ALL, NONE, ALL)
    with pytest.raises(VfhInputError, match="ir_valid"):
        grid.update(AT_ORIGIN, NONE, ALL, NONE, None)
    with pytest.raises(VfhInputError, match="pose"):
        grid.update(Pose2D(math.nan, 0.0, 0.0), NONE, ALL, NONE, ALL)
    with pytest.raises(VfhInputError, match="sonar_range_m"):
        grid.update(AT_ORIGIN, ("far",) * 8, ALL, NONE, ALL)
    with pytest.raises(VfhInputError, match="pose"):
        grid.update(Pose2D(1e300, 0.0, 0.0), NONE, ALL, NONE, ALL)
    with pytest.raises(VfhInputError, match="window position"):
        grid.window(0.0, 1e300)
    # An absurdly long range is simply "no echo", without warnings.
    grid.update(AT_ORIGIN, only(3, 1e300), ALL, NONE, ALL)
    assert not grid.grid.any()


def test_rotated_robot_puts_the_hit_on_the_rotated_axis():
    grid = HistogramGrid(VfhParams(), ROBOT)
    pose = Pose2D(0.05, 0.05, math.pi / 2)  # facing +y: sensor 3 points up
    grid.update(pose, only(3, 0.5), flag(3), NONE, OFF)
    assert grid.certainty_at(0.05, 0.75) == 3
    assert grid.certainty_at(0.75, 0.05) == 0


def test_grid_scrolls_and_keeps_obstacles_at_their_world_coordinates():
    grid = HistogramGrid(VfhParams(), ROBOT)  # 161 cells: +/-8 m, scrolls 33 cells from edge
    grid.reset((0.0, 0.0))
    grid.update(AT_ORIGIN, only(3, 0.5), flag(3), NONE, OFF)
    origin_before = grid.origin_cell
    assert origin_before == (-80, -80)
    for step in range(1, 13):  # drive 6 m along +x with the sensors off
        grid.update(Pose2D(0.05 + 0.5 * step, 0.05, 0.0), NONE, OFF, NONE, OFF)
    assert grid.origin_cell != origin_before  # it scrolled
    assert grid.origin_cell[0] > origin_before[0]
    assert grid.certainty_at(0.75, 0.05) == 3
    assert np.count_nonzero(grid.grid) == 1
    # Back near the obstacle, the window shows it in the same place relative to the robot.
    cells, origin = grid.window(0.05, 0.05)
    assert origin == pytest.approx((-1.6, -1.6))
    assert cells[16, 23] == 3


def test_far_from_the_grid_the_content_is_dropped_and_negative_worlds_work():
    grid = HistogramGrid(VfhParams(), ROBOT)
    grid.update(AT_ORIGIN, only(3, 0.5), flag(3), NONE, OFF)
    far = Pose2D(-40.05, -30.05, math.pi)
    grid.update(far, only(3, 0.5), flag(3), NONE, OFF)  # facing -x: hit at x = -40.75
    assert grid.certainty_at(-40.75, -30.05) == 3
    assert grid.certainty_at(0.75, 0.05) == 0  # dropped: more than a grid away


# ------------------------------------------------------------------ robot-relative wedges (3.1)
def wall_ahead_window(distance_cells: int, certainty: int = 15) -> np.ndarray:
    window = np.zeros((33, 33), dtype=np.uint8)
    window[15:18, 16 + distance_cells] = certainty  # 3 cells: dy = -0.1, 0, +0.1 m
    return window


def test_obstacle_straight_ahead_at_half_a_metre_lights_wedges_3_and_4_only():
    vfh = VfhParams()
    bits = sector_bits(wall_ahead_window(5), 0.0, 0.8, vfh)
    assert list(bits) == [0, 0, 0, 1, 1, 0, 0, 0]


def test_wedge_density_nearest_distance_and_threshold_by_hand():
    vfh = VfhParams()
    occupancy = sector_occupancy(wall_ahead_window(5), 0.0, 0.8, vfh)
    b = 10.0 / vfh.d_max_m
    d_side = math.hypot(0.5, 0.1)
    # wedge 3 (-22.5..0 deg) holds the cell at -11.3 deg; wedge 4 (0..22.5) those at 0 and +11.3
    assert occupancy.density[3] == pytest.approx(225 * (10 - b * d_side))
    assert occupancy.density[4] == pytest.approx(225 * (10 - b * 0.5) + 225 * (10 - b * d_side))
    assert occupancy.nearest_m[4] == pytest.approx(0.5)
    assert occupancy.nearest_m[3] == pytest.approx(d_side)
    assert math.isinf(occupancy.nearest_m[0])
    # threshold: one cell of certainty wedge_min_certainty (5) at the radius
    assert occupancy.threshold == pytest.approx(25 * (10 - b * 0.8))


def test_one_certain_cell_inside_the_radius_counts_a_weak_one_does_not():
    vfh = VfhParams()
    window = np.zeros((33, 33), dtype=np.uint8)
    window[16 + 7, 16 + 1] = 15  # d = 0.707 m at +81.9 deg: wedge 7 (67.5..90)
    window[16 - 7, 16 + 1] = 4   # d = 0.707 m at -81.9 deg: wedge 0, certainty 4 < 5
    window[16 - 3, 16 + 5] = 15  # d = 0.583 m at -31.0 deg: wedge 2 (-45..-22.5)
    assert list(sector_bits(window, 0.0, 0.6, vfh)) == [0, 0, 1, 0, 0, 0, 0, 0]
    assert list(sector_bits(window, 0.0, 0.75, vfh)) == [0, 0, 1, 0, 0, 0, 0, 1]
    # by hand: the weak cell's density 4^2 (a - b 0.707) is below 5^2 (a - b 0.75)
    b = 10.0 / vfh.d_max_m
    assert 16 * (10 - b * math.hypot(0.1, 0.7)) < 25 * (10 - b * 0.75)
    # turned 20 deg left: the cells sit at +61.9 (wedge 6) and -51.0 deg (wedge 1)
    assert list(sector_bits(window, math.radians(20), 0.75, vfh)) == [0, 1, 0, 0, 0, 0, 1, 0]


def test_obstacle_outside_the_radius_or_behind_gives_no_bits():
    vfh = VfhParams()
    assert not sector_bits(wall_ahead_window(10), 0.0, 0.8, vfh).any()  # 1.0 m > 0.8 m
    assert not sector_bits(wall_ahead_window(5), math.pi, 0.8, vfh).any()  # behind the robot
    # The collision margin enlarges the radius.
    assert sector_bits(wall_ahead_window(10), 0.0, 0.8,
                       VfhParams(collision_margin_m=0.25)).any()


def test_heading_wraps_for_wedges():
    polar = PolarHistogram(VfhParams())
    a = polar.sector_occupancy(wall_ahead_window(5), 0.0, 0.8).bits
    b = polar.sector_occupancy(wall_ahead_window(5), 4 * math.pi, 0.8).bits
    np.testing.assert_array_equal(a, b)


# ------------------------------------------------------------------ valley selection
def blocked(*ranges: tuple[int, int]) -> np.ndarray:
    occupied = np.zeros(72, dtype=bool)
    for start, stop in ranges:
        occupied[start:stop + 1] = True
    return occupied


def test_free_target_is_kept():
    assert select_valley(blocked((30, 40)), 5, VfhParams()) == 5


def test_all_occupied_gives_none():
    assert select_valley(np.ones(72, dtype=bool), 5, VfhParams()) is None


def test_wide_valley_steers_half_s_max_from_its_near_border():
    # occupied 62..71 and 0..9 around the target 0; free 10..61 (52 sectors > s_max = 18)
    binary = blocked((0, 9), (62, 71))
    assert select_valley(binary, 0, VfhParams()) == 10 + 9  # 10 is 10 away, 61 is 11 away


def test_narrow_valley_steers_to_its_centre():
    binary = ~blocked((20, 25))  # only 20..25 free: 6 sectors
    assert select_valley(binary, 0, VfhParams()) == 22  # centre of 20..25, rounded toward 20
    binary = ~blocked((50, 55))  # nearest border 55 is 17 clockwise from 0
    assert select_valley(binary, 0, VfhParams()) == 53


def test_wide_valley_clockwise_and_tie_goes_counter_clockwise():
    binary = blocked((5, 40))  # free 41..71, 0..4: target 20 is 21 from 41 and 16 from 4
    assert select_valley(binary, 20, VfhParams()) == (4 - 9) % 72
    binary = blocked((10, 30))  # target 20: 31 and 9 both 11 away
    assert select_valley(binary, 20, VfhParams()) == 31 + 9


def test_select_valley_rejects_bad_input():
    with pytest.raises(VfhInputError, match="target_sector"):
        select_valley(np.zeros(72, dtype=bool), 72, VfhParams())
    with pytest.raises(VfhInputError, match="binary"):
        select_valley(np.zeros(10, dtype=bool), 0, VfhParams())


def reference_himm(grid: HistogramGrid, pose: Pose2D, ranges: list[float], valid: list[bool],
                   vfh: VfhParams, robot: RobotParams) -> dict[tuple[int, int], int]:
    """Per-reading HIMM written plainly: world cell -> summed change for one update."""
    change: dict[tuple[int, int], int] = {}
    axes = list(robot.sonar_angles_rad) + list(robot.ir_angles_rad)
    for i, (r, ok) in enumerate(zip(ranges, valid, strict=True)):
        if not ok or not r >= 0.0:
            continue
        sonar = i < 8
        max_r = robot.sonar_max_range_m if sonar else robot.ir_max_range_m
        inc = vfh.sonar_increment if sonar else vfh.ir_increment
        dec = vfh.sonar_decrement if sonar else vfh.ir_decrement
        angle = pose.heading_rad + axes[i]
        sx = pose.x_m + robot.sensor_offset_m * math.cos(angle)
        sy = pose.y_m + robot.sensor_offset_m * math.sin(angle)
        # Walk back from the far end (the echo, or the maximum range) every half cell.
        hit = r <= max_r
        far = r if hit else max_r
        far_cell = grid.world_cell(sx + far * math.cos(angle), sy + far * math.sin(angle))
        change[far_cell] = change.get(far_cell, 0) + (inc if hit else -dec)
        seen = {far_cell}
        for k in range(1, 10_000):
            t = far - k * vfh.cell_m / 2
            if t < -1e-9:
                break
            cell = grid.world_cell(sx + t * math.cos(angle), sy + t * math.sin(angle))
            if cell not in seen:  # each cell once; the echo cell never decremented
                seen.add(cell)
                change[cell] = change.get(cell, 0) - dec
    return change


@pytest.mark.parametrize("grid_cells, spread_m, sonar_max_m", [(161, 1.0, 3.0), (66, 0.0, 4.0)])
def test_vectorised_update_matches_a_plain_per_reading_himm(grid_cells, spread_m, sonar_max_m):
    # 161 cells: rays always inside the grid; 66 cells (+/-3.3 m around the fixed robot) with a
    # 4 m sonar: rays leave the grid and are clipped.
    vfh, robot = VfhParams(grid_cells=grid_cells), RobotParams(sonar_max_range_m=sonar_max_m)
    grid = HistogramGrid(vfh, robot)
    grid.reset((0.05, 0.05))
    rng = np.random.default_rng(7)
    expected: dict[tuple[int, int], int] = {}
    for _ in range(60):
        xy = 0.05 + rng.uniform(-spread_m, spread_m, 2)
        pose = Pose2D(float(xy[0]), float(xy[1]), rng.uniform(-math.pi, math.pi))
        ranges = list(rng.uniform(0.0, 3.5, 16))
        for i in rng.choice(16, 3, replace=False):
            ranges[i] = (math.inf, math.nan, -0.5)[int(rng.integers(3))]
        valid = [bool(v) for v in rng.random(16) > 0.1]
        for cell, delta in reference_himm(grid, pose, ranges, valid, vfh, robot).items():
            expected[cell] = min(max(expected.get(cell, 0) + delta, 0), vfh.certainty_max)
        grid.update(pose, ranges[:8], valid[:8], ranges[8:], valid[8:])
    ox, oy = grid.origin_cell
    inside = {c: v for c, v in expected.items()
              if 0 <= c[0] - ox < grid_cells and 0 <= c[1] - oy < grid_cells}
    assert (len(inside) < len(expected)) == (grid_cells == 66)  # the small grid clipped rays
    for (ix, iy), value in inside.items():
        assert grid.grid[iy - oy, ix - ox] == value, (ix, iy)
    assert np.count_nonzero(grid.grid) == sum(1 for v in inside.values() if v)
    assert np.count_nonzero(grid.grid) > 50  # the stream really built a map


def test_float_windows_work_and_nan_is_rejected():
    polar = PolarHistogram(VfhParams())
    window = wall_ahead_window(5).astype(float)
    np.testing.assert_allclose(polar.pod(window), polar.pod(wall_ahead_window(5)))
    window[0, 0] = math.nan
    with pytest.raises(VfhInputError, match="window: certainty values must be finite"):
        polar.pod(window)


def test_free_path_along_the_heading_by_hand():
    vfh = VfhParams()
    polar = PolarHistogram(vfh)
    window = np.zeros((33, 33), dtype=np.uint8)
    # one certain cell 1.0 m straight ahead (+x) and 0.1 m to the left of the VCP's cell centre
    window[16 + 1, 16 + 10] = 15
    half_width = 0.3
    expected = 1.0 - math.sqrt(half_width**2 - 0.1**2)  # where the corridor's edge touches it
    assert polar.free_path_m(window, 0.0, half_width, 5) == pytest.approx(expected)
    # heading 90 deg: the cell is 1 m to the right, outside the corridor
    assert polar.free_path_m(window, math.pi / 2, half_width, 5) == math.inf
    # below the certainty threshold it does not count
    window[17, 26] = 4
    assert polar.free_path_m(window, 0.0, half_width, 5) == math.inf
