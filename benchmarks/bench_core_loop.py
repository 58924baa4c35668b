"""The core closed loop without humans (paper method, paper sensor suite, ekf): its cost per
0.1 s control step, with an in-run reference, and optionally against another checkout.

    python -m benchmarks.bench_core_loop [--rounds 15] [--quick] [--against ../main]

Worlds: resources/scenarios/default.json as shipped (it has humans: the crowd code's share
is in it), the same without its humans, and the 200-segment reference world (49 boxes,
benchmarks.bench_closed_loop.REFERENCE). Per world and round it times:
  - step: `Simulation.step()` from reset to done (the reset untimed): us per control step,
    and the real-time factor at the 10 Hz control rate;
  - kept: the same steps of default.json with every StepRecord kept until the run ends, as the
    workbench's timeline keeps them (the garbage collector then walks the kept records);
  - run: `Simulation(scenario, seed=0).run()` of default.json, construction included, per
    step (what a batch evaluation pays for a short run);
  - nav: `Navigator.step` alone on the recorded frames of the no-human default run;
  - reference: a fixed pure-Python + numpy workload (`reference_workload`: small-array numpy
    calls, float math and small objects, the kind of work a control step does), which no
    change to the project alters: each figure is also given as a multiple of it, comparable
    across machines and loads.
The rounds interleave the worlds and the reference, so a load change on a shared machine hits
them alike; medians are printed. Times are the process's CPU time (time.process_time), not
wall time, which on a loaded machine also counts the waits for a core.

--against DIR runs the same rounds in a second process started in DIR (another checkout,
e.g. ../main, with its own nav and sim, running this file) and alternates the two step by step (who goes first
alternates too); it prints both medians and the per-round ratio (this checkout / DIR), the
figure to quote for a before/after comparison on a noisy machine.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks.bench_closed_loop import REFERENCE, world_scenario
from benchmarks.worlds import SCENARIOS_DIR
from sim.engine import Simulation
from sim.scenario_file import load_scenario

DEFAULT_JSON = SCENARIOS_DIR / "default.json"
# CPU time of this process: on a shared, loaded machine wall time also counts the time the
# process waits for a core, which is noise here (the figures are what a step costs)
_clock = time.process_time
CONTROL_DT_S = 0.1
TASKS = ("default", "default-kept", "default-no-humans", REFERENCE, "run-default",
         "nav-default-no-humans", "reference")


def _no_humans(scenario):
    scenario.humans = []
    return scenario


def reference_workload() -> float:
    """A fixed workload of the kind a control step does, in plain Python and numpy only
    (nothing of nav/ or sim/): 100 rounds of a few small-array numpy calls, float math,
    a tuple, a dict and an object. Returns a checksum (so nothing is optimised away)."""
    total = 0.0
    values = np.linspace(0.0, 1.0, 16)
    for k in range(100):
        noisy = values + 0.001 * k
        parts = noisy.tolist()
        nearest = min(parts)
        angle = math.atan2(parts[3] - parts[1], parts[2] + 1.0)
        wrapped = (angle + math.pi) % (2.0 * math.pi) - math.pi
        record = {"k": k, "nearest": nearest, "angle": wrapped, "pair": (parts[0], parts[1])}
        total += record["nearest"] + record["angle"] + float(np.argmax(noisy)) \
            + math.hypot(parts[4], parts[5])
    return total


class Runner:
    """Builds the worlds once and times one task a call (`time_task`)."""

    def __init__(self) -> None:
        self.sims = {
            "default": Simulation(load_scenario(DEFAULT_JSON), seed=0),
            "default-no-humans": Simulation(_no_humans(load_scenario(DEFAULT_JSON)), seed=0),
            REFERENCE: Simulation(world_scenario(REFERENCE), seed=1),
        }
        self.seeds = {"default": 0, "default-no-humans": 0, REFERENCE: 1}
        for sim in self.sims.values():  # warm-up, untimed: loads the compiled kernels
            sim.run()
        # the navigator alone: the frames of the no-human default run, replayed
        sim = Simulation(_no_humans(load_scenario(DEFAULT_JSON)), seed=0)
        self.frames = []
        while not sim.done:
            self.frames.append(sim.step().frame)
        self.navigator = Simulation(_no_humans(load_scenario(DEFAULT_JSON)), seed=0).navigator
        self.nav_start = sim.scenario.start
        self.nav_goal = sim.goal_xy
        self.time_task("nav-default-no-humans")
        self.time_task("reference")

    def time_task(self, task: str) -> float:
        """Microseconds per control step (per reference workload for "reference")."""
        if task == "reference":
            t0 = _clock()
            reference_workload()
            return 1e6 * (_clock() - t0)
        if task == "run-default":
            t0 = _clock()
            sim = Simulation(load_scenario(DEFAULT_JSON), seed=0)
            sim.run()
            return 1e6 * (_clock() - t0) / sim.index
        if task == "default-kept":
            sim = self.sims["default"]
            sim.reset(self.seeds["default"])
            kept = []
            t0 = _clock()
            while not sim.done:
                kept.append(sim.step())
            elapsed = _clock() - t0
            return 1e6 * elapsed / len(kept)
        if task == "nav-default-no-humans":
            nav = self.navigator
            nav.reset(self.nav_start, self.nav_goal)
            t0 = _clock()
            for frame in self.frames:
                nav.step(frame)
            return 1e6 * (_clock() - t0) / len(self.frames)
        sim = self.sims[task]
        sim.reset(self.seeds[task])
        steps = 0
        t0 = _clock()
        while not sim.done:
            sim.step()
            steps += 1
        return 1e6 * (_clock() - t0) / steps


def _worker() -> int:
    """--worker: time the task named on each stdin line, answer with its figure (JSON)."""
    runner = Runner()
    print("ready", flush=True)
    for line in sys.stdin:
        task = line.strip()
        if not task:
            break
        print(json.dumps(runner.time_task(task)), flush=True)
    return 0


class _Remote:
    """A --worker process in another checkout."""

    def __init__(self, checkout: Path) -> None:
        # this file, run with the other checkout's packages first on the path (the other
        # checkout need not have this benchmark: an older main does not)
        env = dict(os.environ, PYTHONPATH=str(checkout))
        self.proc = subprocess.Popen([sys.executable, str(Path(__file__).resolve()),
                                      "--worker"], cwd=checkout, env=env, text=True,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        if self.proc.stdout.readline().strip() != "ready":
            raise RuntimeError(f"--against {checkout}: the worker did not start")

    def time_task(self, task: str) -> float:
        self.proc.stdin.write(task + "\n")
        self.proc.stdin.flush()
        return float(json.loads(self.proc.stdout.readline()))

    def close(self) -> None:
        self.proc.stdin.write("\n")
        self.proc.stdin.flush()
        self.proc.wait(timeout=60)


def _label(task: str) -> str:
    return {"default": "default.json (humans) step",
            "default-kept": "default.json step, records kept", "default-no-humans":
            "default.json, no humans, step", REFERENCE: f"{REFERENCE} (200 segments) step",
            "run-default": "default.json Simulation().run()", "nav-default-no-humans":
            "navigator alone (no-human default)", "reference": "reference workload"}[task]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=15, help="interleaved rounds (default 15)")
    p.add_argument("--against", type=Path, default=None,
                   help="another checkout to alternate with (e.g. ../main)")
    p.add_argument("--quick", action="store_true", help="3 rounds")
    p.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.worker:
        return _worker()
    if args.quick:
        args.rounds = 3
    if args.rounds < 1:
        p.error("--rounds: must be >= 1")
    here = Runner()
    other = _Remote(args.against.resolve()) if args.against is not None else None
    mine: dict[str, list[float]] = {t: [] for t in TASKS}
    theirs: dict[str, list[float]] = {t: [] for t in TASKS}
    try:
        for r in range(args.rounds):
            for task in TASKS:
                if other is None:
                    mine[task].append(here.time_task(task))
                    continue
                if r % 2 == 0:  # who goes first alternates
                    mine[task].append(here.time_task(task))
                    theirs[task].append(other.time_task(task))
                else:
                    theirs[task].append(other.time_task(task))
                    mine[task].append(here.time_task(task))
    finally:
        if other is not None:
            other.close()
    ref = statistics.median(mine["reference"])
    print(f"core closed loop (paper, paper suite, ekf), medians of {args.rounds} interleaved "
          f"rounds; reference workload {ref:.0f} us")
    for task in TASKS[:-1]:
        med = statistics.median(mine[task])
        line = (f"  {_label(task):>38}: {med:7.1f} us/step = {1e6 * CONTROL_DT_S / med:6.0f}x "
                f"real time, {med / ref:.3f} reference workloads")
        if other is not None:
            theirs_med = statistics.median(theirs[task])
            ratio = statistics.median(a / b for a, b in zip(mine[task], theirs[task],
                                                            strict=True))
            line += (f" | {args.against}: {theirs_med:7.1f} us/step; this / that "
                     f"{ratio:.3f} (per-round median)")
        print(line)
    if other is not None:
        theirs_ref = statistics.median(theirs["reference"])
        print(f"  reference workload in {args.against}'s process: {theirs_ref:.0f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
