"""The simulated differential-drive robot behind the seam (DESIGN.md section 3).

`SimRobot` takes `MotionCommand`s and produces `SensorFrame`s, like the real robot does over the
serial link. Physics per control cycle: `physics_substeps` sub-steps (more when needed so one
sub-step never moves farther than half the body radius), each one
  1. ramps both wheel speeds toward the commanded ones at most `max_accel_m_s2 * dt`,
  2. turns the wheels (encoders count this rotation, at the NOMINAL geometry),
  3. moves the body by the TRUE ground travel: nominal travel * (1 + wheel_radius_error) *
     (1 + slip), slip ~ N(0, wheel_slip_sigma) drawn once per control cycle and wheel, over the
     TRUE wheelbase nominal * (1 + wheelbase_error), integrated as an exact arc,
  4. refuses the move if the body circle at the new pose collides (unless it moves out of an
     overlap a walking human caused): the robot stops (wheel speeds 0, wheels stalled, no
     ticks) and one collision is counted per contact episode (the episode ends once the body
     is `CONTACT_RELEASE_M` clear again).
"""

from __future__ import annotations

import math
from typing import Protocol

import numba
import numpy as np

from nav.geometry import TWO_PI, wrap_to_pi
from nav.params import LocalizationParams, RobotParams, range_sensor_specs
from nav.types import (
    RANGE_FRAME_FIELDS,
    MotionCommand,
    Pose2D,
    SensorFrame,
    frozen_from_dict,
)
from sim.crowd import Crowd, has_social
from sim.params import SimParams
from sim.sensors import (
    ECHO_BEAMS,
    RATE_EPS_S,
    Compass,
    Encoders,
    IndoorGps,
    LaserScanner,
    NormalBlocks,
    PirSensors,
    RangeSensors,
    SensorRngs,
)

# the SensorFrame fields of range readings, one per kind (nav.types.RANGE_FRAME_FIELDS)
_RANGE_FIELDS = tuple(fields[0] for fields in RANGE_FRAME_FIELDS.values())
assert _RANGE_FIELDS == ("sonar_range_m", "ir_range_m", "laser_range_m")  # SimRobot.sense

CONTACT_RELEASE_M = 0.02  # a contact episode ends when the body is this far from obstacles
MAX_SUBSTEP_TRAVEL_FRACTION = 0.5  # of the body radius: no sub-step can tunnel through a wall
STRAIGHT_OMEGA_EPS = 1e-9  # [rad/s] below this the arc is integrated as a straight line
# slack of the PIR gate (SimRobot.sense) over the detectors' reach: far above the rounding of
# a detector's position and distance (a few ulp of the coordinates)
PIR_GATE_MARGIN_M = 1e-6
# the PIR gate runs for worlds of up to this many humans (a loop over a few centres costs less
# than the detectors' call it saves; a crowd's detectors read the bodies in one compiled call)
PIR_GATE_MAX_HUMANS = 4


class PhysicsWorld(Protocol):
    def cast_rays(self, origins, angles_rad, max_range_m, time_s=0.0, include_humans=True,
                  return_incidence=False): ...

    def clearance(self, xy, time_s: float) -> tuple[float, float]: ...

    def human_positions(self, time_s: float) -> np.ndarray: ...


@numba.njit(cache=True, nogil=True)
def arc_step(x_m: float, y_m: float, heading_rad: float, v_m_s: float, omega_rad_s: float,
             dt_s: float) -> tuple[float, float, float]:
    """Exact constant-(v, w) arc over dt_s; returns the new (x_m, y_m, heading_rad), the
    heading wrapped to [-pi, pi) as nav.geometry.wrap_to_pi does."""
    dth = omega_rad_s * dt_s
    if abs(omega_rad_s) < STRAIGHT_OMEGA_EPS:
        return (x_m + v_m_s * dt_s * math.cos(heading_rad),
                y_m + v_m_s * dt_s * math.sin(heading_rad), heading_rad)
    r = v_m_s / omega_rad_s
    h1 = heading_rad + dth
    return (x_m + r * (math.sin(h1) - math.sin(heading_rad)),
            y_m - r * (math.cos(h1) - math.cos(heading_rad)), (h1 + math.pi) % TWO_PI - math.pi)


@numba.njit(cache=True, nogil=True)
def _free_bound_m(has_ref: bool, ref_static_m: float, ref_human_m: float, ref_time_s: float,
                  moved_m: float, human_speed_m_s: float, time_s: float) -> float:
    """min(SimRobot.clearance_bound(time_s)): -inf before any exact query."""
    if not has_ref:
        return -np.inf
    return min(ref_static_m - moved_m,
               ref_human_m - moved_m - human_speed_m_s * max(time_s - ref_time_s, 0.0))


@numba.njit(cache=True, nogil=True)
def _free_substeps(k0: int, n: int, t_start_s: float, sub_s: float, dv_m_s: float,
                   gain_l: float, gain_r: float, wheelbase_m: float, radius_m: float,
                   human_speed_m_s: float, release_m: float, x: float, y: float, h: float,
                   vl: float, vr: float, target_l: float, target_r: float, moved_m: float,
                   path_m: float, travel_l_m: float, travel_r_m: float, contact: bool,
                   has_ref: bool, ref_static_m: float, ref_human_m: float, ref_time_s: float):
    """Physics sub-steps k0..n-1 of `SimRobot.advance` that need no world query.

    Each sub-step: at constant wheel speeds, coast the rest of the cycle as one arc if the
    clearance bound proves it free (then done); else ramp the wheel speeds by at most
    dv_m_s, move by the trapezoidal travel times the true gains over the true wheelbase (one
    exact arc), and stop BEFORE committing a move the bound cannot prove free: that sub-step
    needs the world (Python does it). Returns (k, needs_query, the state x, y, h, vl, vr,
    moved_m, path_m, travel_l_m, travel_r_m, contact before sub-step k, and sub-step k's
    candidate move x, y, h, vl, vr, dl_nom, dr_nom, step_m, time_s) - k = n when done.
    """
    for k in range(k0, n):
        t = t_start_s + (k + 1) * sub_s
        vl0, vr0 = vl, vr
        if vl0 == target_l and vr0 == target_r and k < n - 1:
            # the rest of the cycle at constant wheel speeds: one exact arc, if provably free
            span = (n - k) * sub_s
            dl_nom, dr_nom = vl * span, vr * span
            dl, dr = dl_nom * gain_l, dr_nom * gain_r
            ds = 0.5 * (dl + dr)
            t1 = t_start_s + k * sub_s + span
            lb = _free_bound_m(has_ref, ref_static_m, ref_human_m, ref_time_s, moved_m,
                               human_speed_m_s, t1)
            if not lb - abs(ds) < radius_m + release_m:
                if ds != 0.0 or dr != dl:
                    x, y, h = arc_step(x, y, h, ds / span, (dr - dl) / wheelbase_m / span, span)
                    moved_m += abs(ds)
                    travel_l_m += dl_nom
                    travel_r_m += dr_nom
                    path_m += abs(ds)
                if contact and _free_bound_m(has_ref, ref_static_m, ref_human_m, ref_time_s,
                                             moved_m, human_speed_m_s, t1) \
                        >= radius_m + release_m:
                    contact = False
                break
        d_l, d_r = target_l - vl0, target_r - vr0
        vl1 = vl0 + (dv_m_s if d_l > dv_m_s else -dv_m_s if d_l < -dv_m_s else d_l)
        vr1 = vr0 + (dv_m_s if d_r > dv_m_s else -dv_m_s if d_r < -dv_m_s else d_r)
        # trapezoidal wheel travel over the ramp (nominal geometry, what the encoders see)
        dl_nom, dr_nom = 0.5 * (vl0 + vl1) * sub_s, 0.5 * (vr0 + vr1) * sub_s
        dl, dr = dl_nom * gain_l, dr_nom * gain_r
        ds, dth = 0.5 * (dl + dr), (dr - dl) / wheelbase_m
        if ds == 0.0 and dth == 0.0:
            vl, vr = vl1, vr1
            continue
        x1, y1, h1 = arc_step(x, y, h, ds / sub_s, dth / sub_s, sub_s)
        step_m = abs(ds)
        # safe without a query while the bound after this move stays above the body radius
        lb = _free_bound_m(has_ref, ref_static_m, ref_human_m, ref_time_s, moved_m,
                           human_speed_m_s, t)
        if step_m > 0.0 and lb - step_m < radius_m:
            return (k, True, x, y, h, vl, vr, moved_m, path_m, travel_l_m, travel_r_m, contact,
                    x1, y1, h1, vl1, vr1, dl_nom, dr_nom, step_m, t)
        moved_m += step_m
        x, y, h = x1, y1, h1
        vl, vr = vl1, vr1
        travel_l_m += dl_nom
        travel_r_m += dr_nom
        path_m += step_m
        if contact and _free_bound_m(has_ref, ref_static_m, ref_human_m, ref_time_s, moved_m,
                                     human_speed_m_s, t) >= radius_m + release_m:
            contact = False
    return (n, False, x, y, h, vl, vr, moved_m, path_m, travel_l_m, travel_r_m, contact,
            x, y, h, vl, vr, 0.0, 0.0, 0.0, 0.0)


class SimRobot:
    """Simulated robot: `apply(cmd)`, `advance(dt_s)`, `sense(time_s) -> SensorFrame`.

    scenario: provides `.start`, `.nav` (NavParams: robot geometry), `.sim` (SimParams) and
    `.gps_receivers` (objects with x_m, y_m, height_m). rng: one Generator (split into one
    stream per source) or a ready `SensorRngs`.
    """

    def __init__(self, scenario, world: PhysicsWorld,
                 rng: np.random.Generator | SensorRngs | None = None,
                 robot: RobotParams | None = None, sim: SimParams | None = None,
                 localization: LocalizationParams | None = None) -> None:
        self.world = world
        self.robot = robot if robot is not None else scenario.nav.robot
        self.sim = sim if sim is not None else scenario.sim
        self.robot.validate()
        self.sim.validate()
        loc = localization if localization is not None else scenario.nav.localization
        if rng is None:
            rng = np.random.default_rng(0)
        self.rngs = rng if isinstance(rng, SensorRngs) else SensorRngs.from_generator(rng)
        receivers = np.array([[g.x_m, g.y_m, g.height_m] for g in scenario.gps_receivers],
                             dtype=float).reshape(-1, 3)
        # the suite's range sensors: the echo sensors (cone, narrow) in one fan, each laser
        # scan its own (nav.params.range_sensor_specs: one spec per kind)
        specs = range_sensor_specs(self.robot)
        self.range_specs = specs
        scan_specs = tuple(spec for spec in specs if spec.beam not in ECHO_BEAMS)
        # the echo sensors own the range stream unless a laser scanner draws from it too
        self.ranges = RangeSensors(self.robot, self.sim, self.rngs.ranges,
                                   tuple(spec for spec in specs if spec.beam in ECHO_BEAMS),
                                   own_rng=not scan_specs)
        self.scanners = tuple(LaserScanner(spec, self.sim, self.rngs.ranges)
                              for spec in scan_specs)
        # the frame's range fields: every kind's empty by default, the suite's filled in sense
        self._echo_fields = tuple(RANGE_FRAME_FIELDS[spec.kind][0] for spec in self.ranges.specs)
        self._scan_fields = tuple(RANGE_FRAME_FIELDS[sc.spec.kind][0] for sc in self.scanners)
        self._empty_ranges = {fields[0]: () for fields in RANGE_FRAME_FIELDS.values()}
        self._empty_ranges.update({fields[1]: () for fields in RANGE_FRAME_FIELDS.values()
                                   if fields[1] is not None})
        for spec in self.ranges.specs:
            valid_field = RANGE_FRAME_FIELDS[spec.kind][1]
            if valid_field is not None:
                self._empty_ranges[valid_field] = (True,) * len(spec.angles_rad)
        self.pir = PirSensors(self.robot)
        self.compass = Compass(self.sim, self.rngs.compass, own_rng=True)
        self.gps = IndoorGps(receivers, self.sim, loc, self.rngs.gps)
        self.encoders = Encoders(self.robot)
        self._slip_noise = NormalBlocks(self.rngs.slip)  # only advance draws from this stream
        self._substeps = (math.nan, 0, 0.0, 0.0)  # (dt_s, n, sub-step [s], dv [m/s]) cached
        # the frame's constant parts, built once (sense runs every control cycle)
        self._sonar_valid = self._empty_ranges["sonar_valid"]
        self._ir_valid = self._empty_ranges["ir_valid"]
        self._paper_fields = self._echo_fields == ("sonar_range_m", "ir_range_m") \
            and not self.scanners
        # no humans, no PIR detection: World snapshots its humans, so this holds for the run
        n_pir = len(self.robot.pir_angles_rad)
        self._pir_quiet = (False,) * n_pir if not getattr(world, "humans", True) else None
        # A detector fires only for a human centre within pir_max_range_m of the detector,
        # which sits sensor_offset_m from the body centre (PirSensors): a human farther than
        # their sum from the centre fires none, so sense skips the detectors' cone and
        # line-of-sight tests unless one is that near. Few humans only
        # (PIR_GATE_MAX_HUMANS). Squared, with PIR_GATE_MARGIN_M slack.
        self._pir_gate_reach2_m2 = None
        if (self._pir_quiet is None
                and 0 < len(getattr(world, "humans", ())) <= PIR_GATE_MAX_HUMANS):
            reach_m = self.robot.pir_max_range_m + self.robot.sensor_offset_m + PIR_GATE_MARGIN_M
            self._pir_gate_reach2_m2 = reach_m * reach_m
        self._pir_none = (False,) * n_pir
        # the range readings and the PIR detectors in one compiled call where they can be
        # (sense: the paper suite on the real World with humans)
        self._fused_pir = self._pir_quiet is None and self.ranges.fuses_pir(world, self.pir)
        # apply's turn-rate limit: half the largest wheel-speed difference [m/s]
        self._half_speed_difference_max_m_s = (0.5 * self.robot.max_omega_rad_s
                                               * self.robot.wheelbase_m)
        self._true_radius_l = 1.0 + self.sim.wheel_radius_error_left
        self._true_radius_r = 1.0 + self.sim.wheel_radius_error_right
        self._true_wheelbase_m = self.robot.wheelbase_m * (1.0 + self.sim.wheelbase_error)
        # fastest possible ground speed, to size the physics sub-steps (4 sigma of slip)
        self._max_ground_m_s = self.robot.max_speed_m_s * (
            1.0 + max(abs(self.sim.wheel_radius_error_left),
                      abs(self.sim.wheel_radius_error_right)) + 4.0 * self.sim.wheel_slip_sigma)
        self._max_human_speed_m_s = max(
            [float(h.speed_m_s) for h in getattr(world, "humans", []) if h.mode != "stand"],
            default=0.0)
        # social humans (sim/crowd.py) walk with the robot's pose: this robot owns their state
        self.crowd = None
        if has_social(getattr(world, "humans", [])) and hasattr(world, "attach_crowd"):
            self.crowd = Crowd.from_world(world)
            world.attach_crowd(self.crowd)
            self._max_human_speed_m_s = max(self._max_human_speed_m_s,
                                            self.crowd.max_speed_m_s)
        self.reset(scenario.start)

    # -- state -------------------------------------------------------------------------------
    def reset(self, pose: Pose2D) -> None:
        for name, v in (("start.x_m", pose.x_m), ("start.y_m", pose.y_m),
                        ("start.heading_rad", pose.heading_rad)):
            if not math.isfinite(v):
                raise ValueError(f"{name}: must be finite, got {v!r}")
        self._x, self._y, self._h = float(pose.x_m), float(pose.y_m), wrap_to_pi(pose.heading_rad)
        self._vl = self._vr = 0.0  # actual wheel surface speeds (nominal geometry) [m/s]
        self._target_l = self._target_r = 0.0
        self._in_contact = False
        self._clearance_key: tuple[float, float, float] | None = None
        self._clearance = (math.inf, math.inf)
        self._ref: tuple[float, float, float] | None = None  # last exact (static, human, time)
        self._moved_m = 0.0  # centre travel since that query
        self.collisions = 0
        self.path_length_m = 0.0
        self.time_s = 0.0
        self.encoders.reset()
        self.compass.reset()
        self.gps.reset()
        if self.crowd is not None:
            self.crowd.reset()
            self.world.humans_moved()

    @property
    def true_pose(self) -> Pose2D:
        return frozen_from_dict(Pose2D, {"x_m": self._x, "y_m": self._y, "heading_rad": self._h})

    @property
    def wheel_speeds_m_s(self) -> tuple[float, float]:
        return self._vl, self._vr

    @property
    def in_contact(self) -> bool:
        return self._in_contact

    # -- actuation ---------------------------------------------------------------------------
    def apply(self, cmd: MotionCommand) -> None:
        """Set the wheel-speed targets, limited to max_speed_m_s and max_omega_rad_s."""
        if cmd.stop:
            self._target_l = self._target_r = 0.0
            return
        left, right = float(cmd.left_m_s), float(cmd.right_m_s)
        if not (math.isfinite(left) and math.isfinite(right)):
            raise ValueError(f"command: wheel speeds must be finite, got ({left!r}, {right!r})")
        vmax = self.robot.max_speed_m_s
        # clamps as conditionals (the values min(max(v, -lim), lim) gives, without the calls)
        left = vmax if left > vmax else -vmax if left < -vmax else left
        right = vmax if right > vmax else -vmax if right < -vmax else right
        # limit the turn rate by shrinking the wheel-speed difference around the mean
        half_max = self._half_speed_difference_max_m_s
        mean, half = 0.5 * (left + right), 0.5 * (right - left)
        half = half_max if half > half_max else -half_max if half < -half_max else half
        self._target_l, self._target_r = mean - half, mean + half

    def clearance(self, time_s: float) -> tuple[float, float]:
        """(static_m, human_m) from the body CENTRE at time_s (see World.clearance), exact.

        Cached for the current pose and time; every exact query also restarts the free-motion
        bound of `clearance_bound`."""
        key = (self._x, self._y, time_s)
        if self._clearance_key != key:
            self._clearance = self.world.clearance((self._x, self._y), time_s)
            self._clearance_key = key
            self._ref = (self._clearance[0], self._clearance[1], time_s)
            self._moved_m = 0.0
        return self._clearance

    def clearance_bound(self, time_s: float) -> tuple[float, float]:
        """Cheap lower bounds (static_m, human_m) of `clearance(time_s)`, no world query: the last
        exact clearance minus the distance moved since, and minus what the fastest human could
        have closed in the time since. (-inf, -inf) before any exact query."""
        if self._ref is None:
            return -math.inf, -math.inf
        static_m, human_m, t_ref = self._ref
        return (static_m - self._moved_m,
                human_m - self._moved_m - self._max_human_speed_m_s * max(time_s - t_ref, 0.0))

    def advance(self, dt_s: float, time_s: float | None = None) -> bool:
        """Simulate dt_s of physics from time_s (default: the robot's own clock).

        Returns True if a new collision started during it. Collision checks are skipped while
        `clearance_bound` (last exact clearance minus the distance moved since, minus what the
        fastest human could have closed in) stays above the body radius: far from obstacles a
        query is needed only every (clearance - radius) metres of travel.
        """
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s: must be a finite number > 0, got {dt_s!r}")
        if time_s is not None:
            self.time_s = float(time_s)
        r = self.robot
        substeps = self._substeps
        if substeps[0] != dt_s:  # the sub-step sizes of this period (one period in a run)
            n = max(self.sim.physics_substeps,
                    math.ceil(self._max_ground_m_s * dt_s
                              / (MAX_SUBSTEP_TRAVEL_FRACTION * r.radius_m)))
            sub = dt_s / n
            substeps = self._substeps = (dt_s, n, sub, r.max_accel_m_s2 * sub)
        _dt, n, sub, dv = substeps
        sigma = self.sim.wheel_slip_sigma
        if sigma > 0:
            # plain floats: numpy scalars would make every sub-step's arithmetic ~5x slower
            z_l, z_r = self._slip_noise.take_floats(2)  # (the slip stream's own draws)
            slip_l, slip_r = z_l * sigma, z_r * sigma
        else:
            slip_l = slip_r = 0.0
        gain_l = self._true_radius_l * (1.0 + slip_l)
        gain_r = self._true_radius_r * (1.0 + slip_r)
        wb = self._true_wheelbase_m
        radius = r.radius_m
        encoders = self.encoders
        t_start = self.time_s
        if self.crowd is not None:  # the social humans take their step seeing the robot now
            v = 0.5 * (self._vl + self._vr)
            self.crowd.advance(t_start + dt_s, (self._x, self._y),
                               (v * math.cos(self._h), v * math.sin(self._h)), radius)
            self.world.humans_moved()
        new_collision = False
        k = 0
        while k < n:
            ref = self._ref
            has_ref = ref is not None
            rs, rh, rt = ref if has_ref else (0.0, 0.0, 0.0)
            (k, needs_query, self._x, self._y, self._h, self._vl, self._vr, self._moved_m,
             self.path_length_m, encoders.travel_left_m, encoders.travel_right_m,
             self._in_contact, x, y, h, vl, vr, dl_nom, dr_nom, step_m, t) = _free_substeps(
                k, n, t_start, sub, dv, gain_l, gain_r, wb, radius, self._max_human_speed_m_s,
                CONTACT_RELEASE_M, self._x, self._y, self._h, self._vl, self._vr,
                self._target_l, self._target_r, self._moved_m, self.path_length_m,
                encoders.travel_left_m, encoders.travel_right_m, self._in_contact, has_ref,
                rs, rh, rt)
            if not needs_query:
                break
            # sub-step k's move needs the world: check the body circle at the new pose
            k += 1
            static1, human1 = self.world.clearance((x, y), t)
            if static1 < radius or human1 < radius:
                if min(static1, human1) <= min(self.clearance(t)):
                    # move refused: the robot stops against the obstacle, wheels stall
                    self._vl = self._vr = 0.0
                    self._target_l = self._target_r = 0.0
                    if not self._in_contact:
                        self._in_contact = True
                        self.collisions += 1
                        new_collision = True
                    continue
            self._ref, self._moved_m = (static1, human1, t), 0.0
            self._clearance_key = (x, y, t)
            self._clearance = (static1, human1)
            self._x, self._y, self._h = x, y, h
            self._vl, self._vr = vl, vr
            encoders.add_rotation(dl_nom, dr_nom)
            self.path_length_m += step_m
            if self._in_contact and min(self.clearance_bound(t)) >= radius + CONTACT_RELEASE_M:
                self._in_contact = False
        self.time_s = t_start + dt_s
        return new_collision

    # -- sensing -----------------------------------------------------------------------------
    def sense(self, time_s: float, human_xy: np.ndarray | None = None) -> SensorFrame:
        """All readings at the current true pose, stamped time_s. human_xy: the world's
        `human_positions(time_s)` if the caller has them already (only read)."""
        x, y, h = self._x, self._y, self._h
        # the PIR detectors need a look unless no human is near enough to fire one (the
        # gate: a pure test on the centres, so it may come first; the detectors and the
        # range sensors' noise draws are independent)
        pir = self._pir_quiet
        read_pir = False
        if pir is None:
            reach2 = self._pir_gate_reach2_m2
            if reach2 is not None:
                if human_xy is None:
                    human_xy = self.world.human_positions(time_s)
                pir = self._pir_none  # unless a human is near enough to fire a detector
                for hx, hy in human_xy.tolist():
                    dx, dy = hx - x, hy - y
                    if dx * dx + dy * dy <= reach2:
                        read_pir = True
                        break
            else:
                read_pir = True
        if self._paper_fields:  # the paper suite (every cycle): sonar and IR, nothing to merge
            if read_pir and self._fused_pir:  # both in one compiled call
                (sonar, ir), pir = self.ranges.read_with_pir(self.world, x, y, h, time_s,
                                                             self.pir)
                read_pir = False
            else:
                sonar, ir = self.ranges.read(self.world, x, y, h, time_s)
            laser = ()
        else:
            ranges = dict(zip(self._echo_fields, self.ranges.read(self.world, x, y, h, time_s),
                              strict=True))
            for name, scanner in zip(self._scan_fields, self.scanners, strict=True):
                ranges[name] = scanner.read(self.world, x, y, h, time_s)
            sonar, ir, laser = (ranges.get(name, ()) for name in _RANGE_FIELDS)
        if read_pir:
            pir = self.pir.read(self.world, x, y, h, time_s)
        ticks_l, ticks_r = self.encoders.ticks()
        gps = self.gps
        # IndoorGps.read's not-due test inline: it fires at 1-2 Hz, this runs every cycle
        gps_counts = (None if time_s + RATE_EPS_S < gps.gate._next_s
                      else gps.read(x, y, time_s))
        return frozen_from_dict(SensorFrame, {
            "time_s": float(time_s), "ticks_left": ticks_l, "ticks_right": ticks_r,
            "sonar_range_m": sonar, "ir_range_m": ir, "sonar_valid": self._sonar_valid,
            "ir_valid": self._ir_valid, "pir_detected": pir,
            "compass_heading_rad": self.compass.read(h, time_s), "laser_range_m": laser,
            "gps_counts": gps_counts})
