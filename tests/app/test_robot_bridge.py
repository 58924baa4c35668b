"""RobotBridge against the real emulator on a loopback socket (115200 baud, robot clock 5x).

Waits are qtbot.waitSignal / waitUntil and the emulator's Condition waits, never sleep-polling;
every bridge is shut down and every emulator stopped at teardown.
"""

from __future__ import annotations

import copy
import errno
import threading

import pytest
import serial

from app.replay import fill_timeline, load_replay
from app.robot_bridge import (
    STATE_DISCONNECTED,
    STATE_ERROR,
    BridgeError,
    FrameSplitter,
    RobotBridge,
    describe_open_error,
    hex_frame,
)
from app.timeline_store import TimelineStore
from hardware import protocol as p
from hardware.emulator import RobotEmulator, TcpTransport
from hardware.recording import RecordingError
from sim.scenario import Scenario

BAUD = 115200
SPEED = 5.0  # robot seconds per wall second
METHOD = "vfh"  # needs no trained weights
LINK_OPTIONS = dict(lost_after_s=1.0, backoff_initial_s=0.02, backoff_max_s=0.1)


def emulator_scenario(load_bundled) -> Scenario:
    return load_bundled("fig11_obstacle")


@pytest.fixture
def emulator(load_bundled):
    sc = emulator_scenario(load_bundled)
    emu = RobotEmulator(sc, TcpTransport("127.0.0.1", 0), baudrate=BAUD, time_scale=SPEED, seed=1,
                        lockstep=True)
    emu.start()
    yield emu, sc
    emu.stop()


@pytest.fixture
def bridge(qtbot):
    b = RobotBridge(link_options=LINK_OPTIONS, stats_interval_ms=50)
    yield b
    b.shutdown()


def connect(qtbot, bridge, emu, sc, **kwargs):
    """Connect and wait until frames arrive and the session is held (paused)."""
    with qtbot.waitSignal(bridge.sigLinkState, timeout=5000,
                          check_params_cb=lambda s, _r: s == "connected"):
        bridge.connect_robot(emu.address, BAUD, nav_params=sc.nav_params(), method=METHOD,
                             fusion="ekf", goal_xy=sc.goal, start_pose=sc.start, **kwargs)
    assert bridge.session is not None
    assert bridge.session_state == "paused"


# -- pure helpers ------------------------------------------------------------------------------
def crc_by_hand(data: bytes) -> int:
    """The protocol document's bitwise CRC-16/CCITT-FALSE reference."""
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def test_frame_splitter_cuts_whole_valid_frames_out_of_garbage():
    heartbeat = p.encode(p.Heartbeat(), 7)
    crc = crc_by_hand(bytes([0x00, 0x04, 0x07]))
    assert heartbeat == bytes([0xA5, 0x5A, 0x00, 0x04, 0x07, crc & 0xFF, crc >> 8])
    stop = p.encode(p.Stop(), 8)
    corrupt = bytearray(p.encode(p.Stop(), 9))
    corrupt[-1] ^= 0xFF
    splitter = FrameSplitter()
    stream = b"\x00\xa5garbage" + heartbeat + bytes(corrupt) + stop
    # Split mid-frame: the tail of the heartbeat arrives in the second read.
    cut = len(b"\x00\xa5garbage") + 4
    assert splitter.feed(stream[:cut]) == []
    assert splitter.feed(stream[cut:]) == [heartbeat, stop]
    assert hex_frame("rx", heartbeat) == f"rx a5 5a 00 04 07 {crc & 0xFF:02x} {crc >> 8:02x}"


def test_open_errors_are_described_in_words():
    denied = serial.SerialException(errno.EACCES, "could not open port /dev/ttyS0: [Errno 13] "
                                                  "Permission denied: '/dev/ttyS0'")
    assert "permission denied" in describe_open_error("/dev/ttyS0", denied)
    assert "dialout" in describe_open_error("/dev/ttyS0", denied)
    missing = serial.SerialException(errno.ENOENT, "could not open port /dev/ttyX: No such file")
    assert describe_open_error("/dev/ttyX", missing) == "/dev/ttyX: no such port (unplugged, or a typo?)"
    scheme = ValueError("invalid URL, protocol 'nope' not known")
    assert "not a port URL" in describe_open_error("nope://x", scheme)
    refused = serial.SerialException("Could not open port socket://127.0.0.1:9: [Errno 111] "
                                     "Connection refused")
    assert "connection refused" in describe_open_error("socket://127.0.0.1:9", refused)


def test_bad_requests_raise_named_errors(bridge):
    with pytest.raises(BridgeError, match="url"):
        bridge.connect_robot("  ", 9600)
    with pytest.raises(BridgeError, match="baudrate"):
        bridge.connect_robot("loop://", 0)
    with pytest.raises(BridgeError, match="goal_xy"):
        bridge.connect_robot("loop://", 9600, goal_xy=(float("nan"), 1.0))
    assert bridge.state == STATE_DISCONNECTED


# -- against the emulator ----------------------------------------------------------------------
def test_connect_go_steps_and_raw_frames(qtbot, bridge, emulator):
    emu, sc = emulator
    raw: list[str] = []
    bridge.sigRawFrame.connect(raw.append)
    gui_thread = threading.current_thread()
    step_threads: list[threading.Thread] = []
    bridge.sigStep.connect(lambda _r: step_threads.append(threading.current_thread()))
    connect(qtbot, bridge, emu, sc)
    qtbot.waitUntil(lambda: bridge.hello is not None, timeout=2000)
    assert bridge.hello == p.hello_from_robot_params(sc.nav_params().robot)
    with qtbot.waitSignal(bridge.sigStep, timeout=3000) as blocker:
        assert bridge.go((4.0, 2.5))
    record = blocker.args[0]
    assert record.true_pose is None and record.telemetry is not None
    assert record.telemetry.goal == (4.0, 2.5)
    assert step_threads and all(t is gui_thread for t in step_threads)  # marshalled to GUI
    assert emu.wait_for(lambda e: e.stats.commands_received >= 5, 3.0)
    # Sensor frames are 46 bytes on the wire: a5 5a, length 0x27 = 39, type 0x02.
    rx_frames = [t for t in raw if t.startswith("rx a5 5a 27 02 ")]
    assert rx_frames and len(bytes.fromhex(rx_frames[0][3:])) == 46
    assert any(t.startswith("tx a5 5a 05 03 ") for t in raw)  # a MOTION_COMMAND (5 bytes)
    with qtbot.waitSignal(bridge.sigStats, timeout=1000) as stats:
        pass
    snapshot = stats.args[0]
    assert snapshot.link.frames > 0 and snapshot.session.commands_sent > 0
    assert snapshot.url == emu.address and snapshot.baudrate == BAUD


def test_emergency_stop_stops_the_emulated_motors(qtbot, bridge, emulator):
    emu, sc = emulator
    connect(qtbot, bridge, emu, sc)
    bridge.go()
    assert emu.wait_for(lambda e: e.robot.wheel_speeds_m_s[0] > 0.05, 4.0)
    stops_before = emu.stats.stops_received
    with qtbot.waitSignal(bridge.sigLinkState, timeout=1000,
                          check_params_cb=lambda s, _r: s == "estop"):
        bridge.emergency_stop()
    assert emu.wait_for(lambda e: e.stats.stops_received > stops_before and e.motors_stopped, 2.0)
    assert emu.wait_for(lambda e: e.robot.wheel_speeds_m_s == (0.0, 0.0), 2.0)
    assert bridge.session_state == "estop"


def test_unplug_is_lost_within_1_5_s_and_replug_reconnects(qtbot, bridge, emulator):
    emu, sc = emulator
    connect(qtbot, bridge, emu, sc)
    with qtbot.waitSignal(bridge.sigLinkState, timeout=1500,
                          check_params_cb=lambda s, _r: s == "lost"):
        emu.unplug()
    assert bridge.link_state == "lost"
    with qtbot.waitSignal(bridge.sigLinkState, timeout=4000,
                          check_params_cb=lambda s, _r: s == "connected"):
        emu.replug()
    assert bridge.session.link.stats().reconnects == 1


def test_unknown_port_and_bad_url_report_errors(qtbot, bridge):
    for url, expected in (("/dev/ttyFUSIONNAV_NOPE", "no such port"),
                          ("nope://robot", "not a port URL")):
        with qtbot.waitSignal(bridge.sigError, timeout=3000) as blocker:
            bridge.connect_robot(url, 9600)
        assert expected in blocker.args[0]
        assert bridge.state == STATE_ERROR and bridge.session is None and not bridge.active


def test_disconnect_while_connecting_drops_the_late_session(qtbot, bridge, emulator):
    emu, sc = emulator
    states: list[str] = []
    bridge.sigLinkState.connect(lambda s, _r: states.append(s))
    bridge.connect_robot(emu.address, BAUD, nav_params=sc.nav_params(), method=METHOD)
    bridge.disconnect_robot()
    bridge.shutdown()  # joins the worker; its late result must be discarded
    qtbot.wait(100)  # let the queued result arrive (an event-loop wait, not a poll)
    assert bridge.session is None
    assert states == ["connecting", "disconnected"]


def test_recorded_session_replays_into_the_timeline(qtbot, bridge, emulator, tmp_path):
    emu, sc = emulator
    path = tmp_path / "rec" / "session.jsonl"
    connect(qtbot, bridge, emu, sc, record_path=path)
    steps = []
    bridge.sigStep.connect(steps.append)
    bridge.go()
    qtbot.waitUntil(lambda: len(steps) >= 10, timeout=4000)
    bridge.disconnect_robot()
    data = load_replay(path)
    assert data.ok, data.mismatches
    assert len(data.records) >= 10 and data.start_pose == sc.start
    assert data.goal_xy == tuple(sc.goal)
    timeline = TimelineStore()
    assert fill_timeline(timeline, data.records) == len(data.records)
    assert timeline.record_at(data.records[3].index) is data.records[3]
    # The replayed estimates are the ones the live session showed.
    live = {r.index: r for r in steps}
    for rec in data.records[:5]:
        assert rec.telemetry.pose == live[rec.index].telemetry.pose


def test_replay_of_a_malformed_file_names_the_line(tmp_path):
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"format": "fusionnav-robot-recording", "version": 1}\n{oops\n')
    with pytest.raises(RecordingError, match="line"):
        load_replay(bad)


def test_the_robot_geometry_from_hello_drives_the_navigator_and_the_recording(
        qtbot, bridge, load_bundled, tmp_path):
    sc = emulator_scenario(load_bundled)
    real = copy.deepcopy(sc)
    robot = sc.nav_params().robot
    real.nav = real.nav.replace_in("robot", wheelbase_m=round(robot.wheelbase_m * 1.2, 4))
    path = tmp_path / "session.jsonl"
    with RobotEmulator(real, TcpTransport("127.0.0.1", 0), baudrate=BAUD, time_scale=SPEED,
                       seed=2) as emu:
        connect(qtbot, bridge, emu, sc, record_path=str(path))
        qtbot.waitUntil(lambda: bridge.hello is not None, timeout=2000)
        session = bridge.session
        assert session.navigator.params.robot.wheelbase_m == pytest.approx(
            real.nav_params().robot.wheelbase_m, abs=1e-4)
        assert session.navigator.method_name == METHOD  # same method and fusion, rebuilt
        with qtbot.waitSignal(bridge.sigStep, timeout=3000):
            assert bridge.go(sc.goal)
        assert emu.wait_for(lambda e: e.stats.commands_received >= 8, 3.0)
        bridge.disconnect_robot()
    data = load_replay(path)  # the robot event rebuilds the navigator in the replay too
    assert data.ok, data.mismatches
    assert len(data.records) >= 5
    assert any(e["kind"] == "robot" for e in data.recording.events)
