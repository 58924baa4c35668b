"""Humans who see the robot: the social force model and the crowd state the world reads.

A human with `behaviour="social"` is a pedestrian of the social force model (Helbing & Molnar
1995, "Social force model for pedestrian dynamics", Phys. Rev. E 51, 4282): it accelerates
toward its next waypoint at its desired speed (relaxation time tau) and is pushed off by an
exponential, elliptical potential around every other human and the robot (weighted by a
field of view), by an exponential potential of every wall, and, in a group, by the group terms
of Moussaid et al. 2010 (coherence toward the group's centre of mass, repulsion between
members too close). The parameters are the published ones (`SocialForceParams`). Beyond HM95,
which treats pedestrians as points: the body radii come off the distances (as in Helbing,
Farkas & Vicsek 2000; at a given centre distance this multiplies HM95's push by
exp((r_i + r_j) / sigma), about 5 for two 0.25 m bodies and sigma = 0.3 m, so that walkers
keep their bodies apart rather than their centres); bodies never interpenetrate (an overlap after a step is pushed out);
people facing each other both step to their right (a share of the head-on push turned
sideways: without it a symmetric meeting is a frozen equilibrium of the deterministic model);
and a standing human walks back to its place when pushed off it.

The model is written here (numba kernels in sim/crowd_kernels.py) rather than taken from a
library: `pysocialforce` (2020, unmaintained) rebuilds its numpy state every step and costs
milliseconds per step for 50 pedestrians, with no notion of an external robot agent; `socialforce`
needs PyTorch; `pyrvo` (ORCA) pulls in ir-sim. 50 social humans here cost tens of microseconds
per 10 Hz control step.

Blind `path` humans stay exact functions of time (Human.position_at); social humans are
integrated once per control period with the robot's pose and velocity at the period's start,
and in between the world sees them moving linearly (`Crowd.positions_at`). Nothing is random,
so a run is deterministic (and the same for a seed) by construction.
"""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass

import numpy as np

from sim import crowd_kernels as ck
from sim.scenario import Human, HumanWalk

GRID_CELL_M = 1.0  # the crowd's obstacle grid (walls within the cutoff of each cell)
TOUCH_MARGIN_M = 0.5  # the overlap pass's grid: primitives within a body radius + this of a cell


@dataclass(frozen=True)
class SocialForceParams:
    """Published parameters: HM95 (tau, v_max factor, V0, sigma, Delta t, phi, c, U0, R) and
    Moussaid et al. 2010 (group coherence beta2, repulsion beta3); the rest are this model's."""

    relaxation_time_s: float = 0.5  # tau (HM95)
    max_speed_factor: float = 1.3  # v_max = 1.3 * desired speed (HM95)
    pedestrian_strength_m2_s2: float = 2.1  # V0 (HM95)
    pedestrian_range_m: float = 0.3  # sigma (HM95)
    ellipse_step_s: float = 2.0  # Delta t of the elliptical potential (HM95: about 2 s)
    fov_half_angle_deg: float = 100.0  # phi: 2 phi = 200 deg field of view (HM95)
    fov_behind_weight: float = 0.5  # c (HM95)
    wall_strength_m2_s2: float = 10.0  # U0 (HM95)
    wall_range_m: float = 0.2  # R (HM95)
    group_coherence_m_s2: float = 1.0  # beta2 (Moussaid et al. 2010)
    group_repulsion_m_s2: float = 1.0  # beta3 (Moussaid et al. 2010)
    group_repulsion_distance_m: float = 0.55  # members closer than this (centres) push apart
    robot_strength_factor: float = 1.0  # the robot's potential = this x a pedestrian's
    waypoint_tolerance_m: float = 0.3  # a waypoint is reached within this distance
    stand_speed_m_s: float = 0.5  # a standing human steps back to its place at most this fast
    stand_arrive_s: float = 1.0  # ... with desired velocity (place - x) / this
    pedestrian_cutoff_m: float = 4.0  # others farther (centres) are ignored: even a walker
    # heading straight in at 1.3 m/s pushes < 0.015 m/s^2 from there (b >= sqrt(4 x 1.4) m)
    wall_cutoff_m: float = 1.5  # walls with a larger surface gap are ignored: force < 0.03
    keep_right_share: float = 0.2  # of a head-on push, turned to the walker's right
    max_substep_s: float = 0.1  # integration step: one per 10 Hz control period (stable:
    # the stiffest term, the wall's U0 / R^2 = 250 s^-2, gives omega dt = 1.6 < 2)

    def validate(self) -> SocialForceParams:
        for name, value in zip(self.__dataclass_fields__, astuple(self), strict=True):
            ok = math.isfinite(value) and (value >= 0.0 if name in (
                "fov_behind_weight", "group_coherence_m_s2", "group_repulsion_m_s2",
                "group_repulsion_distance_m", "robot_strength_factor", "keep_right_share") else value > 0.0)
            if not ok:
                raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
        if not 0.0 < self.fov_half_angle_deg <= 180.0:
            raise ValueError(f"fov_half_angle_deg: must be in (0, 180], got "
                             f"{self.fov_half_angle_deg!r}")
        return self

    def as_array(self) -> np.ndarray:
        """The float64 vector the kernels read (indices ck.P_*)."""
        p = np.empty(ck.N_PARAMS)
        p[ck.P_TAU] = self.relaxation_time_s
        p[ck.P_VMAX_FACTOR] = self.max_speed_factor
        p[ck.P_V0] = self.pedestrian_strength_m2_s2
        p[ck.P_SIGMA] = self.pedestrian_range_m
        p[ck.P_ELL_DT] = self.ellipse_step_s
        p[ck.P_COS_PHI] = math.cos(math.radians(self.fov_half_angle_deg))
        p[ck.P_FOV_C] = self.fov_behind_weight
        p[ck.P_U0] = self.wall_strength_m2_s2
        p[ck.P_R] = self.wall_range_m
        p[ck.P_GROUP_COH] = self.group_coherence_m_s2
        p[ck.P_GROUP_REP] = self.group_repulsion_m_s2
        p[ck.P_GROUP_REP_D] = self.group_repulsion_distance_m
        p[ck.P_ROBOT_FACTOR] = self.robot_strength_factor
        p[ck.P_WP_TOL] = self.waypoint_tolerance_m
        p[ck.P_STAND_SPEED] = self.stand_speed_m_s
        p[ck.P_STAND_ARRIVE] = self.stand_arrive_s
        p[ck.P_PED_CUTOFF] = self.pedestrian_cutoff_m
        p[ck.P_WALL_CUTOFF] = self.wall_cutoff_m
        p[ck.P_KEEP_RIGHT] = self.keep_right_share
        return p


def has_social(humans) -> bool:
    """Does any human of the list walk with the social force model?"""
    return any(getattr(h, "behaviour", "path") == "social" for h in humans)


def obstacle_primitives(segments: np.ndarray, circles: np.ndarray) -> np.ndarray:
    """(P, 5) rows [x0, y0, x1, y1, r]: the segments (r = 0), then the discs (a point, r)."""
    seg = np.asarray(segments, float).reshape(-1, 4)
    circ = np.asarray(circles, float).reshape(-1, 3)
    prims = np.zeros((len(seg) + len(circ), 5))
    prims[:len(seg), :4] = seg
    prims[len(seg):, 0] = prims[len(seg):, 2] = circ[:, 0]
    prims[len(seg):, 1] = prims[len(seg):, 3] = circ[:, 1]
    prims[len(seg):, 4] = circ[:, 2]
    return prims


class WalkTable:
    """The blind walks of a list of humans (`HumanWalk`s) as flat arrays, so that all their
    positions at a time come from one compiled loop (ck.walk_positions) instead of one Python
    call per human: the same numbers as `HumanWalk.position_at`."""

    def __init__(self, walks: list[HumanWalk]) -> None:
        self.count = np.array([len(w.pts) for w in walks], dtype=np.int64)
        self.start = np.concatenate([[0], np.cumsum(self.count)[:-1]]).astype(np.int64)
        self.pts = np.array([p for w in walks for p in w.pts], float).reshape(-1, 2)
        self.cum = np.array([c for w in walks for c in w.cum], float)
        self.speed = np.array([float(w.speed) for w in walks], float)
        self.loop = np.array([w.loop for w in walks], dtype=np.bool_)
        self.still = np.array([w.still for w in walks], dtype=np.bool_)
        self.all_ids = np.arange(len(walks), dtype=np.int64)
        if len(self.cum) != len(self.pts):
            raise ValueError("walks: each point needs its cumulative length")
        # the same arrays packed for ck.walk_positions_packed (half the arguments per call)
        self._floats = np.ascontiguousarray(np.concatenate([self.pts.ravel(), self.cum,
                                                            self.speed]))
        self._ints = np.ascontiguousarray(np.concatenate([
            [len(self.pts), len(walks)], self.start, self.count, self.loop, self.still
        ]).astype(np.int64))

    def positions_into(self, time_s: float, ids: np.ndarray, out: np.ndarray) -> None:
        """out[ids] = the walkers' centres at time_s (out (H, 2) or wider: columns 0 and 1;
        ids int64)."""
        ck.walk_positions_packed(self._floats, self._ints, ids, float(time_s), out)

    def positions_at(self, time_s: float) -> np.ndarray:
        """(H, 2) centres of every walk at time_s."""
        out = np.empty((len(self.count), 2))
        self.positions_into(time_s, self.all_ids, out)
        return out


class Crowd:
    """The humans' state: social humans integrated per control period, path humans exact.

    humans: the scenario's humans; segments (M, 4) / circles (C, 3): the static obstacles
    (World.segments / World.circles); bounds_m: the floor. `positions_at(t)` gives (H, 2)
    centres for t in the last period [t0, t1] (clamped outside it); `advance(t, robot)` moves
    the period on to [t1, t].
    """

    def __init__(self, humans: list[Human], segments: np.ndarray, circles: np.ndarray,
                 bounds_m: tuple[float, float, float, float],
                 params: SocialForceParams | None = None) -> None:
        self.params = (params or SocialForceParams()).validate()
        self._p = self.params.as_array()
        self.humans = list(humans)
        n = len(self.humans)
        self._walks = [HumanWalk(h) for h in self.humans]
        self.social = np.array([h.behaviour == "social" for h in self.humans], dtype=np.bool_)
        self.radius = np.array([h.radius_m for h in self.humans], float)
        self.still = np.array([w.still for w in self._walks], dtype=np.bool_)
        self.v0 = np.array([0.0 if w.still else float(h.speed_m_s)
                            for h, w in zip(self.humans, self._walks, strict=True)], float)
        self.vmax = self.params.max_speed_factor * np.where(
            self.still, self.params.stand_speed_m_s, self.v0)
        groups = [-1 if h.group is None else int(h.group) for h in self.humans]
        self.group = np.array(groups, dtype=np.int64)
        modes = {"loop": ck.MODE_LOOP, "pingpong": ck.MODE_PINGPONG}
        self.mode = np.array([ck.MODE_STILL if w.still else modes[h.mode]
                              for h, w in zip(self.humans, self._walks, strict=True)],
                             dtype=np.int64)
        pts = [np.asarray(h.path, float).reshape(-1, 2) for h in self.humans]
        self._route_pts = np.ascontiguousarray(np.vstack(pts) if pts else np.zeros((0, 2)))
        self._route_n = np.array([len(p) for p in pts], dtype=np.int64)
        self._route_start = np.concatenate([[0], np.cumsum(self._route_n)[:-1]]).astype(
            np.int64) if n else np.zeros(0, np.int64)
        # obstacle grid over the floor (plus the reach, so walls just outside still count)
        self._prims = np.ascontiguousarray(obstacle_primitives(segments, circles))
        self._geom = ck.prim_geometry(self._prims)  # what the wall tests read (the step's)
        reach = self.params.wall_cutoff_m + (float(self.radius.max()) if n else 0.0)
        x0, y0 = bounds_m[0] - reach, bounds_m[1] - reach
        nx = max(1, math.ceil((bounds_m[2] + reach - x0) / GRID_CELL_M))
        ny = max(1, math.ceil((bounds_m[3] + reach - y0) / GRID_CELL_M))
        self._grid = np.array([x0, y0, GRID_CELL_M, nx, ny], float)
        self._cell_start, self._cell_items = ck.build_obstacle_grid(
            self._prims, x0, y0, GRID_CELL_M, nx, ny, reach)
        # the overlap pass needs only what a body can touch (a primitive farther than a radius
        # from the cell cannot overlap; the margin covers the pass's own pushes)
        touch = (float(self.radius.max()) if n else 0.0) + TOUCH_MARGIN_M
        self._touch_start, self._touch_items = ck.build_obstacle_grid(
            self._prims, x0, y0, GRID_CELL_M, nx, ny, touch)
        self._path_ids = np.flatnonzero(~self.social).astype(np.int64)  # the blind walkers
        self._walk_table = WalkTable(self._walks)
        self._walker1 = np.zeros((n, 2))  # work array: the walkers' positions at the period end
        self._robot = np.zeros(6)
        # the constant arrays as ck.crowd_substeps takes them, packed: few arguments to convert
        # per call (the public per-human arrays above stay as they are)
        self._humans_f = np.ascontiguousarray(np.vstack([self.radius, self.v0, self.vmax]))
        self._humans_b = np.ascontiguousarray(np.vstack([self.social, self.still]))
        self._humans_i = np.ascontiguousarray(np.vstack([self.group, self.mode,
                                                         self._route_start, self._route_n]))
        self._step_params = np.concatenate([self._p, self._grid])  # ck.N_STEP_PARAMS
        # int32: half the cache lines of int64 for the step's lookups (a crowd step runs
        # with its data evicted by the rest of the control loop)
        self._grid_start = np.ascontiguousarray(np.vstack([
            self._cell_start, self._touch_start + len(self._cell_items)]).astype(np.int32))
        self._grid_items = np.ascontiguousarray(np.concatenate(
            [self._cell_items, self._touch_items]).astype(np.int32))
        # crowd_substeps' arguments after the state, in its order (`advance`)
        self._step_constants = (self._humans_f, self._humans_b, self._humans_i, self._robot,
                                self._geom, self._grid_start, self._grid_items,
                                self._step_params, self._route_pts, self._walker1)
        self._max_substep_s = self.params.max_substep_s
        self.reset()

    @classmethod
    def from_world(cls, world, params: SocialForceParams | None = None) -> Crowd:
        """The crowd of a `sim.world.World` (its humans and static geometry)."""
        return cls(world.humans, world.segments, world.circles, world.bounds_m, params)

    def reset(self) -> None:
        """Everyone back at p0, at rest (a path human at its walk's time-0 position)."""
        n = len(self.humans)
        self.t0 = self.t1 = 0.0
        self.pos1 = np.array([w.position_at(0.0) for w in self._walks], float).reshape(n, 2)
        self.pos0 = self.pos1.copy()
        self.vel = np.zeros((n, 2))
        self.wp = np.where(self._route_n > 1, 1, 0).astype(np.int64)
        self.step_dir = np.ones(n, dtype=np.int64)
        self.leg_done_m = np.zeros(n)
        self.path_m = np.zeros(n)
        self._speed = np.where(self.social, 0.0, self.v0)  # at rest, the walkers walking
        self._discs_time = math.nan  # the bodies `discs_at` gave last, and their time
        self._discs = np.zeros((n, 3))
        # what the last step left at its end time: the bodies (`discs_at` hands them out
        # until the next step overwrites them) and their centres, contiguous (`positions_at`)
        self._step_discs = np.zeros((n, 3))
        self._centres = np.zeros((n, 2))
        self._step_end_s = math.nan  # t1 once a step left them (nan: none since the reset)

    @property
    def max_speed_m_s(self) -> float:
        """No human moves faster than this (social ones are capped at v_max)."""
        speeds = [float(self.vmax[i]) if self.social[i] else
                  (0.0 if self._walks[i].still else float(self.humans[i].speed_m_s))
                  for i in range(len(self.humans))]
        return max(speeds, default=0.0)

    def positions_at(self, time_s: float) -> np.ndarray:
        """(H, 2) centres at time_s, a new array: path humans exact; social humans linear over
        [t0, t1] (the centres of `discs_at`). At the period's end, the time the robot senses
        next, a copy of the contiguous centres the step left (a third of the time of copying
        the discs' first two columns)."""
        time_s = float(time_s)
        if self._step_end_holds(time_s):
            return self._centres.copy()
        return self.discs_at(time_s)[:, :2].copy()

    def _step_end_holds(self, time_s: float) -> bool:
        """Are the bodies the last step left (at t1) those at time_s? At t1; and after t1 when
        every human is social: they stay at pos1 until the next step, as ck.crowd_discs_at
        places them (a blind walker walks on). The engine senses at k dt, which the period's
        end (k - 1) dt + dt misses by an ulp in about a third of the steps."""
        t1 = self.t1
        return self._step_end_s == t1 and (
            time_s == t1 or (time_s > t1 and not len(self._path_ids)))

    def discs_at(self, time_s: float) -> np.ndarray:
        """(H, 3) bodies [x, y, r] at time_s (centres as `positions_at`), one compiled call
        (ck.crowd_discs_at). Kept until the next time asked or the next step: callers only
        read it. The step itself leaves the bodies at its end time (ck.crowd_substeps), the
        time the robot senses next, in an array of its own that the next step overwrites."""
        time_s = float(time_s)
        if time_s == self._discs_time:
            return self._discs
        if self._step_end_holds(time_s):
            return self._step_discs
        table = self._walk_table
        discs = np.empty((len(self.humans), 3))
        ck.crowd_discs_at(self.pos0, self.pos1, self.radius, self.t0, self.t1, time_s,
                          table.pts, table.cum, table.start, table.count, table.speed,
                          table.loop, table.still, self._path_ids, discs)
        self._discs, self._discs_time = discs, time_s
        return discs

    def speeds_m_s(self, copy: bool = True) -> np.ndarray:
        """(H,) speeds over the ground [m/s]: a social human's model speed at the end of the
        current period, a blind walker's walking speed (0 standing). copy=False: the crowd's
        own array, for a caller that only reads it at once (the PIR's hot path)."""
        return self._speed.copy() if copy else self._speed  # set by each ck.crowd_substeps

    def progress_m(self) -> np.ndarray:
        """(H,) route distance covered by each social human: the legs completed plus the part
        of the current leg behind it (for the delay the robot caused)."""
        out = self.leg_done_m.copy()  # 0 for the still ones
        pts = self._route_pts.tolist()
        for i in np.flatnonzero(self.social & ~self.still).tolist():
            s = int(self._route_start[i])
            (xj, yj), (xp, yp) = pts[s + int(self.wp[i])], pts[s + self._previous_waypoint(i)]
            leg = math.hypot(xj - xp, yj - yp)
            left = math.hypot(xj - self.pos1[i, 0], yj - self.pos1[i, 1])
            out[i] += min(max(leg - left, 0.0), leg)
        return out

    def _previous_waypoint(self, i: int) -> int:
        n = int(self._route_n[i])
        if self.mode[i] == ck.MODE_LOOP:
            return (int(self.wp[i]) - 1) % n
        return int(self.wp[i]) - int(self.step_dir[i])

    def advance(self, time_s: float, robot_xy=None, robot_velocity_xy=(0.0, 0.0),
                robot_radius_m: float = 0.0) -> None:
        """Move the period on to [t1, time_s]: the social humans walk from the state at t1,
        seeing the robot at robot_xy (None: no robot) moving at robot_velocity_xy."""
        time_s = float(time_s)
        dt = time_s - self.t1
        if not dt > 0.0:
            return
        n_sub = max(1, math.ceil(dt / self._max_substep_s - 1e-9))
        pos = self.pos1.copy()
        vel = self.vel
        ids = self._path_ids
        if len(ids):
            walker1 = self._walker1
            self._walk_table.positions_into(time_s, ids, walker1)
            vel[ids] = (walker1[ids] - pos[ids]) / dt
        rob = self._robot
        if robot_xy is None:
            rob[:] = 0.0
        else:
            rob[0], rob[1] = robot_xy
            rob[2], rob[3] = robot_velocity_xy
            rob[4], rob[5] = robot_radius_m, 1.0
        discs = self._step_discs
        ck.crowd_substeps(pos, vel, self.wp, self.step_dir, self.leg_done_m, self.path_m,
                          self._speed, discs, self._centres, *self._step_constants, n_sub,
                          dt / n_sub)
        self.pos0, self.pos1 = self.pos1, pos
        self.t0 = self.t1
        # the bodies and the centres at the new period's end
        self.t1 = self._discs_time = self._step_end_s = time_s
        self._discs = discs


def humans_alone(humans: list[Human], world, duration_s: float, dt_s: float,
                 params: SocialForceParams | None = None) -> Crowd:
    """The same crowd run for duration_s without a robot (the counterfactual of the social
    metrics: what the robot cost the humans), stepped at dt_s like the closed loop."""
    crowd = Crowd(humans, world.segments, world.circles, world.bounds_m, params)
    steps = int(round(duration_s / dt_s))
    for k in range(1, steps + 1):
        crowd.advance(k * dt_s)
    return crowd


def robot_cost(crowd: Crowd, alone: Crowd) -> tuple[float, float]:
    """(extra path [m], delay [s]) of the social humans of `crowd` against the same humans run
    without the robot (`alone`, same duration), summed over the humans. Extra path: the detour,
    distance walked beyond the route progress made, with minus without (a standing human's
    progress is 0: all it walks is detour). Delay: the route progress lost, divided by each
    walker's desired speed. Both over the same duration, so a walker held up walks less but
    its detour and delay still show."""
    social = crowd.social
    with_p, alone_p = crowd.progress_m(), alone.progress_m()
    detour = (crowd.path_m - with_p) - (alone.path_m - alone_p)
    extra = float(np.sum(detour[social]))
    walkers = social & ~crowd.still
    lost = alone_p[walkers] - with_p[walkers]
    return extra, float(np.sum(lost / crowd.v0[walkers]))


def run_with_social_metrics(sim, time_limit_s: float | None = None):
    """Run a `sim.engine.Simulation` to its end; returns (RunMetrics, SocialMetrics). The
    robot's cost to the humans compares its crowd with the same crowd run alone for as long
    (blind path humans lose nothing: they walk as if the robot were not there)."""
    from sim.metrics import SocialAccumulator

    acc = SocialAccumulator(sim.scenario.humans, sim.nav_params.robot.radius_m)
    metrics = sim.run(time_limit_s, on_step=acc.add)
    crowd = sim.robot.crowd
    if crowd is None:
        extra, delay = (0.0, 0.0) if sim.scenario.humans else (math.nan, math.nan)
    else:
        alone = humans_alone(sim.scenario.humans, sim.world, crowd.t1, sim.dt_s, crowd.params)
        extra, delay = robot_cost(crowd, alone)
    return metrics, acc.result(extra, delay)
