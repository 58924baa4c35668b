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
        raise CliError(f"{name}: expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise CliError(f"{name}: must be a finite number > 0, got {text!r}")
    return value


def parse_seeds(text: str) -> list[int]:
    """'0-19' -> 0..19 inclusive; 'N' -> 0..N-1; '3,5,8' -> those seeds."""
    text = str(text).strip()
    try:
        if "," in text:
            seeds = [int(p) for p in text.split(",")]
        elif "-" in text.lstrip("-"):
            lo_text, hi_text = text.split("-", 1)
            lo, hi = int(lo_text), int(hi_text)
            if hi < lo:
                raise CliError(f"--seeds: range {text!r} is empty (end before start)")
            seeds = list(range(lo, hi + 1))
        else:
            count = int(text)
            if count < 1:
                raise CliError(f"--seeds: a count must be >= 1, got {text!r}")
            seeds = list(range(count))
    except ValueError:
        raise CliError(f"--seeds: expected 'A-B', 'N' or 'a,b,c' with integers, "
                       f"got {text!r}") from None
    if any(s < 0 for s in seeds):
        raise CliError(f"--seeds: seeds must be >= 0, got {text!r}")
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
    p.add_argument("--seed", default="0", help="random seed (integer >= 0)")
    p.add_argument("--time-limit", help="time limit [s] (default: the scenario's)")
    p.add_argument("--json", action="store_true", help="print one JSON object of metrics")
    p.add_argument("--log", help="write a per-step CSV trajectory log here")
    return p


def _parse_seed(text: str) -> int:
    try:
        seed = int(text)
    except (TypeError, ValueError):
        raise CliError(f"--seed: expected an integer >= 0, got {text!r}") from None
    if seed < 0:
        raise CliError(f"--seed: expected an integer >= 0, got {text!r}")
    return seed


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
        limit = 120.0 if args.time_limit is None else parse_positive(args.time_limit,
                                                                    "--time-limit")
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


def run_main(argv: Sequence[str] | None = None) -> int:
    """Entry point of `fusionnav run`; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = _run_parser().parse_args(join_negative_values(argv, ("--start", "--goal")))
        task = _build_run_task(args)
        seed = _parse_seed(args.seed)
        methods = parse_methods(args.method)
        fusions = parse_fusions(args.fusion)
        radius = None if args.robot_radius is None else parse_positive(args.robot_radius,
                                                                      "--robot-radius")
        limit = None if args.time_limit is None else parse_positive(args.time_limit,
                                                                   "--time-limit")
        from sim.batch import load_task
        from sim.engine import Simulation, SimulationError

        scenario = load_task(task, radius)
        sim = Simulation(scenario, method=methods[0], fusion=fusions[0], seed=seed)
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    except (CliError, ScenarioError, ValueError) as exc:
        print(f"fusionnav run: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    log_file = writer = None
    try:
        if args.log:
            try:
                log_file = open(args.log, "w", newline="", encoding="utf-8")  # noqa: SIM115
            except OSError as exc:
                print(f"fusionnav run: error: --log: {_one_line(exc)}", file=sys.stderr)
                return EXIT_BAD_INPUT
            writer = csv.writer(log_file)
            writer.writerow(LOG_COLUMNS)
        on_step = None if writer is None else (lambda rec: writer.writerow(log_row(rec)))
        try:
            metrics = sim.run(time_limit_s=limit, on_step=on_step)
        except SimulationError as exc:
            print(f"fusionnav run: error: {_one_line(exc)}", file=sys.stderr)
            return EXIT_BAD_INPUT
    finally:
        if log_file is not None:
            log_file.close()
    if args.json:
        out = {"scenario": scenario.name, "method": sim.method, "fusion": sim.fusion,
               "seed": seed}
        out.update(metrics.to_json_dict())
        print(json.dumps(out))
    else:
        print(f"{scenario.name}: {metrics.outcome} after {metrics.time_s:.1f} s "
              f"({sim.method}, {sim.fusion}, seed {seed})")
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
    p.add_argument("--workers", help="worker processes (default: CPU count; 1 = serial)")
    p.add_argument("--scheduler", help="Dask scheduler address tcp://host:port "
                                       "(needs the 'cluster' extra)")
    p.add_argument("--scheduler-timeout", default="10",
                   help="seconds to wait for the Dask scheduler (default 10)")
    p.add_argument("--out", default="results.csv", help="CSV of all runs (default results.csv)")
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


def batch_main(argv: Sequence[str] | None = None, executor=None) -> int:
    """Entry point of `fusionnav batch`; `executor` may be injected (tests, embedding)."""
    from sim.batch import (
        ROW_KEYS,
        SUMMARY_KEYS,
        expand_sources,
        format_summary,
        load_task,
        make_jobs,
        run_batch,
        summarize,
        summary_path,
        write_csv,
    )

    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = _batch_parser().parse_args(argv)
        seeds = parse_seeds(args.seeds)
        methods = parse_methods(args.methods)
        fusions = parse_fusions(args.fusion)
        limit = None if args.time_limit is None else parse_positive(args.time_limit,
                                                                   "--time-limit")
        radius = None if args.robot_radius is None else parse_positive(args.robot_radius,
                                                                      "--robot-radius")
        workers = os.cpu_count() or 1
        if args.workers is not None:
            try:
                workers = int(args.workers)
            except ValueError:
                raise CliError(f"--workers: expected an integer >= 1, "
                               f"got {args.workers!r}") from None
            if workers < 1:
                raise CliError(f"--workers: expected an integer >= 1, got {args.workers!r}")
        connect_s = parse_positive(args.scheduler_timeout, "--scheduler-timeout")
        tasks = expand_sources(args.sources)
        for task in dict.fromkeys(tasks):  # check every world once, here, not in the workers
            load_task(task, radius)
        out = Path(args.out)
        if not out.parent.is_dir():
            raise CliError(f"--out: folder {str(out.parent)!r} does not exist")
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    except (CliError, ScenarioError, ValueError) as exc:
        print(f"fusionnav batch: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT

    jobs = make_jobs(tasks, seeds, methods, fusions, limit, radius)
    progress = None if args.quiet else sys.stderr
    client = None
    owned = None
    try:
        if executor is None and args.scheduler:
            try:
                client, executor = _dask_executor(args.scheduler, connect_s)
            except CliError as exc:
                print(f"fusionnav batch: error: {_one_line(exc)}", file=sys.stderr)
                return EXIT_BAD_INPUT
        elif executor is None and workers > 1 and len(jobs) > 1:
            from concurrent.futures import ProcessPoolExecutor

            import sim.engine  # noqa: F401  (forked workers inherit the imported navigator)

            owned = executor = ProcessPoolExecutor(max_workers=min(workers, len(jobs)))
        rows = run_batch(jobs, executor, progress)
    finally:
        if owned is not None:
            owned.shutdown()
        if client is not None:
            client.close()
    summary = summarize(rows)
    try:
        write_csv(rows, out, ROW_KEYS)
        write_csv(summary, summary_path(out), SUMMARY_KEYS)
    except OSError as exc:
        print(f"fusionnav batch: error: --out: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.summary:
        print(format_summary(summary))
    print(f"{len(rows)} runs -> {out} (summary: {summary_path(out)})", file=sys.stderr)
    return 0
