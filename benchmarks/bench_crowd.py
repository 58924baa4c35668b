"""Closed-loop speed with a crowd: 50 social humans (sim/crowd.py) vs the same world without.

    .venv/bin/python -m benchmarks.bench_crowd [--steps 1000] [--repeats 5] [--humans 50]

The world is bench_closed_loop's 200-segment floor (49 boxes on 20 m x 20 m); the humans walk
ping-pong routes between random points clear of the boxes. Prints the medians of
Simulation.step() as a multiple of real time at 10 Hz for: no humans (the in-run reference),
the humans blind (`path`) and the humans `social` (issue 14's target: >= 500x), and the
crowd's own step (Crowd.advance) in microseconds. Times are this process's CPU time
(time.process_time), so a shared machine's other load inflates them less than wall time would;
the ratio to the reference is the figure to compare across machines.
"""

from __future__ import annotations

import argparse
import copy
import statistics
import time

import numpy as np

from benchmarks.bench_closed_loop import boxes_scenario
from sim.engine import Simulation
from sim.scenario import Human, PolygonObstacle


def crowd_scenario(n_humans: int, behaviour: str, seed: int = 11):
    """bench_closed_loop's box world with n_humans walking between points clear of the boxes."""
    scenario = boxes_scenario(49, 0.6, np.random.default_rng(7))
    centres = np.array([np.mean(o.points, axis=0) for o in scenario.obstacles
                        if isinstance(o, PolygonObstacle)])
    rng = np.random.default_rng(seed)

    def clear_point():
        while True:
            p = rng.uniform(1.0, 19.0, 2)
            if np.min(np.hypot(*(centres - p).T)) > 1.0 and np.hypot(*(p - (1.0, 1.0))) > 2.0:
                return float(p[0]), float(p[1])

    scenario.humans = [Human([clear_point(), clear_point()], float(rng.uniform(0.8, 1.2)),
                             "pingpong", behaviour=behaviour) for _ in range(n_humans)]
    return scenario


def _rate(sim: Simulation, steps: int, repeats: int) -> float:
    """Median steps per second over repeats of `steps` steps (a done run restarts)."""
    rates = []
    for _ in range(repeats):
        sim.reset(1)
        t0 = time.process_time()
        for _ in range(steps):
            if sim.done:
                sim.reset()
            sim.step()
        rates.append(steps / (time.process_time() - t0))
    return statistics.median(rates)


def crowd_advance_us(scenario, steps: int, repeats: int) -> float:
    """Median microseconds of one Crowd.advance (the social force step), robot standing."""
    sim = Simulation(scenario, seed=1)
    crowd = sim.robot.crowd
    samples = []
    for _ in range(repeats):
        crowd.reset()
        t0 = time.process_time()
        for k in range(1, steps + 1):
            crowd.advance(0.1 * k, (1.0, 1.0), (0.0, 0.0), 0.2)
        samples.append(1e6 * (time.process_time() - t0) / steps)
    return statistics.median(samples)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--humans", type=int, default=50)
    p.add_argument("--quick", action="store_true", help="300 steps, two repeats")
    args = p.parse_args(argv)
    if args.quick:
        args.steps, args.repeats = 300, 2
    social = crowd_scenario(args.humans, "social")
    blind = copy.deepcopy(social)
    for h in blind.humans:
        h.behaviour = "path"
    empty = copy.deepcopy(social)
    empty.humans = []
    rows = []
    for label, scenario in (("no humans (reference)", empty),
                            (f"{args.humans} path humans", blind),
                            (f"{args.humans} social humans", social)):
        sim = Simulation(scenario, seed=1)
        _rate(sim, 100, 1)  # warm-up, untimed: compiled kernels, windows
        rows.append((label, _rate(sim, args.steps, args.repeats), sim.dt_s))
    ref = rows[0][1]
    for label, rate, dt in rows:
        print(f"closed loop (paper), 200-segment world, {label}: {rate:,.0f} steps/s = "
              f"{rate * dt:,.0f}x real time ({rate / ref:.2f} of the reference)"
              + ("  (target >= 500x)" if "social" in label else ""))
    print(f"crowd step (Crowd.advance, {args.humans} social humans): "
          f"{crowd_advance_us(social, args.steps, args.repeats):.1f} us per 10 Hz step")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
