"""Whole closed-loop runs, metrics and telemetry included, recorded now and compared exactly later.

    python -m benchmarks.run_digests record --out digests.json
    python -m benchmarks.run_digests compare --ref digests.json

For a speed change that must not change behaviour: default.json and fig11 / fig12 / fig7_trap
seeds 0-4 with the paper method, default.json with every other method, four more worlds and
five runs of the social-force crowds, each run to the end by
`Simulation(scenario, method, seed=seed).run()`-style stepping. Per run it keeps the
RunMetrics and the final true pose (their reprs: exact floats) and a SHA-256 of every step's
true pose, collisions, readings, command, estimated pose and covariance, active window,
smoothed POD, the humans' positions, steering angles, network choice, AGPM state, GPS and
compass readings, PIR and sector bits and the exact clearance. `compare` reruns each and
names the runs whose metrics, final pose or digest differ (exit 1 if any). Not a benchmark
(`python -m benchmarks` runs bench_*.py only); writes only the file named by --out. Record with the old code (e.g.
`cd ../main && PYTHONPATH=. python <this checkout>/benchmarks/run_digests.py record ...`),
compare with the new.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import struct
import sys

from benchmarks.bench_closed_loop import world_scenario
from benchmarks.worlds import named_scenario
from sim.engine import Simulation

FIGURES = ("fig11_obstacle", "fig12_human_obstacle", "fig7_trap")
OTHER_METHODS = ("vfh", "vfh-nn", "vfh+", "vfh*", "dwa", "paper*")
RUNS = ([("default", 0, "paper")] + [(name, seed, "paper") for name in FIGURES
                                     for seed in range(5)]
        + [("default", 1, method) for method in OTHER_METHODS]
        + [("boxes49", 1, "paper"), ("cluttered_field", 0, "paper"),
           ("walking_humans", 0, "paper"), ("barn", 0, "paper")]
        # the social-force crowds (sim/crowd.py), with paper*'s human speed cap among them
        + [("crowd_corridor", 1, "paper"), ("crowd_corridor", 8, "paper*"),
           ("crowd_crossing", 0, "paper"), ("crowd_doorway", 0, "paper*"),
           ("crowd_standing_group", 0, "dwa")])


def _scenario(name: str):
    return world_scenario(name) if name.startswith("boxes") else named_scenario(name)


def run_digest(name: str, seed: int, method: str) -> dict[str, object]:
    """{"metrics", "final", "steps", "digest"} of one run (see the module docstring)."""
    sim = Simulation(_scenario(name), method=method, seed=seed)
    h = hashlib.sha256()
    while not sim.done:
        r = sim.step()
        p, t, f = r.true_pose, r.telemetry, r.frame
        values = [p.x_m, p.y_m, p.heading_rad, r.collisions, *f.sonar_range_m, *f.ir_range_m,
                  r.command.left_m_s, r.command.right_m_s, t.pose.x_m, t.pose.y_m,
                  t.pose.heading_rad, t.theta_steer_rad, t.correction_rad, t.nn_choice,
                  -1.0 if r.clearance_m is None else r.clearance_m]
        h.update(struct.pack(f"{len(values)}d", *map(float, values)))
        for array in (t.pose_covariance, t.grid_window, t.spod, r.human_positions):
            h.update(array.tobytes())
        h.update(repr((t.agpm_mode, t.virtual_goal, t.trap_count, t.direction_error_accum_rad,
                       f.gps_counts, f.compass_heading_rad, f.pir_detected, t.gps_status,
                       t.human_bits.tolist(), t.sector_bits.tolist())).encode())
    return {"metrics": repr(sim.metrics()), "final": repr(sim.robot.true_pose),
            "steps": sim.index, "digest": h.hexdigest()}


def _key(name: str, seed: int, method: str) -> str:
    return f"{name}|{seed}|{method}"


def record(out: str) -> int:
    data = {_key(*run): run_digest(*run) for run in RUNS}
    with open(out, "w", encoding="utf-8") as handle:
        json.dump(data, handle, indent=1)
    print(f"recorded {len(data)} runs to {out}")
    return 0


def compare(ref: str) -> int:
    with open(ref, encoding="utf-8") as handle:
        saved = json.load(handle)
    differ = 0
    for key, want in saved.items():
        name, seed, method = key.split("|")
        got = run_digest(name, int(seed), method)
        changed = [field for field in want if got[field] != want[field]]
        if changed:
            differ += 1
            print(f"  {key}: {', '.join(changed)} differ")
    print(f"{len(saved)} runs compared: {differ} differ")
    return 1 if differ else 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("record").add_argument("--out", required=True)
    sub.add_parser("compare").add_argument("--ref", required=True)
    args = p.parse_args(argv)
    return record(args.out) if args.command == "record" else compare(args.ref)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
