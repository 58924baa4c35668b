"""Median cost of the VFH stage of one navigator step on a realistic sensor stream.

Run: .venv/bin/python -m benchmarks.bench_vfh [--quick]
Measures HistogramGrid.update (8 sonar + 8 IR) + window + pod + smooth + binary +
sector_occupancy, per step and per part, through the public (checked) entry points; then the
same stage as Navigator.step runs it: two kernel calls, HistogramGrid.update_window_density
(update + window + pod + smooth + binary) and PolarHistogram.wedge_inputs (wedges + free path
+ network inputs). Target (DESIGN.md 6, share of Navigator.step's 0.1 ms): <= 40 us median for
the whole VFH part.

The stream: the robot drives a gentle S along a 2 m wide corridor with round pillars, 10 Hz at
0.4 m/s, for far longer than the grid (so it scrolls); ranges are cast analytically against the
walls and pillars, with Gaussian noise and occasional sonar misses from a seeded generator.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

from nav.methods.base import free_path_half_width_m
from nav.params import NavParams, RobotParams, VfhParams
from nav.steering import NEAREST_OBSTACLE_DEPTH_M
from nav.types import Pose2D
from nav.vfh import HistogramGrid, PolarHistogram

TARGET_US = 40.0
PILLARS = tuple((2.0 + 1.7 * i, 0.45 * (-1) ** i, 0.2) for i in range(40))  # (x, y, radius) m


def _cast(origin_x: float, origin_y: float, angles: np.ndarray) -> np.ndarray:
    """(16,) distance [m] from one origin along each angle to the walls y = +/-1 or a pillar."""
    dx, dy = np.cos(angles), np.sin(angles)
    with np.errstate(divide="ignore"):
        t_wall = np.where(dy > 0, (1.0 - origin_y) / dy, np.where(dy < 0, (-1.0 - origin_y) / dy,
                                                                 np.inf))
    best = t_wall
    for px, py, r in PILLARS:
        if abs(px - origin_x) > 4.0:
            continue
        fx, fy = origin_x - px, origin_y - py
        b = fx * dx + fy * dy
        disc = b * b - (fx * fx + fy * fy - r * r)
        t = np.where(disc >= 0, -b - np.sqrt(np.maximum(disc, 0.0)), np.inf)
        best = np.minimum(best, np.where(t > 0, t, np.inf))
    return best


def make_stream(n: int, seed: int = 1) -> list[tuple[Pose2D, tuple, tuple]]:
    robot = RobotParams()
    rng = np.random.default_rng(seed)
    axes = np.array(robot.sonar_angles_rad)
    stream = []
    for k in range(n):
        x = 0.04 * k
        y = 0.3 * math.sin(0.15 * x)
        heading = math.atan2(0.3 * 0.15 * math.cos(0.15 * x), 1.0)
        angles = heading + axes
        sx = x + robot.sensor_offset_m * np.cos(angles)
        sy = y + robot.sensor_offset_m * np.sin(angles)
        true = np.array([_cast(sx[i], sy[i], angles[i:i + 1])[0] for i in range(8)])
        sonar = true + rng.normal(0.0, 0.02, 8)
        sonar[(sonar > robot.sonar_max_range_m) | (rng.random(8) < 0.05)] = math.inf
        ir = true + rng.normal(0.0, 0.01, 8)
        ir[ir > robot.ir_max_range_m] = math.inf
        stream.append((Pose2D(x, y, heading), tuple(sonar), tuple(ir)))
    return stream


def run(stream, repeats: int) -> dict[str, float]:
    vfh, robot = VfhParams(), RobotParams()
    valid = (True,) * 8
    parts = ("update", "window", "pod", "smooth", "binary", "sectors", "total")
    medians: dict[str, list[float]] = {p: [] for p in parts}
    for _ in range(repeats):
        grid, polar = HistogramGrid(vfh, robot), PolarHistogram(vfh)
        grid.reset((0.0, 0.0))
        samples: dict[str, list[int]] = {p: [] for p in parts}
        clock = time.perf_counter_ns
        for pose, sonar, ir in stream:
            t0 = clock()
            grid.update(pose, sonar, valid, ir, valid)
            t1 = clock()
            window, _ = grid.window(pose.x_m, pose.y_m)
            t2 = clock()
            pod = polar.pod(window)
            t3 = clock()
            spod = polar.smooth(pod)
            t4 = clock()
            polar.binary(spod)
            t5 = clock()
            polar.sector_occupancy(window, pose.heading_rad, 0.8)
            t6 = clock()
            for name, value in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4,
                                           t6 - t5, t6 - t0), strict=True):
                samples[name].append(value)
        for name in parts:
            medians[name].append(statistics.median(samples[name]) / 1000.0)
    return {name: statistics.median(values) for name, values in medians.items()}


def run_fast(stream, repeats: int) -> float:
    """Median us per step of the VFH stage through the navigator's fused entry points."""
    params = NavParams()
    vfh, robot, steering = params.vfh, params.robot, params.steering
    r0_m = robot.radius_m + steering.stop_margin_m
    half_width_m = free_path_half_width_m(params)
    medians = []
    for _ in range(repeats):
        grid, polar = HistogramGrid(vfh, robot), PolarHistogram(vfh)
        grid.reset((0.0, 0.0))
        samples = []
        clock = time.perf_counter_ns
        for pose, sonar, ir in stream:
            t0 = clock()
            window, _, _, _, _ = grid.update_window_density(
                pose.x_m, pose.y_m, pose.heading_rad, sonar + ir, polar, None)
            inputs, bits = np.empty(10), np.empty(8)
            polar.wedge_inputs(window.ravel(), pose.heading_rad, 0.8, half_width_m,
                               vfh.wedge_min_certainty, NEAREST_OBSTACLE_DEPTH_M, 0.0, 0.0,
                               r0_m, steering.ahead_speed_factor, steering.side_speed_factor,
                               inputs, bits)
            samples.append(clock() - t0)
        medians.append(statistics.median(samples) / 1000.0)
    return statistics.median(medians)


def main(argv: list[str] | None = None) -> int:
    quick = bool(argv) and "--quick" in argv
    stream = make_stream(400 if quick else 3000)
    result = run(stream, 3 if quick else 7)
    print("VFH stage per step, median us: " + ", ".join(
        f"{name} {value:.1f}" for name, value in result.items() if name != "total"))
    total = result["total"]
    print(f"VFH stage total (update 16 sensors + window + pod + smooth + binary + sectors): "
          f"median {total:.1f} us (target <= {TARGET_US:.0f} us: "
          f"{'ok' if total <= TARGET_US else 'MISSED'})")
    fast = run_fast(stream, 3 if quick else 7)
    print(f"VFH stage total as Navigator.step runs it (two fused kernel calls): median "
          f"{fast:.1f} us (target <= {TARGET_US:.0f} us: {'ok' if fast <= TARGET_US else 'MISSED'})")
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main(sys.argv[1:]))
