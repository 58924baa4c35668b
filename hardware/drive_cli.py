"""`fusionnav drive --port URL --goal X,Y [...]`: a robot session without Qt.

For a computer that rides on the robot: the same RobotSession the workbench uses (link,
navigator, HELLO adoption, safety STOPs, recording), progress lines on stdout, and an optional
read-only telemetry stream (`--telemetry 127.0.0.1:PORT`) a workbench can attach to.

Exit codes (also in `fusionnav drive --help`):
    0  arrived at the goal
    1  error while driving (a navigator that keeps failing, a recording that cannot be written)
    2  bad arguments or configuration
    3  time limit reached (robot time, from the first navigated frame)
    4  link lost (or no robot answered within --connect-timeout)
    130 interrupted (Ctrl-C / SIGTERM): STOP was sent
Every exit sends STOP (RobotSession.close) before it returns.
"""

from __future__ import annotations

import argparse
import math
import queue
import signal
import sys
import time
from pathlib import Path

EXIT_ARRIVED = 0
EXIT_ERROR = 1
EXIT_USAGE = 2
EXIT_TIME_LIMIT = 3
EXIT_LINK_LOST = 4
EXIT_INTERRUPTED = 130

PROGRESS_EVERY_S = 1.0  # robot time between progress lines
MAX_STEP_ERRORS = 10  # a navigator failing this often is a bug, not a transient


def _xy(text: str, what: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        x, y = (float(v) for v in parts)
    except ValueError:
        raise ValueError(f"{what}: expected X,Y in metres, got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"{what}: must be finite, got {text!r}")
    return x, y


def _pose(text: str):
    from nav.types import Pose2D

    parts = text.split(",")
    try:
        x, y, h = (float(v) for v in parts)
    except ValueError:
        raise ValueError(f"start: expected X,Y,HEADING_DEG, got {text!r}") from None
    if not all(math.isfinite(v) for v in (x, y, h)):
        raise ValueError(f"start: must be finite, got {text!r}")
    return Pose2D(x, y, math.radians(h))


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="fusionnav drive",
        description="Drive a robot to a goal over the wire protocol (docs/protocol.md), "
                    "without the desktop app.",
        epilog="exit codes: 0 arrived, 1 error, 2 bad arguments, 3 time limit, 4 link lost, "
               "130 interrupted (STOP is sent on every exit)",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--port", required=True, metavar="URL",
                   help="serial device or pyserial URL (/dev/ttyUSB0, socket://HOST:PORT)")
    p.add_argument("--goal", required=True, metavar="X,Y", help="goal in world metres")
    p.add_argument("--scenario", metavar="FILE",
                   help="scenario JSON with the robot, navigator parameters, start pose and "
                        "GPS receivers (default: the built-in defaults, start 0,0,0)")
    p.add_argument("--start", metavar="X,Y,HEADING_DEG",
                   help="start pose (default: the scenario's, or 0,0,0)")
    p.add_argument("--record", metavar="FILE", help="record the session (JSON lines)")
    p.add_argument("--time-limit", type=float, default=None, metavar="S",
                   help="give up after this much robot time [s] (default: the scenario's "
                        "time limit, none without a scenario)")
    p.add_argument("--baud", type=int, default=9600, help="line speed [bit/s] (default 9600)")
    p.add_argument("--method", default="paper", help="navigation method (default paper)")
    p.add_argument("--fusion", default="ekf", help="localisation fusion mode (default ekf)")
    p.add_argument("--telemetry", metavar="127.0.0.1:PORT",
                   help="serve a read-only telemetry stream here for `fusionnav` monitors")
    p.add_argument("--connect-timeout", type=float, default=10.0, metavar="S",
                   help="wall seconds to wait for the robot's first sensor frame (default 10)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        built = _build(args)
    except (ValueError, OSError) as exc:
        print(f"fusionnav drive: {exc}", file=sys.stderr)
        return EXIT_USAGE
    return _drive(args, *built)


def _build(args):
    from hardware.link import SerialLink
    from hardware.recording import SessionRecorder
    from hardware.session import RobotSession
    from hardware.telemetry import TelemetryServer, parse_address
    from nav.navigator import Navigator
    from nav.params import NavParams
    from nav.types import Pose2D

    goal = _xy(args.goal, "goal")
    if args.time_limit is not None and not (math.isfinite(args.time_limit)
                                            and args.time_limit > 0):
        raise ValueError(f"time-limit: must be a number of seconds > 0, got {args.time_limit}")
    if not (math.isfinite(args.connect_timeout) and args.connect_timeout > 0):
        raise ValueError(f"connect-timeout: must be > 0, got {args.connect_timeout}")
    time_limit = args.time_limit
    start = Pose2D(0.0, 0.0, 0.0)
    params = NavParams()
    if args.scenario:
        from sim.scenario_file import load_scenario

        scenario = load_scenario(args.scenario)
        params = scenario.nav_params()
        start = scenario.start
        if time_limit is None:
            time_limit = scenario.time_limit_s
    if args.start:
        start = _pose(args.start)
    events: queue.Queue = queue.Queue()

    def make_navigator(nav_params):
        return Navigator(nav_params, method=args.method, fusion=args.fusion)

    navigator = make_navigator(params.validate())
    _warm_up(navigator, start, goal)
    telemetry = None
    if args.telemetry:
        host, port = parse_address(args.telemetry, loopback_only=True)
        telemetry = TelemetryServer(host, port, goal_xy=goal, method=args.method,
                                    fusion=args.fusion)
    recorder = None
    if args.record:
        path = Path(args.record)
        if not path.parent.is_dir():
            raise ValueError(f"record: folder {path.parent} does not exist")
        recorder = SessionRecorder(path, params, args.method, args.fusion,
                                   network=getattr(navigator, "network", None))
    link = SerialLink(args.port, args.baud)

    def on_step(record):
        if telemetry is not None:
            telemetry.publish_step(record)
        events.put(("step", record))

    def on_state(state, reason):
        if telemetry is not None:
            telemetry.publish_state(state, reason)
        events.put(("state", (state, reason)))

    session = RobotSession(link, navigator, goal, start_pose=start, on_step=on_step,
                           on_state=on_state, recorder=recorder,
                           on_hello=lambda hello: events.put(("hello", hello)),
                           navigator_factory=make_navigator)
    return session, telemetry, events, goal, time_limit


def _warm_up(navigator, start, goal) -> None:
    """Step a copy once: the first step loads the navigator's kernels (a second or two), which
    must not happen while the robot waits for its first command."""
    import copy

    from nav.types import SensorFrame

    twin = copy.deepcopy(navigator)
    twin.reset(start, goal)
    twin.step(SensorFrame(time_s=0.0, ticks_left=0, ticks_right=0,
                          sonar_range_m=(math.inf,) * 8, ir_range_m=(math.inf,) * 8))


def _drive(args, session, telemetry, events, goal, time_limit) -> int:
    def say(text: str) -> None:
        if not args.quiet:
            print(text, flush=True)

    interrupted = []

    def on_signal(signum, _frame):
        interrupted.append(signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, on_signal)
    say(f"driving to ({goal[0]:g}, {goal[1]:g}) over {args.port} at {args.baud} baud"
        + (f"; telemetry on {telemetry.address}" if telemetry is not None else ""))
    code, why = EXIT_ERROR, "stopped"
    first_time_s = None
    next_progress_s = 0.0
    connected = False
    connect_deadline = time.monotonic() + args.connect_timeout
    try:
        session.start()
        while True:
            try:
                kind, payload = events.get(timeout=0.2)
            except queue.Empty:
                if not connected and time.monotonic() > connect_deadline:
                    code, why = EXIT_LINK_LOST, (f"no sensor frame from the robot within "
                                                 f"{args.connect_timeout:g} s")
                    break
                continue
            if kind == "hello":
                note = session.robot_geometry_note
                say(f"robot: protocol v{payload.protocol_version}"
                    + (f" ({note})" if note else ""))
            elif kind == "state":
                state, reason = payload
                if state == "connected":
                    connected = True
                if state == "lost":
                    code, why = EXIT_LINK_LOST, f"link lost: {reason}"
                    break
            elif kind == "step":
                record = payload
                if first_time_s is None:
                    first_time_s = record.time_s
                elapsed_s = record.time_s - first_time_s
                if record.done:
                    code, why = EXIT_ARRIVED, f"arrived after {elapsed_s:.1f} s"
                    break
                if time_limit is not None and elapsed_s >= time_limit:
                    code, why = EXIT_TIME_LIMIT, f"time limit {time_limit:g} s reached"
                    break
                if session.stats().step_errors >= MAX_STEP_ERRORS:
                    code, why = EXIT_ERROR, "the navigator keeps failing (see the log)"
                    break
                if elapsed_s >= next_progress_s:
                    next_progress_s = elapsed_s + PROGRESS_EVERY_S
                    say(_progress(record, goal, elapsed_s, session))
    except KeyboardInterrupt:
        code, why = EXIT_INTERRUPTED, "interrupted"
    finally:
        session.close()  # sends STOP (and a zero command) before the port closes
        if telemetry is not None:
            telemetry.close()
        signal.signal(signal.SIGTERM, previous)
    stats = session.stats()
    link = session.link.stats()
    print(f"{why}; STOP sent. frames {stats.frames_received}, commands {stats.commands_sent}, "
          f"CRC errors {link.crc_errors}, sequence gaps {link.sequence_gaps}, "
          f"reconnects {link.reconnects}", flush=True)
    return code


def _progress(record, goal, elapsed_s: float, session) -> str:
    pose = record.telemetry.pose if record.telemetry is not None else None
    link = session.link.stats()
    stats = session.stats()
    where = "pose ?"
    if pose is not None:
        dist = math.hypot(goal[0] - pose.x_m, goal[1] - pose.y_m)
        where = (f"pose ({pose.x_m:.2f}, {pose.y_m:.2f}, {math.degrees(pose.heading_rad):.0f} deg)"
                 f" to goal {dist:.2f} m")
    latency = "-" if stats.latency_median_ms is None else f"{stats.latency_median_ms:.1f} ms"
    return (f"t {elapsed_s:6.1f} s  {where}  frames {link.frames}  crc {link.crc_errors}  "
            f"gaps {link.sequence_gaps}  latency {latency}")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
