"""Closed-loop speed (sim + nav) on segment, circle, raster and 100,000-obstacle worlds, and
sensor-simulation cost vs world size.

    .venv/bin/python -m benchmarks.bench_closed_loop [--steps 1000] [--repeats 5] [--profile]
        [--worlds boxes49,circles50,...]

Prints medians of:
  1. closed-loop control steps per second of `Simulation(world, "paper", "ekf", 1).step()` as
     a multiple of real time at the 10 Hz control rate (target >= 1000x on every world), with
     the sim side (sense + physics + clearance + record + metrics) and the navigator in
     microseconds per step, on: the 200-segment reference world (49 boxes), circle worlds of
     50, 200, 1,000 (20 m x 20 m) and 10,000 circles (63 m x 63 m, the 1,000 world's
     density: benchmarks.worlds.circle_side_m), the bundled BARN raster map and a
     100,000-obstacle floor (circles, boxes and walls; benchmarks.worlds.mixed_scenario).
     The worlds' repeats are interleaved, so a load change on a shared machine hits them
     alike; each world's cost is also given relative to the reference world's, and the
     10,000-circle world's relative to the 50-circle one's (target <= 1.5x);
  2. the closed loop on the reference world with each sensor suite (nav.params.SENSOR_SUITES:
     paper, sonar-ring, lidar), interleaved, the paper suite the in-run reference (target with
     the lidar: >= 500x real time, 200 us a step for the simulator and the navigator);
  3. sensor simulation (`SimRobot.sense`) per step in a 100- and a 10,000-segment world and their
     ratio (target <= 2x).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import time

import numpy as np

from benchmarks.worlds import boxes_scenario, named_scenario, walls_scenario
from nav.params import SENSOR_SUITES
from nav.types import MotionCommand
from sim.engine import Simulation
from sim.robot import SimRobot
from sim.sensors import SensorRngs
from sim.world import World

REFERENCE = "boxes49"  # the 200-segment world of docs/results.md's closed-loop figure
WORLDS = (REFERENCE, "circles50", "circles200", "circles1000", "circles10000", "barn",
          "mixed100000")
TARGET_X = 1000.0  # real-time factor
TARGET_10K_OVER_50 = 1.5


def world_scenario(name: str):
    """A WORLDS entry's scenario (benchmarks.worlds.named_scenario, plus the boxes)."""
    if name.startswith("boxes"):
        return boxes_scenario(int(name[len("boxes"):]), 0.6, np.random.default_rng(7))
    return named_scenario(name)


class _TimedNavigator:
    """Wraps a navigator and adds up the time spent inside its step()."""

    def __init__(self, navigator) -> None:
        self.inner = navigator
        self.seconds = 0.0

    def step(self, frame):
        t0 = time.perf_counter()
        out = self.inner.step(frame)
        self.seconds += time.perf_counter() - t0
        return out


def _run_steps(sim: Simulation, steps: int) -> tuple[float, float]:
    """(total seconds, navigator seconds) for `steps` Simulation.step() calls."""
    timed = _TimedNavigator(sim.navigator)
    sim.navigator = timed
    nav_s = 0.0
    t0 = time.perf_counter()
    for _ in range(steps):
        if sim.done:
            nav_s += timed.seconds
            sim.reset()
            timed = _TimedNavigator(sim.navigator)
            sim.navigator = timed
        sim.step()
    total = time.perf_counter() - t0
    return total, nav_s + timed.seconds


def closed_loop(steps: int, repeats: int, profile: bool, method: str = "paper",
                worlds: tuple[str, ...] = WORLDS) -> int:
    """Print each world's closed-loop figures; 1 if a target is missed."""
    sims = {}
    for name in worlds:
        sim = Simulation(world_scenario(name), method=method, fusion="ekf", seed=1)
        _run_steps(sim, 100)  # warm-up, untimed: loads the compiled kernels, builds windows
        sims[name] = sim
    total_us: dict[str, list[float]] = {n: [] for n in worlds}
    nav_us: dict[str, list[float]] = {n: [] for n in worlds}
    for _ in range(repeats):  # interleaved: a load change on a shared machine hits all alike
        for name, sim in sims.items():
            sim.reset(1)
            total_s, nav_s = _run_steps(sim, steps)
            total_us[name].append(1e6 * total_s / steps)
            nav_us[name].append(1e6 * nav_s / steps)
    dt_s = next(iter(sims.values())).dt_s
    med = {n: statistics.median(v) for n, v in total_us.items()}
    missed = 0
    print(f"closed loop ({method}, ekf), Simulation.step(), medians of {repeats} x {steps} "
          f"steps (target >= {TARGET_X:.0f}x real time at {1 / dt_s:g} Hz: "
          f"{1e6 * dt_s / TARGET_X:.0f} us a step):")
    for name, sim in sims.items():
        world = sim.world
        rate_x = 1e6 / med[name] * dt_s
        missed += rate_x < TARGET_X
        ref = f"; {med[name] / med[REFERENCE]:.2f}x the {REFERENCE} cost" \
            if REFERENCE in med and name != REFERENCE else ""
        nav = statistics.median(nav_us[name])
        print(f"  {name:>13} ({len(world.segments)} segments, {len(world.circles)} circles): "
              f"{rate_x:,.0f}x real time; sim side {med[name] - nav:.1f} us/step, navigator "
              f"{nav:.1f} us/step{ref}")
    if "circles50" in med and "circles10000" in med:
        ratio = med["circles10000"] / med["circles50"]
        missed += ratio > TARGET_10K_OVER_50
        print(f"  10,000-circle world / 50-circle world cost: {ratio:.2f}x "
              f"(target <= {TARGET_10K_OVER_50}x)")
    if profile:
        sim = sims[worlds[-1]]
        sim.reset(1)
        prof = cProfile.Profile()
        prof.enable()
        _run_steps(sim, steps)
        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(25)
    return 1 if missed else 0


LIDAR_TARGET_X = 500.0  # real-time factor with the lidar suite


def suites_closed_loop(steps: int, repeats: int, method: str = "paper",
                       world: str = REFERENCE) -> int:
    """Print the closed loop on `world` with each sensor suite; 1 if the lidar misses 500x."""
    sims = {}
    for suite in SENSOR_SUITES:
        scenario = world_scenario(world)
        scenario.nav = scenario.nav.replace_in("robot", sensor_suite=suite)
        sim = Simulation(scenario, method=method, fusion="ekf", seed=1)
        _run_steps(sim, 100)  # warm-up, untimed
        sims[suite] = sim
    total_us: dict[str, list[float]] = {s: [] for s in sims}
    nav_us: dict[str, list[float]] = {s: [] for s in sims}
    for _ in range(repeats):  # interleaved: a load change on a shared machine hits all alike
        for suite, sim in sims.items():
            sim.reset(1)
            total_s, nav_s = _run_steps(sim, steps)
            total_us[suite].append(1e6 * total_s / steps)
            nav_us[suite].append(1e6 * nav_s / steps)
    dt_s = sims["paper"].dt_s
    med = {s: statistics.median(v) for s, v in total_us.items()}
    print(f"closed loop ({method}, ekf) per sensor suite, {world} world, medians of {repeats} x "
          f"{steps} steps (lidar target >= {LIDAR_TARGET_X:.0f}x real time):")
    for suite in sims:
        nav = statistics.median(nav_us[suite])
        print(f"  {suite:>10} suite: {1e6 / med[suite] * dt_s:,.0f}x real time; sim side "
              f"{med[suite] - nav:.1f} us/step, navigator {nav:.1f} us/step; "
              f"{med[suite] / med['paper']:.2f}x the paper suite's cost")
    return 1 if 1e6 / med["lidar"] * dt_s < LIDAR_TARGET_X else 0


def sense_cost(n_segments: int, calls: int, repeats: int) -> tuple[float, int]:
    """Median microseconds of one SimRobot.sense() in a world of ~n_segments segments."""
    scenario = walls_scenario(n_segments // 4, np.random.default_rng(3))
    world = World.from_scenario(scenario)
    robot = SimRobot(scenario, world, SensorRngs.from_seed_sequence(np.random.SeedSequence(0)))
    robot.apply(MotionCommand(0.3, 0.25, 0.275, -0.17))
    robot.sense(0.0)  # warm-up, untimed
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(calls):
            robot.sense(0.1 * k)
        samples.append(1e6 * (time.perf_counter() - t0) / calls)
    return statistics.median(samples), len(world.segments)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--profile", action="store_true")
    p.add_argument("--quick", action="store_true", help="300 steps, two repeats")
    p.add_argument("--method", default="paper", help="navigation method (default paper)")
    p.add_argument("--worlds", default=",".join(WORLDS),
                   help=f"comma-separated worlds (default {','.join(WORLDS)})")
    args = p.parse_args(argv)
    if args.quick:
        args.steps, args.repeats = 300, 2
    worlds = tuple(w for w in args.worlds.split(",") if w)
    closed_loop(args.steps, args.repeats, args.profile, args.method, worlds)
    suites_closed_loop(args.steps, args.repeats, args.method)
    small, n_small = sense_cost(100, 500, args.repeats)
    large, n_large = sense_cost(10_000, 500, args.repeats)
    print(f"sensor simulation: {small:.1f} us/step at {n_small} segments, {large:.1f} us/step "
          f"at {n_large} segments: ratio {large / small:.2f}x (target <= 2x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
