"""Telemetry benchmark: a monitor attached to a robot session's stream, at the control rate.

    .venv/bin/python -m benchmarks.bench_telemetry [--seconds 6] [--quick]

The emulated robot runs in real time at its control rate (10 Hz) on a loopback TCP port; a
RobotSession with the real Navigator drives it and publishes every step to a TelemetryServer
(hardware/telemetry.py); a TelemetryClient attached to it decodes the steps, as the workbench's
monitor does. Measured per step: the added latency from the frame's bytes arriving at the PC to
the monitor holding the decoded StepRecord (one process, one perf_counter clock). Reference from
the same run: frame received -> command written. Target (issue 13): telemetry at the control
rate with <= 100 ms added latency.
"""

from __future__ import annotations

import argparse
import statistics
import threading
import time

from hardware.emulator import RobotEmulator, TcpTransport
from hardware.link import SerialLink
from hardware.session import RobotSession
from hardware.telemetry import TelemetryClient, TelemetryServer, encode_line, to_jsonable
from nav.navigator import Navigator
from nav.types import Pose2D
from sim.scenario import CircleObstacle, Scenario


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=6.0)
    ap.add_argument("--quick", action="store_true", help="3 s")
    ap.add_argument("--baud", type=int, default=115200)
    args = ap.parse_args(argv)
    if args.quick:
        args.seconds = 3.0
    scenario = Scenario(obstacles=[CircleObstacle(6.0, 5.0, 0.5)], start=Pose2D(1.0, 5.0, 0.0),
                        goal=(9.0, 5.0), time_limit_s=1e6)
    rx_s: dict[int, float] = {}
    decoded_s: dict[int, float] = {}
    line_bytes: list[int] = []
    encode_s: list[float] = []
    lock = threading.Lock()
    with RobotEmulator(scenario, TcpTransport(), baudrate=args.baud, time_scale=1.0,
                       seed=0) as emulator, TelemetryServer(goal_xy=scenario.goal) as server:
        link = SerialLink(emulator.address, args.baud)

        def on_step(record) -> None:
            with lock:
                rx_s[record.index] = link.last_rx_perf_s
            server.publish_step(record)

        def on_decoded(step) -> None:
            with lock:
                decoded_s[step.record.index] = time.perf_counter()
            if len(line_bytes) < 20:  # the size and cost of one step line, off the hot path
                t0 = time.perf_counter()
                line = encode_line({"kind": "step", "sent_unix_s": 0.0,
                                    "record": to_jsonable(step.record)})
                encode_s.append(time.perf_counter() - t0)
                line_bytes.append(len(line))

        client = TelemetryClient(server.address, on_step=on_decoded).start()
        session = RobotSession(link, Navigator(scenario.nav_params(), method="paper",
                                               fusion="ekf"),
                               scenario.goal, start_pose=scenario.start, on_step=on_step)
        session.start()
        threading.Event().wait(args.seconds)  # the run: everything works on its own threads
        session.close()
        client.close()
        stats = session.stats()
    with lock:
        common = sorted(set(rx_s) & set(decoded_s))[5:]  # skip the start-up transient
        added_ms = [1000.0 * (decoded_s[i] - rx_s[i]) for i in common]
        arrivals = [decoded_s[i] for i in common]
    if len(added_ms) < 10:
        print(f"too few steps reached the monitor ({len(added_ms)})")
        return 1
    rate_hz = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0])
    control_hz = scenario.sim.control_rate_hz
    p95 = statistics.quantiles(added_ms, n=20)[-1]
    print(f"steps at the monitor: {len(added_ms)} at {rate_hz:.2f} steps/s "
          f"(control rate {control_hz:g} Hz: {100.0 * rate_hz / control_hz:.1f} %)")
    print(f"added latency frame received -> monitor decoded: median "
          f"{statistics.median(added_ms):.2f} ms, p95 {p95:.2f} ms, max {max(added_ms):.2f} ms "
          f"(target median <= 100 ms)")
    print(f"reference, same run: frame received -> command written median "
          f"{stats.latency_median_ms:.3f} ms")
    print(f"one step line: {statistics.median(line_bytes):.0f} bytes, encoded in "
          f"{1e3 * statistics.median(encode_s):.2f} ms (median); "
          f"clients dropped {server.clients_dropped}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
