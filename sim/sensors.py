"""Seeded sensor models of the simulated robot (DESIGN.md section 3).

Every model takes its parameters from `RobotParams` (geometry, ranges, layout) and `SimParams`
(noise, rates) and draws randomness only from an injected `numpy.random.Generator`, one per
source (`SensorRngs`), so a run is reproducible for a seed and changing one model's draws does
not shift the others' streams.

Sensors sit on the body edge (`RobotParams.sensor_offset_m` from the centre) along their axes.
All sonar and IR rays of one control cycle go through ONE cast of the sensors' body-fixed
`RayFan`: on the real World one compiled call casts, takes each cone's nearest echo and applies
the noise model (`World.fan_readings_m`); with specular misses, or on a world offering only
`cast_rays`, the same steps run around `cast_fan` / `cast_rays`. That is the simulator's hot
path.

Conventions follow nav/types.py: ranges in metres, `math.inf` = no echo within the maximum
range, `None` = no reading this cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from nav.geometry import TWO_PI
from nav.params import LocalizationParams, RangeSensorSpec, RobotParams, range_sensor_specs
from sim.params import SimParams
from sim.sensor_kernels import scan_readings
from sim.world import PIR_MASK_MAX_DETECTORS, RayFan, World
from sim.world_kernels import range_readings

# PIR: more humans than this take one compiled call (World.pir_flags). 0: every world with
# humans does: even for the two of default.json the call costs a fifth of the per-pair loop
# with its cast_rays (5 us against 28 us a step with a human in range; the same flags: the
# loop stays for worlds without pir_flags and as the reference of the kernel's test)
CROWD_HUMANS = 0

RATE_EPS_S = 1e-9  # tolerance when comparing a frame time with a sensor's next due time
ECHO_BEAMS = ("cone", "narrow")  # beam models RangeSensors casts (nearest echo per reading)


class RayWorld(Protocol):
    """The part of `sim.world.World` the sensors use."""

    def cast_rays(self, origins: np.ndarray, angles_rad: np.ndarray, max_range_m: float,
                  time_s: float = 0.0, include_humans: bool = True,
                  return_incidence: bool = False): ...

    def human_positions(self, time_s: float) -> np.ndarray: ...

    def human_speeds_m_s(self, time_s: float) -> np.ndarray: ...

    @property
    def human_radii(self) -> np.ndarray: ...


class FanWorld(RayWorld, Protocol):
    """A world that casts a prepared body-fixed fan directly (`sim.world.World`)."""

    def cast_fan(self, fan: RayFan, x_m: float, y_m: float, heading_rad: float,
                 max_range_m: float, time_s: float = 0.0, include_humans: bool = True,
                 return_incidence: bool = False): ...


@dataclass(frozen=True)
class SensorRngs:
    """One generator per random source, so the streams are independent of each other."""

    ranges: np.random.Generator  # sonar + IR noise, specular misses
    compass: np.random.Generator
    gps: np.random.Generator
    slip: np.random.Generator  # wheel slip in the robot physics

    @staticmethod
    def from_seed_sequence(seq: np.random.SeedSequence) -> SensorRngs:
        children = seq.spawn(4)
        return SensorRngs(*(np.random.default_rng(c) for c in children))

    @staticmethod
    def from_generator(rng: np.random.Generator) -> SensorRngs:
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng: must be a numpy.random.Generator, got {type(rng).__name__}")
        return SensorRngs(*rng.spawn(4))


NORMAL_BLOCK = 256  # standard normal draws a `NormalBlocks` takes from its Generator at once


class NormalBlocks:
    """The standard normal draws of one Generator, handed out in order but drawn `block` at a
    time: the same numbers in the same order as one `rng.standard_normal(n)` call per
    request (numpy's Generator fills a block of n with exactly the values that successive
    calls would return), without the ~1 us a call costs. Only for a Generator that nothing
    else draws from while this hands out its numbers (it draws ahead)."""

    def __init__(self, rng: np.random.Generator, block: int = NORMAL_BLOCK) -> None:
        if not (isinstance(block, int) and block > 0):
            raise ValueError(f"block: must be an integer > 0, got {block!r}")
        self.rng = rng
        self.block = block
        self._values = np.empty(0)
        self._floats: list[float] = []  # _values as Python floats (take_float(s) hand these)
        self._next = 0

    def take(self, n: int) -> np.ndarray:
        """The next n draws, (n,) float64 (a read-only view: the caller keeps it or copies)."""
        start = self._next
        stop = start + n
        if stop > self._values.size:  # refill: what is left, then a fresh block
            self._refill(start, n)
            start, stop = 0, n
        self._next = stop
        return self._values[start:stop]

    def _refill(self, start: int, n: int) -> None:
        """Keep the draws from start on, then a fresh block (at least n values)."""
        fresh = self.rng.standard_normal(max(self.block, n))
        self._values = np.concatenate((self._values[start:], fresh))
        self._values.flags.writeable = False
        self._floats = self._values.tolist()  # the same values, once per block
        self._next = 0

    def take_floats(self, n: int) -> list[float]:
        """The next n draws as Python floats."""
        start = self._next
        stop = start + n
        if stop > len(self._floats):
            self._refill(start, n)
            start, stop = 0, n
        self._next = stop
        return self._floats[start:stop]

    def take_float(self) -> float:
        """The next draw, a Python float (what `rng.standard_normal()` would return)."""
        i = self._next
        if i >= len(self._floats):
            return self.take_floats(1)[0]
        self._next = i + 1
        return self._floats[i]


class RateGate:
    """Fires at multiples of 1/rate_hz: `due(t)` is True on the first frame at or after each."""

    def __init__(self, rate_hz: float) -> None:
        if not (isinstance(rate_hz, (int, float)) and math.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f"rate_hz: must be a finite number > 0, got {rate_hz!r}")
        self.period_s = 1.0 / rate_hz
        self._next_s = 0.0

    def reset(self) -> None:
        self._next_s = 0.0

    def due(self, time_s: float) -> bool:
        if time_s + RATE_EPS_S < self._next_s:
            return False
        # next multiple of the period strictly after this frame (skips missed slots)
        self._next_s = (math.floor((time_s + RATE_EPS_S) / self.period_s) + 1) * self.period_s
        return True


class RangeSensors:
    """The suite's echo sensors (RangeSensorSpec beams "cone" and "narrow"; the paper suite: 8
    sonar cones + 8 IR beams), cast in one batch.

    Cone (sonar): `sim.sonar_rays_per_cone` rays spread evenly over the spec's width_rad; the
    reading is the nearest echo, with Gaussian noise of std `sigma + rel * range`
    (`SimParams.range_noise` of the spec's kind: for sonar `sonar_noise_sigma_m +
    sonar_noise_rel * range`); nearer than min_range_m reads as the minimum (blind zone),
    farther than max_range_m (after noise) is no echo. With `sonar_specular_miss_prob > 0`,
    each cone ray hitting a surface at an incidence above `sonar_specular_max_incidence_deg`
    loses its echo with that probability (grazing incidence reflects the sound away).
    Narrow (IR): one ray along the axis, noise of its kind (`ir_noise_sigma_m`).
    specs: the echo specs, cone specs first (default: those of robot.sensor_suite).
    """

    def __init__(self, robot: RobotParams, sim: SimParams, rng: np.random.Generator,
                 specs: tuple[RangeSensorSpec, ...] | None = None,
                 own_rng: bool = False) -> None:
        self.robot = robot
        self.sim = sim
        self.rng = rng
        if specs is None:
            specs = tuple(spec for spec in range_sensor_specs(robot)
                          if spec.beam in ECHO_BEAMS)
        beams = [spec.beam for spec in specs]
        if beams != sorted(beams, key=ECHO_BEAMS.index):
            raise ValueError(f"range_sensors: echo sensors must list cone beams before narrow "
                             f"ones, got {beams}")
        self.specs = specs
        cones = [spec for spec in specs if spec.beam == "cone"]
        narrows = [spec for spec in specs if spec.beam == "narrow"]
        n_cone = sim.sonar_rays_per_cone
        cone_steps = np.zeros(1) if n_cone == 1 else np.linspace(-0.5, 0.5, n_cone)
        sonar_axes = np.array([a for spec in cones for a in spec.angles_rad], dtype=float)
        cone_width = np.array([spec.width_rad for spec in cones for _ in spec.angles_rad])
        cone_mount_m = np.array([spec.mount_radius_m for spec in cones for _ in spec.angles_rad])
        ir_axes = np.array([a for spec in narrows for a in spec.angles_rad], dtype=float)
        ir_mount_m = np.array([spec.mount_radius_m for spec in narrows for _ in spec.angles_rad])
        self.n_sonar = sonar_axes.size  # cone sensors (readings), first
        self.n_ir = ir_axes.size  # narrow beams, after them
        self.counts = tuple(len(spec.angles_rad) for spec in specs)
        self.n_cone = n_cone
        self._n_readings = self.n_sonar + self.n_ir
        # per ray: mount axis (where its sensor sits) and ray direction, both body frame (N,);
        # cone-major order (ray c * n_sonar + i = offset c of sonar i) so a cone's nearest echo
        # is a reduction over the leading axis of (n_cone, n_sonar)
        mount = np.concatenate([np.tile(sonar_axes, n_cone), ir_axes])
        mount_m = np.concatenate([np.tile(cone_mount_m, n_cone), ir_mount_m])
        cone_offsets = cone_steps[:, None] * cone_width[None, :]
        self._ray_rel_rad = np.concatenate([(cone_offsets + sonar_axes[None, :]).ravel(),
                                            ir_axes])
        self._mount_xy = mount_m[:, None] * np.stack([np.cos(mount), np.sin(mount)], axis=1)
        sensor_of_ray = np.concatenate([np.tile(np.arange(self.n_sonar), n_cone),
                                        self.n_sonar + np.arange(self.n_ir)]).astype(np.int64)
        self._fan = RayFan(self._mount_xy, self._ray_rel_rad, sensor_of_ray)
        self._n_sonar_rays = self.n_sonar * n_cone
        self.max_range_m = max((spec.max_range_m for spec in specs), default=1.0)
        self._specular = sim.sonar_specular_miss_prob > 0.0
        self._specular_rad = math.radians(sim.sonar_specular_max_incidence_deg)
        # per reading: [noise sigma [m], relative noise, min [m], max [m]] (no far band: an
        # echo sensor's noise grows with range through rel)
        self._model = np.array([(*sim.range_noise(spec.kind)[:2], spec.min_range_m,
                                 spec.max_range_m) for spec in specs
                                for _ in spec.angles_rad], dtype=float).reshape(-1, 4)
        self._bounds = np.cumsum((0,) + self.counts).tolist()
        # own_rng: nothing else draws from rng, so without specular misses (whose uniform draws
        # interleave with the noise) the noise may come from blocks drawn ahead: same values
        self._noise = (NormalBlocks(rng) if own_rng and not self._specular
                       else None)
        # the fan kernel's output buffer (read into tuples at once: fan_readings_m's out)
        self._readings = np.empty(self._n_readings)

    def fuses_pir(self, world, pir: PirSensors) -> bool:
        """Can `read_with_pir` stand for `read` and `pir.read` on this world? The real World
        with humans (the detectors' compiled call: more than CROWD_HUMANS), readings without
        specular misses, at most PIR_MASK_MAX_DETECTORS detectors."""
        return (self._n_readings > 0 and not self._specular and isinstance(world, World)
                and len(world.humans) > CROWD_HUMANS
                and len(pir.detector_args[0]) <= PIR_MASK_MAX_DETECTORS)

    def read_with_pir(self, world: World, x_m: float, y_m: float, heading_rad: float,
                      time_s: float, pir: PirSensors
                      ) -> tuple[tuple[tuple[float, ...], ...], tuple[bool, ...]]:
        """(`read(...)`, `pir.read(...)`) in one compiled call (World.fan_readings_pir): the
        same readings, noise drawn as `read` draws it, and the same flags; only where
        `fuses_pir(world, pir)`."""
        blocks = self._noise
        noise = (self.rng.standard_normal(self._n_readings) if blocks is None
                 else blocks.take(self._n_readings))
        flags = world.fan_readings_pir(self._fan, x_m, y_m, heading_rad, self.max_range_m,
                                       time_s, noise, self._model, self._readings,
                                       *pir.detector_args)
        out = self._readings.tolist()
        bounds = self._bounds
        if len(bounds) == 3:  # two specs (the paper suite's sonar and IR): _split inline
            split = bounds[1]
            return (tuple(out[:split]), tuple(out[split:])), flags
        return self._split(out), flags

    def rays(self, x_m: float, y_m: float, heading_rad: float) -> tuple[np.ndarray, np.ndarray]:
        """World-frame ray origins (N, 2) and angles (N,): the sonar rays first, cone-major (the
        first ray of every cone, then the second, ...), then the IR beams."""
        c, s = math.cos(heading_rad), math.sin(heading_rad)
        # row [mx, my] @ [[c, s], [-s, c]] = body -> world rotation of each mount point
        origins = self._mount_xy @ np.array(((c, s), (-s, c)))
        origins += (x_m, y_m)
        return origins, self._ray_rel_rad + heading_rad

    def _split(self, out: list[float]) -> tuple[tuple[float, ...], ...]:
        bounds = self._bounds
        if len(bounds) == 3:  # two specs (the paper suite's sonar and IR): no generator
            return tuple(out[:bounds[1]]), tuple(out[bounds[1]:])
        return tuple(tuple(out[bounds[k]:bounds[k + 1]]) for k in range(len(self.counts)))

    def read(self, world: RayWorld | FanWorld, x_m: float, y_m: float, heading_rad: float,
             time_s: float) -> tuple[tuple[float, ...], ...]:
        """One tuple of ranges [m] per spec, in spec order (inf = no echo): the paper suite's
        (sonar ranges (8,), IR ranges (8,))."""
        if self._n_readings == 0:
            return ()
        spec = self._specular
        if not spec and isinstance(world, World):  # the hot path: one compiled call
            # (the cast draws nothing, so the noise may be drawn first)
            blocks = self._noise
            noise = (self.rng.standard_normal(self._n_readings) if blocks is None
                     else blocks.take(self._n_readings))
            out = world.fan_readings_m(self._fan, x_m, y_m, heading_rad, self.max_range_m,
                                       time_s, noise, self._model, self._readings).tolist()
            bounds = self._bounds
            if len(bounds) == 3:  # two specs (the paper suite's sonar and IR): _split inline
                split = bounds[1]
                return tuple(out[:split]), tuple(out[split:])
            return self._split(out)
        cast_fan = getattr(world, "cast_fan", None)
        if cast_fan is not None:  # the real World: no per-ray origins to build
            out = cast_fan(self._fan, x_m, y_m, heading_rad, self.max_range_m, time_s,
                           include_humans=True, return_incidence=spec)
        else:
            origins, angles = self.rays(x_m, y_m, heading_rad)
            out = world.cast_rays(origins, angles, self.max_range_m, time_s,
                                  include_humans=True, return_incidence=spec)
        dist = np.asarray(out[0] if spec else out, dtype=float)
        ns, nr = self.n_sonar, self._n_sonar_rays
        cone = dist[:nr].reshape(self.n_cone, ns)
        if spec:
            inc = np.asarray(out[1], dtype=float)[:nr].reshape(self.n_cone, ns)
            # draws in sensor-major order (sonar 0's rays first), as the streams always were
            u = self.rng.random(nr).reshape(ns, self.n_cone).T
            lost = (np.abs(inc) > self._specular_rad) & (u < self.sim.sonar_specular_miss_prob)
            cone = np.where(lost, math.inf, cone)
        true_m = np.concatenate([cone.min(axis=0), dist[nr:]])
        noise = (self.rng.standard_normal(len(true_m)) if self._noise is None
                 else self._noise.take(len(true_m)))
        return self._split(range_readings(true_m, noise, self._model).tolist())


class LaserScanner:
    """A laser scan (a RangeSensorSpec with the "scan" beam): one narrow ray per beam, from the
    spec's mount, through `World.cast_fan`; readings true + z * sigma with the sigma of
    `SimParams.range_noise(spec.kind)` (the far one beyond its far_from_m), z standard normal
    clipped to +-clip; nearer than min_range_m reads as the minimum, beyond max_range_m (after
    noise) is no echo. Humans are seen (they are solid to a laser).

    The scanner sits at the robot centre (its spec's mount_radius_m is 0) and its beams are
    evenly spaced: `World.cast_scan` sweeps each obstacle over the beams it subtends, the
    distances of `World.cast_rays` at a fraction of the cost of a thousand rays.
    """

    def __init__(self, spec: RangeSensorSpec, sim: SimParams, rng: np.random.Generator) -> None:
        self.spec = spec
        self.rng = rng
        angles = np.asarray(spec.angles_rad, dtype=float)
        self.n_beams = angles.size
        steps = np.diff(angles)
        if spec.mount_radius_m != 0.0 or self.n_beams < 2 or not np.allclose(
                steps, steps[0], rtol=0.0, atol=1e-12) or steps[0] <= 0.0:
            raise ValueError(f"range_sensors[{spec.kind}]: a scan is cast from the robot "
                             f"centre (mount_radius_m 0) with 2 or more evenly spaced, "
                             f"ascending beams")
        self._step_rad = float(steps[0])
        self._body_cos = np.cos(angles)
        self._body_sin = np.sin(angles)
        sigma, rel, far_sigma, far_from, clip = sim.range_noise(spec.kind)
        self._model = np.array([sigma, rel, far_sigma, far_from, clip, spec.min_range_m,
                                spec.max_range_m])

    def true_ranges(self, world: FanWorld, x_m: float, y_m: float, heading_rad: float,
                    time_s: float) -> np.ndarray:
        """(n_beams,) noiseless ranges [m] at the pose, inf = nothing within max_range_m."""
        return world.cast_scan(x_m, y_m, heading_rad, self._body_cos, self._body_sin,
                               self._step_rad, self.spec.max_range_m, time_s)

    def read(self, world: FanWorld, x_m: float, y_m: float, heading_rad: float,
             time_s: float) -> np.ndarray:
        """(n_beams,) read-only float64 readings [m], beam order, inf = no echo."""
        noise = self.rng.standard_normal(self.n_beams)
        true_m = self.true_ranges(world, x_m, y_m, heading_rad, time_s)
        out = scan_readings(true_m, noise, self._model)
        out.flags.writeable = False
        return out


class PirSensors:
    """Two passive-infrared motion detectors: they see moving humans only, never walls.

    A detector fires when a human centre is within `pir_max_range_m` of the detector, within
    +-pir_fov_rad/2 of its axis, the human walks at least `pir_motion_threshold_m_s` (the
    detector sees a change of the heat it receives, not a presence: a human standing still
    stays unseen), and no static obstacle blocks the line of sight (walls hide a human; the
    wall itself never triggers the detector).
    """

    def __init__(self, robot: RobotParams) -> None:
        self.robot = robot
        self._axes = np.asarray(robot.pir_angles_rad, dtype=float)
        self._half_fov = 0.5 * robot.pir_fov_rad
        self._quiet = (False,) * self._axes.size
        # World.pir_flags' arguments after the pose and before the time (read_with_pir too)
        self.detector_args = (self._axes, robot.sensor_offset_m, robot.pir_max_range_m,
                              self._half_fov, robot.pir_motion_threshold_m_s)

    def read(self, world: RayWorld, x_m: float, y_m: float, heading_rad: float,
             time_s: float) -> tuple[bool, ...]:
        """Flags (2,), right then left."""
        robot = self.robot
        off, max_m, half = robot.sensor_offset_m, robot.pir_max_range_m, self._half_fov
        threshold = robot.pir_motion_threshold_m_s
        compiled = getattr(world, "pir_flags", None)  # World: one compiled call
        # A crowd goes straight to the compiled call, which reads the bodies itself (the
        # centres copied here would only be counted).
        if compiled is not None and len(world.humans) > CROWD_HUMANS:
            return compiled(self._axes, x_m, y_m, heading_rad, off, max_m, half, threshold,
                            time_s)
        humans_xy = world.human_positions(time_s)
        if len(humans_xy) == 0:  # nobody around (the common case): nothing to convert
            return self._quiet
        humans_xy = np.asarray(humans_xy, dtype=float).reshape(-1, 2)
        radii = np.asarray(world.human_radii, dtype=float)
        speeds = np.asarray(world.human_speeds_m_s(time_s), dtype=float)
        # D x H pairs (2 x a few): plain floats, far cheaper than tiny arrays
        origins, bearings, need = [], [], []  # per candidate pair
        moving = [(hx, hy, r) for (hx, hy), r, v in zip(humans_xy.tolist(), radii.tolist(),
                                                        speeds.tolist(), strict=True)
                  if v >= threshold]
        for d, axis in enumerate(self._axes.tolist()):
            axis_world = heading_rad + axis
            ox = x_m + off * math.cos(axis_world)
            oy = y_m + off * math.sin(axis_world)
            for hx, hy, r in moving:
                vx, vy = hx - ox, hy - oy
                dist = math.hypot(vx, vy)
                bearing = math.atan2(vy, vx)
                rel = (bearing - axis_world + math.pi) % (2 * math.pi) - math.pi
                if dist <= max_m and abs(rel) <= half:
                    origins.append((ox, oy))
                    bearings.append(bearing)
                    need.append((d, dist - r))  # the line of sight must reach the body
        if not origins:
            return self._quiet
        hit = np.asarray(world.cast_rays(np.array(origins), np.array(bearings), max_m, time_s,
                                         include_humans=False), dtype=float).tolist()
        flags = [False] * len(self._quiet)
        for (d, body_m), got in zip(need, hit, strict=True):
            if got > body_m:
                flags[d] = True
        return tuple(flags)


class Compass:
    """Magnetic compass: true heading + constant bias + Gaussian noise, at compass_rate_hz."""

    def __init__(self, sim: SimParams, rng: np.random.Generator, own_rng: bool = False) -> None:
        self.sim = sim
        self.rng = rng
        self.gate = RateGate(sim.compass_rate_hz)
        # own_rng: nothing else draws from rng, so its draws may come in blocks (same values)
        self._noise = NormalBlocks(rng) if own_rng else None

    def reset(self) -> None:
        self.gate.reset()

    def read(self, heading_rad: float, time_s: float) -> float | None:
        gate = self.gate
        # RateGate.due inline (this runs every control cycle): not due, or the next slot
        due_s = time_s + RATE_EPS_S
        if due_s < gate._next_s:
            return None
        gate._next_s = (math.floor(due_s / gate.period_s) + 1) * gate.period_s
        sim = self.sim
        blocks = self._noise
        z = float(self.rng.standard_normal()) if blocks is None else blocks.take_float()
        noise = z * sim.compass_noise_sigma_rad
        # wrap_to_pi inline
        return (heading_rad + sim.compass_bias_rad + noise + math.pi) % TWO_PI - math.pi


class IndoorGps:
    """Ultrasonic indoor GPS: time-of-flight counter values per ceiling receiver (paper 4.1).

    count_i = round(slant_i * CL / c + jitter), slant_i = sqrt(dx^2 + dy^2 + h_i^2) from the
    robot's transmitter (at its centre) to receiver i, h_i its height above the transmitter,
    CL = `gps_counter_clock_hz`, c = `speed_of_sound_m_s` (the navigator inverts this with 4.1).
    Per receiver and cycle: with `gps_dropout_prob` it hears nothing (None); with
    `gps_outlier_prob` it hears a reflection, an extra path drawn from an exponential of mean
    `gps_outlier_extra_m`. Fires at `gps_rate_hz`; otherwise the whole tuple is None.
    """

    def __init__(self, receivers_xyh_m: np.ndarray, sim: SimParams, loc: LocalizationParams,
                 rng: np.random.Generator) -> None:
        rec = np.asarray(receivers_xyh_m, dtype=float).reshape(-1, 3)
        if not np.all(np.isfinite(rec)):
            raise ValueError("gps_receivers: coordinates must be finite")
        self.receivers = rec
        self._receivers_xy_h2 = [(x, y, h * h) for x, y, h in rec.tolist()]
        self.sim = sim
        self.counts_per_m = loc.gps_counter_clock_hz / loc.speed_of_sound_m_s
        self.rng = rng
        self.gate = RateGate(sim.gps_rate_hz)

    def reset(self) -> None:
        self.gate.reset()

    def read(self, x_m: float, y_m: float, time_s: float) -> tuple[int | None, ...] | None:
        gate = self.gate
        if time_s + RATE_EPS_S < gate._next_s:  # not due (RateGate.due's test, no call)
            return None
        n = self.receivers.shape[0]
        if n == 0 or not gate.due(time_s):
            return None
        sim = self.sim
        rng = self.rng
        # a few receivers: plain floats, the same operations as the array expressions
        # slant = sqrt(dx^2 + dy^2 + h^2), path = slant (+ extra if an outlier),
        # count = max(rint(path * counts_per_m + jitter), 0)
        # random(2 n) hands out the values of random(n) twice in a row, in that order
        uniform = rng.random(2 * n).tolist()
        u_drop, u_out = uniform[:n], uniform[n:]
        extra = rng.exponential(1.0, n).tolist()
        jitter = rng.standard_normal(n).tolist()
        counts: list[int | None] = []
        for i, (rx, ry, h2) in enumerate(self._receivers_xy_h2):
            dx, dy = rx - x_m, ry - y_m
            path = math.sqrt(dx * dx + dy * dy + h2)
            if u_out[i] < sim.gps_outlier_prob:
                path += extra[i] * sim.gps_outlier_extra_m
            count = round(path * self.counts_per_m + jitter[i] * sim.gps_jitter_counts)
            counts.append(None if u_drop[i] < sim.gps_dropout_prob else max(count, 0))
        return tuple(counts)


class Encoders:
    """Wheel encoders: cumulative ticks of each wheel's rotation, wrapped like the robot's counter.

    The robot reports wheel ROTATION (motor shaft pulses); `add_rotation` takes that rotation
    expressed as nominal travel [m] (rotation angle * nominal wheel radius). The ground travel
    differs by the true wheel radius and slip (see `sim.robot`), which is exactly the error dead
    reckoning accumulates. ticks = floor(cumulative_travel / metres_per_tick) mod 2**bits.
    """

    def __init__(self, robot: RobotParams) -> None:
        self.metres_per_tick = robot.metres_per_tick
        self.modulus = 2 ** robot.encoder_counter_bits
        self.travel_left_m = 0.0
        self.travel_right_m = 0.0

    def reset(self) -> None:
        self.travel_left_m = 0.0
        self.travel_right_m = 0.0

    def add_rotation(self, left_m: float, right_m: float) -> None:
        self.travel_left_m += left_m
        self.travel_right_m += right_m

    def ticks(self) -> tuple[int, int]:
        mpt = self.metres_per_tick
        return (math.floor(self.travel_left_m / mpt) % self.modulus,
                math.floor(self.travel_right_m / mpt) % self.modulus)
