"""Regression tests for the defects an independent implementation found (issue 13, "Found" 1-4).

A raw PC (a TCP socket, bytes in and out) talks to the emulator, so the tests see exactly what
went over the wire. Every wait is bound by what the robot sent (its frames and its clock), with
a wall-clock timeout only against a hang.
"""

from __future__ import annotations

import queue
import socket
import time
import types

import pytest
import serial

from hardware import protocol as p
from hardware.emulator import RobotEmulator, TcpTransport
from hardware.link import SerialLink
from hardware.session import RobotSession
from nav.navigator import Navigator
from nav.params import RobotParams
from nav.types import Pose2D
from sim.scenario import Scenario

BAUD = 115200
HANG_S = 30.0  # wall-clock guard only; the assertions are about frames and robot time


def open_scene() -> Scenario:
    return Scenario(name="open floor", start=Pose2D(1.0, 1.0, 0.0), goal=(4.0, 1.0),
                    time_limit_s=60.0)


def split_frames(buf: bytearray) -> list[bytes]:
    """Whole CRC-valid frames cut from the front of buf (consumed), as on the wire."""
    frames = []
    while True:
        start = buf.find(p.SYNC)
        if start < 0 or len(buf) - start < p.HEADER_BYTES:
            return frames
        del buf[:start]
        total = p.OVERHEAD_BYTES + buf[2]
        if len(buf) < total:
            return frames
        frame = bytes(buf[:total])
        if p.crc16_ccitt_false(frame[2:-2]) != int.from_bytes(frame[-2:], "little"):
            del buf[:1]
            continue
        frames.append(frame)
        del buf[:total]


class RawPC:
    """A PC made of a socket: reads frames (with their sequence numbers) and writes bytes."""

    def __init__(self, address: str) -> None:
        host, port = address.removeprefix("socket://").split(":")
        self.sock = socket.create_connection((host, int(port)), timeout=HANG_S)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.buf = bytearray()
        self.frames: list[tuple[int, p.Message]] = []  # (sequence, message), in arrival order
        self._encoder = p.Encoder()

    def send(self, *messages: p.Message) -> None:
        self.sock.sendall(b"".join(self._encoder.encode(m) for m in messages))

    def read_until(self, predicate, timeout_s: float = HANG_S) -> list[tuple[int, p.Message]]:
        """Read frames until predicate(frames so far) holds; fail on the hang guard."""
        deadline = time.monotonic() + timeout_s
        while not predicate(self.frames):
            self.sock.settimeout(max(deadline - time.monotonic(), 0.001))
            try:
                data = self.sock.recv(65536)
            except TimeoutError:
                pytest.fail(f"hang guard: {len(self.frames)} frames, condition not met")
            assert data, "the emulator closed the connection"
            self.buf += data
            for frame in split_frames(self.buf):
                message = p.decode_payload(frame[3], frame[5:-2])
                self.frames.append((frame[4], message))
        return self.frames

    def sensor_times_ms(self) -> list[int]:
        return [m.time_ms for _, m in self.frames if isinstance(m, p.SensorFrameMessage)]

    def close(self) -> None:
        self.sock.close()


def robot_time_at_least(ms: int):
    return lambda frames: any(isinstance(m, p.SensorFrameMessage) and m.time_ms >= ms
                              for _, m in frames)


def assert_consecutive(frames: list[tuple[int, p.Message]]) -> None:
    seqs = [s for s, _ in frames]
    bad = [(a, b) for a, b in zip(seqs, seqs[1:], strict=False) if b != (a + 1) % 256]
    assert not bad, f"frames out of sequence order: {bad[:5]} in {seqs[:40]}"


@pytest.fixture
def emulator():
    emu = RobotEmulator(open_scene(), TcpTransport("127.0.0.1", 0), baudrate=BAUD,
                        time_scale=5.0, seed=2)
    emu.start()
    yield emu
    emu.stop()


def test_found_1_a_stop_flood_neither_starves_sensor_frames_nor_kills_the_robot(emulator):
    pc = RawPC(emulator.address)
    try:
        pc.read_until(robot_time_at_least(200))
        # 3000 STOPs at once: far more than the recursion limit, far more than the line's
        # capacity back. The old emulator answered each with a nested STATUS send.
        pc.send(*[p.Stop()] * 3000)
        t0 = pc.sensor_times_ms()[-1]
        pc.read_until(robot_time_at_least(t0 + 2000))  # two more robot seconds of frames
        assert emulator._thread.is_alive()
        assert emulator.stats.stops_received == 3000
        after = [m for _, m in pc.frames if isinstance(m, p.Status)]
        # STATUS on change (motors stopped) plus the 1-s reports: a handful, not thousands.
        assert 1 <= len(after) <= 6
        assert any(s.motors_stopped for s in after)
        times = [t for t in pc.sensor_times_ms() if t > t0]
        # Sensor frames kept coming through the flood: no gap of more than a few cycles (the
        # old emulator sent none for seconds, then none at all).
        assert len(times) >= 10
        assert max(b - a for a, b in zip([t0] + times, times, strict=False)) <= 300
        assert_consecutive(pc.frames)
    finally:
        pc.close()


def test_found_2_frames_leave_in_sequence_order_on_connect_and_after_the_watchdog(emulator):
    pc = RawPC(emulator.address)
    try:
        # Connect: HELLO; then answer every frame like a PC (the first answer earns a HELLO).
        pc.read_until(robot_time_at_least(100))
        pc.send(p.MotionCommandMessage(100, 100))
        pc.read_until(lambda f: sum(isinstance(m, p.Hello) for _, m in f) >= 2)
        # Go silent for more than the watchdog (0.5 s robot time), then speak again: the
        # watchdog's STATUS, then HELLO + STATUS in reply to the next heartbeat.
        t0 = pc.sensor_times_ms()[-1]
        pc.read_until(robot_time_at_least(t0 + 1000))
        assert emulator.stats.watchdog_trips == 1
        pc.send(p.Heartbeat())
        pc.read_until(lambda f: sum(isinstance(m, p.Hello) for _, m in f) >= 3)
        t1 = pc.sensor_times_ms()[-1]
        pc.read_until(robot_time_at_least(t1 + 300))
        assert_consecutive(pc.frames)
        # The link's own counter agrees: nothing was missed, so no "sequence gaps".
        decoder = p.Decoder()
        for seq, message in pc.frames:
            decoder.feed(p.encode(message, seq))
        assert decoder.stats.sequence_gaps == 0
    finally:
        pc.close()


def test_found_3_status_on_every_stop_flag_change_and_no_watchdog_bit_at_power_up(emulator):
    pc = RawPC(emulator.address)
    try:
        # Power-up, no PC command for 1.5 robot seconds: the watchdog is not armed yet.
        pc.read_until(robot_time_at_least(1500))
        statuses = [m for _, m in pc.frames if isinstance(m, p.Status)]
        assert statuses and all(s.flags == 0 for s in statuses)
        assert emulator.stats.watchdog_trips == 0

        def next_status(after: int):
            pc.read_until(lambda f: any(isinstance(m, p.Status) for _, m in f[after:]))
            return next(m for _, m in pc.frames[after:] if isinstance(m, p.Status))

        n = len(pc.frames)
        pc.send(p.MotionCommandMessage(0, 0, stop=True))  # bit 2 set by the stop flag
        assert next_status(n).motors_stopped
        t_stop = pc.sensor_times_ms()[-1]
        n = len(pc.frames)
        pc.send(p.MotionCommandMessage(50, 50))  # bit 2 cleared by a moving command
        status = next_status(n)
        assert not status.motors_stopped and not status.watchdog_tripped
        # Both reports came at once, not with the 1-s periodic STATUS.
        assert pc.sensor_times_ms()[-1] - t_stop < 500
    finally:
        pc.close()


# -- the PC side (Found 4) -------------------------------------------------------------------------


def loop_session(**kwargs):
    port = serial.serial_for_url("loop://", timeout=0.01)
    params = open_scene().nav_params()
    navigator = Navigator(params, method="vfh", fusion="odometry")
    hellos: queue.Queue = queue.Queue()
    link = SerialLink(port=port, lost_after_s=5.0)
    session = RobotSession(link, navigator, (4.0, 1.0), on_hello=hellos.put,
                           navigator_factory=lambda prm: Navigator(prm, method="vfh",
                                                                   fusion="odometry"), **kwargs)
    return port, session, hellos, params


@pytest.mark.parametrize("version", [1, 3])
def test_found_4_a_hello_of_another_version_is_refused_and_said(version):
    port, session, hellos, params = loop_session()
    session.start()
    try:
        hello = p.hello_from_robot_params(RobotParams(wheelbase_m=0.42))
        if version == 1:
            hello = p.Hello(1, *(getattr(hello, f) for f in list(p.Hello.__dataclass_fields__)[1:12]))
        else:
            hello = p.Hello(**{**vars(hello), "protocol_version": version})
        port.write(p.encode(hello, 0))
        assert hellos.get(timeout=HANG_S).protocol_version == version
        note = session.robot_geometry_note
        assert f"protocol version {version}" in note and "configured robot kept" in note
        assert session.navigator.params.robot.wheelbase_m == params.robot.wheelbase_m
    finally:
        session.close()


def test_found_4_a_version_2_hello_brings_limits_and_gps_clock():
    port, session, hellos, params = loop_session()
    session.start()
    try:
        robot = RobotParams(max_speed_m_s=0.35, max_omega_rad_s=1.2)
        port.write(p.encode(p.hello_from_robot_params(robot, gps_counter_clock_hz=40_000), 0))
        hellos.get(timeout=HANG_S)
        adopted = session.navigator.params
        assert session.robot_geometry_note == ""
        assert (adopted.robot.max_speed_m_s, adopted.robot.max_omega_rad_s) == (0.35, 1.2)
        assert adopted.localization.gps_counter_clock_hz == 40_000.0
    finally:
        session.close()


def test_found_4_the_link_loss_stop_is_sent_again_on_the_reopened_port():
    sc = open_scene()
    with RobotEmulator(sc, TcpTransport("127.0.0.1", 0), baudrate=BAUD, time_scale=5.0,
                       seed=4, lockstep=True) as emu:
        states: queue.Queue = queue.Queue()
        link = SerialLink(emu.address, BAUD, backoff_initial_s=0.02, backoff_max_s=0.1)
        session = RobotSession(link, Navigator(sc.nav_params(), method="vfh", fusion="odometry"),
                               sc.goal, start_pose=sc.start,
                               on_state=lambda s, r: states.put(s))
        session.start()
        try:
            assert emu.wait_for(lambda e: e.stats.commands_received >= 5, HANG_S)
            stops_before = emu.stats.stops_received
            emu.unplug()  # a TCP drop: the PC's STOP goes to a dead socket
            while states.get(timeout=HANG_S) != "paused":
                pass
            assert session._stop_owed
            emu.replug()
            # The owed STOP reaches the robot on the new connection, without any resume().
            assert emu.wait_for(lambda e: e.stats.stops_received > stops_before, HANG_S)
            assert emu.motors_stopped and session.state == "paused"
        finally:
            session.close()


def test_a_session_refuses_a_sensor_suite_the_wire_cannot_carry():
    robot = types.SimpleNamespace(sensor_suite="lidar", sonar_angles_rad=(), ir_angles_rad=(),
                                  pir_angles_rad=())
    navigator = types.SimpleNamespace(params=types.SimpleNamespace(robot=robot))
    with pytest.raises(ValueError, match="sensor suite 'lidar'.*8 sonar \\+ 8 IR \\+ 2 PIR"):
        RobotSession(SerialLink("loop://"), navigator, (1.0, 1.0))
    counts = types.SimpleNamespace(sonar_angles_rad=(0.0,) * 16, ir_angles_rad=(0.0,) * 8,
                                   pir_angles_rad=(0.0,) * 2)
    assert "16 sonar" in p.paper_suite_problem(counts)  # type: ignore[arg-type]
    assert p.paper_suite_problem(RobotParams()) == ""


def test_a_receiver_out_of_16_bit_range_is_sent_as_heard_nothing():
    """Found while testing `drive` on a 40-m floor: a count above 65534 killed the robot loop."""
    from hardware.emulator import _wire_gps
    from nav.types import SensorFrame

    frame = SensorFrame(0.0, 0, 0, (1.0,) * 8, (1.0,) * 8, gps_counts=(66231, 5000, None))
    assert _wire_gps(frame).gps_counts == (None, 5000, None)
    p.sensor_frame_to_message(_wire_gps(frame))  # encodable now
