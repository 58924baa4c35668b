"""Per-run metrics (DESIGN.md section 3): `RunMetrics` and the `MetricsAccumulator` that builds it.

The accumulator is fed one record per control step (a `sim.engine.StepRecord`, or anything with
the same attributes), so the app, the batch runner and the hardware session compute identical
numbers. Records without ground truth (`true_pose is None`, a real robot) still give time, path
length of the estimate, collisions and trap counts; localisation and clearance stay NaN/inf.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from nav.types import AGPM_ESCAPE, AGPM_GOAL

METRIC_NAMES = ("success", "time_s", "path_length_m", "collisions", "min_clearance_m",
                "min_human_clearance_m", "trap_detections", "trap_escapes",
                "localization_rms_m", "final_position_error_m")


@dataclass(frozen=True)
class RunMetrics:
    """Outcome of one run.

    time_s: simulated time when the run ended (success: when the goal was first observed within
        tolerance; timeout: the time limit).
    min_clearance_m: smallest distance from the body surface (centre clearance minus robot
        radius) to a static obstacle, sampled at the control rate; inf if none was ever seen.
    min_human_clearance_m: the same to the nearest human's surface; inf without humans.
    trap_detections: sum of the increments of telemetry.trap_count.
    trap_escapes: transitions from Escape-Trap-Mode back to goal mode.
    localization_rms_m: RMS over steps of |estimated position - true position|; NaN without truth.
    final_position_error_m: that error at the last step.
    """

    success: bool
    time_s: float
    path_length_m: float
    collisions: int
    min_clearance_m: float
    min_human_clearance_m: float
    trap_detections: int
    trap_escapes: int
    localization_rms_m: float
    final_position_error_m: float
    outcome: str = "running"
    steps: int = 0

    def to_dict(self) -> dict:
        return asdict(self)

    def to_json_dict(self) -> dict:
        """to_dict() with non-finite floats as None, so strict JSON can carry it."""
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in self.to_dict().items()}


class MetricsAccumulator:
    """Feed it StepRecords in order with `add(record)`; `result()` gives the RunMetrics so far."""

    def __init__(self, robot_radius_m: float) -> None:
        self.robot_radius_m = float(robot_radius_m)
        self.reset()

    def reset(self) -> None:
        self.steps = 0
        self.time_s = 0.0
        self.collisions = 0
        self.outcome = "running"
        self._path_m = 0.0
        self._last_est_xy: tuple[float, float] | None = None
        self._min_static_m = math.inf
        self._min_human_m = math.inf
        self._trap_detections = 0
        self._trap_escapes = 0
        self._prev_trap_count: int | None = None
        self._prev_mode: str | None = None
        self._sq_err_sum = 0.0
        self._err_count = 0
        self._final_err = math.nan

    def add(self, record) -> None:
        end = getattr(record, "end_time_s", None)
        self.add_fields(record.time_s if end is None else end, record.collisions,
                        record.outcome, record.telemetry, getattr(record, "path_length_m", None),
                        getattr(record, "clearance_m", None),
                        getattr(record, "human_clearance_m", None),
                        getattr(record, "true_pose", None))

    def add_fields(self, time_s: float, collisions: int, outcome: str, tel, path,
                   static_m: float | None, human_m: float | None, true_pose) -> None:
        """`add` of a record given as its fields (time_s: end_time_s if set, else time_s; tel:
        telemetry; path: path_length_m), for the engine's hot path: no attribute lookups."""
        self.steps += 1
        self.time_s = float(time_s)
        self.collisions = int(collisions)
        self.outcome = outcome
        if tel is not None:
            pose = tel.pose
            est = (pose.x_m, pose.y_m)
        else:
            est = None
        if path is not None:
            self._path_m = float(path)
        elif est is not None:
            if self._last_est_xy is not None:
                self._path_m += math.dist(est, self._last_est_xy)
        self._last_est_xy = est
        radius = self.robot_radius_m
        # conditionals: the values min(current, v) gives (NaN keeps the current), no calls
        if static_m is not None:
            v = static_m - radius
            if v < self._min_static_m:
                self._min_static_m = v
        if human_m is not None:
            v = human_m - radius
            if v < self._min_human_m:
                self._min_human_m = v
        if tel is not None:
            tc = int(tel.trap_count)
            prev = self._prev_trap_count
            if prev is not None and tc > prev:
                self._trap_detections += tc - prev
            elif prev is None and tc > 0:
                self._trap_detections += tc
            self._prev_trap_count = tc
            mode = tel.agpm_mode
            if self._prev_mode == AGPM_ESCAPE and mode == AGPM_GOAL:
                self._trap_escapes += 1
            self._prev_mode = mode
            if true_pose is not None:
                err = math.hypot(est[0] - true_pose.x_m, est[1] - true_pose.y_m)
                self._sq_err_sum += err * err
                self._err_count += 1
                self._final_err = err

    @property
    def min_clearance_m(self) -> float:
        """Smallest body-surface clearance to static obstacles so far (inf before any)."""
        return self._min_static_m

    @property
    def min_human_clearance_m(self) -> float:
        return self._min_human_m

    def result(self) -> RunMetrics:
        rms = math.sqrt(self._sq_err_sum / self._err_count) if self._err_count else math.nan
        return RunMetrics(
            success=self.outcome == "success", time_s=self.time_s, path_length_m=self._path_m,
            collisions=self.collisions, min_clearance_m=self._min_static_m,
            min_human_clearance_m=self._min_human_m, trap_detections=self._trap_detections,
            trap_escapes=self._trap_escapes, localization_rms_m=rms,
            final_position_error_m=self._final_err, outcome=self.outcome, steps=self.steps)
