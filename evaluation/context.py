"""The configuration of one evaluation and the cached batch runner the claims share.

`Runner.run(...)` turns (tasks x methods x fusions x seeds) into `sim.batch.Job`s and runs the
ones it has not run yet through `sim.batch.run_batch` on the configured executor (a process
pool with `workers` processes; serial when workers == 1), so a scenario used by two claims is
simulated once.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from sim.batch import Job, Task, make_jobs, run_batch

REPO = Path(os.path.abspath(__file__)).parent.parent
SCENARIOS_DIR = REPO / "resources" / "scenarios"
# shared/ lies beside the checkout (as on every developer machine and in CI)
BARN_INDEX = REPO.parent / "shared" / "maps" / "barn" / "index.json"
BARN_ROBOT_RADIUS_M = 0.25  # BARN was made for a ~0.5 m wide robot
METHODS = ("paper", "vfh-nn", "vfh")  # the paper's method and its own ablations (the claims)
# The comparison's order: the paper's variants, then the standard baselines, then the rest.
PREFERRED_ORDER = ("paper", "vfh-nn", "vfh", "vfh+", "vfh*", "dwa")
SENSOR_SUITES = ("paper", "sonar-ring", "lidar")


def compared_methods() -> tuple[str, ...]:
    """Every registered steering method, in PREFERRED_ORDER then by name."""
    from nav.methods import available_methods

    names = available_methods()
    return (tuple(m for m in PREFERRED_ORDER if m in names)
            + tuple(m for m in names if m not in PREFERRED_ORDER))
FUSIONS = ("odometry", "reset", "ekf")


class EvaluationError(ValueError):
    """The evaluation cannot run as configured (bad option, missing input)."""


@dataclass
class EvalConfig:
    """Options of one evaluation (see `python -m evaluation --help`)."""

    out_dir: Path = REPO / "docs"
    seeds: tuple[int, ...] = tuple(range(20))
    barn_seeds: tuple[int, ...] = (0, 1, 2, 3, 4)
    workers: int = 2
    quick: bool = False
    scenarios_dir: Path = SCENARIOS_DIR
    comparison_scenarios: tuple[str, ...] | None = None  # None = every *.json in scenarios_dir
    barn_index: Path = BARN_INDEX
    barn_max_maps: int | None = None  # first N entries only (quick runs)
    barn_robot_radius_m: float = BARN_ROBOT_RADIUS_M
    methods: tuple[str, ...] | None = None  # compared methods (None = every registered one)
    suites: tuple[str, ...] = SENSOR_SUITES  # sensor suites of the comparisons
    training_epochs: int = 50_000
    patrol_time_s: float = 300.0
    time_limit_s: float | None = None  # overrides every scenario's limit (quick runs only)
    before_dir: Path | None = None
    progress: object = field(default=sys.stderr, repr=False)

    def __post_init__(self) -> None:
        if self.workers < 1:
            raise EvaluationError(f"workers: must be >= 1, got {self.workers}")
        if not self.seeds:
            raise EvaluationError("seeds: need at least one seed")
        if any(s < 0 for s in self.seeds + self.barn_seeds):
            raise EvaluationError("seeds: must be integers >= 0")

    @property
    def compared_methods(self) -> tuple[str, ...]:
        return self.methods if self.methods is not None else compared_methods()

    @property
    def figures_dir(self) -> Path:
        return self.out_dir / "figures"

    @property
    def data_dir(self) -> Path:
        return self.out_dir / "eval-data"

    def scenario(self, name: str) -> Path:
        path = self.scenarios_dir / f"{name}.json"
        if not path.is_file():
            raise EvaluationError(f"scenarios_dir: {path} not found")
        return path


class Runner:
    """Runs and caches batch jobs; results are run_traced/run_patrol dicts (row + trace)."""

    def __init__(self, config: EvalConfig) -> None:
        self.config = config
        self._executor: Executor | None = None
        self._cache: dict[tuple, dict] = {}

    def __enter__(self) -> Runner:
        if self.config.workers > 1:
            self._executor = ProcessPoolExecutor(max_workers=self.config.workers)
        return self

    def __exit__(self, *exc) -> None:
        if self._executor is not None:
            self._executor.shutdown(cancel_futures=True)
            self._executor = None

    def run(self, tasks: Sequence[Task], job_fn: Callable[[Job], dict],
            methods: Sequence[str | None] = (None,), fusions: Sequence[str | None] = (None,),
            seeds: Sequence[int] | None = None, time_limit_s: float | None = None,
            robot_radius_m: float | None = None,
            sensors: Sequence[str | None] = (None,)) -> list[dict]:
        """Results of task x sensor suite x method x fusion x seed in that order (cached by
        job content)."""
        seeds = self.config.seeds if seeds is None else seeds
        if time_limit_s is None:
            time_limit_s = self.config.time_limit_s
        jobs = make_jobs(tasks, seeds, methods, fusions, time_limit_s, robot_radius_m,
                         sensors=sensors)
        keys = [_key(job_fn, j) for j in jobs]
        todo = [j for j, k in zip(jobs, keys, strict=True) if k not in self._cache]
        if todo:
            results = run_batch(todo, self._executor, progress=self.config.progress,
                                job_fn=job_fn)
            for job, res in zip(todo, results, strict=True):
                self._cache[_key(job_fn, job)] = res
        return [self._cache[k] for k in keys]


def repo_relative(path: Path) -> str:
    """`path` as generated text names it: relative to the repository (`../shared/...` for
    what lies beside it), never the machine's absolute path."""
    # abspath, not resolve: a shared/ reached through a link is still named as beside the
    # checkout
    return os.path.relpath(os.path.abspath(path), REPO)


def _key(job_fn: Callable[[Job], dict], job: Job) -> tuple:
    """What makes two jobs the same run (the index is only a position in one batch)."""
    return (job_fn.__name__, job.task, job.seed, job.method, job.fusion, job.time_limit_s,
            job.robot_radius_m, job.sensor_suite)
