"""Link benchmark: sustained SENSOR_FRAMEs/s at 9600 baud vs the line's theoretical rate, and
the latency from a frame's bytes read to the navigator's command written.

    .venv/bin/python -m benchmarks.bench_link [--seconds 6] [--baud 9600]

The emulated robot (hardware/emulator.py) is asked for more frames than the line can carry
(control rate above baud / 10 / 46), so its line pacer saturates the line; the real SerialLink
reads them from a pseudo-terminal and a RobotSession with the real Navigator answers each one.
Targets (DESIGN.md section 6): >= 95 % of the theoretical frame rate; median latency <= 2 ms.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import threading
import time
from dataclasses import replace
from pathlib import Path

from hardware.emulator import PtyTransport, RobotEmulator
from hardware.link import SerialLink
from hardware.protocol import SENSOR_FRAME_WIRE_BYTES, SensorFrameMessage
from hardware.session import RobotSession
from nav.navigator import Navigator
from nav.types import Pose2D
from sim.scenario import CircleObstacle, Scenario


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=6.0)
    ap.add_argument("--quick", action="store_true", help="2 s on the line")
    ap.add_argument("--baud", type=int, default=9600)
    args = ap.parse_args(argv)
    if args.quick:
        args.seconds = 2.0
    line_fps = args.baud / 10.0 / SENSOR_FRAME_WIRE_BYTES
    # 1.5x the line's frame rate: the line, not the robot loop, is the bottleneck.
    scenario = Scenario(obstacles=[CircleObstacle(6.0, 5.0, 0.5)], start=Pose2D(1.0, 5.0, 0.0),
                        goal=(9.0, 5.0), time_limit_s=1e6)
    scenario.sim = replace(scenario.sim, control_rate_hz=1.5 * line_fps)
    arrivals: list[float] = []
    lock = threading.Lock()
    with tempfile.TemporaryDirectory() as tmp:
        emulator = RobotEmulator(scenario, PtyTransport(Path(tmp) / "robot"),
                                 baudrate=args.baud, time_scale=1.0, seed=0)
        address = emulator.start()
        navigator = Navigator(scenario.nav_params(), method="vfh", fusion="ekf")
        link = SerialLink(address, args.baud)
        session = RobotSession(link, navigator, scenario.goal, start_pose=scenario.start)
        inner = link.on_message

        def on_message(message) -> None:
            if isinstance(message, SensorFrameMessage):
                with lock:
                    arrivals.append(time.perf_counter())
            inner(message)

        link.on_message = on_message
        session.start()
        done = threading.Event()
        done.wait(args.seconds)  # the benchmark's run time: the link works on its own threads
        session.close()
        emulator.stop()
    with lock:
        times = arrivals[5:]  # skip the start-up transient (open, first frames)
    if len(times) < 10:
        print(f"too few frames received ({len(times)})")
        return 1
    measured_fps = (len(times) - 1) / (times[-1] - times[0])
    gaps_ms = [1000.0 * (b - a) for a, b in zip(times, times[1:], strict=False)]
    stats = session.stats()
    print(f"sensor frame on the wire: {SENSOR_FRAME_WIRE_BYTES} bytes")
    print(f"line theoretical rate at {args.baud} 8N1: {line_fps:.2f} frames/s")
    print(f"sustained through the link: {measured_fps:.2f} frames/s "
          f"({100.0 * measured_fps / line_fps:.1f} % of theoretical; target >= 95 %)")
    print(f"median inter-frame gap: {statistics.median(gaps_ms):.2f} ms")
    print(f"latency frame received -> command written: median {stats.latency_median_ms:.3f} ms, "
          f"max {stats.latency_max_ms:.3f} ms over {stats.frames_navigated} frames "
          f"(target median <= 2 ms)")
    print(f"link: crc errors {link.stats().crc_errors}, sequence gaps {link.stats().sequence_gaps}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
