"""Median cost of Navigator.step on a realistic frame stream (DESIGN.md 6: <= 0.1 ms).

The stream is recorded from the simulator on the default scenario (obstacles, a trap, walking
humans, GPS at 2 Hz), then replayed into fresh navigators so only the navigator is timed, for each method and for
two fusion modes. Stage costs: benchmarks/bench_vfh.py and benchmarks/bench_localization.py.

A second stream drives BARN world 153 with the paper's sensors; for "dense" the grid is filled
beforehand with every obstacle cell of the world, as a laser scanner would leave it (DESIGN.md 6:
DWA and VFH* <= 1 ms with the lidar), so the grid-reading methods pay for a full grid.

Run: .venv/bin/python -m benchmarks.bench_navigator [--quick]
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

from nav.navigator import Navigator
from sim.engine import Simulation
from sim.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parent.parent / "resources" / "scenarios" / "default.json"
BARN_MAP = Path(__file__).resolve().parents[2] / "shared" / "maps" / "barn" / "barn_153.yaml"
TARGET_MS = 0.1
DENSE_TARGET_MS = 1.0


def record_frames(steps: int):
    scenario = load_scenario(SCENARIO)
    sim = Simulation(scenario, method="paper", fusion="ekf", seed=1)
    frames = []
    for _ in range(steps):
        record = sim.step()
        frames.append(record.frame)
        if record.done:
            break
    return scenario, frames


def barn_frames(steps: int):
    """A BARN world (start, goal and robot as the BARN index has them) and a frame stream."""
    from sim.batch import expand_sources, load_task

    tasks = [t for t in expand_sources([str(BARN_MAP.parent / "index.json")])
             if t.map_task is not None and t.map_task.name == BARN_MAP.stem]
    scenario = load_task(tasks[0], 0.25)
    sim = Simulation(scenario, method="paper", fusion="ekf", seed=1)
    frames = []
    for _ in range(steps):
        record = sim.step()
        frames.append(record.frame)
        if record.done:
            break
    return scenario, frames


def fill_grid(nav: Navigator, scenario) -> None:
    """Write every occupied raster cell of the scenario into the navigator's grid (15): the
    grid a lidar would have built (benchmark only: the grid is the navigator's own array)."""
    import numpy as np

    grid = nav._grid
    raster = scenario.raster
    occupied = np.argwhere(raster.occupied)
    cell = grid.cell_m
    ox, oy = grid.origin_cell
    x0, y0 = raster.origin_xy
    xs = x0 + (occupied[:, 1] + 0.5) * raster.resolution_m
    ys = y0 + (occupied[:, 0] + 0.5) * raster.resolution_m
    cols = np.floor(xs / cell).astype(int) - ox
    rows = np.floor(ys / cell).astype(int) - oy
    n = grid.cells.shape[0]
    keep = (rows >= 0) & (rows < n) & (cols >= 0) & (cols < n)
    grid.cells[rows[keep], cols[keep]] = 15


def median_step_ms(scenario, frames, method: str, fusion: str, repeats: int,
                   dense: bool = False) -> float:
    medians = []
    for _ in range(repeats):
        nav = Navigator(scenario.nav_params(), method=method, fusion=fusion)
        nav.reset(scenario.start, scenario.goal)
        if dense:
            fill_grid(nav, scenario)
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
    from nav.methods import available_methods

    print(f"frame stream: {len(frames)} frames from {SCENARIO.name}")
    runs = [(m, "ekf") for m in available_methods()] + [("paper", "odometry")]
    reference = median_step_ms(scenario, frames, "paper", "ekf", repeats)  # measured here
    for method, fusion in runs:
        ms = median_step_ms(scenario, frames, method, fusion, repeats)
        verdict = "ok" if ms <= TARGET_MS else "MISSED"
        print(f"Navigator.step {method:7s} {fusion:9s}: median {ms * 1000:6.1f} us "
              f"({ms / reference:4.1f} x paper; target <= {TARGET_MS * 1000:.0f} us: {verdict})")
    if BARN_MAP.exists():
        barn, barn_stream = barn_frames(150 if quick else 400)
        print(f"frame stream: {len(barn_stream)} frames from {BARN_MAP.name} (paper sensors)")
        paper_ms = median_step_ms(barn, barn_stream, "paper", "ekf", repeats)
        for method in available_methods():
            for dense in (False, True):
                ms = median_step_ms(barn, barn_stream, method, "ekf", repeats, dense)
                target = DENSE_TARGET_MS if dense else TARGET_MS
                verdict = "ok" if ms <= target else "MISSED"
                label = "lidar-dense grid" if dense else "sensed grid     "
                print(f"Navigator.step {method:7s} BARN {label}: median {ms * 1000:7.1f} us "
                      f"({ms / paper_ms:4.1f} x paper; target <= {target * 1000:.0f} us: "
                      f"{verdict})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
