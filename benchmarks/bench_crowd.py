"""Closed-loop speed with a crowd: 50 social humans (sim/crowd.py) vs the same world without.

    .venv/bin/python -m benchmarks.bench_crowd [--steps 1000] [--repeats 5] [--humans 50]

The world is bench_closed_loop's 200-segment floor (49 boxes on 20 m x 20 m); the humans walk
ping-pong routes between random points clear of the boxes. Prints the medians of
Simulation.step() as a multiple of real time at 10 Hz for: no humans (the in-run reference),
the humans blind (`path`) and the humans `social` (issue 14's target: >= 500x), and paper* in
the same social crowd (its plans and human speed cap on top), each as CPU
time (time.process_time: a shared machine's other load inflates it less) and wall time, with
the ratio to the reference and the humans' extra CPU microseconds a step over it (the three
take turns within each repeat, so load swings hit them alike), and the crowd's own step
(Crowd.advance, back to back and inside the running loop) and the crowd evaluation's social
metrics (SocialAccumulator.add) in microseconds. The ratio and the extra microseconds are the
figures to compare across machines.
"""

from __future__ import annotations

import argparse
import copy
import statistics
import time

import numpy as np

from benchmarks.bench_closed_loop import boxes_scenario
from sim.engine import Simulation
from sim.metrics import SocialAccumulator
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


def _time_steps(sim: Simulation, steps: int) -> tuple[float, float]:
    """(CPU seconds, wall seconds) of `steps` steps from a reset (a done run restarts)."""
    sim.reset(1)
    c0, w0 = time.process_time(), time.perf_counter()
    for _ in range(steps):
        if sim.done:
            sim.reset()
        sim.step()
    return time.process_time() - c0, time.perf_counter() - w0


def _rate(sim: Simulation, steps: int, repeats: int) -> float:
    """Median steps per CPU second over repeats of `steps` steps."""
    return statistics.median(steps / _time_steps(sim, steps)[0] for _ in range(repeats))


def interleaved_rates(sims: list[Simulation], steps: int, repeats: int):
    """Per simulation, the median (CPU, wall) steps per second over repeats, the simulations
    taking turns within each repeat, so a shared machine's load swings hit them alike."""
    samples = [[] for _ in sims]
    for _ in range(repeats):
        for sim, out in zip(sims, samples, strict=True):
            out.append(_time_steps(sim, steps))
    return [(statistics.median(steps / c for c, _w in out),
             statistics.median(steps / w for _c, w in out)) for out in samples]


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


def crowd_advance_in_loop_us(scenario, steps: int, repeats: int) -> float:
    """Median microseconds of one Crowd.advance inside the running closed loop (wall time,
    perf_counter_ns around each call): the figure the loop pays. It exceeds
    `crowd_advance_us` (the same calls back to back, robot standing) by about a quarter, not
    by more work (the loop's crowd states replayed back to back cost ~3% more), but because
    between two crowd steps the rest of the loop evicts the crowd's data and code from the
    caches: the kernel and the Python around it both run cold."""
    sim = Simulation(scenario, seed=1)
    samples_ns: list[int] = []

    def time_crowd_steps() -> None:
        """Wrap the advance of the crowd the (re)built robot owns: this instance only."""
        crowd = sim.robot.crowd
        advance = crowd.advance

        def timed_advance(*args, **kwargs) -> None:
            t0 = time.perf_counter_ns()
            advance(*args, **kwargs)
            samples_ns.append(time.perf_counter_ns() - t0)

        crowd.advance = timed_advance

    medians = []
    for repeat in range(repeats + 1):  # the first: warm-up, untimed
        samples_ns.clear()
        sim.reset(1)  # a reset builds a new robot, hence a new crowd
        time_crowd_steps()
        for _ in range(steps):
            if sim.done:
                sim.reset()
                time_crowd_steps()
            sim.step()
        if repeat:
            medians.append(statistics.median(samples_ns) / 1000.0)
    return statistics.median(medians)


def social_metrics_us(scenario, steps: int, repeats: int) -> float:
    """Median microseconds of one SocialAccumulator.add (the crowd evaluation's per-step
    social metrics) over the records of a run."""
    sim = Simulation(scenario, seed=1)
    records = []
    for _ in range(steps):
        if sim.done:
            sim.reset()
        records.append(sim.step())
    acc = SocialAccumulator(scenario.humans, sim.nav_params.robot.radius_m)
    samples = []
    for _ in range(repeats):
        acc.reset()
        t0 = time.process_time()
        for record in records:
            acc.add(record)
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
    # (method, humans, label): paper* last, the method with no robot-caused contact in the
    # crowds, on the same crowd (its A* plans and human speed cap on top of the paper's step)
    runs = (("paper", empty, "no humans (reference)"),
            ("paper", blind, f"{args.humans} path humans"),
            ("paper", social, f"{args.humans} social humans"),
            ("paper*", social, f"{args.humans} social humans"))
    sims = [Simulation(scenario, method=method, seed=1) for method, scenario, _l in runs]
    for sim in sims:
        _rate(sim, 100, 1)  # warm-up, untimed: compiled kernels, windows
    rates = interleaved_rates(sims, args.steps, args.repeats)
    dt = sims[0].dt_s
    (ref_cpu, ref_wall) = rates[0]
    for (method, _scenario, label), (cpu, wall) in zip(runs, rates, strict=True):
        extra = "" if cpu == ref_cpu else (
            f"; +{1e6 * (1 / cpu - 1 / ref_cpu):.0f} us CPU a step over the reference")
        target = "  (target >= 500x)" if method == "paper" and "social" in label else ""
        print(f"closed loop ({method}), 200-segment world, {label}: CPU {cpu * dt:,.0f}x real "
              f"time ({cpu / ref_cpu:.2f} of the reference), wall {wall * dt:,.0f}x "
              f"({wall / ref_wall:.2f}){extra}{target}")
    print(f"crowd step (Crowd.advance, {args.humans} social humans): "
          f"{crowd_advance_us(social, args.steps, args.repeats):.1f} us per 10 Hz step back to "
          f"back, robot standing; inside the closed loop "
          f"{crowd_advance_in_loop_us(social, args.steps, args.repeats):.1f} us (wall)")
    print(f"social metrics (SocialAccumulator.add, {args.humans} humans, the crowd "
          f"evaluation's per-step bookkeeping): "
          f"{social_metrics_us(social, args.steps, args.repeats):.1f} us per step")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
