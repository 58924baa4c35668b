"""The plain-float Localizer (nav/localization.py) and DeadReckoning (nav/odometry.py) against
references written here: the EKF as textbook 3x3 numpy matrix algebra (F P F^T + G Q G^T,
K = P H^T S^-1), dead reckoning as the midpoint update applied step by step, and the fast
constructors of the per-step estimate against the ordinary dataclass ones."""

from __future__ import annotations

import dataclasses
import math
import random

import numpy as np
import pytest

from nav.geometry import wrap_to_pi
from nav.localization import LocalizationEstimate, Localizer
from nav.odometry import DeadReckoning, midpoint_update_floats
from nav.params import LocalizationParams, RobotParams
from nav.types import Pose2D, SensorFrame, frozen_from_fields

RECEIVERS = ((0.0, 0.0, 2.5), (6.0, 0.0, 2.4), (6.0, 5.0, 2.6), (0.0, 5.0, 2.5))
CLOCK_HZ = 1_000_000.0
ROBOT = RobotParams()


def _frames(seed: int, n: int) -> list[SensorFrame]:
    """A random drive (forward, turning, sometimes backwards) with noisy GPS counts every 5th
    frame (some missing, some outliers) and a noisy compass most frames."""
    rng = random.Random(seed)
    mpt, wb = ROBOT.metres_per_tick, ROBOT.wheelbase_m
    ticks_l = ticks_r = 65_000  # wraps past 2^16 early on
    x, y, th = 1.0, 2.5, 0.3
    frames = []
    for k in range(n):
        dl, dr = rng.randint(-5, 40), rng.randint(-5, 40)
        ticks_l, ticks_r = ticks_l + dl, ticks_r + dr
        x, y, th = midpoint_update_floats(x, y, th, dl * mpt, dr * mpt, wb)
        counts = None
        if k % 5 == 0:
            counts = tuple(
                None if rng.random() < 0.03 else
                round(math.sqrt((x - rx) ** 2 + (y - ry) ** 2 + h * h) * CLOCK_HZ / 340.0
                      + rng.gauss(0.0, 20.0) + (3000 if rng.random() < 0.03 else 0))
                for rx, ry, h in RECEIVERS)
        compass = None if rng.random() < 0.1 else th + rng.gauss(0.0, 0.05)
        frames.append(SensorFrame(time_s=0.1 * k, ticks_left=ticks_l % 65536,
                                  ticks_right=ticks_r % 65536, sonar_range_m=(math.inf,) * 8,
                                  ir_range_m=(math.inf,) * 8, compass_heading_rad=compass,
                                  gps_counts=counts))
    return frames


class ReferenceEkf:
    """The EKF of Localizer's docstring with numpy 3x3 matrices, straight from the equations."""

    def __init__(self, params: LocalizationParams, pose: Pose2D, cov: np.ndarray) -> None:
        self.p = params
        self.state = np.array([pose.x_m, pose.y_m, pose.heading_rad])
        self.cov = cov.copy()

    def predict(self, dl: float, dr: float) -> None:
        w = ROBOT.wheelbase_m
        x, y, th = self.state
        dist, turn = 0.5 * (dl + dr), (dr - dl) / w
        mid = th + 0.5 * turn
        c, s = math.cos(mid), math.sin(mid)
        self.state = np.array([x + dist * c, y + dist * s, wrap_to_pi(th + turn)])
        f = np.array([[1.0, 0.0, -dist * s], [0.0, 1.0, dist * c], [0.0, 0.0, 1.0]])
        # columns d(state)/d(dr), d(state)/d(dl) of the midpoint model
        g = np.array([[0.5 * c - dist * s / (2 * w), 0.5 * c + dist * s / (2 * w)],
                      [0.5 * s + dist * c / (2 * w), 0.5 * s - dist * c / (2 * w)],
                      [1.0 / w, -1.0 / w]])
        var = self.p.odometry_sigma_per_m ** 2
        q = np.diag([var * abs(dr), var * abs(dl)])
        self.cov = f @ self.cov @ f.T + g @ q @ g.T

    def update(self, h: np.ndarray, innovation: np.ndarray, r: np.ndarray) -> bool:
        s = h @ self.cov @ h.T + r
        if innovation @ np.linalg.solve(s, innovation) > self.p.gate_chi2:
            return False
        k = self.cov @ h.T @ np.linalg.inv(s)
        self.state = self.state + k @ innovation
        self.state[2] = wrap_to_pi(self.state[2])
        self.cov = self.cov - k @ h @ self.cov
        return True


@pytest.mark.parametrize("seed", [0, 1])
def test_ekf_matches_numpy_matrix_reference_over_a_long_run(seed: int) -> None:
    params = LocalizationParams(gps_receivers_m=RECEIVERS, gps_counter_clock_hz=CLOCK_HZ)
    loc = Localizer(params, ROBOT, "ekf")
    start = Pose2D(1.0, 2.5, 0.3)
    loc.reset(start)
    ref = ReferenceEkf(params, start, loc.covariance)
    accepted = compass_used = 0
    for frame in _frames(seed, 1500):
        est = loc.step(frame)
        if est.d_left_m != 0.0 or est.d_right_m != 0.0:
            ref.predict(est.d_left_m, est.d_right_m)
        if est.gps_status == "accepted" or est.gps_status.startswith("rejected: gated"):
            ok = ref.update(np.eye(3)[:2], np.array(est.gps_fix) - ref.state[:2],
                            params.gps_sigma_m ** 2 * np.eye(2))
            assert ok == (est.gps_status == "accepted")
            accepted += ok
        if frame.compass_heading_rad is not None:
            innovation = wrap_to_pi(frame.compass_heading_rad - ref.state[2])
            ok = ref.update(np.eye(3)[2:], np.array([innovation]),
                            np.array([[params.compass_sigma_rad ** 2]]))
            assert ok == est.compass_used
            compass_used += ok
        got = np.array([est.pose.x_m, est.pose.y_m, est.pose.heading_rad])
        np.testing.assert_allclose(got, ref.state, rtol=0, atol=1e-10)
        np.testing.assert_allclose(est.covariance, ref.cov, rtol=1e-9, atol=1e-15)
        assert np.array_equal(est.covariance, est.covariance.T)
    assert accepted > 200 and compass_used > 1000  # both updates were exercised


def test_dead_reckoning_is_the_midpoint_update_step_by_step() -> None:
    rng = random.Random(5)
    dr = DeadReckoning(ROBOT)
    dr.reset(Pose2D(0.5, -1.0, 3.1))  # near +pi: the heading wraps during the run
    x, y, th = 0.5, -1.0, 3.1
    left = right = 65_500
    assert dr.update(left, right) == (0.0, 0.0)  # baseline only
    for _ in range(3000):
        dl, dr_ticks = rng.randint(-30, 30), rng.randint(-30, 30)
        left, right = (left + dl) % 65536, (right + dr_ticks) % 65536
        d_left, d_right = dr.update(left, right)
        assert (d_left, d_right) == (dl * ROBOT.metres_per_tick, dr_ticks * ROBOT.metres_per_tick)
        x, y, th = midpoint_update_floats(x, y, th, d_left, d_right, ROBOT.wheelbase_m)
        assert dr.pose_floats() == (x, y, th)  # bit-identical
        assert -math.pi <= th < math.pi


def test_fast_pose_is_a_pose2d() -> None:
    fast = frozen_from_fields(Pose2D, x_m=1.5, y_m=-2.0, heading_rad=0.25)
    plain = Pose2D(1.5, -2.0, 0.25)
    assert type(fast) is Pose2D
    assert fast == plain and hash(fast) == hash(plain) and repr(fast) == repr(plain)
    assert fast.as_array().tolist() == [1.5, -2.0, 0.25]
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.x_m = 0.0  # type: ignore[misc]


def test_estimate_constructor_keeps_the_dataclass_interface() -> None:
    names = [f.name for f in dataclasses.fields(LocalizationEstimate)]
    assert names == ["pose", "covariance", "dead_reckoning_pose", "gps_fix", "gps_residual_m",
                     "gps_status", "compass_used", "d_left_m", "d_right_m",
                     "gps_excluded_receiver"]
    cov = np.eye(3)
    args = (Pose2D(1, 2, 0), cov, Pose2D(0, 0, 0), (1.0, 2.0), 0.01, "accepted", True, 0.1, 0.2)
    positional = LocalizationEstimate(*args)
    keywords = LocalizationEstimate(**dict(zip(names, args, strict=False)))
    assert positional.gps_excluded_receiver is None  # the default
    assert [getattr(positional, n) for n in names[:-1]] == list(args)
    assert keywords.pose == positional.pose and keywords.gps_status == "accepted"
    assert LocalizationEstimate(*args, 3).gps_excluded_receiver == 3
    assert "gps_status='accepted'" in repr(positional)
    with pytest.raises(dataclasses.FrozenInstanceError):
        positional.gps_status = "none"  # type: ignore[misc]
    with pytest.raises(TypeError):
        LocalizationEstimate(*args[:-1])  # a field missing


def test_trilateration_result_constructor_keeps_the_dataclass_interface() -> None:
    from nav.localization import TrilaterationResult
    names = [f.name for f in dataclasses.fields(TrilaterationResult)]
    assert names == ["position", "residual_rms_m", "ok", "reason", "excluded_index", "geometry"]
    result = TrilaterationResult((1.0, 2.0), 0.01, True, "")
    assert (result.excluded_index, result.geometry) == (None, 0.0)  # the defaults
    assert result == TrilaterationResult(position=(1.0, 2.0), residual_rms_m=0.01, ok=True,
                                         reason="", excluded_index=None, geometry=0.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.ok = False  # type: ignore[misc]


def test_gps_counts_as_int_float_and_numpy_ints_give_the_same_estimate() -> None:
    # int counts take the inlined fast path, the others _count_to_range: same numbers.
    params = LocalizationParams(gps_receivers_m=RECEIVERS, gps_counter_clock_hz=CLOCK_HZ)
    base = next(f for f in _frames(3, 20) if f.gps_counts is not None and None not in f.gps_counts)
    estimates = []
    for convert in (int, float, np.int64):
        loc = Localizer(params, ROBOT, "ekf")
        loc.reset(Pose2D(1.0, 2.5, 0.3))
        counts = tuple(convert(c) for c in base.gps_counts)
        loc.step(dataclasses.replace(base, gps_counts=counts))
        estimates.append(loc.step(dataclasses.replace(base, gps_counts=counts)))
    assert estimates[0].gps_status == "accepted"
    for est in estimates[1:]:
        assert est.gps_fix == estimates[0].gps_fix
        assert est.pose == estimates[0].pose
        assert np.array_equal(est.covariance, estimates[0].covariance)
    # a bool or a negative count is no reading (3 receivers left), not a number of ticks
    loc = Localizer(params, ROBOT, "ekf")
    loc.reset(Pose2D(1.0, 2.5, 0.3))
    for bad in (True, -5):
        counts = (bad, *base.gps_counts[1:])
        est = loc.step(dataclasses.replace(base, gps_counts=counts))
        assert est.gps_fix is not None and est.gps_excluded_receiver is None
