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
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, as_completed, wait
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from nav.atomic_file import atomic_write
from sim.map_scenario import MapTask, load_map_index, scenario_from_map
from sim.metrics import METRIC_NAMES
from sim.scenario import Scenario, ScenarioError
from sim.scenario_file import load_scenario

ROW_KEYS = ("source", "scenario", "method", "fusion", "sensors", "seed") + METRIC_NAMES + (
    "outcome", "steps", "error")
RUN_KEYS = ("source", "scenario", "method", "fusion", "sensors", "seed")  # identifies a run's row
SUMMARY_KEYS = ("method", "fusion", "sensors", "runs", "success_rate", "mean_time_s",
                "mean_path_length_m", "mean_collisions", "mean_min_clearance_m",
                "min_min_clearance_m", "errors")
ERROR_OUTCOME = "error"  # the outcome of a run that raised; its message is in the "error" column
MAX_RUNS = 100_000  # a batch larger than this is a typo (a seed range 0-1000000000)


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


def iter_jobs(tasks: Sequence[Task], seeds: Sequence[int],
              methods: Sequence[str | None] = (None,), fusions: Sequence[str | None] = (None,),
              time_limit_s: float | None = None,
              robot_radius_m: float | None = None,
              sensors: Sequence[str | None] = (None,)) -> Iterator[Job]:
    """Cartesian product task x sensor suite x method x fusion x seed, indexed in that order,
    made one at a time (seeds may be a `range`: a long seed range costs nothing until its runs
    start)."""
    index = 0
    for task in tasks:
        for suite in sensors:
            for method in methods:
                for fusion in fusions:
                    for seed in seeds:
                        yield Job(index, task, int(seed), method, fusion, time_limit_s,
                                  robot_radius_m, suite)
                        index += 1


def make_jobs(tasks: Sequence[Task], seeds: Sequence[int],
              methods: Sequence[str | None] = (None,), fusions: Sequence[str | None] = (None,),
              time_limit_s: float | None = None,
              robot_radius_m: float | None = None,
              sensors: Sequence[str | None] = (None,)) -> list[Job]:
    """`iter_jobs` as a list."""
    return list(iter_jobs(tasks, seeds, methods, fusions, time_limit_s, robot_radius_m,
                          sensors))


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


def caused_by_interrupt(exc: BaseException | None) -> bool:
    """Is `exc` a Ctrl-C in disguise? A SIGINT that lands inside a numba kernel comes back as
    SystemError("... returned a result with an exception set") caused by the KeyboardInterrupt."""
    seen = 0
    while exc is not None and seen < 20:
        if isinstance(exc, KeyboardInterrupt):
            return True
        exc = exc.__cause__ or exc.__context__
        seen += 1
    return False


def stream_batch(jobs: Iterable[Job], executor: Executor | None = None,
                 job_fn: Callable[[Job], dict] = run_job, max_in_flight: int = 64
                 ) -> Iterator[tuple[Job, dict | None, BaseException | None]]:
    """(job, row, None) or (job, None, exception) for each job AS IT FINISHES.

    Serially when executor is None; otherwise at most max_in_flight jobs are submitted at a
    time, so a long job list is never turned into futures at once. Closing the generator
    (Ctrl-C in the consumer) cancels the jobs not started yet.
    """
    if executor is None:
        for job in jobs:
            try:
                row = job_fn(job)
            except Exception as exc:  # noqa: BLE001 - one failed run is one error row
                if caused_by_interrupt(exc):
                    raise KeyboardInterrupt from None
                yield job, None, exc
            else:
                yield job, row, None
        return
    pending = iter(jobs)
    in_flight: dict = {}
    try:
        for job in pending:
            in_flight[executor.submit(job_fn, job)] = job
            if len(in_flight) >= max_in_flight:
                break
        while in_flight:
            finished, _ = wait(in_flight, return_when=FIRST_COMPLETED)
            for fut in sorted(finished, key=lambda f: in_flight[f].index):
                job = in_flight.pop(fut)
                exc = fut.exception()
                yield job, (None if exc is not None else fut.result()), exc
                nxt = next(pending, None)
                if nxt is not None:
                    in_flight[executor.submit(job_fn, nxt)] = nxt
    finally:
        for fut in in_flight:
            fut.cancel()


def run_key(row: dict) -> tuple[str, ...]:
    """What identifies a run in the table: source, scenario, method, fusion, sensor suite and
    seed (as text)."""
    return tuple(str(row[k]) for k in RUN_KEYS)


def job_key(job: Job, scenario_name: str, method: str, fusion: str,
            sensors: str) -> tuple[str, ...]:
    """run_key of the row `job` will give (method/fusion/sensor suite None = the scenario's
    own)."""
    return (str(job.task.source), str(scenario_name), str(job.method or method),
            str(job.fusion or fusion), str(job.sensor_suite or sensors), str(job.seed))


def error_row(job: Job, scenario_name: str, method: str, fusion: str, sensors: str,
              exc: BaseException) -> dict:
    """The row of a run that raised: its identity, outcome "error" and the one-line message."""
    message = " ".join(f"{type(exc).__name__}: {exc}".split())[:500]
    return {"source": str(job.task.source), "scenario": scenario_name,
            "method": job.method or method, "fusion": job.fusion or fusion,
            "sensors": job.sensor_suite or sensors, "seed": job.seed,
            "outcome": ERROR_OUTCOME, "error": message}


class ResultsTable:
    """The batch's CSV on disk, valid at every moment: the header, then one row per finished
    run, each written whole and flushed as its run finishes (in finishing order).

    Opening it checks the location (a folder, a missing folder, no permission: OSError before
    any run) and writes the header. resume=True keeps the finished rows of an existing table
    (rows of runs that raised are dropped, so they run again). `finish(keys)` rewrites the table
    atomically in job order, so a resumed batch ends with the table a clean one gives.
    """

    def __init__(self, path: str | Path, resume: bool = False) -> None:
        self.path = Path(path)
        self.rows: dict[tuple[str, ...], dict] = {}
        if resume and self.path.is_file():
            for row in read_results(self.path):
                if row.get("outcome") != ERROR_OUTCOME:
                    self.rows[run_key(row)] = row
        self.resumed = len(self.rows)
        write_csv(list(self.rows.values()), self.path, ROW_KEYS)  # atomic: checks the place
        self._file = self.path.open("a", newline="", encoding="utf-8")  # noqa: SIM115
        self._writer = csv.DictWriter(self._file, fieldnames=list(ROW_KEYS),
                                      extrasaction="ignore")

    def __contains__(self, key: tuple[str, ...]) -> bool:
        return key in self.rows

    def add(self, row: dict) -> None:
        self.rows[run_key(row)] = row
        self._writer.writerow(row)
        self._file.flush()

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()

    def finish(self, order: Iterable[tuple[str, ...]]) -> list[dict]:
        """Rewrite the table in `order` (rows of other runs kept after them); returns it."""
        self.close()
        wanted = dict.fromkeys(order)
        rows = ([self.rows[k] for k in wanted if k in self.rows]
                + [r for k, r in self.rows.items() if k not in wanted])
        write_csv(rows, self.path, ROW_KEYS)
        return rows


def read_results(path: str | Path) -> list[dict]:
    """Rows of a batch table written by `ResultsTable`; ScenarioError when it is not one."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            header = tuple(reader.fieldnames or ())
            if header != ROW_KEYS:
                raise ScenarioError("", "cannot resume: not a batch table of this version "
                                    f"(header {','.join(header)[:80]!r})", path.name)
            rows = [row for row in reader if all(v is not None for v in row.values())]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ScenarioError("", f"cannot resume: {exc}", path.name) from None
    return rows


def _mean(values: list[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return sum(finite) / len(finite) if finite else math.nan


def _is_true(value) -> bool:
    """A success cell: True from a run, "True" from a row read back from the CSV."""
    return value is True or value == "True"


def summarize(rows: Sequence[dict]) -> list[dict]:
    """One row per (method, fusion) in first-seen order.

    success_rate over all finished runs; mean time and path length over SUCCESSFUL runs (NaN if
    none); mean collisions over all runs; mean and worst of each run's min clearance (finite
    ones). Runs that raised (outcome "error") count only in `errors`. Rows may come from a run
    (numbers) or from a CSV read back (strings): both give the same summary.
    """
    groups: dict[tuple[str, str], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["method"], row["fusion"], row.get("sensors", "paper")),
                          []).append(row)
    out = []
    for (method, fusion, sensors), group in groups.items():
        done = [r for r in group if r.get("outcome") != ERROR_OUTCOME]
        ok = [r for r in done if _is_true(r["success"])]
        clear = [float(r["min_clearance_m"]) for r in done
                 if math.isfinite(float(r["min_clearance_m"]))]
        out.append({
            "method": method, "fusion": fusion, "sensors": sensors, "runs": len(done),
            "success_rate": len(ok) / len(done) if done else math.nan,
            "mean_time_s": _mean([float(r["time_s"]) for r in ok]),
            "mean_path_length_m": _mean([float(r["path_length_m"]) for r in ok]),
            "mean_collisions": _mean([float(r["collisions"]) for r in done]),
            "mean_min_clearance_m": _mean(clear),
            "min_min_clearance_m": min(clear) if clear else math.nan,
            "errors": len(group) - len(done)})
    return out


def write_csv(rows: Sequence[dict], path: str | Path, keys: Sequence[str]) -> None:
    """Write rows atomically (temp file + rename) with the given column order."""
    with atomic_write(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(keys), extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow(row)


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
                     f"{s['mean_min_clearance_m']:>8.3f}"
                     + (f"  ({s['errors']} runs raised)" if s.get("errors") else ""))
    return "\n".join(lines)

