"""Reference trajectories: record closed-loop runs with the current code, compare later ones.

    python -m benchmarks.golden_runs record --out golden.npz [--steps 300]
    python -m benchmarks.golden_runs compare --ref golden.npz

A run is one (scenario, method, seed) of `Simulation(scenario, method, "ekf", seed)`, stepped
until done or --steps; per step it keeps the true pose (x_m, y_m, heading_rad), the 8 sonar
and 8 IR readings and the collision count. `compare` reruns every recorded run and prints the
runs that differ and the largest deviation of any pose and reading. The world kernels state
their bound (tests/sim: equal to the reference within 1e-9 m, and bit for bit where a change
only selects candidates), so a kernel change must compare 0 differing runs. Not a benchmark
(`python -m benchmarks` runs bench_*.py only); writes only the file named by --out.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from benchmarks.worlds import named_scenario
from sim.engine import Simulation

SCENARIOS = ("default", "cluttered_field", "corridor", "furnished_room", "fig7_trap",
             "fig11_obstacle", "fig12_human_obstacle", "walking_humans", "barn",
             "circles50", "circles200", "circles1000", "mixed2000")
METHODS = ("paper", "vfh", "vfh-nn")
SEEDS = (0, 1)


def run_trajectory(scenario_name: str, method: str, seed: int, steps: int) -> np.ndarray:
    """(steps_run, 20) [x_m, y_m, heading_rad, collisions, 8 sonar m, 8 IR m] per step."""
    sim = Simulation(named_scenario(scenario_name), method=method, fusion="ekf", seed=seed)
    rows = []
    for _ in range(steps):
        rec = sim.step()
        p = rec.true_pose
        rows.append([p.x_m, p.y_m, p.heading_rad, rec.collisions, *rec.frame.sonar_range_m,
                     *rec.frame.ir_range_m])
        if rec.done:
            break
    return np.array(rows, float)


def _runs():
    for name in SCENARIOS:
        for method in METHODS:
            for seed in SEEDS:
                yield f"{name}|{method}|{seed}", name, method, seed


def record(out: str, steps: int) -> int:
    data = {key: run_trajectory(name, method, seed, steps) for key, name, method, seed in _runs()}
    data["steps"] = np.array(steps)
    np.savez_compressed(out, **data)
    print(f"recorded {len(data) - 1} runs of up to {steps} steps to {out}")
    return 0


def _deviation(a: np.ndarray, b: np.ndarray) -> float:
    """Largest |a - b| over finite entries (inf where one is inf and the other not)."""
    if a.shape != b.shape:
        return np.inf
    both_inf = np.isinf(a) & np.isinf(b) & (np.sign(a) == np.sign(b))
    with np.errstate(invalid="ignore"):  # inf - inf where both_inf, replaced by 0
        diff = np.where(both_inf, 0.0, np.abs(a - b))
    return float(np.nanmax(diff)) if diff.size else 0.0


def compare(ref: str) -> int:
    saved = np.load(ref)
    steps = int(saved["steps"])
    differ, worst = 0, 0.0
    keys = [k for k in saved.files if k != "steps"]
    for key in keys:
        name, method, seed = key.split("|")
        now = run_trajectory(name, method, int(seed), steps)
        dev = _deviation(now, saved[key])
        worst = max(worst, dev)
        if dev != 0.0:
            differ += 1
            print(f"  {key}: {len(saved[key])} -> {len(now)} steps, max deviation {dev:.3g}")
    print(f"{len(keys)} runs compared: {differ} differ; max deviation of any pose or reading "
          f"{worst:.3g}")
    return 1 if differ else 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("record")
    r.add_argument("--out", required=True)
    r.add_argument("--steps", type=int, default=300)
    c = sub.add_parser("compare")
    c.add_argument("--ref", required=True)
    args = p.parse_args(argv)
    return record(args.out, args.steps) if args.command == "record" else compare(args.ref)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
