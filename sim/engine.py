"""Fixed-step simulation engine: world + simulated robot + navigator, deterministic for a seed.

One control cycle (`Simulation.step`), at t_k = k / control_rate_hz:
  1. observe: the robot senses at t_k; success is judged on the TRUE pose at t_k;
  2. navigate: `Navigator.step(frame)` -> (MotionCommand, NavTelemetry);
  3. act: the robot applies the command and advances one control period (physics sub-steps);
  4. judge: a collision ends the run only with `sim.stop_on_collision` (the BARN rule); reaching
     t_{k+1} >= time limit is a timeout.
The `StepRecord` describes the state observed at t_k (true pose, frame, telemetry, humans) plus
what the move that followed did (collided, collisions, outcome). A real robot produces the same
record with `true_pose=None` (see hardware/session.py).

Randomness: `np.random.SeedSequence(seed).spawn(2)` -> one child for the robot's sensor/slip
sources (split further, one stream each, by `SensorRngs`) and one for the navigator.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from nav.params import NavParams
from nav.types import MotionCommand, NavTelemetry, Pose2D, SensorFrame, frozen_from_dict
from sim.metrics import MetricsAccumulator, RunMetrics
from sim.robot import SimRobot
from sim.sensors import SensorRngs

OUTCOMES = ("running", "success", "timeout", "collision")


@dataclass(frozen=True)
class StepRecord:
    """One control step. Arrays: human_positions (H, 2) world metres at time_s.

    true_pose / clearance_m / human_clearance_m / path_length_m are None for a real robot.
    time_s is the observation time t_k; end_time_s the clock after the move that followed
    (t_k for a success, t_k + dt otherwise), which is what RunMetrics.time_s reports.
    clearance_m: distance from the robot CENTRE to the nearest static obstacle at time_s;
    human_clearance_m: the same to the nearest human surface (inf without humans). Both are
    None on steps where the engine proved (SimRobot.clearance_bound) that they cannot be below
    the run's minimum so far, so no world query was spent on them.
    """

    index: int
    time_s: float
    true_pose: Pose2D | None
    frame: SensorFrame
    command: MotionCommand
    telemetry: NavTelemetry | None
    human_positions: np.ndarray
    collided: bool
    collisions: int
    outcome: str
    done: bool
    clearance_m: float | None = None
    human_clearance_m: float | None = None
    path_length_m: float | None = None
    end_time_s: float | None = None  # clock after this step's move (time_s when none followed)


class SimulationError(ValueError):
    """A simulation cannot be set up as asked (unknown method, bad seed, ...)."""


def _check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise SimulationError(f"seed: must be an integer >= 0, got {seed!r}")
    return int(seed)


class Simulation:
    """Closed loop of one scenario: `step() -> StepRecord`, `run() -> RunMetrics`, `reset()`."""

    def __init__(self, scenario, method: str | None = None, fusion: str | None = None,
                 seed: int = 0, network=None, nav_params: NavParams | None = None) -> None:
        from nav.navigator import Navigator  # the lead's module; imported here to keep sim light
        from sim.world import World

        self.scenario = scenario
        self.method = method if method is not None else scenario.method
        self.fusion = fusion if fusion is not None else scenario.fusion
        self.nav_params = nav_params if nav_params is not None else scenario.nav_params()
        self.sim_params = scenario.sim.validate()
        self.world = World.from_scenario(scenario)
        self._navigator_cls = Navigator
        self._network = network
        self._shipped_network = None  # (NetworkParams, the shipped weights) once read (reset)
        self.dt_s = self.sim_params.control_dt_s
        self.goal_xy = (float(scenario.goal[0]), float(scenario.goal[1]))
        self.goal_tolerance_m = float(scenario.goal_tolerance_m)
        self.time_limit_s = float(scenario.time_limit_s)
        self.reset(seed)

    def reset(self, seed: int | None = None) -> None:
        """Back to the start; a new seed reseeds every source, None keeps the current one."""
        if seed is not None:
            self.seed = _check_seed(seed)
        robot_seq, nav_seq = np.random.SeedSequence(self.seed).spawn(2)
        network = self._network
        shipped = self._shipped_network
        if network is None and shipped is not None and shipped[0] == self.nav_params.network:
            network = shipped[1]  # the shipped weights read by an earlier reset
        try:
            self.navigator = self._navigator_cls(
                self.nav_params, method=self.method, fusion=self.fusion, network=network,
                rng=np.random.default_rng(nav_seq),
                method_params=self.scenario.method_params.get(self.method))
        except (KeyError, TypeError, ValueError) as exc:
            raise SimulationError(str(exc).strip("'\"")) from None
        if (self._network is None and self.nav_params.network.weights_file == "default"
                and self.navigator.network is not None):
            # the shipped weights (read-only), read once per simulation instead of each reset
            # (kept with the network parameters they were read for)
            self._shipped_network = (self.nav_params.network, self.navigator.network)
        self.robot = SimRobot(self.scenario, self.world, SensorRngs.from_seed_sequence(robot_seq),
                              robot=self.nav_params.robot, sim=self.sim_params,
                              localization=self.nav_params.localization)
        self.navigator.reset(self.scenario.start, self.goal_xy)
        self.index = 0
        self.outcome = "running"
        self.accumulator = MetricsAccumulator(self.nav_params.robot.radius_m)
        self.last_record: StepRecord | None = None

    @property
    def done(self) -> bool:
        return self.outcome != "running"

    @property
    def time_s(self) -> float:
        return self.index * self.dt_s

    def step(self) -> StepRecord:
        """Advance one control cycle (no-op returning the last record once done)."""
        if self.outcome != "running" and self.last_record is not None:  # self.done
            return self.last_record
        k = self.index
        dt = self.dt_s
        t = k * dt  # self.time_s
        robot = self.robot
        pose = robot.true_pose
        humans = self.world.human_positions(t)  # the record's own copy; sense only reads it
        frame = robot.sense(t, humans)
        # exact clearance only when it could lower the run's minimum (a world query is the
        # costliest part of a step); otherwise the cheap bound proves it cannot
        lb_static, lb_human = robot.clearance_bound(t)
        radius = robot.robot.radius_m  # the navigator's robot (SimRobot gets nav_params.robot)
        acc = self.accumulator
        if (lb_static - radius < acc.min_clearance_m
                or lb_human - radius < acc.min_human_clearance_m):
            static_m, human_m = robot.clearance(t)
        else:
            static_m = human_m = None
        command, telemetry = self.navigator.step(frame)
        collided = False
        goal_x, goal_y = self.goal_xy
        if math.hypot(pose.x_m - goal_x, pose.y_m - goal_y) <= self.goal_tolerance_m:
            outcome = "success"
            robot.apply(MotionCommand.halt())
            end_t = t
        else:
            robot.apply(command)
            collided = robot.advance(dt, time_s=t)
            self.index = k + 1
            end_t = (k + 1) * dt  # self.time_s
            if collided and self.sim_params.stop_on_collision:
                outcome = "collision"
            elif end_t >= self.time_limit_s - 1e-9:
                outcome = "timeout"
            else:
                outcome = "running"
        self.outcome = outcome
        collisions, path_m = robot.collisions, robot.path_length_m
        record = frozen_from_dict(StepRecord, {
            "index": k, "time_s": t, "true_pose": pose, "frame": frame, "command": command,
            "telemetry": telemetry, "human_positions": humans, "collided": collided,
            "collisions": collisions, "outcome": outcome, "done": outcome != "running",
            "clearance_m": static_m, "human_clearance_m": human_m, "path_length_m": path_m,
            "end_time_s": end_t})
        acc.add_fields(end_t, collisions, outcome, telemetry, path_m, static_m, human_m, pose)
        self.last_record = record
        return record

    def run(self, time_limit_s: float | None = None,
            on_step: Callable[[StepRecord], None] | None = None) -> RunMetrics:
        """Step until done; time_limit_s overrides the scenario's limit for this run."""
        if time_limit_s is not None:
            if not (math.isfinite(time_limit_s) and time_limit_s > 0):
                raise SimulationError(f"time_limit_s: must be a finite number > 0, "
                                      f"got {time_limit_s!r}")
            self.time_limit_s = float(time_limit_s)
        while self.outcome == "running":  # not self.done
            record = self.step()
            if on_step is not None:
                on_step(record)
        return self.metrics()

    def metrics(self) -> RunMetrics:
        return self.accumulator.result()
