"""A simulated robot that speaks the wire protocol, on a pseudo-terminal or a loopback TCP port.

The emulator runs the firmware's loop around a `sim.robot.SimRobot`:

    every control period (1 / scenario.sim.control_rate_hz of robot time):
        advance the physics one period with the current wheel command;
        watchdog: no valid MOTION_COMMAND / HEARTBEAT for `watchdog_s` -> stop the motors, STATUS;
        sense, encode, send a SENSOR_FRAME (through the fault injector and the line pacer);
    between periods: decode what the PC sent and act on it at once.

The line pacer delivers bytes no faster than baudrate / 10 bytes per wall second (8N1), like a
real line. `time_scale` > 1 runs the robot clock faster than the wall clock (for tests); the
line speed stays in wall time. All randomness (sensors and faults) comes from one seed.

`lockstep=True` (for tests on a loaded machine): after each SENSOR_FRAME the robot clock waits
for the PC's answer (MOTION_COMMAND, HEARTBEAT or STOP), up to `lockstep_timeout_s` of wall
time; a PC that stops answering is waited for once, then the robot runs on its clock again (so
the watchdog still trips). A run then depends on what the PC sends, not on how fast it is.

Outgoing frames go through one outbox and one pump (`_service_until`), which numbers each frame
as it goes on the line: frames always leave in sequence order, and a flood of PC messages only
queues replies (STATUS at most once), it never nests sends.
"""

from __future__ import annotations

import contextlib
import copy
import errno
import ipaddress
import os
import select
import socket
import threading
import time
import tty
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from hardware.protocol import (
    GPS_MAX_COUNT,
    GPS_MAX_RECEIVERS,
    SENSOR_FRAME_WIRE_BYTES,
    STATUS_MOTORS_STOPPED,
    STATUS_WATCHDOG_TRIPPED,
    Decoder,
    Encoder,
    Heartbeat,
    Message,
    MotionCommandMessage,
    SensorFrameMessage,
    Status,
    Stop,
    hello_from_robot_params,
    message_to_motion_command,
    paper_suite_problem,
    sensor_frame_to_message,
)
from nav.types import MotionCommand

WATCHDOG_S = 0.5  # the protocol's robot-side watchdog (docs/protocol.md)
LOCKSTEP_TIMEOUT_S = 0.5  # lockstep: longest wait [wall s] for an answer (below the PC's 1-s loss timer)
STATUS_INTERVAL_S = 1.0  # STATUS at least this often (robot time)
BATTERY_MV = 12000  # the emulated battery never runs low


class EmulatorError(ValueError):
    """Bad emulator configuration (non-loopback address, bad rate, unsupported robot...)."""


@dataclass(frozen=True)
class FaultConfig:
    """Fault injection on the robot -> PC stream.

    drop_prob: probability that a whole outgoing frame is not sent.
    flip_prob: per outgoing byte, probability that one random bit of it is flipped.
    delay_ms: extra latency before every outgoing frame [ms, wall clock].
    disconnect_after_s: unplug the transport after this much robot time (None: never).
    reconnect_after_s: replug this much robot time after such an unplug (None: stay unplugged).
    """

    drop_prob: float = 0.0
    flip_prob: float = 0.0
    delay_ms: float = 0.0
    disconnect_after_s: float | None = None
    reconnect_after_s: float | None = None

    def validate(self) -> FaultConfig:
        for name in ("drop_prob", "flip_prob"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not 0.0 <= value <= 1.0:
                raise EmulatorError(f"{name}: must be a probability in 0..1, got {value!r}")
        if not isinstance(self.delay_ms, (int, float)) or not 0.0 <= self.delay_ms < 10_000:
            raise EmulatorError(f"delay_ms: must be in 0..10000, got {self.delay_ms!r}")
        for name in ("disconnect_after_s", "reconnect_after_s"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, (int, float)) or not value > 0):
                raise EmulatorError(f"{name}: must be a number > 0 or None, got {value!r}")
        return self


# ---------------------------------------------------------------------------------------------
# Transports


class PtyTransport:
    """A pseudo-terminal; the PC opens the slave side (or `link_path`, a symlink to it).

    With `link_path` the device keeps one name across unplug/replug (the symlink is removed on
    unplug and points at the new slave after replug), as socat's `link=` option does.
    """

    def __init__(self, link_path: str | os.PathLike | None = None) -> None:
        self.link_path = None if link_path is None else os.fspath(link_path)
        self._master: int | None = None
        self._slave: int | None = None
        self.slave_name: str | None = None

    @property
    def connected(self) -> bool:
        return self._master is not None

    def open(self) -> str:
        master, slave = os.openpty()
        tty.setraw(slave)  # no echo, no line discipline until the PC's pyserial configures it
        os.set_blocking(master, False)
        self._master, self._slave = master, slave
        self.slave_name = os.ttyname(slave)
        if self.link_path is not None:
            tmp = f"{self.link_path}.tmp{os.getpid()}"
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
            os.symlink(self.slave_name, tmp)
            os.replace(tmp, self.link_path)
        return self.address

    @property
    def address(self) -> str:
        return self.link_path if self.link_path is not None else (self.slave_name or "")

    def read_fds(self) -> list[int]:
        return [] if self._master is None else [self._master]

    def on_readable(self, fd: int) -> bytes:
        try:
            return os.read(fd, 4096)
        except BlockingIOError:
            return b""
        except OSError as exc:
            if exc.errno == errno.EIO:  # no process has the slave open right now
                return b""
            raise

    def write(self, data: bytes) -> bool:
        if self._master is None:
            return False
        try:
            return os.write(self._master, data) == len(data)
        except (BlockingIOError, OSError):
            return False  # nobody reads the slave and its buffer is full: bytes fall on the floor

    def disconnect(self) -> None:
        """Unplug: close both ends (the PC's reads fail with EIO) and remove the symlink."""
        if self.link_path is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.link_path)
        for fd in (self._master, self._slave):
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self._master = self._slave = None

    def close(self) -> None:
        self.disconnect()


def check_loopback(host: str) -> str:
    """The host if it is a loopback IP literal; EmulatorError otherwise (never listen wider)."""
    try:
        address = ipaddress.ip_address(host)
    except ValueError:
        raise EmulatorError(f"listen: {host!r} is not an IP address; use 127.0.0.1") from None
    if not address.is_loopback or address.version != 4:
        raise EmulatorError(f"listen: {host} is not a loopback address; only 127.0.0.1 is allowed")
    return host


class TcpTransport:
    """A loopback TCP server for one PC client at a time (the PC uses socket://HOST:PORT)."""

    def __init__(self, host: str = "127.0.0.1", port: int = 0) -> None:
        self.host = check_loopback(host)
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise EmulatorError(f"listen: port must be in 0..65535, got {port!r}")
        self.port = port
        self._server: socket.socket | None = None
        self._client: socket.socket | None = None
        self.new_connection = False  # set on accept; the emulator then says HELLO

    @property
    def connected(self) -> bool:
        return self._server is not None

    @property
    def address(self) -> str:
        return f"socket://{self.host}:{self.port}"

    def open(self) -> str:
        server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        server.bind((self.host, self.port))
        server.listen(1)
        server.setblocking(False)
        self.port = server.getsockname()[1]  # port 0 = let the OS choose; keep it for replug
        self._server = server
        return self.address

    def read_fds(self) -> list[int]:
        fds = []
        if self._server is not None:
            fds.append(self._server.fileno())
        if self._client is not None:
            fds.append(self._client.fileno())
        return fds

    def on_readable(self, fd: int) -> bytes:
        if self._server is not None and fd == self._server.fileno():
            try:
                client, _ = self._server.accept()
            except BlockingIOError:
                return b""
            if self._client is not None:
                self._client.close()  # a new PC connection replaces the old one
            client.setblocking(False)
            client.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self._client = client
            self.new_connection = True
            return b""
        if self._client is None:
            return b""
        try:
            data = self._client.recv(4096)
        except BlockingIOError:
            return b""
        except OSError:
            data = b""
        if not data:  # the PC hung up
            self._client.close()
            self._client = None
        return data

    def write(self, data: bytes) -> bool:
        if self._client is None:
            return False
        try:
            self._client.sendall(data)
            return True
        except OSError:
            self._client.close()
            self._client = None
            return False

    def disconnect(self) -> None:
        """Unplug: drop the client and stop listening until open() is called again."""
        for sock in (self._client, self._server):
            if sock is not None:
                with contextlib.suppress(OSError):
                    sock.close()
        self._client = self._server = None

    def close(self) -> None:
        self.disconnect()


# ---------------------------------------------------------------------------------------------
# The emulated robot


@dataclass
class EmulatorStats:
    cycles: int = 0
    frames_sent: int = 0
    frames_dropped: int = 0  # by fault injection
    bytes_flipped: int = 0
    bytes_sent: int = 0
    commands_received: int = 0
    heartbeats_received: int = 0
    stops_received: int = 0
    watchdog_trips: int = 0
    frames_skipped: int = 0  # sensor frames replaced by a newer one while the line was busy
    disconnects: int = 0
    reconnects: int = 0


class RobotEmulator:
    """A SimRobot behind the wire protocol.

    scenario: a `sim.scenario.Scenario` (robot geometry, sensors, control rate, start pose).
    transport: PtyTransport or TcpTransport.
    baudrate: line speed the pacer imitates (bytes per second = baudrate / 10).
    time_scale: robot seconds per wall second (1 = real time).
    world: optional prebuilt world (default `sim.world.World.from_scenario(scenario)`).
    """

    def __init__(self, scenario, transport: PtyTransport | TcpTransport, *,
                 baudrate: int = 9600, time_scale: float = 1.0,
                 faults: FaultConfig | None = None, seed: int = 0,
                 watchdog_s: float = WATCHDOG_S, world=None, lockstep: bool = False,
                 lockstep_timeout_s: float = LOCKSTEP_TIMEOUT_S) -> None:
        from sim.robot import SimRobot
        from sim.sensors import SensorRngs

        if isinstance(baudrate, bool) or not isinstance(baudrate, int) or baudrate < 300:
            raise EmulatorError(f"baud: must be an integer >= 300, got {baudrate!r}")
        if not isinstance(time_scale, (int, float)) or not 0 < time_scale <= 1000:
            raise EmulatorError(f"time_scale: must be in (0, 1000], got {time_scale!r}")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise EmulatorError(f"seed: must be an integer >= 0, got {seed!r}")
        if not isinstance(lockstep_timeout_s, (int, float)) or not lockstep_timeout_s > 0:
            raise EmulatorError(f"lockstep_timeout_s: must be > 0, got {lockstep_timeout_s!r}")
        self.faults = (faults or FaultConfig()).validate()
        nav_params = scenario.nav_params()
        self.robot_params = nav_params.robot
        self.gps_counter_clock_hz = nav_params.localization.gps_counter_clock_hz
        if len(scenario.gps_receivers) > GPS_MAX_RECEIVERS:
            raise EmulatorError(f"gps_receivers: the protocol carries at most "
                                f"{GPS_MAX_RECEIVERS}, the scenario has {len(scenario.gps_receivers)}")
        if self.robot_params.encoder_counter_bits > 16:
            raise EmulatorError("nav.robot.encoder_counter_bits: the wire carries 16-bit counters")
        problem = paper_suite_problem(self.robot_params)
        if problem:
            raise EmulatorError(problem)
        if world is None:
            from sim.world import World

            world = World.from_scenario(scenario)
        robot_seq, fault_seq = np.random.SeedSequence(seed).spawn(2)
        self.robot = SimRobot(scenario, world, SensorRngs.from_seed_sequence(robot_seq),
                              robot=nav_params.robot, sim=scenario.sim,
                              localization=nav_params.localization)
        self._fault_rng = np.random.default_rng(fault_seq)
        self.transport = transport
        self.baudrate = baudrate
        self.time_scale = float(time_scale)
        self.watchdog_s = float(watchdog_s)
        self.lockstep = bool(lockstep)
        self.lockstep_timeout_s = float(lockstep_timeout_s)
        self.dt_s = scenario.sim.control_dt_s
        self.stats = EmulatorStats()
        self.decoder = Decoder()
        self._encoder = Encoder()
        self.time_s = 0.0  # robot clock
        # The watchdog is armed by the PC's first MOTION_COMMAND / HEARTBEAT: before that the
        # motors have never run, so there is nothing to trip (STATUS bit 0 stays 0).
        self.watchdog_armed = False
        self.watchdog_tripped = False
        self._hello_due = True  # HELLO again in reply to the PC's first message (see _handle)
        self.motors_stopped = False  # by a STOP message or a MOTION_COMMAND's stop flag
        self.last_command: MotionCommand = MotionCommand.halt()
        self._last_feed_s = 0.0
        self._line_free_at = 0.0  # wall time (perf_counter) when the line is idle again
        self._unplugged_at_s: float | None = None
        self._fault_disconnect_done = False
        self._next_status_s = 0.0
        # Outgoing frames wait here in order; only the pump (_service_until) numbers and writes
        # them, so a frame is numbered when it goes on the line and frames leave in sequence
        # order. HELLO and STATUS are queued at most once each (their content is read when they
        # leave); a SENSOR_FRAME still waiting when the next one is sensed is replaced by it.
        self._outbox: deque[_Faulted | str] = deque()
        self._in_flight: tuple[bytes, float] | None = None  # (frame, wall time it is delivered)
        self._answered = False  # the PC answered the last SENSOR_FRAME (lockstep)
        self._pc_answers = False  # lockstep waits only while the PC keeps answering
        self._stop = threading.Event()
        self._cond = threading.Condition()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()  # guards transport swaps (unplug/replug from tests)
        self.on_cycle: Callable[[RobotEmulator], None] | None = None
        self.address = ""

    # ---------------------------------------------------------------- control

    def start(self) -> str:
        """Open the transport, start the robot thread; returns the address for the PC."""
        # Sense once before power-up: the first call loads the sensor kernels (about a second),
        # which a real robot's first cycle never takes; the PC would count it as link loss.
        # A copy senses, so the robot's own random streams stay as the seed made them.
        copy.deepcopy(self.robot).sense(self.time_s)
        self.address = self.transport.open()
        self._thread = threading.Thread(target=self._run, name="RobotEmulator", daemon=True)
        self._thread.start()
        return self.address

    def stop(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout_s)
        with self._lock:
            self.transport.close()

    def unplug(self) -> None:
        with self._lock:
            self.transport.disconnect()
            self.stats.disconnects += 1
            self._unplugged_at_s = self.time_s
            self._outbox.clear()  # bytes of an unplugged line fall on the floor
            self._in_flight = None

    def replug(self) -> str:
        with self._lock:
            self.address = self.transport.open()
            self.stats.reconnects += 1
            self._unplugged_at_s = None
            self.decoder.reset()
        self._queue(_HELLO)
        return self.address

    def wait_for(self, predicate: Callable[[RobotEmulator], bool], timeout_s: float) -> bool:
        """Block until predicate(self) holds (checked after every control cycle) or timeout.

        timeout_s is a wall-clock guard against a hang; tests put robot time in the predicate
        (e.g. `lambda e: done(e) or e.time_s > limit`) so the outcome never depends on speed.
        """
        with self._cond:
            return self._cond.wait_for(lambda: predicate(self), timeout_s)

    def __enter__(self) -> RobotEmulator:
        if self._thread is None:
            self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # ---------------------------------------------------------------- the firmware loop

    def _hello(self):
        return hello_from_robot_params(self.robot_params, self.gps_counter_clock_hz)

    def _run(self) -> None:
        self._queue(_HELLO)
        wall_next = time.perf_counter()
        first = True
        while not self._stop.is_set():
            if not first:
                self.robot.advance(self.dt_s)
                self.time_s += self.dt_s
            first = False
            self._check_faults()
            self._check_watchdog()
            if self.transport.connected:
                frame = _wire_gps(self.robot.sense(self.time_s))
                # Lockstep waits only for a frame that leaves intact: a PC cannot answer a frame
                # the fault injector dropped or corrupted.
                self._answered = not self._queue(sensor_frame_to_message(frame))
            if self.time_s >= self._next_status_s:
                self._queue(_STATUS)
            self.stats.cycles += 1
            with self._cond:
                self._cond.notify_all()
            callback = self.on_cycle
            if callback is not None:
                callback(self)
            period_s = self.dt_s / self.time_scale
            # A robot that fell more than a cycle behind (a loaded host) does not race to catch
            # up: its clock runs slower for a moment, as a real robot's line would not burst.
            wall_next = max(wall_next + period_s, time.perf_counter() - period_s)
            self._service_until(wall_next)
            if self.lockstep and self._pc_answers and not self._answered:
                # Robot time waits for the PC's answer, so a slow (loaded) PC never looks late
                # to the watchdog; a PC that stops answering is waited for once, then not.
                limit = time.perf_counter() + self.lockstep_timeout_s
                self._service_until(limit, until_answered=True)
                if not self._answered:
                    self._pc_answers = False
                wall_next = max(wall_next, time.perf_counter())

    def _check_faults(self) -> None:
        f = self.faults
        if (f.disconnect_after_s is not None and not self._fault_disconnect_done
                and self.time_s >= f.disconnect_after_s):
            self._fault_disconnect_done = True
            self.unplug()
        if (f.reconnect_after_s is not None and self._unplugged_at_s is not None
                and self.time_s - self._unplugged_at_s >= f.reconnect_after_s):
            self.replug()

    def _check_watchdog(self) -> None:
        if (self.watchdog_armed and not self.watchdog_tripped
                and self.time_s - self._last_feed_s > self.watchdog_s):
            self.watchdog_tripped = True
            self._hello_due = True  # a PC that comes (back) after a silence gets HELLO again
            self.stats.watchdog_trips += 1
            self.robot.apply(MotionCommand.halt())
            self._queue(_STATUS)

    def _feed_watchdog(self) -> None:
        self._last_feed_s = self.time_s
        self.watchdog_armed = True
        if self.watchdog_tripped:
            self.watchdog_tripped = False
            self._queue(_STATUS)

    def _status(self) -> Status:
        flags = ((STATUS_WATCHDOG_TRIPPED if self.watchdog_tripped else 0)
                 | (STATUS_MOTORS_STOPPED if self.motors_stopped else 0))
        self._next_status_s = self.time_s + STATUS_INTERVAL_S
        return Status(flags=flags, battery_mv=BATTERY_MV,
                      rx_crc_errors=self.decoder.stats.crc_errors % 0x10000)

    def _set_motors_stopped(self, stopped: bool) -> None:
        if stopped != self.motors_stopped:
            self.motors_stopped = stopped
            self._queue(_STATUS)  # STATUS on every change of a flag

    def _handle(self, message: Message) -> None:
        """Act on one PC message at once. Only queues replies: never writes, never recurses."""
        if isinstance(message, (MotionCommandMessage, Heartbeat, Stop)):
            self._answered = True
            self._pc_answers = True
        if self._hello_due and isinstance(message, (MotionCommandMessage, Heartbeat)):
            # The PC may have opened the port after the power-up HELLO (or flushed it): answer
            # its first message with HELLO, so it always learns the robot (docs/protocol.md).
            self._hello_due = False
            self._queue(_HELLO)
        if isinstance(message, MotionCommandMessage):
            self.stats.commands_received += 1
            command = message_to_motion_command(message, self.robot_params.wheelbase_m)
            self.last_command = command
            self._feed_watchdog()
            self._set_motors_stopped(command.stop)
            self.robot.apply(command)
        elif isinstance(message, Heartbeat):
            self.stats.heartbeats_received += 1
            self._feed_watchdog()
        elif isinstance(message, Stop):
            self.stats.stops_received += 1
            self.last_command = MotionCommand.halt()
            self.robot.apply(self.last_command)
            self._set_motors_stopped(True)

    def _queue(self, item: Message | str) -> bool:
        """Queue a frame: a SensorFrameMessage, or _HELLO / _STATUS (built when they leave).
        True when a SENSOR_FRAME goes out intact (neither dropped nor corrupted).

        Faults for a SENSOR_FRAME are drawn here, once per sensed frame in robot-time order,
        so a seed injects the same faults whatever the line's or the machine's speed.
        """
        if item in (_HELLO, _STATUS):
            if item not in self._outbox:
                self._outbox.append(item)
            return False
        self.stats.frames_sent += 1  # sensed and sent to the line, dropped by a fault or not
        rng, f = self._fault_rng, self.faults
        if f.drop_prob and rng.random() < f.drop_prob:
            self.stats.frames_dropped += 1
            return False
        flips: tuple[tuple[int, int], ...] = ()
        if f.flip_prob:
            hits = np.flatnonzero(rng.random(SENSOR_FRAME_WIRE_BYTES) < f.flip_prob)
            flips = tuple((int(i), int(rng.integers(8))) for i in hits)
            self.stats.bytes_flipped += len(flips)
        outgoing = _Faulted(item, flips)  # type: ignore[arg-type]
        for i, queued in enumerate(self._outbox):
            if isinstance(queued, _Faulted):
                self._outbox[i] = outgoing  # the line is behind: the newest reading wins
                self.stats.frames_skipped += 1
                return not flips
        self._outbox.append(outgoing)
        return not flips

    def _next_frame(self, now: float) -> None:
        """Take the outbox head onto the line: number it now, apply its faults, pace it."""
        if self._in_flight is not None or not self._outbox:
            return
        item = self._outbox.popleft()
        delay_s = 0.0
        if item == _HELLO:
            frame = bytearray(self._encoder.encode(self._hello()))
        elif item == _STATUS:
            frame = bytearray(self._encoder.encode(self._status()))
        else:
            frame = bytearray(self._encoder.encode(item.message))
            for index, bit in item.flips:
                frame[index] ^= 1 << bit
            delay_s = self.faults.delay_ms / 1000.0
        # The line carries baud/10 bytes per second: the last byte arrives this long after the
        # line became free; the frame is written then.
        begin = max(now + delay_s, self._line_free_at)
        self._line_free_at = begin + len(frame) * 10.0 / self.baudrate
        self._in_flight = (bytes(frame), self._line_free_at)

    def _service_until(self, wall_deadline: float, until_answered: bool = False) -> None:
        """Until the wall deadline: put queued frames on the line, read and handle PC bytes
        (select, never a busy loop). The one place that writes to the transport. The PC's
        bytes are read at least once per call, even when the robot runs late."""
        while not self._stop.is_set():
            now = time.perf_counter()
            self._next_frame(now)
            if self._in_flight is not None and now >= self._in_flight[1]:
                frame, self._in_flight = self._in_flight[0], None
                with self._lock:
                    if self.transport.write(frame):
                        self.stats.bytes_sent += len(frame)
                continue
            wake = wall_deadline if self._in_flight is None else min(wall_deadline,
                                                                       self._in_flight[1])
            self._read_input(max(wake - now, 0.0))
            if time.perf_counter() >= wall_deadline or (until_answered and self._answered):
                return

    def _read_input(self, timeout_s: float) -> None:
        """Wait up to timeout_s for the PC's bytes and act on every message they complete."""
        with self._lock:
            fds = self.transport.read_fds()
        if not fds:
            self._stop.wait(timeout_s)
            return
        try:
            readable, _, _ = select.select(fds, [], [], timeout_s)
        except (OSError, ValueError):  # an fd closed under us by unplug()
            return
        for fd in readable:
            with self._lock:
                try:
                    data = self.transport.on_readable(fd)
                except OSError:
                    data = b""
            for message in self.decoder.feed(data) if data else ():
                self._handle(message)
            if getattr(self.transport, "new_connection", False):
                # A PC just connected (TCP): introduce the robot, as on power-up.
                self.transport.new_connection = False
                self.decoder.reset()
                self._queue(_HELLO)


def _wire_gps(frame):
    """A receiver too far away for a 16-bit count (65534 ticks: 22 m at 1 MHz) heard nothing,
    as the protocol says; the firmware's timer overflows the same way."""
    counts = frame.gps_counts
    if counts is None or all(c is None or c <= GPS_MAX_COUNT for c in counts):
        return frame
    return replace(frame, gps_counts=tuple(None if c is None or c > GPS_MAX_COUNT else c
                                           for c in counts))


# Outbox tokens: HELLO and STATUS are built when they leave, so they report the state then.
_HELLO = "hello"
_STATUS = "status"


@dataclass(frozen=True)
class _Faulted:
    """A SENSOR_FRAME in the outbox with the bit flips drawn for it: (byte index, bit)."""

    message: SensorFrameMessage
    flips: tuple[tuple[int, int], ...]
