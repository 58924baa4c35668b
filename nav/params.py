"""Frozen parameter sets of the navigator, with units in names and the paper's values as defaults.

Every parameter that the paper leaves open (DESIGN.md section 2) is a named field here, so a
scenario file can store it and the app's parameter panel can edit it. `validate()` on each set
raises `ValueError` naming the bad field.
"""

from __future__ import annotations

import argparse
import functools
import math
import numbers
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields, is_dataclass, replace
from types import MappingProxyType
from typing import Any

from nav.types import RANGE_FRAME_FIELDS

SENSOR_SECTOR_DEG = 22.5  # 8 sectors of 22.5 deg across the front half (paper 3.1)


def _front_axes_rad() -> tuple[float, ...]:
    """Axes of the 8 front sensors: -78.75, -56.25, ..., +78.75 deg (centres of 22.5-deg sectors)."""
    return tuple(math.radians(-78.75 + SENSOR_SECTOR_DEG * i) for i in range(8))


_VALIDATED = "_validated"  # instance-dict key of `_checks_once` (not a dataclass field)


def _checks_once(validate: Callable[..., Any]) -> Callable[..., Any]:
    """`validate` of a frozen parameter set, its checks run once per instance: the fields
    cannot change, so neither can the answer (a simulation hands the same sets to the
    navigator and each of its parts, which all check them: ~0.4 ms a construction). A set
    that failed is checked again (and fails again) each call. The mark lives in the
    instance dict, outside the fields: equality, hashing, repr and replace() ignore it."""
    @functools.wraps(validate)
    def checked(self: Any, *args: Any, **kwargs: Any) -> Any:
        state = self.__dict__
        if _VALIDATED in state:
            return self if state[_VALIDATED] else None
        result = validate(self, *args, **kwargs)
        state[_VALIDATED] = result is self
        return result

    return checked


def _check(condition: bool, name: str, message: str) -> None:
    if not condition:
        raise ValueError(f"{name}: {message}")


def _check_finite_positive(obj: Any, *names: str, allow_zero: bool = False,
                           prefix: str = "") -> None:
    for name in names:
        value = getattr(obj, name)
        ok = isinstance(value, (int, float)) and math.isfinite(value)
        ok = ok and (value >= 0 if allow_zero else value > 0)
        _check(ok, f"{prefix}.{name}" if prefix else name,
               f"must be a finite number {'>= 0' if allow_zero else '> 0'}, got {value!r}")


# Beam models of a range sensor (RangeSensorSpec.beam), as the simulator and the grid read them:
# "cone": a sonar cone; the simulator casts SimParams.sonar_rays_per_cone rays over width_rad and
#     reports the nearest echo; the grid updates HIMM on the axis, per reading (paper 2.19).
# "narrow": one ray per reading (IR); HIMM on the axis, per reading.
# "scan": a dense fan of narrow beams (a laser scanner), one ray per reading; the grid takes the
#     whole scan as ONE update: a cell changes once per scan, +increment if any beam ends in it,
#     else -decrement if any beam crosses it (see nav/vfh.py).
BEAM_MODELS = ("cone", "narrow", "scan")

# Hokuyo UTM-30LX (BARN's Jackal): 270 deg field, 0.25 deg steps, 0.1-30 m.
LASER_FIELD_DEG = 270.0
LASER_STEP_DEG = 0.25
LASER_MIN_RANGE_M = 0.10
LASER_MAX_RANGE_M = 30.0



def nested_params_class(cls: type, name: str) -> tuple[type | None, bool]:
    """(the parameter class field `name` of dataclass `cls` holds (`X` or `X | None`), or None
    for a plain value; whether the field may be None)."""
    hint = typing.get_type_hints(cls)[name]
    args = typing.get_args(hint) or (hint,)
    candidates = [t for t in args if t is not type(None)]
    nested = candidates[0] if len(candidates) == 1 and is_dataclass(candidates[0]) else None
    return nested, type(None) in args

@dataclass(frozen=True)
class RangeSensorSpec:
    """A group of range sensors of one kind, as data: what the simulator casts and the grid
    update (HIMM) enters. A sensor suite is a tuple of these (`range_sensor_specs`).

    kind: "sonar", "ir" or "laser": names the SensorFrame field that carries the readings
        (nav.types.RANGE_FRAME_FIELDS) and the simulator's noise model (SimParams.range_noise).
    beam: the beam model, one of BEAM_MODELS.
    angles_rad: sensor axes in the body frame (0 = forward, CCW), ascending: one reading each.
    width_rad: cone opening ("cone") or beam width ("narrow", "scan": informational).
    mount_radius_m: each sensor sits this far from the robot centre along its own axis.
    increment / decrement: HIMM change of the echo cell / of the cells before it.
    grid_range_m: readings enter the grid up to this range [m] (<= max_range_m): an echo
        beyond it, or none, only decrements the cells up to it.
    """

    kind: str
    beam: str
    angles_rad: tuple[float, ...]
    min_range_m: float
    max_range_m: float
    width_rad: float
    mount_radius_m: float
    increment: int
    decrement: int
    grid_range_m: float

    @_checks_once
    def validate(self, name: str = "range_sensor") -> None:
        _check(self.kind in RANGE_FRAME_FIELDS, f"{name}.kind",
               f"must be one of {', '.join(RANGE_FRAME_FIELDS)}, got {self.kind!r}")
        _check(self.beam in BEAM_MODELS, f"{name}.beam",
               f"must be one of {', '.join(BEAM_MODELS)}, got {self.beam!r}")
        _check(len(self.angles_rad) > 0 and all(isinstance(a, float) and math.isfinite(a)
                                                 for a in self.angles_rad),
               f"{name}.angles_rad", "must list one or more finite angles")
        _check_finite_positive(self, "max_range_m", "width_rad", "grid_range_m", prefix=name)
        _check_finite_positive(self, "min_range_m", "mount_radius_m", allow_zero=True,
                               prefix=name)
        _check(self.min_range_m < self.max_range_m, f"{name}.min_range_m",
               "must be below max_range_m")
        _check(self.grid_range_m <= self.max_range_m, f"{name}.grid_range_m",
               "must be <= max_range_m")
        for attr in ("increment", "decrement"):
            value = getattr(self, attr)
            _check(isinstance(value, int) and value >= 0, f"{name}.{attr}",
                   "must be an integer >= 0")


@dataclass(frozen=True)
class Range:
    """The documented range of one numeric parameter (docs/scenario-format.md lists them all).

    A parameter whose name ends in `_rad` is checked and reported in degrees, as the scenario
    file writes it (`pir_fov_deg`); a tuple parameter applies the range to each element.
    """

    lo: float
    hi: float
    lo_open: bool = False  # (lo, ...] instead of [lo, ...]
    hi_open: bool = False
    integer: bool = False
    optional: bool = False  # None is allowed

    def describe(self) -> str:
        if self.integer:
            return f"an integer in {int(self.lo)}..{int(self.hi)}"
        return (f"a number in {'(' if self.lo_open else '['}{self.lo:g}, {self.hi:g}"
                f"{')' if self.hi_open else ']'}")

    def contains(self, value: Any) -> bool:
        kind = type(value)
        if kind is float:  # the usual values, without the abstract-base-class checks
            if self.integer:
                return False
        elif kind is not int:
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                return False
            if self.integer and not isinstance(value, numbers.Integral):
                return False
        try:
            v = float(value)
        except OverflowError:  # an integer too large for a float is out of every range
            return False
        if not math.isfinite(v):
            return False
        above = v > self.lo if self.lo_open else v >= self.lo
        below = v < self.hi if self.hi_open else v <= self.hi
        return above and below

    def argparse_type(self) -> Callable[[str], float | int]:
        """An argparse `type=`: parses the text as an int (integer ranges) or a float and
        refuses, with a message that says this range, what is not a finite number inside it."""
        def parse(text: str) -> float | int:
            try:
                value = int(text) if self.integer else float(text)
            except ValueError:
                kind = "an integer" if self.integer else "a number"
                raise argparse.ArgumentTypeError(f"must be {kind}, got {text[:40]!r}") from None
            if not self.contains(value):
                raise argparse.ArgumentTypeError(f"must be {self.describe()}, got {text[:40]!r}")
            return value

        return parse


def display_name(name: str) -> str:
    """The name a parameter has in a scenario file: `*_rad` is written `*_deg`."""
    return name[:-4] + "_deg" if name.endswith("_rad") else name


def check_ranges(obj: Any, ranges: Mapping[str, Range] | None = None) -> None:
    """Raise ValueError("field: must be ..., got ...") for the first field outside its Range.

    ranges: name -> Range (default: PARAM_RANGES of the object's class)."""
    for name, rng in (PARAM_RANGES[type(obj)] if ranges is None else ranges).items():
        value = getattr(obj, name)
        if value is None and rng.optional:
            continue
        degrees = name.endswith("_rad")
        items = value if isinstance(value, tuple) else (value,)
        for i, item in enumerate(items):
            checked = item
            if degrees and (type(item) is float or isinstance(item, numbers.Real)
                            and not isinstance(item, bool)):
                try:
                    checked = math.degrees(item)
                except OverflowError:
                    checked = math.inf
            if not rng.contains(checked):
                shown = display_name(name)
                where = f"{shown}[{i}]" if isinstance(value, tuple) else shown
                got = (f"{checked:g}" if isinstance(checked, float) and not rng.integer
                       else repr(checked))
                if isinstance(checked, int) and len(got) > 30:
                    got = f"an integer of {len(got)} digits"
                raise ValueError(f"{where}: must be {rng.describe()}"
                                 f"{' deg' if degrees else ''}, got {got}")


@dataclass(frozen=True)
class RobotParams:
    """Geometry of the differential-drive robot and its sensor layout."""

    radius_m: float = 0.20  # body radius used for collision checks and clearance
    wheel_radius_m: float = 0.05  # r in (2.17): the paper writes R
    wheelbase_m: float = 0.30  # W: distance between the drive wheels
    encoder_pulses_per_rev: int = 500  # P (pulses/rev of the motor shaft)
    gear_ratio: float = 19.0  # G (motor revolutions per wheel revolution)
    encoder_counter_bits: int = 16  # the robot's tick counters wrap modulo 2**bits
    max_speed_m_s: float = 0.6
    max_accel_m_s2: float = 1.0
    max_omega_rad_s: float = 2.5
    sonar_angles_rad: tuple[float, ...] = field(default_factory=_front_axes_rad)
    ir_angles_rad: tuple[float, ...] = field(default_factory=_front_axes_rad)
    pir_angles_rad: tuple[float, ...] = (math.radians(-40.0), math.radians(40.0))
    pir_fov_rad: float = math.radians(80.0)
    sonar_min_range_m: float = 0.15
    sonar_max_range_m: float = 3.0
    sonar_cone_rad: float = math.radians(30.0)
    ir_min_range_m: float = 0.10
    ir_max_range_m: float = 0.80
    pir_max_range_m: float = 3.0
    # A passive-infrared detector sees a change of the heat it receives, not a presence: a
    # human walking slower than this [m/s] (one standing still) does not trigger it. Only the
    # simulator reads it (a real robot's detectors report what they see).
    pir_motion_threshold_m_s: float = 0.2
    sensor_mount_radius_m: float | None = None  # sensors sit on the body edge when None
    # The range sensors: a name of SENSOR_SUITES ("paper": the 8 sonar + 8 IR above, the wire
    # protocol's suite; "sonar-ring": 16 sonars over 360 deg; "lidar": a 270-deg laser scanner).
    # PIR, compass, GPS and encoders are in every suite. See range_sensor_specs.
    sensor_suite: str = "paper"
    laser_max_range_m: float = LASER_MAX_RANGE_M  # the lidar suite's range (0.1 m .. this)

    @property
    def sensor_offset_m(self) -> float:
        return self.radius_m if self.sensor_mount_radius_m is None else self.sensor_mount_radius_m

    @property
    def metres_per_tick(self) -> float:
        """2*pi*r / (P*G): distance one encoder tick moves a wheel (2.17, 2.18)."""
        return 2.0 * math.pi * self.wheel_radius_m / (self.encoder_pulses_per_rev * self.gear_ratio)

    @_checks_once
    def validate(self) -> None:
        check_ranges(self)
        _check_finite_positive(self, "radius_m", "wheel_radius_m", "wheelbase_m", "gear_ratio",
                               "max_speed_m_s", "max_accel_m_s2", "max_omega_rad_s",
                               "pir_fov_rad", "sonar_max_range_m", "sonar_cone_rad",
                               "ir_max_range_m", "pir_max_range_m")
        _check_finite_positive(self, "sonar_min_range_m", "ir_min_range_m",
                               "pir_motion_threshold_m_s", allow_zero=True)
        _check(isinstance(self.encoder_pulses_per_rev, int) and self.encoder_pulses_per_rev > 0,
               "encoder_pulses_per_rev", "must be a positive integer")
        _check(isinstance(self.encoder_counter_bits, int) and 8 <= self.encoder_counter_bits <= 64,
               "encoder_counter_bits", "must be an integer in 8..64")
        _check(len(self.sonar_angles_rad) == 8, "sonar_angles_rad", "must list 8 angles")
        _check(len(self.ir_angles_rad) == 8, "ir_angles_rad", "must list 8 angles")
        _check(len(self.pir_angles_rad) == 2, "pir_angles_rad", "must list 2 angles")
        _check(self.sonar_min_range_m < self.sonar_max_range_m, "sonar_min_range_m",
               "must be below sonar_max_range_m")
        _check(self.ir_min_range_m < self.ir_max_range_m, "ir_min_range_m",
               "must be below ir_max_range_m")
        _check(isinstance(self.sensor_suite, str) and self.sensor_suite in SENSOR_SUITES,
               "sensor_suite", f"must be one of {', '.join(SENSOR_SUITES)}, "
               f"got {self.sensor_suite!r}")


@dataclass(frozen=True)
class VfhParams:
    """Histogram grid, active window and polar histogram (paper 2.19-2.24, Borenstein & Koren)."""

    cell_m: float = 0.10  # histogram-grid cell size
    window_cells: int = 33  # ws: active window is ws x ws cells around the VCP
    grid_cells: int = 161  # the grid kept around the robot (scrolls with it), cells per side
    sector_deg: float = 5.0  # alpha: angular width of one polar sector (72 sectors)
    smoothing_l: int = 5  # l in (2.24)
    smoothing_normalise: bool = True  # divide (2.24) by 2l+1 as the paper writes it
    threshold: float = 500.0  # SPOD value above which a sector is occupied (binary histogram)
    certainty_max: int = 15  # HIMM: certainty values clamp to 0..15
    sonar_increment: int = 3  # HIMM: +3 on the cell at the measured range on the axis
    sonar_decrement: int = 1  # HIMM: -1 on the cells before it
    ir_increment: int = 3  # IR uses its own (narrow, short) model
    ir_decrement: int = 1
    laser_increment: int = 3  # laser scan (lidar suite): once per scan on each echo cell
    laser_decrement: int = 1  # ... and on each cell a beam crossed (no echo in it)
    # Laser echoes enter the grid up to this range [m] (farther ones only decrement up to it):
    # the paper sonar's 3 m, so every suite fills the grid to the same reach and a comparison
    # of suites is one of coverage and accuracy; the update's cost grows with its square (an
    # open-field scan samples ~4,100 cells at 3 m, ~6,800 at 4 m, ~9,500 at 5 m).
    laser_grid_range_m: float = 3.0
    collision_margin_m: float = 0.0  # grid cells nearer than radius+margin count as blocking
    valley_wide_sectors: int = 18  # s_max of classic VFH: a valley this wide is "wide"
    # Sector bit (3.1): a robot-relative wedge is blocked when its density inside the collision
    # radius exceeds that of one cell of this certainty at the radius (see nav/vfh.py).
    wedge_min_certainty: int = 5
    # Cells farther from the VCP than the goal (+ robot radius) do not count in the polar
    # histogram, so a wall behind the goal does not block the last metre (beyond the paper).
    ignore_beyond_goal: bool = True

    @property
    def n_sectors(self) -> int:
        return int(round(360.0 / self.sector_deg))

    @property
    def d_max_m(self) -> float:
        """d_max = sqrt(2) (ws - 1) / 2 cells (2.23), in metres."""
        return math.sqrt(2.0) * (self.window_cells - 1) / 2.0 * self.cell_m

    @_checks_once
    def validate(self) -> None:
        check_ranges(self)
        _check_finite_positive(self, "cell_m", "sector_deg", "threshold", "laser_grid_range_m")
        _check(isinstance(self.window_cells, int) and self.window_cells >= 3
               and self.window_cells % 2 == 1, "window_cells", "must be an odd integer >= 3")
        _check(isinstance(self.grid_cells, int) and self.grid_cells >= 2 * self.window_cells,
               "grid_cells", "must be an integer >= 2 * window_cells")
        _check(abs(360.0 / self.sector_deg - round(360.0 / self.sector_deg)) < 1e-9,
               "sector_deg", "must divide 360")
        _check(isinstance(self.smoothing_l, int) and self.smoothing_l >= 1, "smoothing_l",
               "must be an integer >= 1")
        for name in ("certainty_max", "sonar_increment", "sonar_decrement", "ir_increment",
                     "ir_decrement", "laser_increment", "laser_decrement",
                     "valley_wide_sectors", "wedge_min_certainty"):
            value = getattr(self, name)
            _check(isinstance(value, int) and value >= 0, name, "must be an integer >= 0")


@dataclass(frozen=True)
class NetworkParams:
    """The 10-5-8 backpropagation network (paper 3.2, Table 1, 5.2)."""

    weights_file: str = "default"  # "default" = resources/network_weights.npz; "user" = trained
    # by `fusionnav train` into the per-user data folder (nav/user_paths.py); or a .npz path
    # Table 1: one-hot output k -> correction theta [deg]; +CCW. Row 3 read as -45 by symmetry.
    output_corrections_deg: tuple[float, ...] = (-10.0, -20.0, -45.0, -90.0,
                                                 10.0, 20.0, 45.0, 90.0)
    learning_rate: float = 2.0  # batch mode: step on the pattern-averaged gradient (nav/neural.py)
    momentum: float = 0.9
    epochs: int = 50_000
    target_mse: float = 0.012

    @_checks_once
    def validate(self) -> None:
        check_ranges(self)
        _check(len(self.output_corrections_deg) == 8, "output_corrections_deg", "must list 8 values")
        _check_finite_positive(self, "learning_rate", "target_mse")
        _check_finite_positive(self, "momentum", allow_zero=True)
        _check(isinstance(self.epochs, int) and self.epochs > 0, "epochs", "must be a positive integer")


@dataclass(frozen=True)
class SteeringParams:
    """Path correction (paper 3.1, 3.3): collision radius, human weighting, speed law."""

    collision_radius_m: float = 0.8  # obstacles inside this radius trigger a correction
    human_radius_gain: float = 1.5  # a human (PIR) enlarges the collision radius by this factor
    human_correction_gain: float = 1.5  # ... and the correction angle by this factor
    heading_gain_per_s: float = 2.5  # omega = gain * heading error (proportional controller)
    min_speed_m_s: float = 0.05  # floor of the speed law while moving
    slow_heading_error_rad: float = math.radians(90.0)  # speed falls to the floor at this error
    slow_density_threshold_factor: float = 16.0  # speed reaches its floor at SPOD ahead = this x threshold
    goal_approach_gain_per_s: float = 1.0  # speed <= gain * distance to the goal (no overshoot)
    stop_margin_m: float = 0.02  # forward motion stops when an obstacle ahead is this near the body
    ahead_speed_factor: float = 0.2  # speed factor with an obstacle ahead at the body
    side_speed_factor: float = 0.5  # speed cap with an obstacle beside the robot at the body
    free_path_gain_per_s: float = 1.0  # speed <= gain * free straight path ahead of the body
    goal_tolerance_m: float = 0.25  # the navigator stops when its estimate is this close
    # What the network's correction theta of (3.1) is added to while an obstacle is inside the
    # collision radius: "heading" (the sector bits are robot-relative, so the teacher's theta is
    # a turn from the current heading; at first contact heading = theta_Tar) or "target" (the
    # literal theta_steer = theta_Tar + theta). See nav/methods/neural_vfh.py.
    correction_reference: str = "heading"

    @_checks_once
    def validate(self) -> None:
        check_ranges(self)
        _check_finite_positive(self, "collision_radius_m", "human_radius_gain",
                               "human_correction_gain", "heading_gain_per_s",
                               "slow_heading_error_rad", "slow_density_threshold_factor",
                               "goal_tolerance_m", "goal_approach_gain_per_s")
        _check_finite_positive(self, "stop_margin_m", "side_speed_factor", allow_zero=True)
        _check_finite_positive(self, "free_path_gain_per_s")
        _check(self.side_speed_factor <= 1.0, "side_speed_factor", "must be in 0..1")
        _check_finite_positive(self, "min_speed_m_s", allow_zero=True)
        _check(self.correction_reference in ("heading", "target"), "correction_reference",
               f"must be 'heading' or 'target', got {self.correction_reference!r}")


@dataclass(frozen=True)
class AgpmParams:
    """Adaptive Goal Perturbation Method (paper 3.4); every threshold is a parameter."""

    enter_heading_gap_deg: float = 90.0  # Avoid-Trap-Mode while |target - heading| < this
    trap_direction_error_deg: float = 150.0  # accumulated direction error that means "trapped"
    trap_epsilon_m: float = 0.6  # ... while within this distance of the saved trap point
    virtual_goal_distance_m: float = 1.5  # first virtual goal, along the nearest free direction
    virtual_goal_growth_m: float = 1.0  # added per trap_count in Escape-Trap-Mode
    escape_clear_distance_m: float = 2.0  # out of the trap: this far from the trap point
    virtual_goal_reached_m: float = 0.3
    # Check-Trap-Situation adds the direction error's change each step: "signed" sums it with its
    # sign (the net turn away from the goal: an avoidance swing that comes back cancels, a U-turn
    # in a trap reaches 180 deg), "absolute" sums its magnitude (also counts noise and swings).
    direction_error_sum: str = "signed"
    # Where Escape-Trap-Mode puts its virtual goal: "sideways" = from the trap point, at right
    # angles to the goal direction on the free side, so the robot goes round the trap instead of
    # backing out and driving straight in again; "free" = along the nearest free direction.
    escape_direction: str = "sideways"
    escape_timeout_s: float = 20.0  # give up an unreachable escape goal; the next goes the other way
    # The "nearest free direction" for virtual goals: this far inside the free valley nearest the
    # goal direction, from its border (classic VFH steers s_max/2 = 45 deg in: too far for AGPM).
    free_direction_margin_deg: float = 15.0
    # "A wall appears" (Avoid-Trap-Mode): this many central wedges are all blocked (2: the two
    # beside straight ahead; 4: +/-45 deg, a wall rather than a post the network steers round).
    wall_wedges: int = 4

    @_checks_once
    def validate(self) -> None:
        check_ranges(self)
        _check_finite_positive(self, *[f.name for f in fields(self)
                                       if f.name not in ("direction_error_sum",
                                                         "escape_direction", "wall_wedges")])
        _check(self.wall_wedges in (2, 4, 6, 8), "wall_wedges", "must be 2, 4, 6 or 8")
        _check(self.escape_direction in ("sideways", "free"), "escape_direction",
               f"must be 'sideways' or 'free', got {self.escape_direction!r}")
        _check(self.direction_error_sum in ("signed", "absolute"), "direction_error_sum",
               f"must be 'signed' or 'absolute', got {self.direction_error_sum!r}")


@dataclass(frozen=True)
class LocalizationParams:
    """Dead reckoning, indoor GPS (paper 4.1) and compass (4.2) fusion."""

    gps_receivers_m: tuple[tuple[float, float, float], ...] = ()  # (x, y, height above sensor)
    gps_counter_clock_hz: float = 1_000_000.0  # CL in (4.1)
    speed_of_sound_m_s: float = 340.0  # (4.1): 34000 cm/s
    gps_max_residual_m: float = 0.15  # reject fixes whose RMS range residual exceeds this
    gps_min_geometry: float = 0.05  # reject near-collinear receivers (see localization.py)
    gps_sigma_m: float = 0.03  # EKF: std dev of a GPS fix per axis
    # EKF: compass std dev. Wider than its noise (a few deg) because its error is mostly a slow
    # bias a white-noise model cannot represent: at 3 deg the filter followed the simulated 2-deg
    # bias and held 0.04 m of error on the evaluation's patrol; at 11.5 deg the GPS track keeps
    # the heading honest (0.015-0.02 m). The compass still bounds the heading when standing.
    compass_sigma_rad: float = math.radians(11.5)
    compass_reset_gain: float = 0.3  # `reset` mode: fraction of the compass error applied
    odometry_sigma_per_m: float = 0.02  # EKF process noise: wheel distance std per metre
    gate_chi2: float = 11.8  # EKF innovation gate (chi-square, 2 dof, ~0.27 %)

    @_checks_once
    def validate(self) -> None:
        check_ranges(self)
        _check_finite_positive(self, "gps_counter_clock_hz", "speed_of_sound_m_s",
                               "gps_max_residual_m", "gps_min_geometry", "gps_sigma_m",
                               "compass_sigma_rad", "odometry_sigma_per_m", "gate_chi2")
        _check_finite_positive(self, "compass_reset_gain", allow_zero=True)
        for i, receiver in enumerate(self.gps_receivers_m):
            _check(len(receiver) == 3 and all(math.isfinite(v) for v in receiver),
                   f"gps_receivers_m[{i}]", "must be three finite numbers (x, y, height)")


@dataclass(frozen=True)
class NavParams:
    """All navigator parameters."""

    robot: RobotParams = field(default_factory=RobotParams)
    vfh: VfhParams = field(default_factory=VfhParams)
    network: NetworkParams = field(default_factory=NetworkParams)
    steering: SteeringParams = field(default_factory=SteeringParams)
    agpm: AgpmParams = field(default_factory=AgpmParams)
    localization: LocalizationParams = field(default_factory=LocalizationParams)

    @_checks_once
    def validate(self) -> NavParams:
        for part in (self.robot, self.vfh, self.network, self.steering, self.agpm,
                     self.localization):
            try:
                part.validate()
            except ValueError as exc:
                raise ValueError(f"{_section_name(part)}.{exc}") from None
        return self

    def replace_in(self, section: str, **changes: Any) -> NavParams:
        """A copy with fields of one section changed: params.replace_in("vfh", threshold=300)."""
        return replace(self, **{section: replace(getattr(self, section), **changes)})


# ----------------------------------------------------------------------------- sensor suites


def paper_suite(robot: RobotParams, vfh: VfhParams) -> tuple[RangeSensorSpec, ...]:
    """The paper's 8 sonar cones and 8 IR beams in front (RobotParams' sonar_* / ir_* fields)."""
    offset = robot.sensor_offset_m
    return (RangeSensorSpec("sonar", "cone", tuple(robot.sonar_angles_rad),
                            robot.sonar_min_range_m, robot.sonar_max_range_m,
                            robot.sonar_cone_rad, offset, vfh.sonar_increment,
                            vfh.sonar_decrement, robot.sonar_max_range_m),
            RangeSensorSpec("ir", "narrow", tuple(robot.ir_angles_rad), robot.ir_min_range_m,
                            robot.ir_max_range_m, SENSOR_BEAM_WIDTH_RAD, offset,
                            vfh.ir_increment, vfh.ir_decrement, robot.ir_max_range_m))


def sonar_ring_suite(robot: RobotParams, vfh: VfhParams) -> tuple[RangeSensorSpec, ...]:
    """16 sonars evenly over 360 deg (as on a Pioneer), the paper's sonar cone, range and HIMM:
    axes -168.75, -146.25, ..., +168.75 deg, the paper's 8 front axes among them."""
    angles = tuple(math.radians(-168.75 + SENSOR_SECTOR_DEG * i) for i in range(16))
    return (RangeSensorSpec("sonar", "cone", angles, robot.sonar_min_range_m,
                            robot.sonar_max_range_m, robot.sonar_cone_rad,
                            robot.sensor_offset_m, vfh.sonar_increment, vfh.sonar_decrement,
                            robot.sonar_max_range_m),)


def laser_angles_rad() -> tuple[float, ...]:
    """The 1081 beam axes of the lidar suite: -135, -134.75, ..., +135 deg (0.25-deg steps)."""
    n = int(round(LASER_FIELD_DEG / LASER_STEP_DEG)) + 1
    return tuple(math.radians(-0.5 * LASER_FIELD_DEG + LASER_STEP_DEG * i) for i in range(n))


def lidar_suite(robot: RobotParams, vfh: VfhParams) -> tuple[RangeSensorSpec, ...]:
    """A 2D laser scanner like the Hokuyo UTM-30LX at the robot centre: 270 deg, 1081 beams,
    0.1 m .. robot.laser_max_range_m; echoes enter the grid up to vfh.laser_grid_range_m."""
    max_m = float(robot.laser_max_range_m)
    return (RangeSensorSpec("laser", "scan", laser_angles_rad(), LASER_MIN_RANGE_M, max_m,
                            math.radians(LASER_STEP_DEG), 0.0, vfh.laser_increment,
                            vfh.laser_decrement, min(vfh.laser_grid_range_m, max_m)),)


SENSOR_BEAM_WIDTH_RAD = math.radians(2.0)  # IR beam width (informational: one ray is cast)

# Named suites: constructors of the range-sensor list. PIR, compass, GPS, encoders: in all.
SENSOR_SUITES: dict[str, Callable[[RobotParams, VfhParams], tuple[RangeSensorSpec, ...]]] = {
    "paper": paper_suite,
    "sonar-ring": sonar_ring_suite,
    "lidar": lidar_suite,
}


@functools.lru_cache(maxsize=64)
def range_sensor_specs(robot: RobotParams, vfh: VfhParams | None = None
                       ) -> tuple[RangeSensorSpec, ...]:
    """The range sensors of robot.sensor_suite, in reading order (validated; cached, both
    parameter sets being frozen). vfh gives the HIMM increments (default VfhParams())."""
    vfh = vfh if vfh is not None else VfhParams()
    builder = SENSOR_SUITES.get(robot.sensor_suite)
    _check(builder is not None, "sensor_suite", f"must be one of {', '.join(SENSOR_SUITES)}, "
           f"got {robot.sensor_suite!r}")
    specs = builder(robot, vfh)
    kinds = [spec.kind for spec in specs]
    _check(len(set(kinds)) == len(kinds), "sensor_suite",
           f"{robot.sensor_suite!r} lists a sensor kind twice ({kinds})")
    for i, spec in enumerate(specs):
        spec.validate(f"range_sensors[{i}]")
    return specs


def _section_name(part: Any) -> str:
    return {RobotParams: "robot", VfhParams: "vfh", NetworkParams: "network",
            SteeringParams: "steering", AgpmParams: "agpm",
            LocalizationParams: "localization"}[type(part)]


def _pos(hi: float) -> Range:
    """(0, hi]: a positive quantity."""
    return Range(0.0, hi, lo_open=True)


def _nonneg(hi: float) -> Range:
    return Range(0.0, hi)


def _int(lo: int, hi: int) -> Range:
    return Range(lo, hi, integer=True)


_ANGLE = Range(-180.0, 180.0)  # a direction relative to the robot's heading [deg]
_UNIT = Range(0.0, 1.0)  # a fraction or a probability

# Each numeric parameter's documented range (angles `*_rad` in degrees). The bounds keep every
# run finite and physical: they are what a 1-10 m indoor robot can be, widened generously, and
# they stop a typo (sector_deg 0.001, 10^9 epochs) from turning into a run that never ends.
# Lower bounds matter too: a 1e-60 m robot or wheel makes step counts and encoder ticks that no
# 64-bit integer holds (found by tests/sim/test_fuzz_inputs.py).
PARAM_RANGES: Mapping[type, Mapping[str, Range]] = MappingProxyType({
    RobotParams: MappingProxyType({
        "radius_m": Range(0.01, 5.0), "wheel_radius_m": Range(0.001, 1.0),
        "wheelbase_m": Range(0.01, 10.0),
        "encoder_pulses_per_rev": _int(1, 100_000), "gear_ratio": Range(0.01, 1000.0),
        "encoder_counter_bits": _int(8, 64), "max_speed_m_s": _pos(20.0),
        "max_accel_m_s2": _pos(100.0), "max_omega_rad_s": _pos(100.0),
        "sonar_angles_rad": _ANGLE, "ir_angles_rad": _ANGLE, "pir_angles_rad": _ANGLE,
        "pir_fov_rad": _pos(360.0), "sonar_min_range_m": _nonneg(100.0),
        "sonar_max_range_m": _pos(100.0), "sonar_cone_rad": _pos(180.0),
        "ir_min_range_m": _nonneg(100.0), "ir_max_range_m": _pos(100.0),
        "pir_max_range_m": _pos(100.0), "pir_motion_threshold_m_s": _nonneg(10.0),
        "sensor_mount_radius_m": Range(0.0, 5.0, optional=True),
        "laser_max_range_m": Range(LASER_MIN_RANGE_M, LASER_MAX_RANGE_M, lo_open=True)}),
    VfhParams: MappingProxyType({
        "cell_m": Range(0.01, 1.0), "window_cells": _int(3, 255),
        "grid_cells": _int(6, 2001), "sector_deg": Range(1.0, 90.0),
        "smoothing_l": _int(1, 90), "threshold": _pos(1e9), "certainty_max": _int(1, 255),
        "sonar_increment": _int(0, 255), "sonar_decrement": _int(0, 255),
        "ir_increment": _int(0, 255), "ir_decrement": _int(0, 255),
        "collision_margin_m": _nonneg(10.0), "valley_wide_sectors": _int(0, 360),
        "wedge_min_certainty": _int(0, 255), "laser_increment": _int(0, 255),
        "laser_decrement": _int(0, 255), "laser_grid_range_m": _pos(LASER_MAX_RANGE_M)}),
    NetworkParams: MappingProxyType({
        "output_corrections_deg": _ANGLE, "learning_rate": _pos(100.0),
        "momentum": Range(0.0, 1.0, hi_open=True), "epochs": _int(1, 10_000_000),
        "target_mse": _pos(1.0)}),
    SteeringParams: MappingProxyType({
        "collision_radius_m": _pos(20.0), "human_radius_gain": _pos(10.0),
        "human_correction_gain": _pos(10.0), "heading_gain_per_s": _pos(100.0),
        "min_speed_m_s": _nonneg(20.0), "slow_heading_error_rad": _pos(180.0),
        "slow_density_threshold_factor": _pos(1e6), "goal_approach_gain_per_s": _pos(100.0),
        "stop_margin_m": _nonneg(10.0), "ahead_speed_factor": _UNIT,
        "side_speed_factor": _UNIT, "free_path_gain_per_s": _pos(100.0),
        "goal_tolerance_m": _pos(100.0)}),
    AgpmParams: MappingProxyType({
        "enter_heading_gap_deg": _pos(180.0), "trap_direction_error_deg": _pos(3600.0),
        "trap_epsilon_m": _pos(100.0), "virtual_goal_distance_m": _pos(1000.0),
        "virtual_goal_growth_m": _pos(1000.0), "escape_clear_distance_m": _pos(1000.0),
        "virtual_goal_reached_m": _pos(100.0), "escape_timeout_s": _pos(1e6),
        "free_direction_margin_deg": _pos(180.0), "wall_wedges": _int(2, 8)}),
    LocalizationParams: MappingProxyType({
        "gps_counter_clock_hz": Range(1.0, 1e9), "speed_of_sound_m_s": Range(1.0, 10_000.0),
        "gps_max_residual_m": _pos(1000.0), "gps_min_geometry": _pos(1e6),
        "gps_sigma_m": _pos(100.0), "compass_sigma_rad": _pos(360.0),
        "compass_reset_gain": _UNIT, "odometry_sigma_per_m": _pos(10.0),
        "gate_chi2": _pos(1e6)}),
})
