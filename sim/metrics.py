"""Per-run metrics (DESIGN.md section 3): `RunMetrics` and the `MetricsAccumulator` that builds it.

The accumulator is fed one record per control step (a `sim.engine.StepRecord`, or anything with
the same attributes), so the app, the batch runner and the hardware session compute identical
numbers. Records without ground truth (`true_pose is None`, a real robot) still give time, path
length of the estimate, collisions and trap counts; localisation and clearance stay NaN/inf.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from nav.types import AGPM_ESCAPE, AGPM_GOAL
from sim.metrics_kernels import social_step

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


# ----------------------------------------------------------------------------------------------
# Social metrics: how the robot treated the humans (issue 14)
# ----------------------------------------------------------------------------------------------

CONTACT_GAP_M = 0.02  # robot and human bodies within this gap = touching (the robot's
# physics stops it up to one sub-step short of contact: 0.015 m at 0.6 m/s, 4 sub-steps)
CONTACT_RELEASE_GAP_M = 0.04  # a contact with a human ends once the gap exceeds this


@dataclass(frozen=True)
class SocialMetrics:
    """How the robot treated the humans in one run (all gaps body surface to body surface).

    min_human_gap_m: smallest gap to any human, sampled at the control rate (inf: no human).
    intimate_time_s / personal_time_s: robot time inside a human's intimate (default 0.45 m)
    or personal (1.2 m) zone, summed over the humans (Hall's proxemics); per_human_* the same
    per human, in scenario order.
    contacts: touching episodes (gap <= CONTACT_GAP_M) with a human; each is attributed from
    the velocities over the step that closed it: robot_contacts where the robot's speed toward
    the human exceeded the human's speed toward the robot, human_contacts otherwise (a walker
    closing on a robot that stands or drives away).
    humans_extra_path_m / humans_delay_s: what the robot cost the social humans, against the
    same crowd run without the robot for as long (sim.crowd.robot_cost): their detour (distance
    walked beyond the route progress made, with minus without) and their route progress lost,
    divided by their desired speed; 0 for blind path humans, NaN when not measured.
    """

    humans: int
    min_human_gap_m: float
    intimate_time_s: float
    personal_time_s: float
    contacts: int
    robot_contacts: int
    human_contacts: int
    humans_extra_path_m: float = math.nan
    humans_delay_s: float = math.nan
    per_human_intimate_s: tuple[float, ...] = ()
    per_human_personal_s: tuple[float, ...] = ()

    def to_dict(self) -> dict:
        return asdict(self)


class SocialAccumulator:
    """Feed it the run's StepRecords in order (`add`); `result()` gives SocialMetrics.

    humans: the scenario's humans (radius_m, intimate_zone_m, personal_zone_m read from each).
    The state observed at a record's time_s is taken to hold until its end_time_s.
    """

    def __init__(self, humans, robot_radius_m: float) -> None:
        self.robot_radius_m = float(robot_radius_m)
        self._radius = np.array([h.radius_m for h in humans], float)
        self._intimate = np.array([h.intimate_zone_m for h in humans], float)
        self._personal = np.array([h.personal_zone_m for h in humans], float)
        self.reset()

    def reset(self) -> None:
        n = len(self._radius)
        self._min_gap = math.inf
        self._in_intimate = np.zeros(n)
        self._in_personal = np.zeros(n)
        self._touching = np.zeros(n, dtype=bool)
        self._contacts = self._robot_contacts = self._human_contacts = 0
        self._has_prev = False  # the previous record: its time, robot and humans
        self._prev_t_s = self._prev_x_m = self._prev_y_m = 0.0
        self._prev_humans = np.zeros((n, 2))

    def add(self, record) -> None:
        pose = record.true_pose
        if pose is None or len(self._radius) == 0:
            return
        t = float(record.time_s)
        end = getattr(record, "end_time_s", None)
        held_s = max((t if end is None else float(end)) - t, 0.0)
        humans = np.asarray(record.human_positions, dtype=float).reshape(-1, 2)
        x, y = float(pose.x_m), float(pose.y_m)
        gap, robot_contacts, human_contacts = social_step(
            humans, x, y, self._radius, self.robot_radius_m, self._intimate, self._personal,
            held_s, CONTACT_GAP_M, CONTACT_RELEASE_GAP_M, self._in_intimate,
            self._in_personal, self._touching, self._has_prev, self._prev_t_s,
            self._prev_x_m, self._prev_y_m, self._prev_humans, t)
        if gap < self._min_gap:
            self._min_gap = gap
        self._contacts += robot_contacts + human_contacts
        self._robot_contacts += robot_contacts
        self._human_contacts += human_contacts
        self._has_prev = True
        self._prev_t_s, self._prev_x_m, self._prev_y_m = t, x, y

    def result(self, extra_path_m: float = math.nan, delay_s: float = math.nan
               ) -> SocialMetrics:
        return SocialMetrics(
            humans=len(self._radius), min_human_gap_m=self._min_gap,
            intimate_time_s=float(self._in_intimate.sum()),
            personal_time_s=float(self._in_personal.sum()), contacts=self._contacts,
            robot_contacts=self._robot_contacts, human_contacts=self._human_contacts,
            humans_extra_path_m=float(extra_path_m), humans_delay_s=float(delay_s),
            per_human_intimate_s=tuple(self._in_intimate.tolist()),
            per_human_personal_s=tuple(self._in_personal.tolist()))
