"""A Simulation copied mid-run (pickle, as a process pool or a worker process sends it, or
copy.deepcopy) steps on exactly as the original: the navigator's grid is a view into a longer
buffer, and the navigator keeps a second reference to it; a copy that loaded either as an array
of its own drifted from the original once the grid changed (dwa at its next plan, paper after
about 40 steps on default.json)."""

from __future__ import annotations

import copy
import pickle
from pathlib import Path

import numpy as np
import pytest

from sim.engine import Simulation
from sim.scenario_file import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "resources" / "scenarios"
STEPS_BEFORE_COPY = 60
STEPS_AFTER_COPY = 120


def step_summary(sim: Simulation, steps: int) -> list[tuple]:
    rows = []
    for _ in range(steps):
        if sim.done:
            break
        r = sim.step()
        tel = r.telemetry
        rows.append((r.true_pose, r.command, tel.pose, tel.pod.tobytes(),
                     tel.grid_window.tobytes(), r.human_positions.tobytes()))
    return rows


@pytest.mark.parametrize("scenario_name,method", [
    ("default", "paper"), ("default", "dwa"), ("crowd_corridor", "paper*"),
])
@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_a_copy_made_mid_run_steps_as_the_original(scenario_name, method, how):
    scenario = load_scenario(SCENARIOS / f"{scenario_name}.json")
    original = Simulation(scenario, method=method, seed=1)
    step_summary(original, STEPS_BEFORE_COPY)
    twin = (pickle.loads(pickle.dumps(original, protocol=5)) if how == "pickle"
            else copy.deepcopy(original))
    # the copy's grid is its own live array, shared with its navigator as in the original
    assert twin.navigator._grid_cells is twin.navigator._grid.cells
    assert np.shares_memory(twin.navigator._grid.cells, twin.navigator._grid._biased)
    assert not np.shares_memory(twin.navigator._grid.cells, original.navigator._grid.cells)
    expected = step_summary(original, STEPS_AFTER_COPY)
    got = step_summary(twin, STEPS_AFTER_COPY)
    assert len(got) == len(expected) > 50
    assert got == expected
