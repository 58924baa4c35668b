"""`python -m sim.warmup` (run by `make setup`) compiles every numba kernel the simulator,
navigator and trainer call, so no first Step in the app or first run of a batch worker has to."""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

from numba.core.registry import CPUDispatcher

import nav
import sim
from sim.engine import Simulation
from sim.scenario_file import load_scenario
from sim.warmup import warm_up

SCENARIOS = Path(__file__).resolve().parents[2] / "resources" / "scenarios"


def all_kernels() -> dict[str, CPUDispatcher]:
    found = {}
    for package in (nav, sim):
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            module = importlib.import_module(info.name)
            for name, value in vars(module).items():
                if isinstance(value, CPUDispatcher) and value.__module__ == info.name:
                    found[f"{info.name}.{name}"] = value
    return found


def compiled_versions(kernels: dict[str, CPUDispatcher]) -> dict[str, int]:
    return {name: len(kernel.overloads) for name, kernel in kernels.items()}


def test_after_warm_up_real_runs_compile_nothing_new():
    kernels = all_kernels()
    assert len(kernels) >= 20  # nav/vfh, nav/steering, nav/neural, sim/world, sim/robot
    assert warm_up() > 0.0
    before = compiled_versions(kernels)
    assert sum(before.values()) >= 10
    # Real scenarios: walls, polygons, traps, walking humans, a raster map, every method.
    for name, method, fusion in (("default", "paper", "ekf"), ("fig7_trap", "vfh", "reset"),
                                 ("walking_humans", "vfh-nn", "odometry"),
                                 ("barn_example", "paper", "ekf"),
                                 ("furnished_room", "paper", "ekf")):
        run = Simulation(load_scenario(SCENARIOS / f"{name}.json"), method=method,
                         fusion=fusion, seed=3)
        for _ in range(150):
            if run.done:
                break
            run.step()
    after = compiled_versions(kernels)
    assert {n: (before[n], after[n]) for n in kernels if after[n] != before[n]} == {}
