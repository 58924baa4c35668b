"""Round 2 of the navigator's speed work against plain references written out here.

- HistogramGrid.update_window_density (one kernel: HIMM, window, POD, smoothing, binary) with
  its packed tables, its ranges as a list or as the tuple itself (the kernel's tuple form), the HIMM walk that stops at the first sample behind the sensor and the
  window pass that skips empty rows: bit-identical to the per-sample HIMM loop of
  test_equivalence.reference_himm, the window cut from that grid, the bincount POD and the
  dense smoothing matrix.
- SteeringNetwork.forward_pattern (the navigator's network call, memoised per input pattern):
  bit-identical to forward, which itself matches the sigmoid equations to rounding.
- The Localizer's usual EKF cycle (no GPS) as one kernel, _ekf_predict_compass: bit-identical
  to Localizer._predict then Localizer._compass, which test_equivalence_localization checks
  against the textbook matrix EKF.
- The heading controller's arithmetic as one kernel (wheel_speeds_kernel): bit-identical to
  the Python form it replaced, kept here.
- The sensor axis vectors of both grid update paths (_ray_directions): libm's cos, within an
  ulp of numpy's cos (the same bits on this machine).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from nav.geometry import wrap_to_pi
from nav.localization import Localizer, _ekf_predict_compass
from nav.neural import MAX_MEMO_PATTERNS, SteeringNetwork
from nav.params import LocalizationParams, RobotParams, SteeringParams, VfhParams
from nav.steering import motion_command_unchecked
from nav.types import MotionCommand, Pose2D
from nav.vfh import HistogramGrid, PolarHistogram
from nav.vfh_kernels import _ray_directions
from tests.nav.test_equivalence import reference_himm
from tests.nav.test_equivalence_localization import CLOCK_HZ, RECEIVERS, _frames
from tests.nav.test_kernels import numpy_pod

VFH = VfhParams()
ROBOT = RobotParams()


def dense_smooth(polar: PolarHistogram, pod: np.ndarray) -> np.ndarray:
    """(2.24) as the dense circulant matrix, row by row, column after column."""
    matrix = polar._smoother
    n = polar.n_sectors
    return np.array([sum(matrix[k, j] * pod[j] for j in range(n)) for k in range(n)])


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("container", [list, tuple])  # a tuple: the navigator's healthy frame
def test_update_window_density_matches_the_plain_references(seed: int, container) -> None:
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
            pose.x_m, pose.y_m, pose.heading_rad, container(ranges.tolist()), polar, cutoff)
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
    for _round in range(2):  # the first round fills the memo, the second reads it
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


# ------------------------------------------------------------------ the EKF cycle in one kernel
STATE_SLOTS = ("_x", "_y", "_th", "_p00", "_p01", "_p02", "_p11", "_p12", "_p22")


def random_state(rng: np.random.Generator) -> tuple[float, ...]:
    """A pose (headings near the +-pi seam too) and an SPD covariance, as floats."""
    heading = float(rng.choice([rng.uniform(-math.pi, math.pi), math.pi - 1e-3, -math.pi]))
    root = rng.normal(0.0, 0.05, (3, 3))
    cov = root @ root.T + np.diag(rng.uniform(1e-6, 1e-3, 3))
    return (float(rng.uniform(-5, 5)), float(rng.uniform(-5, 5)), heading,
            float(cov[0, 0]), float(cov[0, 1]), float(cov[0, 2]), float(cov[1, 1]),
            float(cov[1, 2]), float(cov[2, 2]))


def test_ekf_kernel_is_bit_identical_to_predict_then_compass() -> None:
    loc = Localizer(LocalizationParams(), RobotParams(), "ekf")
    rng = np.random.default_rng(21)
    used = gated = still = 0
    for trial in range(3000):
        state = random_state(rng)
        d_left, d_right = (float(v) for v in rng.normal(0.0, 0.03, 2))
        if trial % 10 == 0:
            d_left = d_right = 0.0  # standing still: no prediction
        kind = trial % 7
        compass = {0: math.nan, 1: math.inf}.get(kind, state[2] + float(rng.normal(0, 0.1)))
        if kind == 2:
            compass = state[2] + math.pi * 0.9  # a far-off reading: gated out
        for name, value in zip(STATE_SLOTS, state, strict=True):
            setattr(loc, name, value)
        if d_left != 0.0 or d_right != 0.0:
            loc._predict(d_left, d_right)
        want_used = loc._compass(compass)
        want = tuple(getattr(loc, name) for name in STATE_SLOTS)
        cov = np.full((3, 3), np.nan)
        got = _ekf_predict_compass(*state, d_left, d_right, loc._wheelbase_m,
                                   loc._two_wheelbase_m, loc._inv_wheelbase,
                                   loc._odo_var_per_m, compass, loc._compass_var,
                                   loc._gate_chi2, cov)
        assert got[:9] == want, trial  # every float to the last bit
        assert got[9] is want_used
        np.testing.assert_array_equal(cov, loc._cov_array())
        assert all(type(v) is float for v in got[:9])
        used += want_used
        gated += kind == 2 and not want_used
        still += d_left == d_right == 0.0
    assert used > 1000 and gated > 100 and still > 100


def test_ekf_kernel_by_hand_straight_drive_no_compass() -> None:
    """From (0, 0, 0) with P = diag(1e-4, 1e-4, 1e-4), both wheels 0.1 m: x = 0.1, heading 0;
    F = [[1, 0, 0], [0, 1, 0.1], [0, 0, 1]] adds 0.1 * 1e-4 to P12 and 0.01 * 1e-4 to P11; the
    wheels' columns G = (0.5, +-0.1 / 2w, +-1 / w) add 2 q (0.1 / 2w) / w to P12 and cancel in
    P01 and P02."""
    loc = Localizer(LocalizationParams(), RobotParams(), "ekf")
    w, var = loc._wheelbase_m, loc._odo_var_per_m
    cov = np.full((3, 3), np.nan)
    got = _ekf_predict_compass(0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 1e-4, 0.0, 1e-4, 0.1, 0.1, w,
                               2 * w, 1 / w, var, math.nan, loc._compass_var, loc._gate_chi2,
                               cov)
    x, y, th, p00, p01, p02, p11, p12, p22, used = got
    assert (x, y, th, used) == (0.1, 0.0, 0.0, False)
    q = var * 0.1  # each wheel's travel variance
    assert p00 == pytest.approx(1e-4 + 2 * q * 0.25, rel=1e-12)  # both wheels: 0.5 each
    assert p11 == pytest.approx(1e-4 + 1e-2 * 1e-4 + 2 * q * (0.1 / (2 * w)) ** 2, rel=1e-12)
    assert p12 == pytest.approx(0.1 * 1e-4 + 2 * q * (0.1 / (2 * w)) / w, rel=1e-12)
    assert p22 == pytest.approx(1e-4 + 2 * q / w ** 2, rel=1e-12)
    assert p01 == pytest.approx(0.0, abs=1e-18) and p02 == pytest.approx(0.0, abs=1e-18)
    np.testing.assert_array_equal(cov, cov.T)


@pytest.mark.parametrize(("seed", "mode"), [(0, "ekf"), (1, "ekf"), (2, "odometry"),
                                            (3, "reset")])
def test_localizer_kernel_cycle_equals_the_python_cycle(seed: int, mode: str) -> None:
    """The same stream twice: compass readings as floats (the kernel cycle; "reset" mode
    never takes it) and as numpy floats (which take the Python methods): every estimate
    identical to the last bit."""
    params = LocalizationParams(gps_receivers_m=RECEIVERS, gps_counter_clock_hz=CLOCK_HZ)
    fast, plain = Localizer(params, ROBOT, mode), Localizer(params, ROBOT, mode)
    start = Pose2D(1.0, 2.5, 0.3)
    fast.reset(start)
    plain.reset(start)
    for frame in _frames(seed, 800):
        compass = frame.compass_heading_rad
        slow_frame = dataclasses.replace(
            frame, compass_heading_rad=None if compass is None else np.float64(compass))
        a, b = fast.step(frame), plain.step(slow_frame)
        assert (a.pose, a.dead_reckoning_pose) == (b.pose, b.dead_reckoning_pose)
        assert type(a.pose.x_m) is float and type(a.pose.heading_rad) is float
        np.testing.assert_array_equal(a.covariance, b.covariance)
        assert (a.gps_fix, a.gps_residual_m, a.gps_status, a.compass_used) == (
            b.gps_fix, b.gps_residual_m, b.gps_status, b.compass_used)
        assert (a.d_left_m, a.d_right_m, a.gps_excluded_receiver) == (
            b.d_left_m, b.d_right_m, b.gps_excluded_receiver)


# ------------------------------------------------------------------ heading controller kernel
def python_motion_command(heading_rad: float, theta_steer_rad: float, speed_m_s: float,
                          robot: RobotParams, steering: SteeringParams) -> MotionCommand:
    """The Python form the kernel replaced (round 1's motion_command_unchecked), verbatim."""
    error = wrap_to_pi(theta_steer_rad - heading_rad)
    v = min(max(speed_m_s, -robot.max_speed_m_s), robot.max_speed_m_s)
    omega = steering.heading_gain_per_s * error
    omega = min(max(omega, -robot.max_omega_rad_s), robot.max_omega_rad_s)
    half_track = robot.wheelbase_m / 2.0
    left, right = v - omega * half_track, v + omega * half_track
    peak = max(abs(left), abs(right))
    if peak > robot.max_speed_m_s:
        scale = robot.max_speed_m_s / peak
        left, right, v, omega = left * scale, right * scale, v * scale, omega * scale
    return MotionCommand(left, right, v, omega)


def test_motion_command_kernel_is_bit_identical_to_the_python_form() -> None:
    rng = np.random.default_rng(31)
    robot, steering = RobotParams(), SteeringParams()
    scaled = clipped = 0
    for trial in range(5000):
        heading = float(rng.uniform(-4.0, 4.0))
        steer = heading + float(rng.normal(0.0, 1.5))
        speed = float(rng.choice([0.0, robot.max_speed_m_s, rng.uniform(-1.0, 1.0)]))
        if trial % 11 == 0:
            steer = heading + math.pi  # on the wrap seam
        got = motion_command_unchecked(heading, steer, speed, robot, steering)
        want = python_motion_command(heading, steer, speed, robot, steering)
        assert (got.left_m_s, got.right_m_s, got.v_m_s, got.omega_rad_s, got.stop) == (
            want.left_m_s, want.right_m_s, want.v_m_s, want.omega_rad_s, want.stop), trial
        assert all(type(v) is float for v in (got.left_m_s, got.right_m_s, got.v_m_s))
        scaled += abs(want.v_m_s) < abs(min(max(speed, -robot.max_speed_m_s),
                                            robot.max_speed_m_s))
        clipped += abs(want.omega_rad_s) == robot.max_omega_rad_s
    assert scaled > 500 and clipped > 500


def test_motion_command_by_hand() -> None:
    """On course at half speed: both wheels at the speed; a quarter turn left at rest: omega
    clipped to the maximum, wheels +-omega W/2."""
    robot, steering = RobotParams(), SteeringParams()
    straight = motion_command_unchecked(0.3, 0.3, 0.5 * robot.max_speed_m_s, robot, steering)
    assert straight.left_m_s == straight.right_m_s == 0.5 * robot.max_speed_m_s
    assert straight.omega_rad_s == 0.0
    turn = motion_command_unchecked(0.0, math.pi / 2, 0.0, robot, steering)
    omega = min(steering.heading_gain_per_s * math.pi / 2, robot.max_omega_rad_s)
    half = robot.wheelbase_m / 2.0
    peak = omega * half
    scale = min(1.0, robot.max_speed_m_s / peak)
    assert turn.omega_rad_s == pytest.approx(omega * scale, rel=1e-12)
    assert turn.right_m_s == pytest.approx(peak * scale, rel=1e-12)
    assert turn.left_m_s == pytest.approx(-peak * scale, rel=1e-12)


def test_ray_directions_are_the_axes_cosines_and_sines() -> None:
    """Both grid update paths take their axis vectors from _ray_directions: libm's cos of
    heading + axis (row 0) and of heading + axis - pi/2 (row 1, the sine), and within an ulp
    of 1 of numpy's cos (the form it replaced; here the same bits)."""
    grid = HistogramGrid(VFH, ROBOT)
    axes = list(ROBOT.sonar_angles_rad) + list(ROBOT.ir_angles_rad)
    for heading in np.random.default_rng(41).uniform(-4.0, 4.0, 300).tolist() + [0.0, math.pi]:
        dirs = _ray_directions(heading, grid._axes2_rad, grid._ray_floats[3:5], grid._scan)
        assert dirs.shape == (2, 16)
        assert dirs[0].tolist() == [math.cos(heading + a) for a in grid._axes2_rad[0]]
        assert dirs[1].tolist() == [math.cos(heading + a) for a in grid._axes2_rad[1]]
        np.testing.assert_allclose(dirs, np.cos(heading + grid._axes2_rad), rtol=0,
                                   atol=2.3e-16)
        np.testing.assert_allclose(dirs[1], [math.sin(heading + a) for a in axes], atol=1e-15)


def test_network_inputs_and_sector_bits_are_shared_per_pattern() -> None:
    """vfh-nn / paper hand out one read-only (inputs, sector_bits) pair per (kept wedges, PIR
    bits) pattern: the values the kernel wrote, by hand here; PIR bits that are not the
    navigator's shared arrays get copies of their own."""
    from nav.methods import MethodContext, create_method
    from nav.methods.base import HUMAN_BITS_BY_FLAGS, NO_HUMAN_BITS
    from nav.neural import load_network
    from nav.params import NavParams
    from nav.types import frozen_from_dict

    params = NavParams()
    method = create_method("vfh-nn", params, None, None)
    method.network = load_network(params.network)
    polar = PolarHistogram(params.vfh)
    ws, h = params.vfh.window_cells, params.vfh.window_cells // 2
    window = np.zeros((ws, ws), dtype=np.uint8)
    window[h, h + 3] = 15  # one certain cell 0.3 m straight ahead: wedges 3 and 4 (ahead)
    window[h, h + 4] = 15

    def decide(human_bits: np.ndarray):
        ctx = frozen_from_dict(MethodContext, {
            "pose": Pose2D(0.0, 0.0, 0.0), "goal_xy": (5.0, 0.0), "window": window.copy(),
            "pod": np.zeros(72), "spod": np.zeros(72), "binary": np.zeros(72, dtype=bool),
            "human_bits": human_bits, "polar": polar, "dt_s": 0.1, "time_s": 0.0,
            "grid": None, "grid_origin_cell": (0, 0), "previous_command": None})
        return method.decide(ctx)

    first, second = decide(NO_HUMAN_BITS), decide(NO_HUMAN_BITS)
    assert first.sector_bits is second.sector_bits and first.nn_inputs is second.nn_inputs
    assert not first.sector_bits.flags.writeable and not first.nn_inputs.flags.writeable
    bits = first.sector_bits.tolist()
    assert sum(bits) >= 1 and bits[0] == bits[7] == 0.0  # an obstacle ahead, none beside
    assert first.nn_inputs.tolist() == bits + [0.0, 0.0]
    left = decide(HUMAN_BITS_BY_FLAGS[(False, True)])
    assert left.nn_inputs is not first.nn_inputs and left.nn_inputs.tolist()[8:] == [0.0, 1.0]
    own_bits = np.array([1.0, 0.0])  # not one of the navigator's arrays: copies, not shared
    mine, again = decide(own_bits), decide(own_bits)
    assert mine.nn_inputs is not again.nn_inputs and mine.nn_inputs.flags.writeable
    assert mine.nn_inputs.tolist()[8:] == [1.0, 0.0]
    np.testing.assert_array_equal(mine.nn_inputs, again.nn_inputs)
