"""Compile the numba kernels once, ahead of use: `python -m sim.warmup` (run by `make setup`).

The hot-path kernels in nav/ and sim/ compile on their first call (about 10 s for all of them
on a 2-core machine) and are cached in `__pycache__` from then on. Without this step that first
call would land on the app's first Step or a test's first run. It runs every steering method and
fusion mode for a few control cycles on a small world with an obstacle, a human and GPS (with
the social metrics of a crowd evaluation), every
shipped scenario (polygons, walls, traps, a raster map) for a few cycles, and a few training
epochs: that reaches every kernel the simulator, the navigator and the trainer use
(tests/sim/test_warmup.py checks that real runs compile nothing new afterwards).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

WARMUP_STEPS = 30  # enough cycles for the obstacle to enter the collision radius
SCENARIOS = Path(__file__).resolve().parent.parent / "resources" / "scenarios"


def warm_up() -> float:
    """Run everything once; returns the seconds it took (compiling, or loading the cache)."""
    from nav.methods import available_methods
    from nav.neural import SteeringNetwork, train
    from nav.teacher import make_training_set
    from nav.types import Pose2D
    from sim.engine import Simulation
    from sim.metrics import SocialAccumulator
    from sim.scenario import (
        FUSION_MODES,
        CircleObstacle,
        GpsReceiver,
        Human,
        Scenario,
    )
    from sim.scenario_file import load_scenario

    start = time.perf_counter()
    scenario = Scenario(
        name="warm-up", bounds_m=(0.0, 0.0, 6.0, 4.0),
        obstacles=[CircleObstacle(2.2, 2.0, 0.3)],
        humans=[Human(path=[(3.0, 3.2), (3.0, 0.8)], speed_m_s=0.5, mode="pingpong")],
        gps_receivers=[GpsReceiver(0.0, 0.0, 2.5), GpsReceiver(6.0, 0.0, 2.5),
                       GpsReceiver(6.0, 4.0, 2.5), GpsReceiver(0.0, 4.0, 2.5)],
        start=Pose2D(0.5, 2.0, 0.0), goal=(5.5, 2.0), time_limit_s=WARMUP_STEPS * 0.1)
    runs = [Simulation(scenario, method=method, fusion=fusion, seed=0)
            for method in available_methods() for fusion in FUSION_MODES]
    runs += [Simulation(load_scenario(path), seed=0) for path in sorted(SCENARIOS.glob("*.json"))]
    social = SocialAccumulator(scenario.humans, scenario.nav.robot.radius_m)
    for sim in runs:
        for _ in range(WARMUP_STEPS):
            if sim.done:
                break
            record = sim.step()
            if sim.scenario is scenario:  # the social metrics' kernel too
                social.add(record)
    # DWA's recovery reads its distance field from Python (only when stuck: the short runs
    # above never get there)
    from nav.methods.dwa_kernels import field_bilinear

    field_bilinear(np.zeros((3, 3)), 0.0, 0.0, 10.0, 1.0, 0.15, 0.15)
    data = make_training_set()
    net = SteeringNetwork.initial(np.random.default_rng(0))
    kept = ~data.heldout
    train(net, data.inputs[kept], data.targets[kept], epochs=3, learning_rate=0.5,
          momentum=0.9, callback_every=1)
    return time.perf_counter() - start


def main() -> int:
    seconds = warm_up()
    print(f"numba kernels ready ({seconds:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
