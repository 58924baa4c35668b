"""Median cost of World.cast_rays (64 rays of 3 m from one point, as one control step casts)
against world size, plus the multi-origin (sonar-cone) path, the robot's body-fixed sensor fan
(`World.cast_fan`, what `SimRobot.sense` uses) and clearance.

Run: .venv/bin/python -m benchmarks.bench_world [--quick]
Target (DESIGN.md 6): 10,000 segments no more than 2x the cost of 100 (same obstacle density,
larger floor: what the bucket index is for), checked for the generic cast and for the sensor fan.
The same queries on the other static kinds behind the one index: the circle worlds of
bench_closed_loop (50, 200, 1,000 circles on 20 m x 20 m, 10,000 on 63 m x 63 m), the bundled
BARN raster map and the 100,000-obstacle floor, each also as a ratio to the 200-segment world
measured in the same run (the machine may be shared).
The cost per control step itself is bench_closed_loop's figure (the fan is what a step casts).
"""

from __future__ import annotations

import math
import statistics
import sys
import time

import numpy as np

from benchmarks.worlds import named_scenario
from nav.params import RobotParams
from sim.params import SimParams
from sim.sensors import RangeSensors
from sim.world import World

DENSITY_PER_M2 = 2.0  # short wall segments per square metre in every benchmark world
TARGET_RATIO = 2.0
OTHER_WORLDS = ("circles50", "circles200", "circles1000", "circles10000", "barn", "mixed100000")


def make_world(n_segments: int, rng: np.random.Generator) -> tuple[World, float]:
    """n random 0.1-0.5 m segments on a square floor sized for DENSITY_PER_M2."""
    side_m = math.sqrt(n_segments / DENSITY_PER_M2)
    p0 = rng.uniform(0.0, side_m, (n_segments, 2))
    ang = rng.uniform(0.0, 2.0 * math.pi, n_segments)
    length = rng.uniform(0.1, 0.5, n_segments)
    p1 = p0 + length[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
    return World(np.hstack([p0, p1]), np.zeros((0, 3)), [], (0.0, 0.0, side_m, side_m)), side_m


def median_us(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e6


def main(argv: list[str] | None = None) -> int:
    quick = "--quick" in (argv if argv is not None else sys.argv[1:])
    repeats = 300 if quick else 3000
    rng = np.random.default_rng(0)
    angles = np.linspace(-math.pi, math.pi, 64, endpoint=False)
    fan = RangeSensors(RobotParams(), SimParams(), rng)._fan  # 7-ray sonar cones + IR: 64 rays
    results, fan_results, clear_results = {}, {}, {}
    worlds = [(f"segments{n}", *make_world(n, rng)) for n in (100, 200, 1000, 10_000)]
    for name in OTHER_WORLDS:
        world = World.from_scenario(named_scenario(name))
        worlds.append((name, world, world.bounds_m[2] - world.bounds_m[0]))
    for name, world, _side in worlds:
        x0, y0, x1, y1 = world.bounds_m
        # query points in the middle 60 % of the floor, off the solids (a robot's places)
        points = rng.uniform((x0 + 0.2 * (x1 - x0), y0 + 0.2 * (y1 - y0)),
                             (x0 + 0.8 * (x1 - x0), y0 + 0.8 * (y1 - y0)), (64, 2))
        points = np.array([p for p in points if not world.inside_static(*p)][:16])
        it = iter(range(10**9))

        def shared(world=world, points=points, it=it):
            world.cast_rays(points[next(it) % 16], angles, 3.0)

        def spread(world=world, points=points, it=it):
            p = points[next(it) % 16]
            origins = p + 0.2 * np.column_stack([np.cos(angles), np.sin(angles)])
            world.cast_rays(origins, angles, 3.0)

        def sensor_fan(world=world, points=points, it=it):
            k = next(it)
            p = points[k % 16]
            world.cast_fan(fan, p[0], p[1], 0.1 * k, 3.0)

        def clear(world=world, points=points, it=it):
            world.clearance(points[next(it) % 16])

        results[name] = median_us(shared, repeats)
        fan_results[name] = median_us(sensor_fan, repeats // 3)
        clear_results[name] = median_us(clear, repeats)
        ref = "segments200"
        vs = (f" | {fan_results[name] / fan_results[ref]:.2f}x the 200-segment fan, "
              f"{clear_results[name] / clear_results[ref]:.2f}x its clearance"
              if ref in fan_results and not name.startswith("segments") else "")
        print(f"{name:>14} ({len(world.segments)} segments, {len(world.circles)} circles): "
              f"cast_rays 64 rays/one origin {results[name]:7.1f} us | "
              f"64 origins {median_us(spread, repeats // 3):7.1f} us | "
              f"sensor fan {fan_results[name]:7.1f} us | "
              f"clearance {clear_results[name]:6.1f} us{vs}")
    results[100], results[10_000] = results["segments100"], results["segments10000"]
    fan_results[100], fan_results[10_000] = (fan_results["segments100"],
                                             fan_results["segments10000"])
    ratio = results[10_000] / results[100]
    fan_ratio = fan_results[10_000] / fan_results[100]
    ok = ratio <= TARGET_RATIO and fan_ratio <= TARGET_RATIO
    print(f"10k / 100 segments cost ratio: cast_rays {ratio:.2f}, sensor fan {fan_ratio:.2f} "
          f"(target <= {TARGET_RATIO:.1f}) -> {'OK' if ok else 'MISSED'}")
    c_ratio = results["circles10000"] / results["circles50"]
    c_fan = fan_results["circles10000"] / fan_results["circles50"]
    print(f"10,000 / 50 circles cost ratio: cast_rays {c_ratio:.2f}, sensor fan {c_fan:.2f} "
          f"(20x the density, see benchmarks.worlds.circle_side_m)")
    d_ratio = results["circles10000"] / results["circles1000"]
    d_fan = fan_results["circles10000"] / fan_results["circles1000"]
    print(f"10,000 / 1,000 circles (same density, 10x the floor) cost ratio: cast_rays "
          f"{d_ratio:.2f}, sensor fan {d_fan:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
