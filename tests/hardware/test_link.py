"""SerialLink over loop:// (what is written comes back): exchange tables, resync, lost, close."""

from __future__ import annotations

import queue
import threading
import time

import pytest
import serial

from hardware import protocol as p
from hardware.link import LinkError, SerialLink
from hardware.ports import PortInfo, list_ports
from nav.params import RobotParams

EXCHANGE_TABLE = [
    # (message written, messages the loop delivers back)
    (p.hello_from_robot_params(RobotParams()), [p.hello_from_robot_params(RobotParams())]),
    (p.MotionCommandMessage(120, -80), [p.MotionCommandMessage(120, -80)]),
    (p.Heartbeat(), [p.Heartbeat()]),
    (p.Stop(), [p.Stop()]),
    (p.Status(flags=p.STATUS_WATCHDOG_TRIPPED, battery_mv=12000),
     [p.Status(flags=p.STATUS_WATCHDOG_TRIPPED, battery_mv=12000)]),
]


class Recorder:
    def __init__(self) -> None:
        self.messages: queue.Queue = queue.Queue()
        self.states: queue.Queue = queue.Queue()

    def on_message(self, message) -> None:
        self.messages.put(message)

    def on_state(self, state, reason) -> None:
        self.states.put((state, reason))

    def wait_state(self, wanted: str, timeout_s: float = 3.0) -> str:
        """The reason of the first `wanted` state within timeout_s in all (queue.Empty if none)."""
        deadline = time.monotonic() + timeout_s
        while True:
            state, reason = self.states.get(timeout=max(deadline - time.monotonic(), 0.0))
            if state == wanted:
                return reason


@pytest.fixture
def loop_link():
    rec = Recorder()
    link = SerialLink("loop://", 9600, peer="any", on_message=rec.on_message, on_state=rec.on_state)
    link.start()
    rec.wait_state("open")
    yield link, rec
    link.close()


def test_exchange_table_over_loop(loop_link):
    link, rec = loop_link
    sent_bytes = 0
    for sent, expected in EXCHANGE_TABLE:
        assert link.write(sent)
        sent_bytes += p.OVERHEAD_BYTES + p.PAYLOAD_BYTES[p._TYPE_OF[type(sent)]]
        got = [rec.messages.get(timeout=2.0) for _ in expected]
        assert got == expected
    stats = link.stats()
    assert stats.frames == len(EXCHANGE_TABLE)
    assert stats.bytes_out == stats.bytes_in == sent_bytes
    assert stats.sequence_gaps == 0 and stats.crc_errors == 0
    assert link.state == "connected"


def test_garbage_and_corrupt_frames_are_counted_and_survived():
    port = serial.serial_for_url("loop://", timeout=0.01)
    rec = Recorder()
    link = SerialLink(port=port, peer="any", on_message=rec.on_message, on_state=rec.on_state).start()
    try:
        bad = bytearray(p.encode(p.MotionCommandMessage(1, 1), 0))
        bad[-1] ^= 0xFF
        good = p.encode(p.MotionCommandMessage(5, 6), 2)
        port.write(b"\x00\xa5\x13garbage" + bytes(bad) + good)
        assert rec.messages.get(timeout=2.0) == p.MotionCommandMessage(5, 6)
        stats = link.stats()
        assert stats.crc_errors == 1
        assert stats.bytes_discarded == 10 + len(bad)
    finally:
        link.close()


def test_lost_after_silence_then_connected_again():
    rec = Recorder()
    link = SerialLink("loop://", peer="any", on_message=rec.on_message, on_state=rec.on_state,
                      lost_after_s=0.2).start()
    try:
        rec.wait_state("open")
        link.write(p.Heartbeat())
        rec.wait_state("connected")
        assert "no valid frame for 0.2 s" in rec.wait_state("lost")
        link.write(p.Heartbeat())
        rec.wait_state("connected")
    finally:
        link.close()


def test_close_joins_the_reader_thread_and_reports_closed(loop_link):
    link, rec = loop_link
    thread = link._thread
    link.close()
    assert not thread.is_alive()
    assert rec.wait_state("closed") == "closed by the application"
    assert not link.write(p.Stop())  # nothing to write to any more
    assert link.stats().write_errors == 1


def test_missing_port_keeps_retrying_without_raising():
    rec = Recorder()
    link = SerialLink("/dev/fusionnav-no-such-port", on_state=rec.on_state,
                      backoff_initial_s=0.01, backoff_max_s=0.05).start()
    try:
        assert not link.write(p.Heartbeat())
        assert link.state == "connecting"
        assert rec.states.empty()
    finally:
        link.close()


def test_callback_exceptions_do_not_kill_the_reader():
    got = threading.Event()
    calls = []

    def on_message(message):
        calls.append(message)
        if len(calls) == 1:
            raise RuntimeError("GUI bug")
        got.set()

    link = SerialLink("loop://", peer="any", on_message=on_message).start()
    try:
        link.write(p.Stop())
        link.write(p.Heartbeat())
        assert got.wait(2.0)
        assert link.stats().callback_errors == 1
    finally:
        link.close()


@pytest.mark.parametrize("kwargs, field", [
    ({"url": "loop://", "baudrate": 0}, "baudrate"),
    ({"url": "loop://", "lost_after_s": -1}, "lost_after_s"),
    ({}, "url"),
])
def test_bad_configuration_names_the_field(kwargs, field):
    with pytest.raises(LinkError, match=field):
        SerialLink(**kwargs)


def test_list_ports_reports_vid_pid(monkeypatch):
    class Info:
        def __init__(self, device, description, vid, pid):
            self.device, self.description, self.vid, self.pid = device, description, vid, pid

    fake = [Info("/dev/ttyUSB0", "FT232R USB UART", 0x0403, 0x6001),
            Info("/dev/ttyS0", "n/a", None, None)]
    monkeypatch.setattr("hardware.ports._list_ports.comports", lambda: fake)
    assert list_ports() == [PortInfo("/dev/ttyS0", "", ""),
                            PortInfo("/dev/ttyUSB0", "FT232R USB UART", "0403:6001")]


@pytest.mark.robot
def test_real_robot_says_hello(robot_port):
    rec = Recorder()
    link = SerialLink(robot_port, on_message=rec.on_message).start()
    try:
        deadline = time.monotonic() + 5.0
        while True:
            message = rec.messages.get(timeout=max(deadline - time.monotonic(), 0.0))
            if isinstance(message, (p.Hello, p.SensorFrameMessage)):
                break
    finally:
        link.close()


# -- a PC talking to a robot (peer="robot"): which frames keep the link alive ---------------------


def test_status_only_robot_is_lost_and_wrong_direction_frames_are_ignored():
    """Found 4: a robot that sends only STATUS (or frames of the PC's own direction, as an
    echoing line does) must not look connected: only SENSOR_FRAMEs keep the link alive."""
    port = serial.serial_for_url("loop://", timeout=0.01)
    rec = Recorder()
    link = SerialLink(port=port, on_message=rec.on_message, on_state=rec.on_state,
                      lost_after_s=0.3).start()
    try:
        rec.wait_state("open")
        status = p.Status(battery_mv=12000)
        port.write(p.encode(status, 0) + p.encode(p.Heartbeat(), 1) + p.encode(p.Stop(), 2))
        assert rec.messages.get(timeout=2.0) == status  # STATUS is handed on...
        assert "no valid SENSOR_FRAME for 0.3 s" in rec.wait_state("lost")  # ...but is no proof
        assert link.stats().wrong_direction == 2
        assert rec.messages.empty()  # HEARTBEAT / STOP were never handed on
        frame = p.SensorFrameMessage(0, 0, 0, (p.SONAR_NO_ECHO,) * 8, (p.IR_NO_ECHO,) * 8,
                                     False, False, p.COMPASS_NONE, False, ())
        port.write(p.encode(frame, 3))
        assert rec.wait_state("connected") == "receiving sensor frames"
    finally:
        link.close()


def test_bad_peer_is_refused():
    with pytest.raises(LinkError, match="peer"):
        SerialLink("loop://", peer="pc")
