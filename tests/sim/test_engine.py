"""Simulation engine with the real World and Navigator: determinism, outcomes, records."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from nav.types import MotionCommand, Pose2D
from sim.engine import Simulation, SimulationError, StepRecord
from sim.params import SimParams
from sim.scenario import CircleObstacle, Scenario
from sim.scenario_file import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "resources" / "scenarios"


def _open_field(**kw) -> Scenario:
    base = dict(name="open", bounds_m=(0.0, 0.0, 10.0, 10.0),
                obstacles=[CircleObstacle(6.0, 5.3, 0.4)], start=Pose2D(1.0, 5.0, 0.0),
                goal=(9.0, 5.0), goal_tolerance_m=0.3, time_limit_s=3.0)
    base.update(kw)
    return Scenario(**base).validate()


def _trace(sim: Simulation) -> list[tuple]:
    out = []
    while not sim.done:
        r = sim.step()
        out.append((r.true_pose, r.frame, r.command.left_m_s, r.command.right_m_s))
    return out


def test_same_seed_identical_different_seed_differs():
    scenario = _open_field()
    a = _trace(Simulation(scenario, method="vfh", fusion="ekf", seed=5))
    b = _trace(Simulation(scenario, method="vfh", fusion="ekf", seed=5))
    c = _trace(Simulation(scenario, method="vfh", fusion="ekf", seed=6))
    assert len(a) == 30  # 3 s at 10 Hz
    assert a == b
    assert [f.sonar_range_m for _, f, _, _ in a] != [f.sonar_range_m for _, f, _, _ in c]


def test_reset_with_same_seed_replays_the_run():
    sim = Simulation(_open_field(), method="vfh", seed=2)
    first = _trace(sim)
    sim.reset()
    assert _trace(sim) == first
    sim.reset(3)
    assert sim.seed == 3 and _trace(sim) != first


def test_reset_reads_the_shipped_weights_once_and_only_for_them(tmp_path: Path) -> None:
    import shutil

    from nav.neural import DEFAULT_WEIGHTS

    sim = Simulation(_open_field(), method="paper", seed=2)
    shipped = sim.navigator.network
    first = _trace(sim)
    sim.reset()
    assert sim.navigator.network is shipped  # not read again from the file
    assert _trace(sim) == first  # and the run is the same
    # other network parameters (a weights file of their own): read for them, not the cache
    copy = tmp_path / "copy.npz"
    shutil.copy(DEFAULT_WEIGHTS, copy)
    sim.nav_params = sim.nav_params.replace_in("network", weights_file=str(copy))
    sim.reset()
    assert sim.navigator.network is not shipped  # read from the copy
    assert _trace(sim) == first  # the same weights, so the same run
    # a method without the network keeps none
    assert Simulation(_open_field(), method="vfh", seed=2).navigator.network is None

def test_timeout_after_time_limit_steps():
    sim = Simulation(_open_field(time_limit_s=1.0), method="vfh", seed=0)
    records = []
    metrics = sim.run(on_step=records.append)
    assert len(records) == 10 and metrics.steps == 10
    assert [r.index for r in records] == list(range(10))
    assert records[-1].outcome == "timeout" and records[-1].done
    assert all(r.outcome == "running" for r in records[:-1])
    assert metrics.outcome == "timeout" and not metrics.success
    assert records[-1].time_s == pytest.approx(0.9)  # observed at 0.9 s, then moved to 1.0 s
    assert metrics.time_s == pytest.approx(1.0)
    assert metrics.path_length_m == pytest.approx(sim.robot.path_length_m)
    assert isinstance(records[0], StepRecord) and records[0].human_positions.shape == (0, 2)


def test_success_is_judged_on_the_true_pose():
    # start 0.2 m from the goal with a 0.3 m tolerance: success at the first observation
    sim = Simulation(_open_field(start=Pose2D(8.8, 5.0, 0.0)), method="vfh", seed=0)
    rec = sim.step()
    assert rec.outcome == "success" and rec.done and rec.time_s == 0.0
    m = sim.metrics()
    assert m.success and m.steps == 1 and m.time_s == 0.0
    assert sim.step() is rec  # done: no further motion


class _Forward:
    """A navigator double that always drives straight ahead (to exercise collisions)."""

    def step(self, frame):
        return MotionCommand(0.5, 0.5, 0.5, 0.0), None


def test_collision_ends_run_only_with_stop_on_collision():
    wall = _open_field(obstacles=[CircleObstacle(2.5, 5.0, 0.5)], time_limit_s=6.0)
    sim = Simulation(wall, method="vfh", seed=0)
    sim.navigator = _Forward()
    m = sim.run()
    assert m.outcome == "timeout" and m.collisions == 1
    # the body never went inside the obstacle, and it did drive up to it
    pose = sim.robot.true_pose
    assert math.hypot(pose.x_m - 2.5, pose.y_m - 5.0) >= 0.5 + 0.2
    assert pose.x_m > 1.7
    strict = dataclasses.replace(wall, sim=SimParams(stop_on_collision=True))
    sim = Simulation(strict, method="vfh", seed=0)
    sim.navigator = _Forward()
    records = []
    m = sim.run(on_step=records.append)
    assert m.outcome == "collision" and not m.success
    assert records[-1].collided and records[-1].collisions == 1
    sampled = [r.clearance_m for r in records if r.clearance_m is not None]
    assert m.min_clearance_m == pytest.approx(min(sampled) - 0.2)
    # the final stop against the obstacle is the minimum: body surface touching it (< 1 step)
    assert 0.0 <= m.min_clearance_m < 0.5 * 0.1
    assert m.min_clearance_m >= 0.0


def test_bad_seed_and_method_are_clear_errors():
    with pytest.raises(SimulationError, match="seed"):
        Simulation(_open_field(), seed=-1)
    with pytest.raises(SimulationError, match="seed"):
        Simulation(_open_field(), seed=1.5)
    with pytest.raises(SimulationError, match="nonsense"):
        Simulation(_open_field(), method="nonsense")
    with pytest.raises(SimulationError, match="time_limit_s"):
        Simulation(_open_field(), method="vfh").run(time_limit_s=math.nan)


def test_localization_error_matches_records():
    sim = Simulation(_open_field(time_limit_s=2.0), method="vfh", fusion="odometry", seed=1)
    records = []
    m = sim.run(on_step=records.append)
    errs = np.array([math.hypot(r.telemetry.pose.x_m - r.true_pose.x_m,
                                r.telemetry.pose.y_m - r.true_pose.y_m) for r in records])
    assert m.localization_rms_m == pytest.approx(math.sqrt(np.mean(errs ** 2)))
    assert m.final_position_error_m == pytest.approx(errs[-1])


@pytest.mark.slow
def test_fig11_paper_reaches_goal_without_collision():
    path = SCENARIOS / "fig11_obstacle.json"
    if not path.exists():
        pytest.skip("fig11_obstacle.json not written yet")
    scenario = load_scenario(path)
    m = Simulation(scenario, method="paper", seed=0).run()
    assert m.outcome == "success", m
    assert m.collisions == 0


def test_step_record_without_truth_feeds_the_metrics():
    """A real robot's session builds the same record with true_pose None."""
    from sim.metrics import MetricsAccumulator

    sim = Simulation(_open_field(time_limit_s=0.3), method="vfh", seed=0)
    sim_records = []
    sim.run(on_step=sim_records.append)
    acc = MetricsAccumulator(robot_radius_m=0.2)
    for r in sim_records:
        acc.add(dataclasses.replace(r, true_pose=None, clearance_m=None, human_clearance_m=None,
                                    path_length_m=None))
    m = acc.result()
    est = [(r.telemetry.pose.x_m, r.telemetry.pose.y_m) for r in sim_records]
    chords = sum(math.dist(a, b) for a, b in zip(est[:-1], est[1:], strict=True))
    assert chords > 0.01 and m.path_length_m == pytest.approx(chords)
    assert math.isnan(m.localization_rms_m) and m.steps == 3 and m.outcome == "timeout"


def test_skipped_clearance_queries_do_not_change_the_minimum():
    path = SCENARIOS / "walking_humans.json"
    if not path.exists():
        pytest.skip("walking_humans.json not written yet")
    scenario = load_scenario(path)
    sim = Simulation(scenario, method="paper", seed=0)
    records = []
    m = sim.run(time_limit_s=15.0, on_step=records.append)
    exact = [sim.world.clearance((r.true_pose.x_m, r.true_pose.y_m), r.time_s) for r in records]
    radius = sim.nav_params.robot.radius_m
    assert any(r.clearance_m is None for r in records)  # the shortcut did skip some queries
    assert m.min_clearance_m == pytest.approx(min(s for s, _ in exact) - radius)
    assert m.min_human_clearance_m == pytest.approx(min(h for _, h in exact) - radius)


def test_engine_metrics_equal_its_records_fed_through_add():
    """The engine feeds its accumulator field by field (add_fields); the records it returns,
    fed through the generic add(record), give the very same RunMetrics."""
    from sim.metrics import MetricsAccumulator

    sim = Simulation(load_scenario(SCENARIOS / "walking_humans.json"), method="vfh", seed=3)
    records = []
    metrics = sim.run(time_limit_s=8.0, on_step=records.append)
    acc = MetricsAccumulator(sim.nav_params.robot.radius_m)
    for r in records:
        acc.add(r)
    assert acc.result().to_json_dict() == metrics.to_json_dict()  # NaN-safe equality
    assert metrics.steps == len(records) > 10
    assert any(r.clearance_m is not None for r in records)
