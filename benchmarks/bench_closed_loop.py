"""Closed-loop speed (sim + nav) and sensor-simulation cost vs world size.

    .venv/bin/python -m benchmarks.bench_closed_loop [--steps 1000] [--repeats 5] [--profile]

Prints medians of:
  1. closed-loop control steps per second in a 200-segment world, as a multiple of real time at
     the 10 Hz control rate (DESIGN.md target >= 1000x, floor 500x), and the sim-side share
     (sense + physics + clearance + record + metrics) and the navigator's, in microseconds per
     step (together they have the 100 us a step that 1000x at 10 Hz allows);
  2. the same closed loop with each sensor suite (nav.params.SENSOR_SUITES: paper, sonar-ring,
     lidar), the paper suite measured in the same run as the reference (target with the lidar:
     >= 500x real time, 200 us a step for the simulator and the navigator together);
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

from nav.params import SENSOR_SUITES
from nav.types import MotionCommand, Pose2D
from sim.engine import Simulation
from sim.robot import SimRobot
from sim.scenario import PolygonObstacle, Scenario, WallObstacle
from sim.sensors import SensorRngs
from sim.world import World


def boxes_scenario(n_boxes: int, size_m: float, rng: np.random.Generator,
                   keep_clear: tuple[tuple[float, float], ...] = ((1.0, 1.0), (19.0, 19.0)),
                   ) -> Scenario:
    """A 20 m x 20 m floor with n_boxes square boxes (4 segments each) away from start/goal."""
    obstacles = []
    while len(obstacles) < n_boxes:
        x, y = rng.uniform(1.0, 19.0, 2)
        if any(np.hypot(x - cx, y - cy) < 1.5 for cx, cy in keep_clear):
            continue
        h = size_m / 2
        obstacles.append(PolygonObstacle([(x - h, y - h), (x + h, y - h), (x + h, y + h),
                                          (x - h, y + h)]))
    return Scenario(name=f"boxes{n_boxes}", bounds_m=(0.0, 0.0, 20.0, 20.0),
                    obstacles=obstacles, start=Pose2D(1.0, 1.0, 0.78), goal=(19.0, 19.0),
                    goal_tolerance_m=0.3, time_limit_s=1e5)


def walls_scenario(n_walls: int, rng: np.random.Generator) -> Scenario:
    """Short thin walls scattered over a floor sized so density stays ~constant."""
    side = max(20.0, float(np.sqrt(n_walls)) * 2.0)
    obstacles = []
    for _ in range(n_walls):
        x, y = rng.uniform(0.0, side, 2)
        a = rng.uniform(0, np.pi)
        obstacles.append(WallObstacle(x, y, x + 0.5 * np.cos(a), y + 0.5 * np.sin(a), 0.05))
    return Scenario(name=f"walls{n_walls}", bounds_m=(0.0, 0.0, side, side), obstacles=obstacles,
                    start=Pose2D(side / 2, side / 2, 0.0), goal=(side / 2 + 1, side / 2),
                    time_limit_s=1e5)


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
                suite: str | None = None, quiet: bool = False) -> tuple[float, float, float]:
    """Print (unless quiet) and return the medians (steps/s, sim us/step, nav us/step)."""
    scenario = boxes_scenario(49, 0.6, np.random.default_rng(7))
    if suite is not None:
        scenario.nav = scenario.nav.replace_in("robot", sensor_suite=suite)
    n_seg = len(World.from_scenario(scenario).segments)
    sim = Simulation(scenario, method=method, seed=1)
    _run_steps(sim, 100)  # warm-up, untimed: loads the compiled kernels, builds the windows
    rates, sim_us, nav_us = [], [], []
    for _ in range(repeats):
        sim.reset(1)
        total_s, nav_s = _run_steps(sim, steps)
        rates.append(steps / total_s)
        sim_us.append(1e6 * (total_s - nav_s) / steps)
        nav_us.append(1e6 * nav_s / steps)
    rate = statistics.median(rates)
    if quiet:
        return rate, statistics.median(sim_us), statistics.median(nav_us)
    print(f"closed loop ({method}), {n_seg}-segment world, Simulation.step(): {rate:,.0f} "
          f"steps/s = {rate * sim.dt_s:,.0f}x real time at {1 / sim.dt_s:g} Hz "
          f"(target >= 1000x, floor 500x)")
    print(f"  sim side (sense + physics + clearance + record + metrics): "
          f"{statistics.median(sim_us):.1f} us/step; navigator: "
          f"{statistics.median(nav_us):.1f} us/step (1000x allows 100 us for both)")
    if profile:
        sim.reset(1)
        prof = cProfile.Profile()
        prof.enable()
        _run_steps(sim, steps)
        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(25)
    return rate, statistics.median(sim_us), statistics.median(nav_us)


def suites_closed_loop(steps: int, repeats: int, method: str) -> None:
    """The closed loop with each sensor suite, interleaved (suite by suite, `repeats` rounds)
    so a shared machine's load falls on all alike; the paper suite is the reference."""
    rounds = {suite: [] for suite in SENSOR_SUITES}
    for _ in range(repeats):
        for suite in SENSOR_SUITES:
            rounds[suite].append(closed_loop(steps, 1, False, method, suite, quiet=True))
    reference = statistics.median(r[0] for r in rounds["paper"])
    for suite, results in rounds.items():
        rate = statistics.median(r[0] for r in results)
        sim_us = statistics.median(r[1] for r in results)
        nav_us = statistics.median(r[2] for r in results)
        print(f"  {suite:<10} suite: {rate:8,.0f} steps/s = {rate * 0.1:6,.0f}x real time "
              f"({sim_us:5.1f} us sim + {nav_us:5.1f} us navigator a step; "
              f"{rate / reference:4.2f}x the paper suite's rate; lidar target >= 500x)")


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
    args = p.parse_args(argv)
    if args.quick:
        args.steps, args.repeats = 300, 2
    closed_loop(args.steps, args.repeats, args.profile, args.method)
    print(f"closed loop ({args.method}) per sensor suite, same world:")
    suites_closed_loop(args.steps, args.repeats, args.method)
    small, n_small = sense_cost(100, 500, args.repeats)
    large, n_large = sense_cost(10_000, 500, args.repeats)
    print(f"sensor simulation: {small:.1f} us/step at {n_small} segments, {large:.1f} us/step "
          f"at {n_large} segments: ratio {large / small:.2f}x (target <= 2x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
