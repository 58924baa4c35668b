"""Localisation: indoor GPS (paper 4.1, equations 4.1-4.3), compass (4.2) and their fusion
with dead reckoning.

Indoor GPS. A transmitter on the robot fires; each ceiling receiver i counts clock ticks CS_i
until the ultrasonic wave arrives. Then (SI units instead of the paper's cm):
    r_i = CS_i * speed_of_sound / CL                 slant range [m]                   (4.1)
    d_i = sqrt(r_i^2 - h_i^2)                        horizontal distance [m]           (4.2)
and the position solves |p - P_i| = d_i for N >= 3 receivers (4.3). Subtracting the mean of
the circle equations |p|^2 - 2 P_i.p + |P_i|^2 - d_i^2 = 0 removes |p|^2 and leaves the linear
system 2 (P_i - mean P) . p = c_i - mean c, with c_i = |P_i|^2 - d_i^2, solved by least squares.

Geometry measure. With C the (N, 2) matrix of receiver positions minus their mean, the spread
ratio is sigma_min(C) / sigma_max(C): 1 for an isotropic layout, 0 for collinear receivers
(where the linear system is singular). A fix is rejected as degenerate when the ratio is below
LocalizationParams.gps_min_geometry; the ratio is scale-free, so the threshold does not depend
on the room size.

Fusion modes (Localizer):
- "odometry": dead reckoning only (fixes and compass are still decoded and reported).
- "reset" (the paper): an accepted GPS fix replaces the position; the compass heading corrects
  the heading by the fraction compass_reset_gain of the (wrapped) difference.
- "ekf" (beyond the paper): extended Kalman filter over [x, y, heading] with the midpoint
  odometry model, GPS position and compass heading updates, Mahalanobis gating.
All modes propagate the same covariance model so the telemetry always has one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from nav.geometry import TWO_PI, wrap_to_pi
from nav.kinematics import wrap_heading
from nav.odometry import DeadReckoning, OdometryError
from nav.params import LocalizationParams, RobotParams
from nav.types import Pose2D, SensorFrame, frozen_from_dict

FUSION_MODES = ("odometry", "reset", "ekf")

# A slant range this much shorter than the receiver height is still read as "directly below"
# (d = 0): timing jitter makes r < h by a few millimetres there. Shorter than that: invalid.
RANGE_BELOW_HEIGHT_TOLERANCE_M = 0.02

# Covariance after reset() when the caller gives none: the start pose is known to this level.
INITIAL_POSITION_SIGMA_M = 0.02
INITIAL_HEADING_SIGMA_RAD = math.radians(1.0)

MIN_RECEIVERS = 3


class LocalizationError(ValueError):
    """Bad localisation input: the message names the field and says what is wrong."""


@dataclass(frozen=True, init=False)
class TrilaterationResult:
    """Outcome of trilaterate().

    position: (x_m, y_m) of the least-squares solution, None when none could be computed.
    residual_rms_m: RMS range residual of that solution, None without a position.
    ok: the fix passed the geometry and (if requested) residual checks.
    reason: why it failed ("" when ok), e.g. "degenerate geometry (spread ratio 0.001 < 0.05)".
    excluded_index: the receiver left out as an outlier (index into the inputs), or None.
    geometry: spread ratio sigma_min/sigma_max of the centred receivers used (0..1).
    """

    position: tuple[float, float] | None
    residual_rms_m: float | None
    ok: bool
    reason: str
    excluded_index: int | None = None
    geometry: float = 0.0

    def __init__(self, position: tuple[float, float] | None, residual_rms_m: float | None,
                 ok: bool, reason: str, excluded_index: int | None = None,
                 geometry: float = 0.0) -> None:
        # instance dict filled directly: the frozen dataclass __init__ costs ~0.8 us (see
        # LocalizationEstimate); the same object
        fields = self.__dict__
        fields["position"] = position
        fields["residual_rms_m"] = residual_rms_m
        fields["ok"] = ok
        fields["reason"] = reason
        fields["excluded_index"] = excluded_index
        fields["geometry"] = geometry


@dataclass(frozen=True, init=False)
class LocalizationEstimate:
    """One Localizer step.

    pose: fused estimate. covariance: (3, 3) over [x_m, y_m, heading_rad], symmetric positive
    definite. dead_reckoning_pose: pure dead reckoning from the same start (for its trail).
    gps_fix: trilaterated (x_m, y_m) this step when a position was computed, even if it was then
    rejected (gps_status says); None otherwise. gps_residual_m: its RMS range residual.
    gps_status: "none" (no GPS this step), "accepted", or "rejected: <why>".
    compass_used: the compass reading corrected the heading this step.
    d_left_m / d_right_m: wheel travel this step. gps_excluded_receiver: the receiver index
    dropped as an outlier from an accepted or rejected fix, or None.
    """

    pose: Pose2D
    covariance: np.ndarray
    dead_reckoning_pose: Pose2D
    gps_fix: tuple[float, float] | None
    gps_residual_m: float | None
    gps_status: str
    compass_used: bool
    d_left_m: float
    d_right_m: float
    gps_excluded_receiver: int | None = None

    def __init__(self, pose: Pose2D, covariance: np.ndarray, dead_reckoning_pose: Pose2D,
                 gps_fix: tuple[float, float] | None, gps_residual_m: float | None,
                 gps_status: str, compass_used: bool, d_left_m: float, d_right_m: float,
                 gps_excluded_receiver: int | None = None) -> None:
        # The frozen dataclass __init__ sets each field through object.__setattr__ (~1.2 us for
        # ten); filling the instance dict directly makes the same object in a third of that.
        fields = self.__dict__
        fields["pose"] = pose
        fields["covariance"] = covariance
        fields["dead_reckoning_pose"] = dead_reckoning_pose
        fields["gps_fix"] = gps_fix
        fields["gps_residual_m"] = gps_residual_m
        fields["gps_status"] = gps_status
        fields["compass_used"] = compass_used
        fields["d_left_m"] = d_left_m
        fields["d_right_m"] = d_right_m
        fields["gps_excluded_receiver"] = gps_excluded_receiver


# --------------------------------------------------------------------------- indoor GPS


def _count_to_range(count: object, metres_per_count: float) -> float | None:
    """Slant range [m] of one count, None when the count is missing, NaN, inf or negative."""
    if count is None or isinstance(count, (bool, np.bool_)):
        return None
    if not isinstance(count, (int, float, np.integer, np.floating)):
        return None
    if not math.isfinite(count) or count < 0:
        return None
    return float(count) * metres_per_count


def gps_ranges_m(counts: Sequence[float | None], clock_hz: float, speed_m_s: float) -> np.ndarray:
    """(4.1) slant ranges r_i = CS_i * speed / CL [m], shape (N,).

    Entries whose count is None, NaN, inf, negative or not a number are NaN (no range).
    """
    if not (isinstance(clock_hz, (int, float)) and math.isfinite(clock_hz) and clock_hz > 0):
        raise LocalizationError(f"clock_hz: must be a finite number > 0, got {clock_hz!r}")
    if not (isinstance(speed_m_s, (int, float)) and math.isfinite(speed_m_s) and speed_m_s > 0):
        raise LocalizationError(f"speed_m_s: must be a finite number > 0, got {speed_m_s!r}")
    metres_per_count = speed_m_s / clock_hz
    out = np.full(len(counts), math.nan)
    for i, count in enumerate(counts):
        r = _count_to_range(count, metres_per_count)
        if r is not None:
            out[i] = r
    return out


def _horizontal(r_m: float, h_m: float, tolerance_m: float) -> float | None:
    if r_m < h_m - tolerance_m:
        return None
    return math.sqrt(max(r_m * r_m - h_m * h_m, 0.0))


def horizontal_distances_m(ranges_m: np.ndarray, heights_m: np.ndarray,
                           tolerance_m: float = RANGE_BELOW_HEIGHT_TOLERANCE_M
                           ) -> tuple[np.ndarray, np.ndarray]:
    """(4.2) d_i = sqrt(r_i^2 - h_i^2): returns (distances_m (N,), valid (N,) bool).

    A range shorter than its receiver height by more than tolerance_m cannot be a real echo:
    it is marked invalid (valid False, distance NaN) instead of taking the root of a negative;
    within the tolerance it reads as d = 0 (directly below). NaN ranges are invalid too.
    """
    r = np.asarray(ranges_m, dtype=float)
    h = np.asarray(heights_m, dtype=float)
    if r.ndim != 1 or r.shape != h.shape:
        raise LocalizationError(f"heights_m: must have the shape of ranges_m {r.shape}, got {h.shape}")
    if not np.all(np.isfinite(h)):
        raise LocalizationError("heights_m: must be finite")
    valid = np.isfinite(r) & (np.nan_to_num(r, nan=-np.inf) >= h - tolerance_m)
    d = np.full(r.shape, math.nan)
    d[valid] = np.sqrt(np.maximum(r[valid] ** 2 - h[valid] ** 2, 0.0))
    return d, valid


def _spread_ratio(xs: Sequence[float], ys: Sequence[float]) -> tuple[float, float, float, float,
                                                                      float, float]:
    """(ratio, mean_x, mean_y, Sxx, Sxy, Syy) of the centred receiver matrix C (N, 2).

    The singular values of C are the square roots of the eigenvalues of C^T C = [[Sxx, Sxy],
    [Sxy, Syy]], so ratio = sqrt(lambda_min / lambda_max).
    """
    n = len(xs)
    mx = sum(xs) / n
    my = sum(ys) / n
    sxx = sxy = syy = 0.0
    for x, y in zip(xs, ys, strict=True):
        cx, cy = x - mx, y - my
        sxx += cx * cx
        sxy += cx * cy
        syy += cy * cy
    half_trace = 0.5 * (sxx + syy)
    root = math.sqrt(0.25 * (sxx - syy) ** 2 + sxy * sxy)
    lam_max = half_trace + root
    lam_min = max(half_trace - root, 0.0)
    ratio = math.sqrt(lam_min / lam_max) if lam_max > 0.0 else 0.0
    return ratio, mx, my, sxx, sxy, syy


def _solve(xs: Sequence[float], ys: Sequence[float], ds: Sequence[float],
           hs: Sequence[float] | None, min_geometry: float,
           spread: tuple[float, float, float, float, float, float] | None = None
           ) -> TrilaterationResult:
    """Linearised least squares for one receiver set (no outlier search); spread:
    `_spread_ratio(xs, ys)` when the caller has it already (it depends on the receivers only)."""
    ratio, mx, my, sxx, sxy, syy = _spread_ratio(xs, ys) if spread is None else spread
    if ratio < min_geometry:
        return TrilaterationResult(None, None, False,
                                   f"degenerate geometry (spread ratio {ratio:.3g} < "
                                   f"{min_geometry:.3g})", geometry=ratio)
    # Rows 2 (P_i - mean P) . p = c_i - mean c; normal equations (C^T C) p = 0.5 C^T c, where
    # the mean of c drops out because the columns of C sum to zero.
    bx = by = 0.0
    for x, y, d in zip(xs, ys, ds, strict=True):
        c = x * x + y * y - d * d
        bx += (x - mx) * c
        by += (y - my) * c
    det = sxx * syy - sxy * sxy
    px = 0.5 * (syy * bx - sxy * by) / det
    py = 0.5 * (sxx * by - sxy * bx) / det
    total = 0.0
    for i, (x, y, d) in enumerate(zip(xs, ys, ds, strict=True)):
        horizontal = math.hypot(px - x, py - y)
        if hs is None:
            total += (horizontal - d) ** 2
        else:
            h2 = hs[i] * hs[i]
            total += (math.sqrt(horizontal * horizontal + h2) - math.sqrt(d * d + h2)) ** 2
    rms = math.sqrt(total / len(xs))
    return TrilaterationResult((px, py), rms, True, "", geometry=ratio)


def trilaterate_lists(xs: Sequence[float], ys: Sequence[float], ds: Sequence[float],
                      min_geometry: float, max_residual_m: float | None = None,
                      heights_m: Sequence[float] | None = None,
                      spread: tuple[float, float, float, float, float, float] | None = None
                      ) -> TrilaterationResult:
    """trilaterate() on plain float sequences (no input checks): the Localizer's fast path.
    spread: `_spread_ratio(xs, ys)` of all the receivers, if the caller keeps it."""
    n = len(xs)
    if n < MIN_RECEIVERS:
        return TrilaterationResult(None, None, False, f"fewer than {MIN_RECEIVERS} receivers")
    full = _solve(xs, ys, ds, heights_m, min_geometry, spread)
    if not full.ok or max_residual_m is None or full.residual_rms_m <= max_residual_m:
        return full
    residual_reason = f"residual {full.residual_rms_m:.3g} m > {max_residual_m:.3g} m"
    if n > MIN_RECEIVERS:
        # Leave-one-out: one bad range (multipath, a blocked receiver) spoils the full fit but
        # not the fit without it; keep the best subset if the rest agree within the limit.
        best: TrilaterationResult | None = None
        for k in range(n):
            keep = [i for i in range(n) if i != k]
            sub = _solve([xs[i] for i in keep], [ys[i] for i in keep], [ds[i] for i in keep],
                         None if heights_m is None else [heights_m[i] for i in keep],
                         min_geometry)
            if sub.ok and sub.residual_rms_m <= max_residual_m and (
                    best is None or sub.residual_rms_m < best.residual_rms_m):
                best = TrilaterationResult(sub.position, sub.residual_rms_m, True, "",
                                           excluded_index=k, geometry=sub.geometry)
        if best is not None:
            return best
    return TrilaterationResult(full.position, full.residual_rms_m, False, residual_reason,
                               geometry=full.geometry)


def trilaterate(receivers_xy: np.ndarray, distances_m: np.ndarray, min_geometry: float,
                max_residual_m: float | None = None,
                heights_m: np.ndarray | None = None) -> TrilaterationResult:
    """(4.3) position from N >= 3 receivers by linearised least squares.

    receivers_xy: (N, 2) receiver positions [m]; distances_m: (N,) horizontal distances [m].
    min_geometry: smallest accepted spread ratio (module docstring). max_residual_m: when given,
    a fit whose RMS residual exceeds it is rejected, unless (N >= 4) leaving out one receiver
    gives a fit within it (excluded_index says which). heights_m: (N,) receiver heights; when
    given the residual is over slant ranges sqrt(d^2 + h^2), otherwise over horizontal distances.
    """
    rx = np.asarray(receivers_xy, dtype=float)
    d = np.asarray(distances_m, dtype=float)
    if rx.ndim != 2 or rx.shape[1] != 2:
        raise LocalizationError(f"receivers_xy: must have shape (N, 2), got {rx.shape}")
    if d.shape != (rx.shape[0],):
        raise LocalizationError(f"distances_m: must have shape ({rx.shape[0]},), got {d.shape}")
    if not np.all(np.isfinite(rx)):
        raise LocalizationError("receivers_xy: must be finite")
    if not np.all(np.isfinite(d)) or np.any(d < 0):
        raise LocalizationError("distances_m: must be finite and >= 0")
    if not (isinstance(min_geometry, (int, float)) and math.isfinite(min_geometry)
            and min_geometry >= 0):
        raise LocalizationError(f"min_geometry: must be a finite number >= 0, got {min_geometry!r}")
    hs = None
    if heights_m is not None:
        h = np.asarray(heights_m, dtype=float)
        if h.shape != d.shape or not np.all(np.isfinite(h)):
            raise LocalizationError(f"heights_m: must be {d.shape} finite values")
        hs = h.tolist()
    return trilaterate_lists(rx[:, 0].tolist(), rx[:, 1].tolist(), d.tolist(), float(min_geometry),
                             max_residual_m, hs)


# --------------------------------------------------------------------------- fusion


def _check_covariance(covariance: object) -> np.ndarray:
    cov = np.asarray(covariance, dtype=float)
    if cov.shape != (3, 3):
        raise LocalizationError(f"covariance: must have shape (3, 3), got {cov.shape}")
    if not np.all(np.isfinite(cov)):
        raise LocalizationError("covariance: must be finite")
    if not np.allclose(cov, cov.T, rtol=1e-9, atol=1e-15):
        raise LocalizationError("covariance: must be symmetric")
    try:
        np.linalg.cholesky(cov)
    except np.linalg.LinAlgError:
        raise LocalizationError("covariance: must be positive definite") from None
    return cov


@numba.njit(cache=True, nogil=True)
def _wrap_heading(angle_rad: float) -> float:
    """nav.kinematics.wrap_heading: unchanged inside [-pi, pi), else wrap_to_pi."""
    if -math.pi <= angle_rad < math.pi:
        return angle_rad
    return (angle_rad + math.pi) % TWO_PI - math.pi


@numba.njit(cache=True, nogil=True)
def _ekf_predict_compass(x: float, y: float, th: float, p00: float, p01: float, p02: float,
                         p11: float, p12: float, p22: float, d_left_m: float, d_right_m: float,
                         wheelbase_m: float, two_wheelbase_m: float, inv_wheelbase: float,
                         odo_var_per_m: float, compass_rad: float, compass_var: float,
                         gate_chi2: float, cov: np.ndarray):
    """Localizer._predict (when a wheel moved), then the ekf-mode compass update of
    Localizer._compass (compass_rad NaN: no reading), in one call: the usual EKF cycle, no GPS.

    The same expressions in the same order as those methods (libm cos/sin, Python's float %):
    bit-identical. Returns the new (x, y, th, p00, p01, p02, p11, p12, p22) and whether the
    compass was used, and fills cov (3, 3) with the new covariance (as Localizer._cov_array
    builds it; the caller passes a fresh array, kept by the estimate: a returned array would
    cost the dispatch more than np.empty does).
    """
    if d_left_m != 0.0 or d_right_m != 0.0:
        # midpoint model (2.12-2.14) and P <- F P F^T + G Q G^T, as in Localizer._predict
        distance = 0.5 * (d_right_m + d_left_m)
        turn = (d_right_m - d_left_m) / wheelbase_m
        mid = th + 0.5 * turn
        c, s = math.cos(mid), math.sin(mid)
        x += distance * c
        y += distance * s
        heading = _wrap_heading(th + turn)
        a, b = -distance * s, distance * c
        q00 = p00 + 2.0 * a * p02 + a * a * p22
        q01 = p01 + a * p12 + b * p02 + a * b * p22
        q02 = p02 + a * p22
        q11 = p11 + 2.0 * b * p12 + b * b * p22
        q12 = p12 + b * p22
        a_w2, b_w2 = a / two_wheelbase_m, b / two_wheelbase_m
        gr0, gr1, gr2 = 0.5 * c + a_w2, 0.5 * s + b_w2, inv_wheelbase
        gl0, gl1, gl2 = 0.5 * c - a_w2, 0.5 * s - b_w2, -inv_wheelbase
        vr = odo_var_per_m * abs(d_right_m)
        vl = odo_var_per_m * abs(d_left_m)
        vr0, vr1, vl0, vl1 = vr * gr0, vr * gr1, vl * gl0, vl * gl1
        p00 = q00 + vr0 * gr0 + vl0 * gl0
        p01 = q01 + vr0 * gr1 + vl0 * gl1
        p02 = q02 + vr0 * gr2 + vl0 * gl2
        p11 = q11 + vr1 * gr1 + vl1 * gl1
        p12 = q12 + vr1 * gr2 + vl1 * gl2
        p22 = p22 + vr * gr2 * gr2 + vl * gl2 * gl2
        th = heading
    used = False
    if math.isfinite(compass_rad):
        # H = [0 0 1], innovation wrapped, gated on its squared Mahalanobis distance
        innovation = (compass_rad - th + math.pi) % TWO_PI - math.pi
        s_var = p22 + compass_var
        if not innovation * innovation / s_var > gate_chi2:
            k0, k1, k2 = p02 / s_var, p12 / s_var, p22 / s_var
            x += k0 * innovation
            y += k1 * innovation
            th = _wrap_heading(th + k2 * innovation)
            p00 -= k0 * p02
            p01 -= k0 * p12
            p02 -= k0 * p22
            p11 -= k1 * p12
            p12 -= k1 * p22
            p22 = p22 - k2 * p22
            used = True
    cov[0, 0], cov[0, 1], cov[0, 2] = p00, p01, p02
    cov[1, 0], cov[1, 1], cov[1, 2] = p01, p11, p12
    cov[2, 0], cov[2, 1], cov[2, 2] = p02, p12, p22
    return x, y, th, p00, p01, p02, p11, p12, p22, used


class Localizer:
    """Fuses dead reckoning with the indoor GPS and the compass, one SensorFrame at a time.

    Localizer(params, robot, mode): mode is "odometry", "reset" or "ekf" (module docstring).
    The first step after reset() only sets the encoder baseline. Pure dead reckoning runs in
    parallel in every mode (LocalizationEstimate.dead_reckoning_pose).

    EKF details. State [x, y, heading]; prediction by the midpoint model with wheel travel
    (dl, dr) as input; per-wheel travel variance odometry_sigma_per_m^2 * |d| (a random walk:
    odometry_sigma_per_m is the std after one metre, and the total does not depend on the
    step size). GPS: H = [I2 0], R = gps_sigma_m^2 I2. Compass: H = [0 0 1], R =
    compass_sigma_rad^2, innovation wrapped to [-pi, pi). Both are gated: an update whose
    squared Mahalanobis distance exceeds gate_chi2 is skipped (GPS: "rejected: gated ...").
    The covariance is held as its six upper-triangle floats and updated as
    P - P H^T S^-1 H P, which keeps it symmetric and positive definite.
    """

    # Slots: attribute reads and writes are most of the plain-float EKF's cost (~15 % faster).
    __slots__ = ("_params", "_mode", "_dr", "_wheelbase_m", "_two_wheelbase_m", "_inv_wheelbase",
                 "_rx_x", "_rx_y", "_rx_h", "_full_spread", "_metres_per_count", "_odo_var_per_m",
                 "_gps_var", "_compass_var", "_gate_chi2", "_x", "_y", "_th", "_p00", "_p01",
                 "_p02", "_p11", "_p12", "_p22")

    def __init__(self, params: LocalizationParams | None = None, robot: RobotParams | None = None,
                 mode: str = "ekf") -> None:
        params = params if params is not None else LocalizationParams()
        robot = robot if robot is not None else RobotParams()
        if mode not in FUSION_MODES:
            raise LocalizationError(f"mode: must be one of {', '.join(FUSION_MODES)}, got {mode!r}")
        params.validate()
        robot.validate()
        self._params = params
        self._mode = mode
        self._dr = DeadReckoning(robot)
        self._wheelbase_m = float(robot.wheelbase_m)
        self._two_wheelbase_m = 2.0 * self._wheelbase_m
        self._inv_wheelbase = 1.0 / self._wheelbase_m
        # Precomputed once: receiver coordinates, and the count -> metres factor of (4.1).
        self._rx_x = [float(r[0]) for r in params.gps_receivers_m]
        self._rx_y = [float(r[1]) for r in params.gps_receivers_m]
        self._rx_h = [float(r[2]) for r in params.gps_receivers_m]
        # _spread_ratio of all the receivers: every fix that hears them all uses it
        self._full_spread = (_spread_ratio(self._rx_x, self._rx_y)
                             if len(self._rx_x) >= MIN_RECEIVERS else None)
        self._metres_per_count = params.speed_of_sound_m_s / params.gps_counter_clock_hz
        self._odo_var_per_m = params.odometry_sigma_per_m ** 2
        self._gps_var = params.gps_sigma_m ** 2
        self._compass_var = params.compass_sigma_rad ** 2
        self._gate_chi2 = params.gate_chi2
        self.reset(Pose2D(0.0, 0.0, 0.0))

    @property
    def mode(self) -> str:
        return self._mode

    @property
    def pose(self) -> Pose2D:
        return Pose2D(self._x, self._y, self._th)

    @property
    def covariance(self) -> np.ndarray:
        """(3, 3) current covariance over [x_m, y_m, heading_rad] (a copy)."""
        return self._cov_array()

    @property
    def dead_reckoning_pose(self) -> Pose2D:
        return self._dr.pose

    def reset(self, pose: Pose2D, covariance: np.ndarray | None = None) -> None:
        """Restart both estimates at pose; covariance (3, 3) defaults to the INITIAL_* sigmas."""
        try:
            self._dr.reset(pose)
        except OdometryError as exc:
            raise LocalizationError(str(exc)) from None
        self._x, self._y, self._th = self._dr.pose_floats()
        if covariance is None:
            pv = INITIAL_POSITION_SIGMA_M ** 2
            cov = np.diag([pv, pv, INITIAL_HEADING_SIGMA_RAD ** 2])
        else:
            cov = _check_covariance(covariance)
        self._p00, self._p01, self._p02 = float(cov[0, 0]), float(cov[0, 1]), float(cov[0, 2])
        self._p11, self._p12, self._p22 = float(cov[1, 1]), float(cov[1, 2]), float(cov[2, 2])

    def _cov_array(self) -> np.ndarray:
        p01, p02, p12 = self._p01, self._p02, self._p12
        # from a flat tuple, shaped in place: about 3x cheaper than from nested lists
        cov = np.array((self._p00, p01, p02, p01, self._p11, p12, p02, p12, self._p22))
        cov.shape = (3, 3)
        return cov

    # -- prediction

    def _predict(self, d_left_m: float, d_right_m: float) -> None:
        """Midpoint model (2.12-2.14) on the fused state, with its covariance."""
        th = self._th
        distance = 0.5 * (d_right_m + d_left_m)
        turn = (d_right_m - d_left_m) / self._wheelbase_m
        mid = th + 0.5 * turn
        # midpoint_update_floats inlined, the same expressions in the same order (bit-identical),
        # so that one cos/sin serves both the state and its Jacobian.
        c, s = math.cos(mid), math.sin(mid)
        self._x += distance * c
        self._y += distance * s
        heading = th + turn
        self._th = heading if -math.pi <= heading < math.pi else wrap_to_pi(heading)
        # F = I + a e0 e2^T + b e1 e2^T (state Jacobian); P <- F P F^T, expanded by hand.
        a, b = -distance * s, distance * c
        p00, p01, p02, p11, p12, p22 = (self._p00, self._p01, self._p02, self._p11,
                                        self._p12, self._p22)
        q00 = p00 + 2.0 * a * p02 + a * a * p22
        q01 = p01 + a * p12 + b * p02 + a * b * p22
        q02 = p02 + a * p22
        q11 = p11 + 2.0 * b * p12 + b * b * p22
        q12 = p12 + b * p22
        # Input Jacobian columns for dr and dl, and their variances sigma^2 |d|.
        w2 = self._two_wheelbase_m
        inv_w = self._inv_wheelbase
        a_w2, b_w2 = a / w2, b / w2
        gr0, gr1, gr2 = 0.5 * c + a_w2, 0.5 * s + b_w2, inv_w
        gl0, gl1, gl2 = 0.5 * c - a_w2, 0.5 * s - b_w2, -inv_w
        vr = self._odo_var_per_m * abs(d_right_m)
        vl = self._odo_var_per_m * abs(d_left_m)
        # Shared left factors: vr * g * h evaluates as (vr * g) * h, so reusing vr * g is exact.
        vr0, vr1, vl0, vl1 = vr * gr0, vr * gr1, vl * gl0, vl * gl1
        self._p00 = q00 + vr0 * gr0 + vl0 * gl0
        self._p01 = q01 + vr0 * gr1 + vl0 * gl1
        self._p02 = q02 + vr0 * gr2 + vl0 * gl2
        self._p11 = q11 + vr1 * gr1 + vl1 * gl1
        self._p12 = q12 + vr1 * gr2 + vl1 * gl2
        self._p22 = p22 + vr * gr2 * gr2 + vl * gl2 * gl2

    # -- GPS

    def _gps_fix(self, counts: object) -> tuple[str, TrilaterationResult | None, int | None]:
        """(status or "" when a fix is ok, result, excluded receiver index)."""
        n = len(self._rx_x)
        if counts is None or n == 0:
            return "none", None, None
        if not isinstance(counts, (tuple, list, np.ndarray)):
            raise LocalizationError(f"gps_counts: must be a tuple or None, got {type(counts).__name__}")
        if len(counts) != n:
            return f"rejected: expected {n} counts, got {len(counts)}", None, None
        used: list[int] = []
        ds: list[float] = []
        metres_per_count, heights = self._metres_per_count, self._rx_h
        for i, count in enumerate(counts):
            if type(count) is int and count >= 0:  # the usual reading: _count_to_range inlined
                r = float(count) * metres_per_count
            else:
                r = _count_to_range(count, metres_per_count)
                if r is None:
                    continue
            h = heights[i]
            if r < h - RANGE_BELOW_HEIGHT_TOLERANCE_M:  # _horizontal inlined
                continue
            used.append(i)
            ds.append(math.sqrt(max(r * r - h * h, 0.0)))
        spread = None
        if len(used) == n:  # every receiver heard (the usual case): the full lists, no copies
            xs, ys, hs = self._rx_x, self._rx_y, heights
            spread = self._full_spread  # their geometry, computed once
        else:
            xs = [self._rx_x[i] for i in used]
            ys = [self._rx_y[i] for i in used]
            hs = [heights[i] for i in used]
        result = trilaterate_lists(xs, ys, ds, self._params.gps_min_geometry,
                                   self._params.gps_max_residual_m, hs, spread)
        excluded = None if result.excluded_index is None else used[result.excluded_index]
        return ("" if result.ok else f"rejected: {result.reason}"), result, excluded

    def _ekf_gps(self, zx: float, zy: float) -> str:
        r = self._gps_var
        p00, p01, p02, p11, p12 = self._p00, self._p01, self._p02, self._p11, self._p12
        s00, s11 = p00 + r, p11 + r
        det = s00 * s11 - p01 * p01
        i00, i01, i11 = s11 / det, -p01 / det, s00 / det
        nx, ny = zx - self._x, zy - self._y
        m2 = nx * nx * i00 + 2.0 * nx * ny * i01 + ny * ny * i11
        if m2 > self._params.gate_chi2:
            return f"rejected: gated (Mahalanobis^2 {m2:.3g} > {self._params.gate_chi2:.3g})"
        # K = B S^-1 with B = P H^T (rows (p_i0, p_i1)); P <- P - K B^T.
        k00, k01 = p00 * i00 + p01 * i01, p00 * i01 + p01 * i11
        k10, k11 = p01 * i00 + p11 * i01, p01 * i01 + p11 * i11
        k20, k21 = p02 * i00 + p12 * i01, p02 * i01 + p12 * i11
        self._x += k00 * nx + k01 * ny
        self._y += k10 * nx + k11 * ny
        self._th = wrap_heading(self._th + k20 * nx + k21 * ny)
        self._p00 = p00 - (k00 * p00 + k01 * p01)
        self._p01 = p01 - (k00 * p01 + k01 * p11)
        self._p02 = p02 - (k00 * p02 + k01 * p12)
        self._p11 = p11 - (k10 * p01 + k11 * p11)
        self._p12 = p12 - (k10 * p02 + k11 * p12)
        self._p22 = self._p22 - (k20 * p02 + k21 * p12)
        return "accepted"

    def _reset_gps(self, zx: float, zy: float) -> str:
        # The fix replaces the position, so its error is the fix's own, uncorrelated with heading.
        self._x, self._y = zx, zy
        self._p00 = self._p11 = self._gps_var
        self._p01 = self._p02 = self._p12 = 0.0
        return "accepted"

    # -- compass

    def _compass(self, heading: object) -> bool:
        if heading is None:
            return False
        if type(heading) is not float and (isinstance(heading, (bool, np.bool_)) or not isinstance(
                heading, (int, float, np.integer, np.floating))):  # (a float: the common case)
            raise LocalizationError(
                f"compass_heading_rad: must be a number or None, got {type(heading).__name__}")
        if not math.isfinite(heading) or self._mode == "odometry":
            return False  # a NaN/inf reading carries no information: ignore it
        innovation = (float(heading) - self._th + math.pi) % TWO_PI - math.pi  # wrap_to_pi inlined
        if self._mode == "reset":
            gain = self._params.compass_reset_gain
            if gain <= 0.0:
                return False
            self._th = wrap_heading(self._th + gain * innovation)
            # Fixed-gain blend of independent errors: var <- (1-g)^2 var + g^2 var_compass.
            keep = 1.0 - gain
            self._p22 = keep * keep * self._p22 + gain * gain * self._compass_var
            self._p02 *= keep
            self._p12 *= keep
            return True
        p02, p12, p22 = self._p02, self._p12, self._p22
        s = p22 + self._compass_var
        if innovation * innovation / s > self._gate_chi2:
            return False
        k0, k1, k2 = p02 / s, p12 / s, p22 / s
        self._x += k0 * innovation
        self._y += k1 * innovation
        heading = self._th + k2 * innovation
        self._th = heading if -math.pi <= heading < math.pi else wrap_to_pi(heading)
        self._p00 -= k0 * p02
        self._p01 -= k0 * p12
        self._p02 -= k0 * p22
        self._p11 -= k1 * p12
        self._p12 -= k1 * p22
        self._p22 = p22 - k2 * p22
        return True

    # -- one step

    def step(self, frame: SensorFrame) -> LocalizationEstimate:
        """Advance by one sensor frame and return the estimate (see LocalizationEstimate)."""
        try:
            d_left_m, d_right_m = self._dr.update(frame.ticks_left, frame.ticks_right)
        except OdometryError as exc:
            raise LocalizationError(str(exc)) from None
        counts = frame.gps_counts
        compass = frame.compass_heading_rad
        if counts is None and self._mode != "reset" and (compass is None
                                                         or type(compass) is float):
            # The usual cycle (the GPS fires at 1-2 Hz): prediction and compass in one kernel
            # call, bit-identical to _predict then _compass (which ignores the compass in
            # "odometry" mode: NaN is no reading).
            if compass is None or self._mode == "odometry":
                compass = math.nan
            covariance = np.empty((3, 3))
            (self._x, self._y, self._th, self._p00, self._p01, self._p02, self._p11, self._p12,
             self._p22, compass_used) = _ekf_predict_compass(
                self._x, self._y, self._th, self._p00, self._p01, self._p02, self._p11,
                self._p12, self._p22, d_left_m, d_right_m, self._wheelbase_m,
                self._two_wheelbase_m, self._inv_wheelbase, self._odo_var_per_m,
                compass, self._compass_var, self._gate_chi2, covariance)
            dr_x, dr_y, dr_th = self._dr.pose_floats()
            # every field from a dict literal (frozen_from_dict: no __init__ per step)
            return frozen_from_dict(LocalizationEstimate, {
                "pose": frozen_from_dict(Pose2D, {"x_m": self._x, "y_m": self._y,
                                                  "heading_rad": self._th}),
                "covariance": covariance,
                "dead_reckoning_pose": frozen_from_dict(Pose2D, {"x_m": dr_x, "y_m": dr_y,
                                                                 "heading_rad": dr_th}),
                "gps_fix": None, "gps_residual_m": None, "gps_status": "none",
                "compass_used": compass_used, "d_left_m": d_left_m, "d_right_m": d_right_m,
                "gps_excluded_receiver": None})

        if d_left_m != 0.0 or d_right_m != 0.0:
            self._predict(d_left_m, d_right_m)
        if counts is None:  # most cycles: the GPS fires at 1-2 Hz
            status, fix, excluded = "none", None, None
        else:
            status, fix, excluded = self._gps_fix(counts)
        gps_xy = None if fix is None else fix.position
        if status == "":
            if self._mode == "ekf":
                status = self._ekf_gps(gps_xy[0], gps_xy[1])
            elif self._mode == "reset":
                status = self._reset_gps(gps_xy[0], gps_xy[1])
            else:
                status = "accepted"  # a valid fix, reported but not used by pure odometry

        compass_used = self._compass(compass)
        # positional arguments: keyword matching costs ~0.1 us per field on this hot path
        dr_x, dr_y, dr_th = self._dr.pose_floats()
        # the poses without Pose2D's frozen __init__ (one object.__setattr__ per field)
        return frozen_from_dict(LocalizationEstimate, {
            "pose": frozen_from_dict(Pose2D, {"x_m": self._x, "y_m": self._y,
                                              "heading_rad": self._th}),
            "covariance": self._cov_array(),
            "dead_reckoning_pose": frozen_from_dict(Pose2D, {"x_m": dr_x, "y_m": dr_y,
                                                             "heading_rad": dr_th}),
            "gps_fix": gps_xy, "gps_residual_m": None if fix is None else fix.residual_rms_m,
            "gps_status": status, "compass_used": compass_used, "d_left_m": d_left_m,
            "d_right_m": d_right_m, "gps_excluded_receiver": excluded})
