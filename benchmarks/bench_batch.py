"""Parallel efficiency of a batch on 2 worker processes vs serial (DESIGN.md target >= 85 %).

    .venv/bin/python -m benchmarks.bench_batch [--jobs 16] [--time-limit 60] [--repeats 3]

efficiency = T_serial / (workers * T_parallel), medians over the repeats; T_parallel includes
starting the ProcessPoolExecutor, as `fusionnav batch` does. The same run also checks that the
parallel rows equal the serial ones.
"""

from __future__ import annotations

import argparse
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from sim.batch import expand_sources, make_jobs, run_batch

SCENARIO = Path(__file__).resolve().parents[1] / "resources" / "scenarios" / "cluttered_field.json"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--jobs", type=int, default=16)
    p.add_argument("--time-limit", type=float, default=60.0)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--scenario", default=str(SCENARIO))
    p.add_argument("--quick", action="store_true", help="4 jobs x 20 s, one repeat")
    args = p.parse_args(argv)
    if args.quick:
        args.jobs, args.time_limit, args.repeats = 4, 20.0, 1
    jobs = make_jobs(expand_sources([args.scenario]), list(range(args.jobs)), ["paper"],
                     time_limit_s=args.time_limit)
    serial_s, parallel_s = [], []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        serial = run_batch(jobs)
        serial_s.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            parallel = run_batch(jobs, executor=pool)
        parallel_s.append(time.perf_counter() - t0)
        if parallel != serial:
            print("ERROR: parallel rows differ from serial rows")
            return 1
    ts, tp = statistics.median(serial_s), statistics.median(parallel_s)
    print(f"batch of {len(jobs)} runs ({Path(args.scenario).name}, {args.time_limit:g} s each): "
          f"serial {ts:.2f} s, {args.workers} workers {tp:.2f} s (medians of {args.repeats})")
    print(f"parallel efficiency: {100 * ts / (args.workers * tp):.1f} % (target >= 85 %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
