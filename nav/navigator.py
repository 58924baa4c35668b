"""The navigator: one `step(SensorFrame) -> (MotionCommand, NavTelemetry)` per control cycle.

Pipeline of one step (DESIGN.md section 2):
1. check the frame: NaN, negative or out-of-type readings become explicit invalid readings
   (listed in telemetry.invalid_readings), never a crash or a silently wrong pose;
2. localisation: dead reckoning from the encoder ticks, corrected by GPS and compass according to
   the fusion mode (`odometry`, `reset`, `ekf`);
3. VFH: sonar and IR update the one histogram grid (the low-level fusion), the active window
   gives the polar obstacle density, its smoothed form and the binary histogram;
4. the steering method (`vfh`, `vfh-nn`, `paper`, ...) decides where to steer and how fast;
5. the heading controller turns that into wheel speeds.

`step` is pure with respect to the outside world: it never sleeps, starts threads, reads clocks
or draws. Time comes from the frame.
"""

from __future__ import annotations

import math

import numpy as np

from nav.localization import FUSION_MODES, Localizer
from nav.methods import MethodContext, create_method
from nav.methods.base import HUMAN_BITS_BY_FLAGS
from nav.neural import SteeringNetwork, load_network
from nav.params import NavParams
from nav.steering import motion_command_unchecked
from nav.types import (
    RANGE_FRAME_FIELDS,
    MotionCommand,
    NavTelemetry,
    Pose2D,
    SensorFrame,
    frozen_from_dict,
)
from nav.vfh import MAX_WORLD_M, HistogramGrid, PolarHistogram, VfhInputError

DEFAULT_DT_S = 0.1  # assumed control period for the first frame after a reset


class NavigatorError(ValueError):
    """A configuration or input the navigator cannot work with; the message names it."""


class Navigator:
    """The navigation core behind the seam.

    Navigator(params, method="paper", fusion="ekf", network=None, rng=None):
    params: NavParams (validated here); method: a name from nav.methods.available_methods();
    fusion: "odometry" | "reset" | "ekf"; network: the 10-5-8 SteeringNetwork (default: the one
    params.network.weights_file names, loaded only if the method uses a network); rng: a
    numpy Generator for methods that randomise (none of the shipped ones do); method_params:
    the method's own parameters (its `params_class`, e.g. DwaParams; None: its defaults).
    """

    def __init__(self, params: NavParams | None = None, method: str = "paper",
                 fusion: str = "ekf", network: SteeringNetwork | None = None,
                 rng: np.random.Generator | None = None,
                 method_params: object | None = None) -> None:
        params = params if params is not None else NavParams()
        if not isinstance(params, NavParams):
            raise NavigatorError(f"params: expected NavParams, got {type(params).__name__}")
        params.validate()
        if fusion not in FUSION_MODES:
            raise NavigatorError(f"fusion: unknown fusion mode {fusion!r} "
                                 f"(choose from {', '.join(FUSION_MODES)})")
        self.params = params
        self.fusion = fusion
        self.rng = rng if rng is not None else np.random.default_rng(0)
        method_obj = create_method(method, params, None, method_params)
        if method_obj.uses_network:
            method_obj.network = network if network is not None else load_network(params.network)
        self.method_name = method
        self._method = method_obj
        self._localizer = Localizer(params.localization, params.robot, fusion)
        self._grid = HistogramGrid(params.vfh, params.robot)
        self._polar = PolarHistogram(params.vfh)
        self._grid_cells = self._grid.cells  # the live array (scrolls and resets in place)
        # the suite's readings: per range-sensor group (kind, frame field, validity field,
        # count), in the grid's ray order
        specs = self._grid.specs
        self._groups = tuple((spec.kind, *RANGE_FRAME_FIELDS[spec.kind], len(spec.angles_rad))
                             for spec in specs)
        counts = {spec.kind: len(spec.angles_rad) for spec in specs}
        self._n_sonar, self._n_ir = counts.get("sonar", 0), counts.get("ir", 0)
        self._n_rays = self._grid.n_rays
        # A suite of sonar and IR only, sonar first (the paper's), has the fast path for a
        # healthy frame (tuples, every flag set): _healthy_ranges
        self._sonar_ir_only = [spec.kind for spec in specs] in (["sonar", "ir"], ["sonar"],
                                                                ["ir"])
        self._all_valid = ((True,) * self._n_sonar, (True,) * self._n_ir)  # a healthy frame
        # read every step: looked up once
        self._goal_tolerance_m = params.steering.goal_tolerance_m
        self._approach_gain_per_s = params.steering.goal_approach_gain_per_s
        self._min_speed_m_s = params.steering.min_speed_m_s
        self._cutoff_margin_m = params.robot.radius_m if params.vfh.ignore_beyond_goal else None
        self._cell_m = params.vfh.cell_m
        self._threshold = params.vfh.threshold
        self._goal: tuple[float, float] = (0.0, 0.0)
        self._last_time_s: float | None = None
        self.reset(Pose2D(0.0, 0.0, 0.0), (0.0, 0.0))

    def __setstate__(self, state: dict) -> None:
        # _grid_cells aliases the grid's live array; a pickle (a copy of a Simulation) would
        # load it as an array of its own, so it is taken again from the loaded grid
        self.__dict__.update(state)
        self._grid_cells = self._grid.cells

    @property
    def network(self) -> SteeringNetwork | None:
        return self._method.network

    @property
    def goal(self) -> tuple[float, float]:
        return self._goal

    def reset(self, pose: Pose2D, goal_xy: tuple[float, float]) -> None:
        """Start a new run from `pose` toward `goal_xy`: the map, filters and AGPM forget all."""
        values = (pose.x_m, pose.y_m, pose.heading_rad, *goal_xy)
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in values):
            raise NavigatorError(f"reset: pose and goal must be finite numbers, got {pose}, "
                                 f"{goal_xy}")
        self._goal = (float(goal_xy[0]), float(goal_xy[1]))
        self._localizer.reset(pose)
        self._grid.reset((pose.x_m, pose.y_m))
        self._method.reset(self._goal)
        self._last_time_s = None
        self._last_command: MotionCommand | None = None

    def set_goal(self, goal_xy: tuple[float, float]) -> None:
        """Change the goal mid-run (a click on the map, a robot session's new target)."""
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in goal_xy):
            raise NavigatorError(f"goal: must be two finite numbers, got {goal_xy!r}")
        self._goal = (float(goal_xy[0]), float(goal_xy[1]))
        self._method.reset(self._goal)

    def step(self, frame: SensorFrame) -> tuple[MotionCommand, NavTelemetry]:
        """One control cycle. Returns the wheel command and everything the panels show."""
        if not isinstance(frame, SensorFrame):
            raise NavigatorError(f"frame: expected SensorFrame, got {type(frame).__name__}")
        if not (isinstance(frame.time_s, (int, float)) and math.isfinite(frame.time_s)):
            raise NavigatorError(f"frame.time_s: must be a finite number, got {frame.time_s!r}")
        invalid: list[str] = []
        healthy = (_healthy_ranges(frame, self._all_valid, self._n_rays)
                   if self._sonar_ir_only else None)
        if healthy is not None:
            ranges, nearest_m = healthy
        else:
            ranges, nearest_m = self._clean_readings(frame, invalid)
        compass = frame.compass_heading_rad
        if compass is not None and not (isinstance(compass, (int, float))
                                        and math.isfinite(compass)):
            invalid.append(f"compass: {compass!r}")

        dt_s = DEFAULT_DT_S if self._last_time_s is None else frame.time_s - self._last_time_s
        if not dt_s > 0:
            invalid.append(f"time_s: {frame.time_s} not after {self._last_time_s}")
            dt_s = DEFAULT_DT_S
        self._last_time_s = frame.time_s

        estimate = self._localizer.step(frame)
        pose = estimate.pose
        x_m, y_m, heading_rad = pose.x_m, pose.y_m, pose.heading_rad
        # The VFH stage through its unchecked entry points (the public ones check every input;
        # here the ranges are clean and the pose is checked once, as HistogramGrid.update does).
        if not (math.isfinite(x_m + y_m + heading_rad) and abs(x_m) + abs(y_m) < MAX_WORLD_M):
            raise VfhInputError(f"pose: x_m, y_m and heading_rad must be finite (|x|, |y| < "
                                f"{MAX_WORLD_M:.0e} m), got {pose!r}")
        goal_distance_m = math.hypot(self._goal[0] - x_m, self._goal[1] - y_m)
        goal_reached = goal_distance_m <= self._goal_tolerance_m
        cutoff_m = (goal_distance_m + self._cutoff_margin_m
                    if self._cutoff_margin_m is not None else None)
        window, window_origin, pod, spod, binary = self._grid.update_window_density(
            float(x_m), float(y_m), float(heading_rad), ranges, self._polar, cutoff_m)
        pir = frame.pir_detected
        # two flags (every step of the paper suite): the shared read-only bits of those flags
        # (no detector fired: NO_HUMAN_BITS, which the methods know)
        try:
            human_bits = (HUMAN_BITS_BY_FLAGS.get(pir) if type(pir) is tuple and len(pir) == 2
                          else None)
        except TypeError:  # a flag that cannot be hashed (a 0-d array): made as below
            human_bits = None
        if human_bits is None:
            human_bits = np.array([1.0 if flag else 0.0 for flag in pir[:2]])
        ctx = frozen_from_dict(MethodContext, {
            "pose": pose, "goal_xy": self._goal, "window": window, "pod": pod, "spod": spod,
            "binary": binary, "human_bits": human_bits, "polar": self._polar, "dt_s": dt_s,
            "time_s": float(frame.time_s), "grid": self._grid_cells,
            "grid_origin_cell": self._grid.origin_cell,
            "previous_command": self._last_command})
        decision = self._method.decide(ctx)
        if goal_reached:
            command = MotionCommand.halt()
        else:
            # Slow down on the final approach so the robot stops on the goal, not past it.
            speed = min(decision.speed_m_s,
                        max(self._approach_gain_per_s * goal_distance_m, self._min_speed_m_s))
            # unchecked: the pose was checked above and the method's outputs derive from it
            command = motion_command_unchecked(heading_rad, decision.theta_steer_rad, speed,
                                               self.params.robot, self.params.steering)

        # Built field by field, which is what NavTelemetry.__init__ does, without its matching
        # of 38 keyword arguments (~2 us a step); tests/nav/test_unchecked.py checks that every
        # field is set and the result equals the keyword construction.
        tel = object.__new__(NavTelemetry)
        tel.time_s = float(frame.time_s)
        tel.method = self.method_name
        tel.fusion = self.fusion
        tel.pose = pose
        # the estimate's covariance is a fresh array (Localizer.step builds it): no copy
        tel.pose_covariance = estimate.covariance
        tel.dead_reckoning_pose = estimate.dead_reckoning_pose
        tel.gps_fix = estimate.gps_fix
        tel.gps_residual_m = estimate.gps_residual_m
        tel.gps_status = estimate.gps_status
        tel.compass_used = estimate.compass_used
        tel.grid_window = window
        tel.grid_window_origin_m = window_origin
        tel.grid_cell_m = self._cell_m
        tel.pod = pod
        tel.spod = spod
        tel.pod_threshold = self._threshold
        tel.pod_binary = binary
        tel.sector_bits = decision.sector_bits
        tel.human_bits = human_bits
        tel.nn_inputs = decision.nn_inputs
        tel.nn_hidden = decision.nn_hidden
        tel.nn_outputs = decision.nn_outputs
        tel.nn_choice = decision.nn_choice
        tel.correction_rad = decision.correction_rad
        tel.theta_target_rad = decision.theta_target_rad
        tel.theta_steer_rad = decision.theta_steer_rad
        tel.collision_radius_m = decision.collision_radius_m
        tel.nearest_obstacle_m = nearest_m
        agpm = decision.agpm
        if agpm is None:
            tel.agpm_mode, tel.virtual_goal, tel.trap_point = "goal", None, None
            tel.trap_count, tel.direction_error_accum_rad = 0, 0.0
        else:
            tel.agpm_mode, tel.virtual_goal, tel.trap_point = (agpm.mode, agpm.virtual_goal,
                                                               agpm.trap_point)
            tel.trap_count = agpm.trap_count
            tel.direction_error_accum_rad = agpm.direction_error_accum_rad
        tel.goal = self._goal
        tel.active_goal = decision.active_goal
        tel.command = command
        tel.goal_reached = goal_reached
        tel.invalid_readings = tuple(invalid)
        tel.method_view = decision.method_view
        self._last_command = command
        return command, tel


    def _clean_readings(self, frame: SensorFrame, invalid: list[str]
                        ) -> tuple[list[float] | np.ndarray, float]:
        """Every range-sensor group of the suite from the frame, unusable readings NaN (and
        listed in `invalid`): (the rays' ranges in the grid's order, the nearest valid one)."""
        parts: list[list[float] | np.ndarray] = []
        nearest_m = math.inf
        for kind, range_field, valid_field, count in self._groups:
            values = getattr(frame, range_field)
            if valid_field is None:  # a scan: an array, NaN = invalid
                part, near = _clean_scan(values, count, kind, invalid)
            else:
                cleaned, oks = _clean_ranges(values, getattr(frame, valid_field), count, kind,
                                             invalid)
                part = [r if ok else math.nan for r, ok in zip(cleaned, oks, strict=True)]
                near = min((r for r, ok in zip(cleaned, oks, strict=True) if ok),
                           default=math.inf)
            parts.append(part)
            nearest_m = min(nearest_m, near)
        if len(parts) == 1:
            return parts[0], nearest_m
        if all(isinstance(part, list) for part in parts):
            return [r for part in parts for r in part], nearest_m
        return np.concatenate([np.asarray(part, dtype=np.float64) for part in parts]), nearest_m


def _clean_scan(values: object, count: int, name: str, invalid: list[str]
                ) -> tuple[np.ndarray, float]:
    """A laser scan as (count,) float64 with every unusable reading NaN, and its nearest valid
    range. NaN (the scanner's own mark) is skipped silently; negative or non-numeric readings
    are listed in `invalid` (one line per kind of fault); a scan of the wrong length is
    refused whole (all NaN)."""
    if isinstance(values, np.ndarray) and values.dtype == np.float64 and values.shape == (count,):
        nearest = float(values.min())
        if nearest >= 0.0:  # NaN anywhere makes the minimum NaN
            return values, nearest
        scan = values.copy()
    else:
        try:
            scan = np.array(values, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            invalid.append(f"{name}: not a list of numbers")
            return np.full(count, math.nan), math.inf
        if scan.shape != (count,):
            invalid.append(f"{name}: expected {count} ranges, got {scan.size}")
            return np.full(count, math.nan), math.inf
    negative = scan < 0.0
    if negative.any():
        first = int(np.argmax(negative))
        invalid.append(f"{name}: {int(negative.sum())} negative ranges (first {name}[{first}] "
                       f"= {scan[first]:g})")
        scan[negative] = math.nan
    usable = scan[~np.isnan(scan)]
    return scan, float(usable.min()) if usable.size else math.inf


def _healthy_ranges(frame: SensorFrame, all_valid: tuple[tuple[bool, ...], tuple[bool, ...]],
                    count: int) -> tuple[tuple[float, ...], float] | None:
    """(sonar then IR ranges, the nearest of them) when every reading is usable (every cycle of a healthy robot): tuples of floats, none NaN or
    negative, every flag True; None otherwise (then `_clean_ranges` sorts out each reading)."""
    sonar, ir = frame.sonar_range_m, frame.ir_range_m
    if not (type(sonar) is tuple and type(ir) is tuple and type(frame.sonar_valid) is tuple
            and type(frame.ir_valid) is tuple and frame.sonar_valid == all_valid[0]
            and frame.ir_valid == all_valid[1]):
        return None
    ranges = sonar + ir
    if len(ranges) != count or len(sonar) != len(all_valid[0]) or set(map(type, ranges)) != {float}:
        return None
    # NaN anywhere makes the sum NaN (min() skips a NaN not first)
    nearest_m = min(ranges)
    if not nearest_m >= 0.0:
        return None
    total = sum(ranges)
    return (ranges, nearest_m) if total == total else None


def _clean_ranges(values: object, valid: object, count: int, name: str,
                  invalid: list[str]) -> tuple[list[float], list[bool]]:
    """Ranges and validity flags with every unusable reading marked invalid (and listed).

    NaN, negative, non-numeric or missing entries are invalid; math.inf (no echo) is valid.
    """
    seq = tuple(values) if isinstance(values, (tuple, list)) else ()
    flags = tuple(valid) if isinstance(valid, (tuple, list)) else ()
    # Fast path (every cycle of a healthy robot): count floats, none NaN or negative, all valid.
    if (len(seq) == count and len(flags) == count and all(flags)
            and all(type(v) is float for v in seq) and min(seq) >= 0.0):
        total = sum(seq)  # NaN anywhere makes the sum NaN (min() skips a NaN not first)
        if total == total:
            return list(seq), [True] * count
    ranges: list[float] = [math.inf] * count
    ok: list[bool] = [False] * count
    if len(seq) != count:
        invalid.append(f"{name}: expected {count} ranges, got {len(seq)}")
    for i in range(count):
        if i >= len(seq):
            continue
        value = seq[i]
        if i < len(flags) and not flags[i]:
            continue  # the robot marked it invalid; not an error of ours to report
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            invalid.append(f"{name}[{i}]: {value!r} is not a number")
        elif math.isnan(value):
            invalid.append(f"{name}[{i}]: NaN")
        elif value < 0:
            invalid.append(f"{name}[{i}]: negative range {value}")
        else:
            ranges[i] = float(value)
            ok[i] = True
    return ranges, ok
