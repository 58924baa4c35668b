"""Median cost of Navigator.step on recorded frame streams, sparse and dense (DESIGN.md 6:
<= 40 us sparse, <= 50 us in dense clutter).

Each stream is recorded once from the simulator (`Simulation(scenario, "paper", "ekf", 1)`),
then replayed into fresh navigators so only the navigator is timed, for each configuration
(method, fusion) of CONFIGS. STREAMS: the sparse default scenario (obstacles, a trap, walking
humans, GPS at 2 Hz) and the dense ones, the bundled BARN raster map and the circle worlds of
bench_closed_loop. To add a line, add a stream or a configuration to the tables below.
Stage costs: benchmarks/bench_vfh.py and benchmarks/bench_localization.py.

Every registered method is timed on the sparse stream (target <= 100 us each with the paper
suite), and on the BARN world's lidar stream, where the grid is as full as a laser scanner makes
it (DESIGN.md 6: DWA and VFH* <= 1 ms with the lidar). Last, paper, paper* and dwa on the frames
of a paper* run among 50 social humans (benchmarks/bench_crowd's world): median and mean, as
paper*'s A* replans are a few steps' worth of the mean.

Run: .venv/bin/python -m benchmarks.bench_navigator [--quick]
"""

from __future__ import annotations

import statistics
import sys
import time
from dataclasses import dataclass

from benchmarks.worlds import named_scenario
from nav.navigator import Navigator
from nav.params import SENSOR_SUITES
from sim.engine import Simulation


@dataclass(frozen=True)
class Stream:
    """A recorded frame stream: its world (a benchmarks.worlds name) and its target."""

    world: str
    kind: str  # "sparse" or "dense"
    target_us: float


STREAMS = (Stream("default", "sparse", 40.0), Stream("barn", "dense", 50.0),
           Stream("circles1000", "dense", 50.0), Stream("circles10000", "dense", 50.0))
CONFIGS = (("paper", "ekf"), ("vfh-nn", "ekf"), ("vfh", "ekf"), ("paper", "odometry"))
METHOD_TARGET_US = 100.0  # every method with the paper suite (issue 10)
LIDAR_TARGET_US = 1000.0  # DWA and VFH* (and every other method) with the lidar suite
DENSE_CONFIGS = (("paper", "ekf"),)  # the dense streams: the paper method (the figure)


def record_frames(world: str, steps: int, suite: str | None = None):
    """(scenario, frames) of up to `steps` control steps of the paper method (with the robot's
    sensor suite set to `suite`, a name of nav.params.SENSOR_SUITES, if given)."""
    scenario = named_scenario(world)
    if suite is not None:
        scenario.nav = scenario.nav.replace_in("robot", sensor_suite=suite)
    return scenario, frames_of(Simulation(scenario, method="paper", fusion="ekf", seed=1), steps)


def frames_of(sim: Simulation, steps: int) -> list:
    """The sensor frames of up to `steps` control steps of `sim` (fewer if its run ends)."""
    frames = []
    for _ in range(steps):
        record = sim.step()
        frames.append(record.frame)
        if record.done:
            break
    return frames


def replay_us(scenario, frames, method: str, fusion: str) -> list[float]:
    """Navigator.step time [us] of each frame, replayed into a fresh navigator."""
    nav = Navigator(scenario.nav_params(), method=method, fusion=fusion)
    nav.reset(scenario.start, scenario.goal)
    step = nav.step
    samples = []
    for frame in frames:
        t0 = time.perf_counter_ns()
        step(frame)
        samples.append((time.perf_counter_ns() - t0) / 1e3)
    return samples


def main(argv: list[str] | None = None) -> int:
    quick = "--quick" in (argv or [])
    steps, repeats = (150, 3) if quick else (600, 7)
    recorded = [(s, *record_frames(s.world, steps)) for s in STREAMS]
    print("frame streams: " + ", ".join(f"{s.world} ({s.kind}, {len(f)} frames)"
                                        for s, _sc, f in recorded))
    lines = [(stream, scenario, frames, method, fusion)
             for stream, scenario, frames in recorded
             for method, fusion in (CONFIGS if stream.kind == "sparse" else DENSE_CONFIGS)]
    medians: list[list[float]] = [[] for _ in lines]
    fastest: list[list[float] | None] = [None for _ in lines]  # per frame, over the replays
    for _ in range(repeats):  # interleaved: a load change on a shared machine hits all alike
        for i, line in enumerate(lines):
            samples = replay_us(*line[1:])
            medians[i].append(statistics.median(samples))
            fastest[i] = samples if fastest[i] is None else list(map(min, fastest[i], samples))
    reference = statistics.median(medians[0])  # the first line: the sparse stream, paper + ekf
    print(f"median over {repeats} interleaved replays of each line's median step (in brackets "
          f"the median over frames of each frame's fastest replay: what a shared machine's "
          f"load inflates least):")
    for i, (stream, _sc, _frames, method, fusion) in enumerate(lines):
        us = statistics.median(medians[i])
        verdict = "ok" if us <= stream.target_us else "MISSED"
        print(f"Navigator.step {stream.world:>12} {method:7s} {fusion:9s}: median "
              f"{us:6.1f} us ({statistics.median(fastest[i]):5.1f} us), {us / reference:.2f}x "
              f"the first line (target <= {stream.target_us:.0f} us: {verdict})")
    suites_per_method(steps, repeats)
    methods_per_suite(steps, repeats)
    crowd_methods(steps, repeats)
    return 0


def record_crowd_frames(steps: int, method: str = "paper*", humans: int = 50):
    """(scenario, frames) of up to `steps` control steps of `method` in benchmarks/bench_crowd's
    box world with `humans` social walkers (the PIRs fire most steps there)."""
    from benchmarks.bench_crowd import crowd_scenario

    scenario = crowd_scenario(humans, "social")
    return scenario, frames_of(Simulation(scenario, method=method, fusion="ekf", seed=1), steps)


def crowd_methods(steps: int, repeats: int) -> None:
    """Navigator.step of the paper's methods in a crowd: the frames of a paper* run among 50
    social humans, replayed (interleaved) into paper, paper* (its A* path on a grid that
    walkers keep closing, and its human-aware speed cap while a PIR holds a human) and dwa;
    `paper` is the reference."""
    scenario, frames = record_crowd_frames(2 * steps)
    detected = sum(1 for frame in frames if any(frame.pir_detected))
    methods = ("paper", "paper*", "dwa")
    medians: dict[str, list[float]] = {m: [] for m in methods}
    means: dict[str, list[float]] = {m: [] for m in methods}
    for _ in range(repeats):
        for method in methods:
            samples = replay_us(scenario, frames, method, "ekf")
            medians[method].append(statistics.median(samples))
            means[method].append(statistics.fmean(samples))
    print(f"per method (crowd: 50 social humans, paper suite, {len(frames)} frames of paper*, "
          f"a PIR firing in {detected}):")
    ref = statistics.median(medians["paper"])
    for method in methods:
        us = statistics.median(medians[method])
        print(f"Navigator.step {method:7s} ekf, crowd: median {us:7.1f} us, mean "
              f"{statistics.median(means[method]):7.1f} us (the mean counts the replans) "
              f"({us / ref:4.2f}x paper)")


def suites_per_method(steps: int, repeats: int, world: str = "default") -> None:
    """Navigator.step per sensor suite: each suite's own frame stream of the same world,
    replays interleaved; the paper suite is the reference (target <= 100 us with it)."""
    streams = {suite: record_frames(world, steps, suite) for suite in SENSOR_SUITES}
    lines = [(suite, method) for method in ("paper", "vfh") for suite in SENSOR_SUITES]
    medians: dict[tuple[str, str], list[float]] = {line: [] for line in lines}
    for _ in range(repeats):
        for suite, method in lines:
            medians[(suite, method)].append(
                statistics.median(replay_us(*streams[suite], method, "ekf")))
    print(f"per sensor suite ({world} world, each suite's own frame stream):")
    for suite, method in lines:
        us = statistics.median(medians[(suite, method)])
        ref = statistics.median(medians[("paper", method)])
        print(f"Navigator.step {method:7s} ekf, {suite:<10} suite: median {us:6.1f} us "
              f"({us / ref:4.2f}x the paper suite)")


def methods_per_suite(steps: int, repeats: int) -> None:
    """Navigator.step of every registered method: on the default world's paper-suite stream
    and on the BARN world's lidar stream (replays interleaved; `paper` is each one's reference)."""
    from nav.methods import available_methods

    methods = available_methods()
    streams = {("default", "paper", METHOD_TARGET_US): record_frames("default", steps, "paper"),
               ("barn", "lidar", LIDAR_TARGET_US): record_frames("barn", steps, "lidar")}
    medians: dict[tuple, list[float]] = {(key, m): [] for key in streams for m in methods}
    for _ in range(repeats):
        for (key, method), values in medians.items():
            values.append(statistics.median(replay_us(*streams[key], method, "ekf")))
    for key in streams:
        world, suite, target = key
        ref = statistics.median(medians[(key, "paper")])
        print(f"per method ({world} world, {suite} suite, {len(streams[key][1])} frames):")
        for method in methods:
            us = statistics.median(medians[(key, method)])
            verdict = "ok" if us <= target else "MISSED"
            print(f"Navigator.step {method:7s} ekf, {suite:<6} suite: median {us:7.1f} us "
                  f"({us / ref:4.2f}x paper; target <= {target:.0f} us: {verdict})")


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
