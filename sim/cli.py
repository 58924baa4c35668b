"""`fusionnav run` and `fusionnav batch`: headless runs with metrics, logs and CSV tables.

Bad input (unreadable or invalid scenario/map/index, unknown method or fusion mode, NaN in a
coordinate, a bad seed range) prints ONE line `fusionnav <cmd>: error: ...` on stderr and exits
with status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from sim.scenario import FUSION_MODES, ScenarioError

EXIT_BAD_INPUT = 2


class CliError(Exception):
    """Bad command-line input: reported as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """argparse that raises CliError (one line) instead of printing usage and exiting."""

    def error(self, message: str):  # noqa: D401 - argparse hook
        raise CliError(message)


# -- value parsers ------------------------------------------------------------------------------
def parse_floats(text: str, n: int, name: str) -> tuple[float, ...]:
    """'1.5,2,90' -> (1.5, 2.0, 90.0); CliError unless exactly n finite numbers."""
    parts = [p.strip() for p in str(text).split(",")]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise CliError(f"{name}: expected {n} comma-separated numbers, got {text!r}") from None
    if len(values) != n:
        raise CliError(f"{name}: expected {n} comma-separated numbers, got {len(values)}")
    if not all(math.isfinite(v) for v in values):
        raise CliError(f"{name}: values must be finite, got {text!r}")
    return values


def parse_positive(text: str, name: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise CliError(f"{name}: expected a number, got {str(text)[:40]!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise CliError(f"{name}: must be a finite number > 0, got {str(text)[:40]!r}")
    return value


MAX_SEED = 2**63 - 1  # seeds are written to CSV tables and read back as integers


def parse_seeds(text: str) -> Sequence[int]:
    """'0-19' -> 0..19 inclusive; 'N' -> 0..N-1; '3,5,8' -> those seeds.

    A range comes back as a `range` (lazy: nothing is built for '0-99999'); more than
    sim.batch.MAX_RUNS seeds is refused."""
    from sim.batch import MAX_RUNS

    text = str(text).strip()
    try:
        if "," in text:
            seeds: Sequence[int] = [int(p) for p in text.split(",")]
        elif "-" in text.lstrip("-"):
            lo_text, hi_text = text.split("-", 1)
            lo, hi = int(lo_text), int(hi_text)
            if hi < lo:
                raise CliError(f"--seeds: range {text!r} is empty (end before start)")
            seeds = range(lo, hi + 1)
        else:
            count = int(text)
            if count < 1:
                raise CliError(f"--seeds: a count must be >= 1, got {text[:40]!r}")
            seeds = range(count)
    except ValueError:
        raise CliError(f"--seeds: expected 'A-B', 'N' or 'a,b,c' with integers, "
                       f"got {text[:40]!r}") from None
    # a range's length by arithmetic: len() of range(10**30) raises OverflowError
    count = (seeds.stop - seeds.start) if isinstance(seeds, range) else len(seeds)
    if count > MAX_RUNS:
        raise CliError(f"--seeds: {count} seeds is more than one batch runs "
                       f"(at most {MAX_RUNS}); split it into several batches")
    if min(seeds) < 0 or max(seeds) > MAX_SEED:
        raise CliError(f"--seeds: seeds must be integers in 0..2**63-1, got {text[:40]!r}")
    return seeds


def parse_methods(text: str | None) -> list[str | None]:
    if text is None:
        return [None]
    from nav.methods import available_methods

    known = list(available_methods())
    names = [m.strip() for m in text.split(",") if m.strip()]
    if not names:
        raise CliError("--method: no method given")
    for m in names:
        if m not in known:
            raise CliError(f"--method: unknown method {m!r} (choose from {', '.join(known)})")
    return names


def parse_fusions(text: str | None) -> list[str | None]:
    if text is None:
        return [None]
    names = [m.strip() for m in text.split(",") if m.strip()]
    if not names:
        raise CliError("--fusion: no fusion mode given")
    for f in names:
        if f not in FUSION_MODES:
            raise CliError(f"--fusion: unknown fusion mode {f!r} "
                           f"(choose from {', '.join(FUSION_MODES)})")
    return names


def parse_sensor_suites(text: str | None) -> list[str | None]:
    """--sensors: a comma list of nav.params.SENSOR_SUITES names; [None] = the scenario's."""
    if text is None:
        return [None]
    from nav.params import SENSOR_SUITES

    names = [m.strip() for m in text.split(",") if m.strip()]
    if not names:
        raise CliError("--sensors: no sensor suite given")
    for name in names:
        if name not in SENSOR_SUITES:
            raise CliError(f"--sensors: unknown sensor suite {name!r} "
                           f"(choose from {', '.join(SENSOR_SUITES)})")
    return names


def join_negative_values(argv: Sequence[str], flags: Sequence[str]) -> list[str]:
    """['--start', '-2.25,3,90'] -> ['--start=-2.25,3,90']: argparse would take a value that
    starts with '-' (a negative coordinate list) for an option."""
    out: list[str] = []
    it = iter(range(len(argv)))
    for i in it:
        arg = argv[i]
        nxt = argv[i + 1] if i + 1 < len(argv) else ""
        if arg in flags and nxt[:1] == "-" and (nxt[1:2].isdigit() or nxt[1:2] == "."):
            out.append(f"{arg}={nxt}")
            next(it, None)
        else:
            out.append(arg)
    return out


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


# -- run ----------------------------------------------------------------------------------------
RUN_DESCRIPTION = """Run one scenario JSON, or a ROS map with --start/--goal, headless.

A map run uses the map's extent as the floor and places indoor-GPS receivers automatically: a
grid on the ceiling 2.5 m above the robot, inset 10 % from the map's edges, at least 2 x 2 and at
most 6 m apart (sim/map_scenario.py)."""


def _run_parser() -> _Parser:
    p = _Parser(prog="fusionnav run", description=RUN_DESCRIPTION,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scenario", nargs="?", help="scenario JSON file")
    p.add_argument("--map", help="ROS map_server YAML (instead of a scenario)")
    p.add_argument("--start", help="x,y,heading_deg (with --map)")
    p.add_argument("--goal", help="x,y (with --map)")
    p.add_argument("--goal-tolerance", help="success radius [m] (with --map; default 0.5)")
    p.add_argument("--robot-radius", help="robot body radius [m]")
    p.add_argument("--method", help="paper, paper*, vfh-nn, vfh, vfh+, vfh* or dwa "
                                    "(default: the scenario's)")
    p.add_argument("--fusion", help="odometry, reset or ekf (default: the scenario's)")
    p.add_argument("--sensors", help="sensor suite: paper, sonar-ring or lidar "
                                     "(default: the scenario's)")
    p.add_argument("--seed", default="0", help="random seed (integer >= 0)")
    p.add_argument("--time-limit", help="time limit [s] (default: the scenario's)")
    p.add_argument("--json", action="store_true", help="print one JSON object of metrics")
    p.add_argument("--log", help="write a per-step CSV trajectory log here")
    return p


def _parse_seed(text: str) -> int:
    try:
        seed = int(text)
    except (TypeError, ValueError):
        raise CliError(f"--seed: expected an integer >= 0, got {str(text)[:40]!r}") from None
    if not 0 <= seed <= MAX_SEED:
        raise CliError(f"--seed: expected an integer in 0..2**63-1, got {str(text)[:40]!r}")
    return seed


def parse_radius(text: str | None) -> float | None:
    """--robot-radius: a number in the documented range of nav.robot.radius_m."""
    if text is None:
        return None
    from nav.params import PARAM_RANGES, RobotParams

    value = parse_positive(text, "--robot-radius")
    allowed = PARAM_RANGES[RobotParams]["radius_m"]
    if not allowed.contains(value):
        raise CliError(f"--robot-radius: must be {allowed.describe()} m, got {text!r}")
    return value


def parse_time_limit(text: str | None) -> float | None:
    if text is None:
        return None
    from sim.scenario import MAX_TIME_S

    value = parse_positive(text, "--time-limit")
    if value > MAX_TIME_S:
        raise CliError(f"--time-limit: must be <= {MAX_TIME_S:g} s, got {text!r}")
    return value


def _one(values: list, flag: str) -> str | None:
    if len(values) > 1:
        raise CliError(f"{flag}: run takes one, got {len(values)} "
                       f"({', '.join(map(str, values))}); fusionnav batch runs several")
    return values[0]


def _build_run_task(args):
    from sim.batch import Task
    from sim.map_scenario import MapTask

    if (args.scenario is None) == (args.map is None):
        raise CliError("give either a scenario JSON or --map MAP.yaml (not both)")
    if args.map is not None:
        if args.start is None or args.goal is None:
            raise CliError("--map needs --start x,y,heading_deg and --goal x,y")
        start = parse_floats(args.start, 3, "--start")
        goal = parse_floats(args.goal, 2, "--goal")
        tol = 0.5 if args.goal_tolerance is None else parse_positive(args.goal_tolerance,
                                                                     "--goal-tolerance")
        limit = 120.0 if args.time_limit is None else parse_time_limit(args.time_limit)
        return Task(source=args.map, map_task=MapTask(args.map, start, goal, tol, limit))
    for flag in ("start", "goal", "goal_tolerance"):
        if getattr(args, flag) is not None:
            raise CliError(f"--{flag.replace('_', '-')}: only with --map")
    return Task(source=args.scenario, scenario_path=args.scenario)


LOG_COLUMNS = ("time_s", "true_x_m", "true_y_m", "true_heading_deg", "est_x_m", "est_y_m",
               "est_heading_deg", "dr_x_m", "dr_y_m", "dr_heading_deg", "cmd_left_m_s",
               "cmd_right_m_s", "cmd_v_m_s", "cmd_omega_rad_s", "theta_target_deg",
               "theta_steer_deg", "correction_deg", "agpm_mode", "trap_count", "sector_bits",
               "human_bits", "gps_status", "collisions", "outcome")


def log_row(record) -> list:
    """One CSV row (LOG_COLUMNS) of a StepRecord."""
    tel, cmd, true = record.telemetry, record.command, record.true_pose
    deg = math.degrees

    def pose(p):
        return ["", "", ""] if p is None else [f"{p.x_m:.4f}", f"{p.y_m:.4f}",
                                               f"{deg(p.heading_rad):.3f}"]

    row = [f"{record.time_s:.3f}", *pose(true)]
    if tel is None:
        row += ["", "", "", "", "", ""]
    else:
        row += [*pose(tel.pose), *pose(tel.dead_reckoning_pose)]
    row += [f"{cmd.left_m_s:.4f}", f"{cmd.right_m_s:.4f}", f"{cmd.v_m_s:.4f}",
            f"{cmd.omega_rad_s:.4f}"]
    if tel is None:
        row += ["", "", "", "", "", "", "", ""]
    else:
        row += [f"{deg(tel.theta_target_rad):.3f}", f"{deg(tel.theta_steer_rad):.3f}",
                f"{deg(tel.correction_rad):.3f}", tel.agpm_mode, tel.trap_count,
                "".join(str(int(b)) for b in tel.sector_bits),
                "".join(str(int(b)) for b in tel.human_bits), tel.gps_status]
    row += [record.collisions, record.outcome]
    return row


def _format_value(v) -> str:
    if isinstance(v, float):
        return f"{v:.3f}"
    return str(v)


def _run_logged(sim, limit: float | None, log_path: str):
    """sim.run with a per-step CSV log, written atomically: the old log stays whole until the
    new one is complete (a failed or interrupted run leaves it untouched)."""
    from nav.atomic_file import atomic_write

    with atomic_write(log_path, "w", newline="", encoding="utf-8") as log_file:
        writer = csv.writer(log_file)
        writer.writerow(LOG_COLUMNS)
        return sim.run(time_limit_s=limit, on_step=lambda rec: writer.writerow(log_row(rec)))


def run_main(argv: Sequence[str] | None = None) -> int:
    """Entry point of `fusionnav run`; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = _run_parser().parse_args(join_negative_values(argv, ("--start", "--goal")))
        task = _build_run_task(args)
        seed = _parse_seed(args.seed)
        method = _one(parse_methods(args.method), "--method")
        fusion = _one(parse_fusions(args.fusion), "--fusion")
        radius = parse_radius(args.robot_radius)
        limit = parse_time_limit(args.time_limit)
        from sim.batch import load_task
        from sim.engine import Simulation, SimulationError
        from sim.runnable import check_runnable

        suites = parse_sensor_suites(args.sensors)
        if len(suites) > 1:
            raise CliError("--sensors: `run` takes one sensor suite (batch takes a list)")
        scenario = load_task(task, radius, suites[0])
        check_runnable(scenario, Path(task.source).name)
        sim = Simulation(scenario, method=method, fusion=fusion, seed=seed)
        if args.log and Path(args.log).is_dir():
            raise CliError(f"--log: {args.log!r} is a folder, not a file")
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    except (CliError, ScenarioError, ValueError) as exc:
        print(f"fusionnav run: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        metrics = sim.run(time_limit_s=limit) if not args.log else _run_logged(sim, limit,
                                                                               args.log)
    except SimulationError as exc:
        print(f"fusionnav run: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        print(f"fusionnav run: error: --log: {exc.strerror or _one_line(exc)}: {args.log}",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.json:
        out = {"scenario": scenario.name, "method": sim.method, "fusion": sim.fusion,
               "sensors": scenario.nav.robot.sensor_suite, "seed": seed}
        out.update(metrics.to_json_dict())
        print(json.dumps(out, allow_nan=False))
    else:
        print(f"{scenario.name}: {metrics.outcome} after {metrics.time_s:.1f} s "
              f"({sim.method}, {sim.fusion}, seed {seed})")
        print(f"  {'sensors':<24} {scenario.nav.robot.sensor_suite}")
        for key, value in metrics.to_dict().items():
            if key not in ("outcome",):
                print(f"  {key:<24} {_format_value(value)}")
    return 0


# -- batch --------------------------------------------------------------------------------------
def _batch_parser() -> _Parser:
    p = _Parser(prog="fusionnav batch",
                description="Run sources x seeds x methods x fusion modes; write a CSV table "
                            "(one row per run) and <out>.summary.csv (one row per method).")
    p.add_argument("sources", nargs="+",
                   help="scenario JSON files, folders of them, or BARN-style index.json files")
    p.add_argument("--seeds", default="1", help="'A-B' (inclusive), 'N' (0..N-1) or 'a,b,c'")
    p.add_argument("--methods", help="comma list (default: each scenario's own)")
    p.add_argument("--fusion", help="comma list of odometry, reset, ekf (default: scenario's)")
    p.add_argument("--sensors", help="comma list of sensor suites: paper, sonar-ring, lidar "
                                     "(default: each scenario's)")
    p.add_argument("--workers", help="worker processes (default: CPU count; 1 = serial)")
    p.add_argument("--scheduler", help="Dask scheduler address tcp://host:port "
                                       "(needs the 'cluster' extra)")
    p.add_argument("--scheduler-timeout", default="10",
                   help="seconds to wait for the Dask scheduler (default 10)")
    p.add_argument("--out", default="results.csv",
                   help="CSV of all runs (default results.csv), written row by row as runs "
                        "finish")
    p.add_argument("--resume", action="store_true",
                   help="keep the finished rows already in --out and run only the others")
    p.add_argument("--summary", action="store_true", help="print the per-method summary")
    p.add_argument("--time-limit", help="override every scenario's time limit [s]")
    p.add_argument("--robot-radius", help="override the robot body radius [m]")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _dask_executor(address: str, timeout_s: float):
    """A concurrent.futures.Executor on a Dask cluster (imported lazily: optional extra)."""
    try:
        from dask.distributed import Client
    except ImportError:
        raise CliError("--scheduler: dask.distributed is not installed; install the "
                       "'cluster' extra: pip install 'fusionnav[cluster]'") from None
    try:
        client = Client(address, timeout=timeout_s)
    except (OSError, TimeoutError, ValueError) as exc:
        raise CliError(f"--scheduler: cannot connect to {address}: {_one_line(exc)}") from None
    return client, client.get_executor()


def _ignore_sigint() -> None:
    """Pool workers ignore Ctrl-C: the main process stops the batch and keeps its rows."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stop_pool(pool, interrupted: bool) -> None:
    """Shut our own process pool down; after Ctrl-C, end the runs still going at once."""
    pool.shutdown(wait=False, cancel_futures=True)
    if interrupted:
        for process in list((getattr(pool, "_processes", None) or {}).values()):
            process.terminate()
    pool.shutdown(wait=True)


def batch_main(argv: Sequence[str] | None = None, executor=None) -> int:
    """Entry point of `fusionnav batch`; `executor` may be injected (tests, embedding).

    Rows are written to --out as runs finish; a run that raises becomes an "error" row; Ctrl-C
    keeps every finished row, writes the summary of what finished and returns 130; --resume
    runs only what is missing. At the end the table is rewritten in job order."""
    from sim.batch import (
        MAX_RUNS,
        SUMMARY_KEYS,
        ProgressBar,
        ResultsTable,
        caused_by_interrupt,
        error_row,
        expand_sources,
        format_summary,
        iter_jobs,
        job_key,
        load_task,
        stream_batch,
        summarize,
        summary_path,
        write_csv,
    )
    from sim.runnable import check_runnable

    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = _batch_parser().parse_args(argv)
        seeds = parse_seeds(args.seeds)
        methods = parse_methods(args.methods)
        fusions = parse_fusions(args.fusion)
        suites = parse_sensor_suites(args.sensors)
        limit = parse_time_limit(args.time_limit)
        radius = parse_radius(args.robot_radius)
        workers = os.cpu_count() or 1
        if args.workers is not None:
            try:
                workers = int(args.workers)
            except ValueError:
                raise CliError(f"--workers: expected an integer >= 1, "
                               f"got {args.workers[:40]!r}") from None
            if not 1 <= workers <= 1024:
                raise CliError(f"--workers: expected an integer in 1..1024, got {args.workers!r}")
        connect_s = parse_positive(args.scheduler_timeout, "--scheduler-timeout")
        tasks = list(dict.fromkeys(expand_sources(args.sources)))
        total = len(tasks) * len(suites) * len(methods) * len(fusions) * len(seeds)
        if total > MAX_RUNS:
            raise CliError(f"{total} runs is more than one batch runs (at most {MAX_RUNS}); "
                           "split it into several batches")
        # task -> (scenario name, its method, its fusion, its sensor suite), for keys and error
        # rows
        names = {}
        for task in tasks:  # check every world once, here, not in the workers
            scenario = load_task(task, radius)
            check_runnable(scenario, Path(task.source).name)
            names[task] = (scenario.name, scenario.method, scenario.fusion,
                           scenario.nav.robot.sensor_suite)
        out = Path(args.out)
        if out.is_dir():
            raise CliError(f"--out: {args.out!r} is a folder, not a file")
        if not out.parent.is_dir():
            raise CliError(f"--out: folder {str(out.parent)!r} does not exist")
        client = None
        if executor is None and args.scheduler:
            client, executor = _dask_executor(args.scheduler, connect_s)
        try:
            table = ResultsTable(out, resume=args.resume)  # checks the place before any run
        except OSError as exc:
            if client is not None:
                client.close()
            raise CliError(f"--out: cannot write {args.out!r}: "
                           f"{exc.strerror or _one_line(exc)}") from None
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    except (CliError, ScenarioError, ValueError) as exc:
        print(f"fusionnav batch: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT

    def key(job):
        return job_key(job, *names[job.task])

    def jobs():
        return iter_jobs(tasks, seeds, methods, fusions, limit, radius, suites)

    todo = (job for job in jobs() if key(job) not in table)
    bar = ProgressBar(total - table.resumed, None if args.quiet else sys.stderr)
    owned = None
    interrupted = False
    errors = 0
    try:
        if executor is None and workers > 1 and total - table.resumed > 1:
            from concurrent.futures import ProcessPoolExecutor

            import sim.engine  # noqa: F401  (forked workers inherit the imported navigator)

            owned = executor = ProcessPoolExecutor(
                max_workers=min(workers, total - table.resumed), initializer=_ignore_sigint)
        import sim.batch  # looked up here, so a test can replace run_job

        stream = stream_batch(todo, executor, job_fn=sim.batch.run_job,
                              max_in_flight=4 * workers)
        try:
            for job, row, exc in stream:
                if exc is not None:
                    row = error_row(job, *names[job.task], exc)
                    errors += 1
                table.add(row)
                bar.update()
        finally:
            stream.close()
    except KeyboardInterrupt:
        interrupted = True
    except Exception as exc:  # a Ctrl-C that numba or the pool handed back wrapped
        if not caused_by_interrupt(exc):
            raise
        interrupted = True
    finally:
        if owned is not None:
            _stop_pool(owned, interrupted)
        if client is not None:
            client.close()
    if interrupted:
        table.close()
        rows = list(table.rows.values())
    else:
        rows = table.finish(key(job) for job in jobs())
    summary = summarize(rows)
    try:
        write_csv(summary, summary_path(out), SUMMARY_KEYS)
    except OSError as exc:
        print(f"fusionnav batch: error: --out: {exc.strerror or _one_line(exc)}",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.summary or interrupted:
        print(format_summary(summary))
    if errors:
        print(f"{errors} runs raised: see the 'error' column of {out}", file=sys.stderr)
    if interrupted:
        if bar.stream is not None:
            bar.stream.write("\n")
        print(f"interrupted: {len(rows)} finished runs kept in {out}; run the same command "
              "with --resume to finish the batch", file=sys.stderr)
        return 130
    print(f"{len(rows)} runs -> {out} (summary: {summary_path(out)})", file=sys.stderr)
    return 0
