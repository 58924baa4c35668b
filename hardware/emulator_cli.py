"""`fusionnav emulate SCENARIO.json [--pty [--link PATH] | --listen 127.0.0.1:PORT] ...`."""

from __future__ import annotations

import argparse
import signal
import sys
import threading

from hardware.emulator import (
    EmulatorError,
    FaultConfig,
    PtyTransport,
    RobotEmulator,
    TcpTransport,
    check_loopback,
)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="fusionnav emulate",
        description="Run a simulated robot that speaks the FusionNav wire protocol "
                    "(docs/protocol.md) on a pseudo-terminal or a loopback TCP port.")
    p.add_argument("scenario", help="scenario JSON file (robot, world, start pose)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--pty", action="store_true", help="serve on a pseudo-terminal (default)")
    where.add_argument("--listen", metavar="HOST:PORT",
                       help="serve on a loopback TCP port; connect with socket://HOST:PORT")
    p.add_argument("--link", metavar="PATH",
                   help="with --pty: a stable symlink to the slave device (survives replug)")
    p.add_argument("--baud", type=int, default=9600, help="line speed to imitate [bit/s]")
    p.add_argument("--speed", type=float, default=1.0,
                   help="robot seconds per wall second (faster than real time for tests)")
    p.add_argument("--drop", type=float, default=0.0, metavar="P", help="frame drop probability")
    p.add_argument("--flip", type=float, default=0.0, metavar="P",
                   help="per-byte probability of one flipped bit")
    p.add_argument("--delay-ms", type=float, default=0.0, metavar="X",
                   help="extra latency per frame [ms]")
    p.add_argument("--disconnect-after", type=float, default=None, metavar="S",
                   help="unplug after S seconds of robot time")
    p.add_argument("--reconnect-after", type=float, default=None, metavar="S",
                   help="replug S seconds after an unplug")
    p.add_argument("--seed", type=int, default=0, help="seed of sensors and faults")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="stop after S wall seconds (default: until Ctrl-C)")
    return p


def parse_listen(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit():
        raise EmulatorError(f"listen: expected HOST:PORT, got {text!r}")
    return check_loopback(host), int(port)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        from sim.scenario import load_scenario

        scenario = load_scenario(args.scenario)
        if args.listen:
            host, port = parse_listen(args.listen)
            transport = TcpTransport(host, port)
        else:
            transport = PtyTransport(args.link)
        faults = FaultConfig(drop_prob=args.drop, flip_prob=args.flip, delay_ms=args.delay_ms,
                             disconnect_after_s=args.disconnect_after,
                             reconnect_after_s=args.reconnect_after)
        emulator = RobotEmulator(scenario, transport, baudrate=args.baud, time_scale=args.speed,
                                 faults=faults, seed=args.seed)
    except (ValueError, OSError) as exc:  # ScenarioError and EmulatorError are ValueErrors
        print(f"fusionnav emulate: {exc}", file=sys.stderr)
        return 2
    done = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: done.set())
    signal.signal(signal.SIGTERM, lambda *_: done.set())
    address = emulator.start()
    print(f"emulated robot on {address} at {args.baud} baud; Ctrl-C to stop", flush=True)
    try:
        done.wait(args.duration)
    finally:
        emulator.stop()
        s = emulator.stats
        print(f"sent {s.frames_sent} frames ({s.frames_dropped} dropped, {s.bytes_flipped} bytes "
              f"flipped), received {s.commands_received} commands, "
              f"{s.watchdog_trips} watchdog trips", flush=True)
    return 0
