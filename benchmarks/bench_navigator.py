"""Median cost of Navigator.step on a realistic frame stream (DESIGN.md 6: <= 0.1 ms).

The stream is recorded from the simulator on the default scenario (obstacles, a trap, walking
humans, GPS at 2 Hz), then replayed into fresh navigators so only the navigator is timed, for each method and for
two fusion modes. Stage costs: benchmarks/bench_vfh.py and benchmarks/bench_localization.py.

Run: .venv/bin/python -m benchmarks.bench_navigator [--quick]
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

from nav.navigator import Navigator
from nav.params import SENSOR_SUITES
from sim.engine import Simulation
from sim.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parent.parent / "resources" / "scenarios" / "default.json"
TARGET_MS = 0.1


def record_frames(steps: int, suite: str | None = None):
    scenario = load_scenario(SCENARIO)
    if suite is not None:
        scenario.nav = scenario.nav.replace_in("robot", sensor_suite=suite)
    sim = Simulation(scenario, method="paper", fusion="ekf", seed=1)
    frames = []
    for _ in range(steps):
        record = sim.step()
        frames.append(record.frame)
        if record.done:
            break
    return scenario, frames


def median_step_ms(scenario, frames, method: str, fusion: str, repeats: int) -> float:
    medians = []
    for _ in range(repeats):
        nav = Navigator(scenario.nav_params(), method=method, fusion=fusion)
        nav.reset(scenario.start, scenario.goal)
        step = nav.step
        samples = []
        for frame in frames:
            t0 = time.perf_counter_ns()
            step(frame)
            samples.append(time.perf_counter_ns() - t0)
        medians.append(statistics.median(samples) / 1e6)
    return statistics.median(medians)


def main(argv: list[str] | None = None) -> int:
    quick = "--quick" in (argv or [])
    scenario, frames = record_frames(150 if quick else 600)
    repeats = 3 if quick else 7
    print(f"frame stream: {len(frames)} frames from {SCENARIO.name}")
    for method, fusion in (("paper", "ekf"), ("vfh-nn", "ekf"), ("vfh", "ekf"),
                           ("paper", "odometry")):
        ms = median_step_ms(scenario, frames, method, fusion, repeats)
        verdict = "ok" if ms <= TARGET_MS else "MISSED"
        print(f"Navigator.step {method:7s} {fusion:9s}: median {ms * 1000:6.1f} us "
              f"(target <= {TARGET_MS * 1000:.0f} us: {verdict})")
    print("per sensor suite (each suite's own frame stream from the same scenario; the paper "
          "suite is the reference):")
    streams = {suite: record_frames(150 if quick else 600, suite)
               for suite in SENSOR_SUITES}
    for method in ("paper", "vfh"):
        times = {suite: median_step_ms(*streams[suite], method, "ekf", repeats)
                 for suite in SENSOR_SUITES}
        for suite, ms in times.items():
            print(f"Navigator.step {method:7s} ekf, {suite:<10} suite: median "
                  f"{ms * 1000:6.1f} us ({ms / times['paper']:4.2f}x the paper suite)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
