"""Parallel efficiency of a batch on 2 worker processes vs serial (DESIGN.md target >= 85 %).

    .venv/bin/python -m benchmarks.bench_batch [--seeds 16] [--repeats 3] [--workers 2] [--quick]

efficiency = T_serial / (workers * T_parallel), medians over the repeats; T_parallel includes
starting the ProcessPoolExecutor, as `fusionnav batch` does. The same run also checks that the
parallel rows equal the serial ones.

The target figure is a representative batch: every scenario in resources/scenarios x `--seeds`
seeds with the paper's method and each scenario's own time limit (runs from ~18 s to 120 s of
simulated time, so the load is as uneven as in a real evaluation; 144 runs, about 4 s serial). The reference line is a tiny
batch (16 runs of cluttered_field cut at 20 s, well under a second serial): there the pool's
start-up and the last job's tail are most of the time, so it shows the fixed overhead, not the
scaling.
"""

from __future__ import annotations

import argparse
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from sim.batch import Job, expand_sources, make_jobs, run_batch

SCENARIOS = Path(__file__).resolve().parents[1] / "resources" / "scenarios"
SMALL_SCENARIO = SCENARIOS / "cluttered_field.json"
TARGET_EFFICIENCY = 0.85


def _timed_batches(jobs: list[Job], workers: int, repeats: int) -> tuple[float, float] | None:
    """(median serial s, median parallel s), or None when the parallel rows differ."""
    run_batch(jobs[:1])  # warm-up: numba kernels and the network load once, before any timing
    serial_s, parallel_s = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        serial = run_batch(jobs)
        serial_s.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        with ProcessPoolExecutor(max_workers=workers) as pool:
            parallel = run_batch(jobs, executor=pool)
        parallel_s.append(time.perf_counter() - t0)
        if parallel != serial:
            return None
    return statistics.median(serial_s), statistics.median(parallel_s)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=16, help="seeds per scenario (default 16)")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--quick", action="store_true", help="1 seed, one repeat, no reference")
    args = p.parse_args(argv)
    if args.quick:
        args.seeds, args.repeats = 1, 1

    tasks = expand_sources([str(SCENARIOS)])
    jobs = make_jobs(tasks, list(range(args.seeds)), ["paper"])
    timed = _timed_batches(jobs, args.workers, args.repeats)
    if timed is None:
        print("ERROR: parallel rows differ from serial rows")
        return 1
    ts, tp = timed
    efficiency = ts / (args.workers * tp)
    verdict = "ok" if efficiency >= TARGET_EFFICIENCY else "MISSED"
    print(f"batch of {len(jobs)} runs ({len(tasks)} scenarios x {args.seeds} seeds, paper, own "
          f"time limits): serial {ts:.2f} s, {args.workers} workers {tp:.2f} s "
          f"(medians of {args.repeats})")
    print(f"parallel efficiency: {100 * efficiency:.1f} % (target >= "
          f"{100 * TARGET_EFFICIENCY:.0f} %: {verdict})")
    if args.quick:
        return 0

    small_jobs = make_jobs(expand_sources([str(SMALL_SCENARIO)]), list(range(16)), ["paper"],
                           time_limit_s=20.0)
    small = _timed_batches(small_jobs, args.workers, args.repeats)
    if small is None:
        print("ERROR: parallel rows differ from serial rows (small batch)")
        return 1
    ss, sp = small
    print(f"reference, tiny batch of {len(small_jobs)} runs ({SMALL_SCENARIO.name}, 20 s each): "
          f"serial {ss:.2f} s, {args.workers} workers {sp:.2f} s, efficiency "
          f"{100 * ss / (args.workers * sp):.1f} % (pool start-up and tail dominate)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
