"""Batch evaluation: sources x seeds x methods x fusion modes through any concurrent.futures.Executor.

Workers receive plain, picklable `Job`s (paths and parameters, never objects with state) and
return plain dict rows, so the same code runs serially, on a `ProcessPoolExecutor`, or on a Dask
cluster (`dask.distributed.Client(address).get_executor()`). Rows come back in job order whatever
the completion order, so a parallel batch gives exactly the rows of a serial one.

A source is a scenario JSON, a folder of them (every *.json except index.json files, sorted), or a
BARN-style index.json (see `sim.map_scenario.load_map_index`).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from sim.map_scenario import MapTask, load_map_index, scenario_from_map
from sim.metrics import METRIC_NAMES
from sim.scenario import Scenario, ScenarioError, load_scenario

ROW_KEYS = ("source", "scenario", "method", "fusion", "sensors", "seed") + METRIC_NAMES + (
    "outcome", "steps")
SUMMARY_KEYS = ("method", "fusion", "sensors", "runs", "success_rate", "mean_time_s", "mean_path_length_m",
                "mean_collisions", "mean_min_clearance_m", "min_min_clearance_m")


@dataclass(frozen=True)
class Task:
    """One world to run: a scenario file or a map task, with the source it came from."""

    source: str
    scenario_path: str | None = None
    map_task: MapTask | None = None


@dataclass(frozen=True)
class Job:
    """One run: picklable, self-contained. method/fusion/sensor_suite None = the scenario's
    own (sensor_suite: a name of nav.params.SENSOR_SUITES)."""

    index: int
    task: Task
    seed: int
    method: str | None = None
    fusion: str | None = None
    time_limit_s: float | None = None
    robot_radius_m: float | None = None
    sensor_suite: str | None = None


def expand_sources(sources: Iterable[str]) -> list[Task]:
    """Tasks of every source, in order (ScenarioError for a missing or unreadable source)."""
    tasks: list[Task] = []
    for src in sources:
        path = Path(src)
        if path.is_dir():
            files = sorted(p for p in path.glob("*.json") if p.name != "index.json")
            if not files:
                raise ScenarioError("", "folder holds no scenario *.json files", str(src))
            tasks.extend(Task(source=str(src), scenario_path=str(p)) for p in files)
        elif path.name == "index.json" or _looks_like_index(path):
            tasks.extend(Task(source=str(src), map_task=t) for t in load_map_index(path))
        elif path.is_file():
            tasks.append(Task(source=str(src), scenario_path=str(path)))
        else:
            raise ScenarioError("", "file not found", str(src))
    return tasks


def _looks_like_index(path: Path) -> bool:
    """An index is a JSON list; a scenario is an object. Peek at the first non-blank byte."""
    try:
        with path.open("rb") as fh:
            head = fh.read(256).lstrip()
    except OSError:
        return False
    return head[:1] == b"["


def load_task(task: Task, robot_radius_m: float | None = None,
              sensor_suite: str | None = None) -> Scenario:
    """The Scenario of a task, with optional robot-radius and sensor-suite overrides
    (validated)."""
    if task.scenario_path is not None:
        scenario = load_scenario(task.scenario_path)
    elif task.map_task is not None:
        scenario = scenario_from_map(task.map_task)
    else:
        raise ScenarioError("task", "names neither a scenario file nor a map")
    if robot_radius_m is not None:
        scenario.nav = scenario.nav.replace_in("robot", radius_m=float(robot_radius_m))
        scenario.validate()
    if sensor_suite is not None:
        scenario.nav = scenario.nav.replace_in("robot", sensor_suite=sensor_suite)
        scenario.validate()
    return scenario


def make_jobs(tasks: Sequence[Task], seeds: Sequence[int],
              methods: Sequence[str | None] = (None,), fusions: Sequence[str | None] = (None,),
              time_limit_s: float | None = None,
              robot_radius_m: float | None = None,
              sensors: Sequence[str | None] = (None,)) -> list[Job]:
    """Cartesian product task x sensor suite x method x fusion x seed, indexed in that
    order."""
    jobs = []
    for task in tasks:
        for suite in sensors:
            for method in methods:
                for fusion in fusions:
                    for seed in seeds:
                        jobs.append(Job(len(jobs), task, int(seed), method, fusion,
                                        time_limit_s, robot_radius_m, suite))
    return jobs


def run_job(job: Job) -> dict:
    """Run one job in this process; returns one CSV row (dict keyed by ROW_KEYS)."""
    from sim.engine import Simulation  # lazy: keeps `import sim.batch` light for the CLI

    scenario = load_task(job.task, job.robot_radius_m, job.sensor_suite)
    sim = Simulation(scenario, method=job.method, fusion=job.fusion, seed=job.seed)
    metrics = sim.run(time_limit_s=job.time_limit_s)
    row = {"source": job.task.source, "scenario": scenario.name, "method": sim.method,
           "fusion": sim.fusion, "sensors": scenario.nav.robot.sensor_suite, "seed": job.seed}
    row.update(metrics.to_dict())
    return row


class ProgressBar:
    """A tiny text progress bar: `[#####-----] 12/40` redrawn in place on a stream."""

    def __init__(self, total: int, stream: TextIO | None = None, width: int = 30) -> None:
        self.total = max(int(total), 0)
        self.stream = stream
        self.width = width
        self.done = 0

    def update(self, n: int = 1) -> None:
        self.done += n
        if self.stream is None:
            return
        filled = self.width if self.total == 0 else round(self.width * self.done / self.total)
        self.stream.write(f"\r[{'#' * filled}{'-' * (self.width - filled)}] "
                          f"{self.done}/{self.total}")
        if self.done >= self.total:
            self.stream.write("\n")
        self.stream.flush()


def run_batch(jobs: Sequence[Job], executor: Executor | None = None,
              progress: TextIO | None = None,
              job_fn: Callable[[Job], dict] = run_job) -> list[dict]:
    """Run every job (serially when executor is None); rows in job order."""
    bar = ProgressBar(len(jobs), progress)
    rows: list[dict | None] = [None] * len(jobs)
    if executor is None:
        for i, job in enumerate(jobs):
            rows[i] = job_fn(job)
            bar.update()
    else:
        futures = {executor.submit(job_fn, job): i for i, job in enumerate(jobs)}
        try:
            for fut in as_completed(futures):
                rows[futures[fut]] = fut.result()
                bar.update()
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise
    return rows  # type: ignore[return-value]


def _mean(values: list[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return sum(finite) / len(finite) if finite else math.nan


def summarize(rows: Sequence[dict]) -> list[dict]:
    """One row per (method, fusion) in first-seen order.

    success_rate over all runs; mean time and path length over SUCCESSFUL runs (NaN if none);
    mean collisions over all runs; mean and worst of each run's min clearance (finite ones).
    """
    groups: dict[tuple[str, str], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["method"], row["fusion"], row.get("sensors", "paper")),
                          []).append(row)
    out = []
    for (method, fusion, sensors), group in groups.items():
        ok = [r for r in group if r["success"]]
        clear = [float(r["min_clearance_m"]) for r in group
                 if math.isfinite(float(r["min_clearance_m"]))]
        out.append({
            "method": method, "fusion": fusion, "sensors": sensors, "runs": len(group),
            "success_rate": len(ok) / len(group),
            "mean_time_s": _mean([float(r["time_s"]) for r in ok]),
            "mean_path_length_m": _mean([float(r["path_length_m"]) for r in ok]),
            "mean_collisions": _mean([float(r["collisions"]) for r in group]),
            "mean_min_clearance_m": _mean(clear),
            "min_min_clearance_m": min(clear) if clear else math.nan})
    return out


def write_csv(rows: Sequence[dict], path: str | Path, keys: Sequence[str]) -> None:
    """Write rows atomically (temp file + rename) with the given column order."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(keys), extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow(row)
    tmp.replace(path)


def summary_path(out: str | Path) -> Path:
    """results.csv -> results.summary.csv"""
    out = Path(out)
    return out.with_name(out.stem + ".summary.csv")


def format_summary(summary: Sequence[dict]) -> str:
    """A fixed-width text table of `summarize` rows."""
    head = (f"{'method':<10} {'fusion':<9} {'sensors':<10} {'runs':>5} {'success':>8} "
            f"{'time_s':>8} "
            f"{'path_m':>8} {'collis':>7} {'clear_m':>8}")
    lines = [head, "-" * len(head)]
    for s in summary:
        lines.append(f"{s['method']:<10} {s['fusion']:<9} {s.get('sensors', 'paper'):<10} "
                     f"{s['runs']:>5d} "
                     f"{100 * s['success_rate']:>7.1f}% {s['mean_time_s']:>8.2f} "
                     f"{s['mean_path_length_m']:>8.2f} {s['mean_collisions']:>7.2f} "
                     f"{s['mean_min_clearance_m']:>8.3f}")
    return "\n".join(lines)

