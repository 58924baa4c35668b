"""Median cost of Localizer.step (ekf) without and with a GPS fix.

Run: .venv/bin/python -m benchmarks.bench_localization
Target (DESIGN.md 6, share of Navigator.step's 0.1 ms): <= 25 us per step without a GPS fix.
"""

from __future__ import annotations

import math
import statistics
import time

from nav.localization import Localizer
from nav.params import LocalizationParams, RobotParams
from nav.types import Pose2D, SensorFrame

RECEIVERS = ((0.0, 0.0, 2.5), (6.0, 0.0, 2.4), (6.0, 5.0, 2.6), (0.0, 5.0, 2.5))
CLOCK_HZ = 1_000_000.0
TARGET_US = 25.0


def _frames(n: int, with_gps: bool) -> list[SensorFrame]:
    """A straight drive at 0.3 m/s, 10 Hz; GPS counts every frame when with_gps."""
    robot = RobotParams()
    frames = []
    for k in range(n):
        x, y = 1.0 + 0.03 * k / 10.0, 2.5
        ticks = round(0.03 * k / 10.0 / robot.metres_per_tick) % (1 << 16)
        counts = None
        if with_gps:
            counts = tuple(round(math.sqrt((x - rx) ** 2 + (y - ry) ** 2 + h * h) * CLOCK_HZ / 340.0)
                           for rx, ry, h in RECEIVERS)
        frames.append(SensorFrame(time_s=0.1 * k, ticks_left=ticks, ticks_right=ticks,
                                  sonar_range_m=(math.inf,) * 8, ir_range_m=(math.inf,) * 8,
                                  compass_heading_rad=0.0, gps_counts=counts))
    return frames


def median_step_us(with_gps: bool, n: int = 2000, repeats: int = 7) -> float:
    params = LocalizationParams(gps_receivers_m=RECEIVERS, gps_counter_clock_hz=CLOCK_HZ)
    frames = _frames(n, with_gps)
    medians = []
    for _ in range(repeats):
        loc = Localizer(params, RobotParams(), "ekf")
        loc.reset(Pose2D(1.0, 2.5, 0.0))
        step = loc.step
        samples = []
        for f in frames:
            t0 = time.perf_counter_ns()
            step(f)
            samples.append(time.perf_counter_ns() - t0)
        medians.append(statistics.median(samples) / 1000.0)
    return statistics.median(medians)


def main() -> None:
    without = median_step_us(False)
    with_fix = median_step_us(True)
    print(f"Localizer.step (ekf, compass, no GPS fix): median {without:.1f} us "
          f"(target <= {TARGET_US:.0f} us: {'ok' if without <= TARGET_US else 'MISSED'})")
    print(f"Localizer.step (ekf, compass, GPS fix 4 receivers): median {with_fix:.1f} us")


if __name__ == "__main__":
    main()
