"""`fusionnav emulate SCENARIO.json [--pty [--link PATH] | --listen 127.0.0.1:PORT] ...`.

Bad input (a scenario that cannot be run, an argument out of range, a port in use, a --link
path in a missing folder or onto a folder) prints one line `fusionnav emulate: error: ...` on
stderr and exits 2; Ctrl-C or --duration ends the run cleanly with status 0.
"""

from __future__ import annotations

import argparse
import contextlib
import os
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
from nav.params import Range

MAX_DURATION_S = 1.0e7  # about 4 months of wall time; threading's wait takes no more than ~292 y


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # noqa: D401  (argparse would print usage and exit)
        raise _UsageError(message)


def _number(lo: float, hi: float, lo_open: bool = False, integer: bool = False):
    """An argparse type: a finite number (an integer if asked) in [lo, hi] ((lo, hi] if open)."""
    return Range(lo, hi, lo_open=lo_open, integer=integer).argparse_type()


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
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
    p.add_argument("--baud", type=_number(300, 4_000_000, integer=True), default=9600, help="line speed to imitate [bit/s]")
    p.add_argument("--speed", type=_number(0.0, 1000.0, lo_open=True), default=1.0,
                   help="robot seconds per wall second (faster than real time for tests)")
    p.add_argument("--drop", type=_number(0.0, 1.0), default=0.0, metavar="P", help="frame drop probability")
    p.add_argument("--flip", type=_number(0.0, 1.0), default=0.0, metavar="P",
                   help="per-byte probability of one flipped bit")
    p.add_argument("--delay-ms", type=_number(0.0, 9999.0), default=0.0, metavar="X",
                   help="extra latency per frame [ms]")
    p.add_argument("--disconnect-after", type=_number(0.0, MAX_DURATION_S, lo_open=True),
                   default=None, metavar="S",
                   help="unplug after S seconds of robot time")
    p.add_argument("--reconnect-after", type=_number(0.0, MAX_DURATION_S, lo_open=True),
                   default=None, metavar="S",
                   help="replug S seconds after an unplug")
    p.add_argument("--seed", type=_number(0, 2**63 - 1, integer=True), default=0, help="seed of sensors and faults")
    p.add_argument("--duration", type=_number(0.0, MAX_DURATION_S, lo_open=True), default=None, metavar="S",
                   help="stop after S wall seconds (default: until Ctrl-C)")
    return p


def parse_listen(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit():
        raise EmulatorError(f"listen: expected HOST:PORT, got {text!r}")
    return check_loopback(host), int(port)


def _check_link(path: str) -> None:
    """--link must name a new or symlink path in an existing folder (checked before opening)."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise EmulatorError(f"--link: folder {os.path.dirname(path) or '.'!r} does not exist")
    if os.path.isdir(path) and not os.path.islink(path):
        raise EmulatorError(f"--link: {path!r} is a folder; give the path of a new link")
    if os.path.lexists(path) and not os.path.islink(path):  # never replace a user's file
        raise EmulatorError(f"--link: {path!r} exists and is not a link; give a new path")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise EmulatorError(f"--link: folder {os.path.dirname(path) or '.'!r} is not writable")


def main(argv: list[str] | None = None) -> int:
    try:
        args = _parser().parse_args(argv)
        if args.link is not None and args.listen:
            raise EmulatorError("--link: only with --pty (a TCP port has no device path)")
        from sim.runnable import check_runnable
        from sim.scenario_file import load_scenario

        scenario = load_scenario(args.scenario)
        check_runnable(scenario, os.path.basename(args.scenario))
        if args.listen:
            host, port = parse_listen(args.listen)
            transport = TcpTransport(host, port)
        else:
            if args.link is not None:
                _check_link(args.link)
            transport = PtyTransport(args.link)
        faults = FaultConfig(drop_prob=args.drop, flip_prob=args.flip, delay_ms=args.delay_ms,
                             disconnect_after_s=args.disconnect_after,
                             reconnect_after_s=args.reconnect_after)
        emulator = RobotEmulator(scenario, transport, baudrate=args.baud, time_scale=args.speed,
                                 faults=faults, seed=args.seed)
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    except (_UsageError, ValueError, OSError) as exc:  # ScenarioError, EmulatorError: ValueError
        print(f"fusionnav emulate: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    try:
        address = emulator.start()
    except OSError as exc:  # the port is in use, the link cannot be made, no pty left
        with contextlib.suppress(OSError):
            transport.close()
        where = f"--listen {args.listen}" if args.listen else (
            f"--link {args.link}" if args.link else "--pty")
        print(f"fusionnav emulate: error: {where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    done = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: done.set())
    signal.signal(signal.SIGTERM, lambda *_: done.set())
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
