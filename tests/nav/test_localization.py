"""Indoor GPS (paper 4.1-4.3), compass and the three fusion modes, with numbers worked by hand."""

import math

import numpy as np
import pytest

from nav.localization import (
    LocalizationError,
    Localizer,
    gps_ranges_m,
    horizontal_distances_m,
    trilaterate,
)
from nav.params import LocalizationParams, RobotParams
from nav.types import Pose2D, SensorFrame

ROBOT = RobotParams()
CLOCK_HZ = 340_000.0  # with 340 m/s, one count is exactly 1 mm: counts are easy to write down
RECEIVERS = ((0.0, 0.0, 2.5), (6.0, 0.0, 2.4), (6.0, 5.0, 2.6), (0.0, 5.0, 2.5))


def params(receivers=RECEIVERS, **changes) -> LocalizationParams:
    return LocalizationParams(gps_receivers_m=receivers, gps_counter_clock_hz=CLOCK_HZ, **changes)


def counts_at(x_m, y_m, receivers=RECEIVERS, noise_m=None, rng=None):
    """Time-of-flight counts a transmitter at (x, y) produces: r = sqrt(d^2 + h^2), CS = r CL / c."""
    out = []
    for rx, ry, h in receivers:
        r = math.sqrt((x_m - rx) ** 2 + (y_m - ry) ** 2 + h * h)
        if noise_m is not None:
            r += rng.normal(0.0, noise_m)
        out.append(round(r * CLOCK_HZ / 340.0))
    return tuple(out)


def frame(ticks_left=0, ticks_right=0, compass=None, gps=None, time_s=0.0) -> SensorFrame:
    return SensorFrame(time_s=time_s, ticks_left=ticks_left, ticks_right=ticks_right,
                       sonar_range_m=(math.inf,) * 8, ir_range_m=(math.inf,) * 8,
                       compass_heading_rad=compass, gps_counts=gps)


# --------------------------------------------------------------------------- 4.1, 4.2


def test_gps_ranges_4_1():
    # 13000 counts * 340 m/s / 340000 Hz = 13 m; 1 MHz: 1000 counts = 0.34 m
    r = gps_ranges_m([13000, None, -1, math.nan, 0], CLOCK_HZ, 340.0)
    assert r[0] == pytest.approx(13.0)
    assert np.isnan(r[1:4]).all()
    assert r[4] == 0.0
    assert gps_ranges_m([1000], 1e6, 340.0)[0] == pytest.approx(0.34)


def test_horizontal_distances_4_2():
    # 5-12-13 and 3-4-5 triangles; 11.99 is within the 2 cm tolerance below h = 12 -> d = 0;
    # 11.9 is 10 cm short of the height: invalid, not NaN from a negative root.
    d, valid = horizontal_distances_m(np.array([13.0, 5.0, 11.99, 11.9, math.nan]),
                                      np.array([12.0, 3.0, 12.0, 12.0, 2.0]))
    assert valid.tolist() == [True, True, True, False, False]
    assert d[:3] == pytest.approx([5.0, 4.0, 0.0])


# --------------------------------------------------------------------------- 4.3


def test_trilaterate_three_receivers_circumcentre():
    # (3, 4) is 5 m from (0, 0), (6, 0) and (0, 8): the hypotenuse midpoint of that right triangle
    result = trilaterate(np.array([[0.0, 0.0], [6.0, 0.0], [0.0, 8.0]]), np.array([5.0, 5.0, 5.0]),
                         0.05)
    assert result.ok and result.reason == ""
    assert result.position == pytest.approx((3.0, 4.0))
    assert result.residual_rms_m == pytest.approx(0.0, abs=1e-12)


def test_trilaterate_four_receivers_from_counts():
    # counts computed for (2.5, 1.5) with heights 2.4..2.6 m, quantised to 1 mm
    counts = counts_at(2.5, 1.5)
    ranges = gps_ranges_m(counts, CLOCK_HZ, 340.0)
    heights = np.array([h for _, _, h in RECEIVERS])
    d, valid = horizontal_distances_m(ranges, heights)
    assert valid.all()
    rx = np.array([[x, y] for x, y, _ in RECEIVERS])
    result = trilaterate(rx, d, 0.05, max_residual_m=0.15, heights_m=heights)
    assert result.ok
    assert result.position == pytest.approx((2.5, 1.5), abs=2e-3)
    assert result.residual_rms_m < 1e-3
    assert result.excluded_index is None


def test_spread_ratio_of_a_rectangle():
    # corners of a 4 x 1 rectangle: centred x = +-2, y = +-0.5 -> Sxx = 16, Syy = 1, Sxy = 0,
    # ratio = sqrt(1/16) = 0.25; a square gives 1
    rect = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 1.0], [0.0, 1.0]])
    d = np.hypot(rect[:, 0] - 1.0, rect[:, 1] - 0.5)
    assert trilaterate(rect, d, 0.05).geometry == pytest.approx(0.25)
    assert trilaterate(rect, d, 0.3).reason.startswith("degenerate geometry")
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert trilaterate(square, np.full(4, 0.7), 0.05).geometry == pytest.approx(1.0)


def test_collinear_receivers_rejected():
    rx = np.array([[0.0, 0.0], [2.0, 0.0], [4.0, 0.01]])
    d = np.hypot(rx[:, 0] - 1.0, rx[:, 1] - 2.0)
    result = trilaterate(rx, d, 0.05)
    assert not result.ok
    assert result.position is None
    assert "degenerate geometry" in result.reason


def test_outlier_receiver_left_out():
    rx = np.array([[0.0, 0.0], [6.0, 0.0], [6.0, 5.0], [0.0, 5.0]])
    d = np.hypot(rx[:, 0] - 2.5, rx[:, 1] - 1.5)
    d[2] += 0.8  # multipath on receiver 2
    full = trilaterate(rx, d, 0.05)  # no residual limit: the spoiled fit is returned as is
    assert full.residual_rms_m > 0.15
    result = trilaterate(rx, d, 0.05, max_residual_m=0.15)
    assert result.ok and result.excluded_index == 2
    assert result.position == pytest.approx((2.5, 1.5), abs=1e-9)


def test_large_residual_rejected():
    # all four ranges 0.3 m long around the square's centre: every subset fits the centre with
    # every residual exactly 0.3 m, so no receiver can be blamed
    rx = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
    d = np.full(4, math.sqrt(8.0) + 0.3)
    result = trilaterate(rx, d, 0.05, max_residual_m=0.15)
    assert not result.ok
    assert result.position == pytest.approx((2.0, 2.0))
    assert result.residual_rms_m == pytest.approx(0.3)
    assert result.reason == "residual 0.3 m > 0.15 m"


def test_trilaterate_bad_input():
    with pytest.raises(LocalizationError, match="^receivers_xy:"):
        trilaterate(np.zeros((3, 3)), np.zeros(3), 0.05)
    with pytest.raises(LocalizationError, match="^distances_m:"):
        trilaterate(np.zeros((3, 2)), np.array([1.0, math.nan, 1.0]), 0.05)
    assert trilaterate(np.zeros((2, 2)), np.ones(2), 0.05).reason == "fewer than 3 receivers"


# --------------------------------------------------------------------------- Localizer


def localizer(mode, pose=None, cov=None, **changes) -> Localizer:
    loc = Localizer(params(**changes), ROBOT, mode)
    loc.reset(pose if pose is not None else Pose2D(1.0, 1.0, 0.0), cov)
    loc.step(frame())  # baseline ticks
    return loc


def test_ekf_gps_update_by_hand():
    # P = diag(0.1^2, 0.1^2, 0.05^2), R = 0.03^2: gain k = 0.01 / 0.0109 on each axis
    cov = np.diag([0.01, 0.01, 0.0025])
    loc = localizer("ekf", Pose2D(2.4, 1.6, 0.3), cov)
    est = loc.step(frame(gps=counts_at(2.5, 1.5)))
    assert est.gps_status == "accepted"
    fx, fy = est.gps_fix
    assert (fx, fy) == pytest.approx((2.5, 1.5), abs=2e-3)
    k = 0.01 / (0.01 + 0.03 ** 2)
    assert est.pose.x_m == pytest.approx(2.4 + k * (fx - 2.4))
    assert est.pose.y_m == pytest.approx(1.6 + k * (fy - 1.6))
    assert est.pose.heading_rad == pytest.approx(0.3)  # no cross-covariance: heading untouched
    assert est.covariance[0, 0] == pytest.approx(0.01 * 0.03 ** 2 / 0.0109)
    assert est.covariance[2, 2] == pytest.approx(0.0025)
    # covariance shrinks after the GPS update
    assert np.trace(est.covariance[:2, :2]) < np.trace(cov[:2, :2])


def test_ekf_prediction_straight_by_hand():
    # Straight 1000 ticks (D = 0.0330694 m) at heading 0: F adds D * heading to y; each wheel
    # adds variance k^2 D along its input column (0.5, +-D/(2W), +-1/W).
    k2, width = 0.02 ** 2, ROBOT.wheelbase_m
    d = 2 * math.pi * 0.05 * 1000 / 9500
    cov = np.diag([1e-4, 1e-4, 1e-3])
    loc = localizer("ekf", Pose2D(0.0, 0.0, 0.0), cov)
    est = loc.step(frame(1000, 1000))
    p = est.covariance
    assert p[0, 0] == pytest.approx(1e-4 + 2 * k2 * d * 0.25)
    assert p[1, 1] == pytest.approx(1e-4 + d * d * 1e-3 + 2 * k2 * d * (d / (2 * width)) ** 2)
    assert p[2, 2] == pytest.approx(1e-3 + 2 * k2 * d / width ** 2)
    assert p[1, 2] == pytest.approx(d * 1e-3 + 2 * k2 * d * d / (2 * width ** 2))
    assert p[0, 1] == pytest.approx(0.0, abs=1e-18) and p[0, 2] == pytest.approx(0.0, abs=1e-18)


def test_ekf_prediction_matches_numeric_jacobians():
    # F P F^T + G Q G^T with F, G from central differences of the midpoint model (2.12-2.14)
    from nav.odometry import midpoint_update

    width, k2 = ROBOT.wheelbase_m, 0.02 ** 2
    start = np.array([0.5, -0.2, 0.7])
    cov = np.array([[4e-4, 1e-4, 2e-5], [1e-4, 3e-4, -1e-5], [2e-5, -1e-5, 1e-3]])
    loc = localizer("ekf", Pose2D(*start), cov)
    est = loc.step(frame(800, 2500))
    dl, dr = est.d_left_m, est.d_right_m
    eps = 1e-7
    f = np.zeros((3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = eps
        f[:, j] = (midpoint_update(start + e, dl, dr, width)
                   - midpoint_update(start - e, dl, dr, width)) / (2 * eps)
    g_left = (midpoint_update(start, dl + eps, dr, width)
              - midpoint_update(start, dl - eps, dr, width)) / (2 * eps)
    g_right = (midpoint_update(start, dl, dr + eps, width)
               - midpoint_update(start, dl, dr - eps, width)) / (2 * eps)
    expected = (f @ cov @ f.T + k2 * abs(dl) * np.outer(g_left, g_left)
                + k2 * abs(dr) * np.outer(g_right, g_right))
    assert est.covariance == pytest.approx(expected, rel=1e-6, abs=1e-12)
    assert (est.pose.x_m, est.pose.y_m, est.pose.heading_rad) == pytest.approx(
        tuple(midpoint_update(start, dl, dr, width)))


def test_ekf_compass_update_wraps():
    # heading 179 deg, compass -179 deg: the innovation is +2 deg, not -358 deg
    var_h = 0.05 ** 2
    var_c = LocalizationParams().compass_sigma_rad ** 2
    loc = localizer("ekf", Pose2D(0.0, 0.0, math.radians(179.0)), np.diag([0.01, 0.01, var_h]))
    est = loc.step(frame(compass=math.radians(-179.0)))
    assert est.compass_used
    k = var_h / (var_h + var_c)
    expected = math.radians(179.0) + k * math.radians(2.0)
    expected = (expected + math.pi) % (2 * math.pi) - math.pi
    assert est.pose.heading_rad == pytest.approx(expected)
    assert est.covariance[2, 2] == pytest.approx(var_h * var_c / (var_h + var_c))


def test_ekf_gates_a_far_fix():
    loc = localizer("ekf", Pose2D(0.5, 0.5, 0.0))
    est = loc.step(frame(gps=counts_at(2.5, 1.5)))  # 2.2 m away with sigma ~ 0.036 m
    assert est.gps_status.startswith("rejected: gated")
    assert (est.pose.x_m, est.pose.y_m) == (0.5, 0.5)
    assert est.gps_fix == pytest.approx((2.5, 1.5), abs=2e-3)


def test_reset_mode_replaces_position_and_blends_compass():
    loc = localizer("reset", Pose2D(0.5, 0.5, 0.2))
    est = loc.step(frame(gps=counts_at(2.5, 1.5), compass=0.3))
    assert est.gps_status == "accepted"
    assert (est.pose.x_m, est.pose.y_m) == est.gps_fix
    assert est.pose.heading_rad == pytest.approx(0.2 + 0.3 * 0.1)  # gain 0.3 of the error
    assert est.compass_used
    assert est.covariance[0, 0] == pytest.approx(0.03 ** 2)


def test_odometry_mode_reports_but_ignores_fixes():
    loc = localizer("odometry", Pose2D(0.5, 0.5, 0.2))
    est = loc.step(frame(gps=counts_at(2.5, 1.5), compass=0.3))
    assert est.gps_status == "accepted"
    assert est.pose == Pose2D(0.5, 0.5, 0.2)
    assert not est.compass_used


def test_dead_reckoning_runs_in_parallel():
    loc = localizer("reset", Pose2D(0.0, 0.0, 0.0))
    est = loc.step(frame(1000, 1000, gps=counts_at(2.5, 1.5)))
    step_m = 2 * math.pi * 0.05 * 1000 / 9500
    assert est.d_left_m == pytest.approx(step_m) and est.d_right_m == pytest.approx(step_m)
    assert est.dead_reckoning_pose.x_m == pytest.approx(step_m)
    assert est.pose.x_m == pytest.approx(2.5, abs=2e-3)


def test_outlier_receiver_in_localizer():
    counts = list(counts_at(2.5, 1.5))
    counts[1] += 700  # receiver 1 reads 0.7 m long
    est = localizer("reset").step(frame(gps=tuple(counts)))
    assert est.gps_status == "accepted"
    assert est.gps_excluded_receiver == 1
    assert est.gps_fix == pytest.approx((2.5, 1.5), abs=2e-3)


@pytest.mark.parametrize("gps, status", [
    (None, "none"),
    ((10, None, None, 2800), "rejected: fewer than 3 receivers"),
    ((2600, 2500, 2700), "rejected: expected 4 counts, got 3"),
    ((2600, None, 100, 2700), "rejected: fewer than 3 receivers"),  # 0.1 m < 2.6 m height
])
def test_gps_status_for_bad_counts(gps, status):
    est = localizer("ekf").step(frame(gps=gps))
    assert est.gps_status == status
    assert est.gps_fix is None


def test_negative_and_nan_counts_ignored():
    counts = list(counts_at(2.5, 1.5))
    counts[3] = -5
    est = localizer("reset").step(frame(gps=tuple(counts)))
    assert est.gps_status == "accepted"
    assert est.gps_fix == pytest.approx((2.5, 1.5), abs=2e-3)
    counts[3] = math.nan
    assert localizer("reset").step(frame(gps=tuple(counts))).gps_status == "accepted"


def test_no_receivers_means_no_gps():
    est = localizer("ekf", receivers=()).step(frame(gps=(1000, 1000, 1000)))
    assert est.gps_status == "none"


def test_collinear_receivers_in_localizer():
    line = ((0.0, 0.0, 2.5), (3.0, 0.0, 2.5), (6.0, 0.0, 2.5))
    est = localizer("ekf", receivers=line).step(frame(gps=counts_at(2.0, 1.0, line)))
    assert est.gps_status.startswith("rejected: degenerate geometry")


def test_bad_compass_is_ignored():
    for compass in (math.nan, math.inf):
        est = localizer("ekf", Pose2D(0.0, 0.0, 0.4)).step(frame(compass=compass))
        assert not est.compass_used
        assert est.pose.heading_rad == 0.4
    with pytest.raises(LocalizationError, match="^compass_heading_rad:"):
        localizer("ekf").step(frame(compass="north"))


def test_nan_ticks_raise_naming_the_field():
    loc = localizer("ekf")
    with pytest.raises(LocalizationError, match="^ticks_right:"):
        loc.step(frame(0, math.nan))
    assert issubclass(LocalizationError, ValueError)


def test_bad_construction():
    with pytest.raises(LocalizationError, match="^mode:"):
        Localizer(params(), ROBOT, "kalman")
    with pytest.raises(ValueError, match="gps_sigma_m"):
        Localizer(params(gps_sigma_m=-1.0), ROBOT, "ekf")
    with pytest.raises(LocalizationError, match="^covariance:"):
        Localizer(params(), ROBOT, "ekf").reset(Pose2D(0, 0, 0), -np.eye(3))


# --------------------------------------------------------------------------- simulated run


def simulate_run(seed: int, steps: int = 600):
    """A noisy drive generated here: true path, encoder ticks with a 2 % too-large right wheel
    and slip, a 3-deg compass every step and a GPS fix (1 cm range noise) every 10 steps."""
    rng = np.random.default_rng(seed)
    dt, wheelbase = 0.1, ROBOT.wheelbase_m
    mpt = ROBOT.metres_per_tick
    true_mpt_left, true_mpt_right = mpt, mpt * 1.02  # the real right wheel is 2 % larger
    x, y, th = 1.0, 2.5, 0.0
    tick_l = tick_r = 1000.0
    modulus = 1 << ROBOT.encoder_counter_bits
    truth, frames = [(x, y)], [frame(1000, 1000)]
    for k in range(1, steps + 1):
        t = k * dt
        v, w = 0.3, 0.5 * math.sin(2 * math.pi * t / 15.0)
        dl = (v - 0.5 * wheelbase * w) * dt * (1 + rng.normal(0, 0.01))
        dr = (v + 0.5 * wheelbase * w) * dt * (1 + rng.normal(0, 0.01))
        mid = th + 0.5 * (dr - dl) / wheelbase
        x += 0.5 * (dl + dr) * math.cos(mid)
        y += 0.5 * (dl + dr) * math.sin(mid)
        th += (dr - dl) / wheelbase
        tick_l += dl / true_mpt_left
        tick_r += dr / true_mpt_right
        compass = th + rng.normal(0.0, math.radians(3.0))
        gps = counts_at(x, y, noise_m=0.01, rng=rng) if k % 10 == 0 else None
        frames.append(frame(round(tick_l) % modulus, round(tick_r) % modulus,
                            compass=compass, gps=gps, time_s=t))
        truth.append((x, y))
    return frames, np.array(truth)


def run_mode(mode, frames, truth):
    loc = Localizer(params(), ROBOT, mode)
    loc.reset(Pose2D(1.0, 2.5, 0.0))
    estimates = [loc.step(f) for f in frames]
    xy = np.array([(e.pose.x_m, e.pose.y_m) for e in estimates])
    rms = float(np.sqrt(np.mean(np.sum((xy - truth) ** 2, axis=1))))
    return rms, estimates


def test_ekf_and_reset_beat_odometry_on_a_noisy_run():
    frames, truth = simulate_run(seed=7)
    rms_odo, odo = run_mode("odometry", frames, truth)
    rms_reset, _ = run_mode("reset", frames, truth)
    rms_ekf, ekf = run_mode("ekf", frames, truth)
    assert rms_odo > 0.3  # the 2 % wheel error really does drift (heading ~0.02 rad/s)
    assert rms_ekf < 0.3 * rms_odo
    assert rms_reset < 0.3 * rms_odo
    assert rms_ekf < 0.1
    assert rms_ekf < rms_reset  # the filter weighs fixes against odometry instead of trusting them
    # the parallel dead reckoning equals the odometry-mode estimate
    assert ekf[-1].dead_reckoning_pose == odo[-1].pose
    accepted = sum(e.gps_status == "accepted" for e in ekf)
    assert accepted >= 50  # 60 fixes offered; a few may be gated
    for est in ekf:
        cov = est.covariance
        assert np.array_equal(cov, cov.T)
        assert np.linalg.eigvalsh(cov).min() > 0.0
