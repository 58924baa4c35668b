"""Polygon validity check (sim/polygon.py, a Shamos-Hoey sweep) against world size.

Run: .venv/bin/python -m benchmarks.bench_polygon [--quick]
Target (issue 11): a 10,000-vertex polygon is checked well under a second (the all-pairs check
it replaced took 118 s). The reference in the same run is that all-pairs check on 1,000
vertices (quadratic: 100x that for 10,000), so the ratio survives a loaded machine.
Shapes: a circle (few edges cross the sweep line at once) and a star whose 10,000 spikes all
cross it near the centre (the sweep's worst case: half the edges active at once).
"""

from __future__ import annotations

import math
import statistics
import sys
import time

from sim.polygon import polygon_is_simple, segments_touch

TARGET_S = 1.0


def circle(n: int) -> list[tuple[float, float]]:
    return [(math.cos(2 * math.pi * i / n), math.sin(2 * math.pi * i / n)) for i in range(n)]


def star(n: int) -> list[tuple[float, float]]:
    return [((1 + 9 * (i % 2)) * math.cos(2 * math.pi * i / n),
             (1 + 9 * (i % 2)) * math.sin(2 * math.pi * i / n)) for i in range(n)]


def all_pairs_is_simple(points: list[tuple[float, float]]) -> bool:
    """The check the sweep replaced: every pair of non-adjacent edges."""
    n = len(points)
    for i in range(n):
        a, b = points[i], points[(i + 1) % n]
        for j in range(i + 2, n):
            if (j + 1) % n == i:
                continue
            if segments_touch(a, b, points[j], points[(j + 1) % n]):
                return False
    return True


def median_s(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        assert fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    quick = "--quick" in (argv if argv is not None else sys.argv[1:])
    repeats = 3 if quick else 7
    reference = median_s(lambda: all_pairs_is_simple(circle(1000)), 1 if quick else 3)
    print(f"reference: all-pairs check, 1,000-vertex circle: {reference:.3f} s "
          f"(x100 for 10,000 vertices: ~{100 * reference:.0f} s)")
    worst = 0.0
    for name, shape in (("circle", circle), ("star", star)):
        for n in (1_000, 10_000):
            pts = shape(n)
            t = median_s(lambda pts=pts: polygon_is_simple(pts), repeats)
            worst = max(worst, t) if n == 10_000 else worst
            print(f"sweep, {n:>6,}-vertex {name:<6}: median {t:.3f} s "
                  f"({reference / t:.1f}x faster than all-pairs on 1,000)")
    ok = worst < TARGET_S
    print(f"target: 10,000 vertices < {TARGET_S:g} s: {'met' if ok else 'MISSED'} "
          f"(worst {worst:.3f} s; shared machine, medians of {repeats})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
