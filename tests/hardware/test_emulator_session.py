"""The real link + session + Navigator against the emulated robot, over a pty and over socket://.

Runs at 115200 baud with the robot clock up to 5x faster than the wall clock, in lockstep (the
robot clock waits for the PC's answer to each frame), so a loaded machine slows a test down but
never changes what happens. Waits are Event / Condition waits on robot events or robot time;
their wall-clock timeout (HANG_S) only guards against a hang, never decides a result.
"""

from __future__ import annotations

import copy
import math
import os
import queue
import threading
import time
from pathlib import Path

import pytest

from hardware import protocol as p
from hardware.emulator import (
    EmulatorError,
    FaultConfig,
    PtyTransport,
    RobotEmulator,
    TcpTransport,
    check_loopback,
)
from hardware.emulator_cli import main as emulate_main
from hardware.emulator_cli import parse_listen
from hardware.link import SerialLink
from hardware.recording import SessionRecorder, load_recording, replay
from hardware.session import RobotSession
from nav.navigator import Navigator
from nav.types import Pose2D
from sim.scenario import CircleObstacle, Scenario
from sim.scenario_file import load_scenario

BAUD = 115200
SPEED = 5.0  # robot seconds per wall second (at most: lockstep waits for the PC)
HANG_S = 60.0  # wall-clock guard of every wait (a hang); results are bound by robot events
METHOD = "paper"  # the full method drives the emulated robot, as it drives the simulated one
FIG11 = Path(__file__).resolve().parents[2] / "resources" / "scenarios" / "fig11_obstacle.json"


def scenario() -> Scenario:
    """Fig. 11 when the scenario engineer's file exists; else an obstacle between start and goal."""
    if FIG11.exists():
        return load_scenario(FIG11)
    return Scenario(name="fig11-like", obstacles=[CircleObstacle(3.0, 2.0, 0.4)],
                    start=Pose2D(1.0, 2.0, 0.0), goal=(5.0, 2.0), time_limit_s=60.0)


class States:
    def __init__(self) -> None:
        self.q: queue.Queue = queue.Queue()

    def __call__(self, state: str, reason: str) -> None:
        self.q.put((state, reason))

    def wait(self, wanted: str, timeout_s: float = HANG_S) -> str:
        """The reason of the first `wanted` state within timeout_s in all (queue.Empty if none):
        one deadline, so a link cycling through other states cannot keep the wait alive."""
        deadline = time.monotonic() + timeout_s
        while True:
            state, reason = self.q.get(timeout=max(deadline - time.monotonic(), 0.0))
            if state == wanted:
                return reason


def distance_to_goal(emu: RobotEmulator, goal) -> float:
    pose = emu.robot.true_pose
    return math.hypot(pose.x_m - goal[0], pose.y_m - goal[1])


def start_session(address: str, sc: Scenario, **kwargs):
    navigator = Navigator(sc.nav_params(), method=METHOD, fusion="ekf")
    states = States()
    link = SerialLink(address, BAUD, lost_after_s=1.0, backoff_initial_s=0.02,
                      backoff_max_s=0.1)
    session = RobotSession(link, navigator, sc.goal, start_pose=sc.start, on_state=states,
                           **kwargs)
    session.start()
    return session, states


@pytest.fixture
def pty_emulator(tmp_path):
    sc = scenario()
    emu = RobotEmulator(sc, PtyTransport(tmp_path / "robot"), baudrate=BAUD, time_scale=SPEED,
                        seed=3, lockstep=True)
    emu.start()
    yield emu, sc
    emu.stop()


@pytest.mark.parametrize("transport", ["pty", "tcp"])
def test_navigator_drives_the_emulated_robot_to_the_goal(tmp_path, transport):
    sc = scenario()
    tr = PtyTransport(tmp_path / "robot") if transport == "pty" else TcpTransport("127.0.0.1", 0)
    steps: queue.Queue = queue.Queue()
    with RobotEmulator(sc, tr, baudrate=BAUD, time_scale=SPEED, seed=1, lockstep=True) as emu:
        session, states = start_session(emu.address, sc, on_step=steps.put)
        try:
            states.wait("connected")
            start_distance = distance_to_goal(emu, sc.goal)
            # Past the obstacle and near the goal (the classic-VFH baseline used here circles
            # within ~0.6 m of the Fig. 11 goal in the plain simulator too).
            # Bound by robot time: within 40 robot seconds, however slow the machine.
            assert emu.wait_for(lambda e: distance_to_goal(e, sc.goal) < 1.0 or e.time_s > 40.0,
                                HANG_S)
            assert distance_to_goal(emu, sc.goal) < 1.0, f"not there at {emu.time_s:.1f} s"
            assert start_distance > 5.0
            assert emu.robot.collisions == 0
            record = steps.get(timeout=HANG_S)
            assert record.true_pose is None and record.telemetry is not None
            stats = session.stats()
            assert stats.commands_sent >= 20 and stats.step_errors == 0
            assert stats.latency_median_ms is not None  # its size: benchmarks/bench_link.py
            assert session.robot_description == p.hello_from_robot_params(sc.nav_params().robot)
            assert session.link.stats().crc_errors == 0
        finally:
            session.close()


def test_watchdog_stops_the_motors_when_the_pc_goes_silent(pty_emulator):
    emu, sc = pty_emulator
    session, states = start_session(emu.address, sc)
    try:
        assert emu.wait_for(lambda e: e.robot.wheel_speeds_m_s[0] > 0.1, HANG_S)
        assert emu.stats.watchdog_trips == 0
        statuses: queue.Queue = queue.Queue()
        session.on_status = statuses.put
        # The PC keeps the port open but stops answering frames (only STATUS is watched).
        session.link.on_message = lambda m: statuses.put(m) if isinstance(m, p.Status) else None
        assert emu.wait_for(lambda e: e.stats.watchdog_trips == 1, HANG_S)
        assert emu.wait_for(lambda e: e.robot.wheel_speeds_m_s == (0.0, 0.0), HANG_S)
        deadline = time.monotonic() + HANG_S  # one deadline for all the STATUS reports
        status = statuses.get(timeout=HANG_S)
        while not status.watchdog_tripped:
            status = statuses.get(timeout=max(deadline - time.monotonic(), 0.0))
        assert status.watchdog_tripped
    finally:
        session.close()


def test_pause_sends_stop_and_heartbeats_keep_the_watchdog_quiet(pty_emulator):
    emu, sc = pty_emulator
    session, states = start_session(emu.address, sc)
    try:
        assert emu.wait_for(lambda e: e.stats.commands_received >= 5, HANG_S)
        session.pause()
        assert states.wait("paused") == "paused by the application"
        assert emu.wait_for(lambda e: e.stats.stops_received >= 1, HANG_S)
        # 1.5 s of robot time paused: heartbeats arrive, the watchdog never trips.
        t_pause = emu.time_s
        assert emu.wait_for(lambda e: e.time_s > t_pause + 1.5, HANG_S)
        assert emu.stats.heartbeats_received >= 3
        assert emu.stats.watchdog_trips == 0
        assert emu.robot.wheel_speeds_m_s == (0.0, 0.0)
        sent = emu.stats.commands_received
        session.resume()
        assert emu.wait_for(lambda e: e.stats.commands_received > sent + 3, HANG_S)
        session.emergency_stop()
        assert states.wait("estop") == "emergency stop"
        assert emu.wait_for(lambda e: e.stats.stops_received >= 2, HANG_S)
    finally:
        session.close()
    assert emu.wait_for(lambda e: e.stats.stops_received >= 3, HANG_S)  # close sends STOP too


def test_unplug_detected_within_1s_and_replug_reconnects(pty_emulator):
    emu, sc = pty_emulator
    session, states = start_session(emu.address, sc)
    lost = threading.Event()
    try:
        states.wait("connected")
        emu.unplug()
        reason = states.wait("lost")  # the 1-s silence timer itself: tests/hardware/test_link
        lost.set()
        assert reason.startswith(("port error", "no valid SENSOR_FRAME"))
        assert session.state == "paused"
        assert not os.path.exists(emu.address)
        emu.replug()
        states.wait("connected")
        assert session.link.stats().reconnects == 1
        session.resume()
        n = emu.stats.commands_received
        assert emu.wait_for(lambda e: e.stats.commands_received > n + 3, HANG_S)
    finally:
        session.close()
    assert lost.is_set()


def test_tcp_unplug_and_replug_through_fault_injection():
    sc = scenario()
    faults = FaultConfig(disconnect_after_s=1.0, reconnect_after_s=1.0)
    with RobotEmulator(sc, TcpTransport(), baudrate=BAUD, time_scale=SPEED, faults=faults,
                       seed=2, lockstep=True) as emu:
        session, states = start_session(emu.address, sc)
        try:
            states.wait("connected")
            states.wait("lost")
            states.wait("connected")
            assert emu.stats.disconnects == 1 and emu.stats.reconnects == 1
        finally:
            session.close()


def test_corrupted_stream_is_counted_and_survived(tmp_path):
    sc = scenario()
    faults = FaultConfig(flip_prob=0.01, drop_prob=0.1)
    with RobotEmulator(sc, PtyTransport(tmp_path / "robot"), baudrate=BAUD, time_scale=SPEED,
                       faults=faults, seed=5, lockstep=True) as emu:
        session, states = start_session(emu.address, sc)
        try:
            assert emu.wait_for(lambda e: e.stats.frames_sent >= 120, HANG_S)
            # generous: wait_for returns as soon as the robot is there; only a failure waits long
            assert emu.wait_for(lambda e: distance_to_goal(e, sc.goal) < 1.5 or e.time_s > 50.0,
                                HANG_S)
            assert distance_to_goal(emu, sc.goal) < 1.5, f"not there at {emu.time_s:.1f} s"
            link_stats = session.link.stats()
            assert emu.stats.bytes_flipped > 0 and emu.stats.frames_dropped > 0
            assert link_stats.crc_errors + link_stats.malformed > 0
            assert link_stats.sequence_gaps > 0
            assert session.stats().step_errors == 0
        finally:
            session.close()


def test_fault_injection_is_deterministic_with_a_seed(tmp_path):
    sc = scenario()
    faults = FaultConfig(drop_prob=0.3, flip_prob=0.05)
    runs = []
    for run in range(2):
        emu = RobotEmulator(sc, PtyTransport(tmp_path / f"r{run}"), baudrate=BAUD,
                            time_scale=50.0, faults=faults, seed=11)
        history: list[tuple[int, int]] = []
        emu.on_cycle = lambda e, h=history: h.append((e.stats.frames_dropped,
                                                       e.stats.bytes_flipped))
        with emu:
            assert emu.wait_for(lambda e: e.stats.cycles >= 40, HANG_S)
        runs.append(history[:40])
    assert runs[0] == runs[1]  # the same seed injects the same faults cycle by cycle
    dropped, flipped = runs[0][-1]
    assert 0 < dropped < 40 and flipped > 0


def test_recording_replays_to_the_same_commands(tmp_path):
    sc = scenario()
    path = tmp_path / "session.jsonl"
    with RobotEmulator(sc, TcpTransport(), baudrate=BAUD, time_scale=SPEED, seed=4,
                       lockstep=True) as emu:
        recorder = SessionRecorder(path, sc.nav_params(), METHOD, "ekf")
        session, states = start_session(emu.address, sc, recorder=recorder)
        try:
            assert emu.wait_for(lambda e: e.stats.commands_received >= 15, HANG_S)
            session.set_goal(4.0, 3.0)
            n = emu.stats.commands_received
            assert emu.wait_for(lambda e: e.stats.commands_received >= n + 10, HANG_S)
        finally:
            session.close()
    recording = load_recording(path)
    assert len(recording.frames) >= 25
    assert any(e["kind"] == "goal" and e["goal"] == (4.0, 3.0) for e in recording.events)
    result = replay(recording)
    assert result.ok, result.mismatches
    assert len(result.records) == len(recording.frames)
    assert result.records[-1].telemetry.goal == (4.0, 3.0)


@pytest.mark.parametrize("host", ["0.0.0.0", "192.168.1.5", "example.com", "::1"])
def test_only_loopback_is_ever_served(host):
    with pytest.raises(EmulatorError, match="listen"):
        check_loopback(host)
    with pytest.raises(EmulatorError, match="listen"):
        TcpTransport(host, 0)


def test_cli_refuses_non_loopback_and_reports_bad_scenarios(tmp_path, capsys):
    assert parse_listen("127.0.0.1:5760") == ("127.0.0.1", 5760)
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert emulate_main([str(bad), "--listen", "127.0.0.1:0"]) == 2
    assert "fusionnav emulate:" in capsys.readouterr().err
    good = tmp_path / "good.json"
    from sim.scenario_file import save_scenario

    save_scenario(scenario(), good)
    assert emulate_main([str(good), "--listen", "0.0.0.0:5760"]) == 2
    assert "loopback" in capsys.readouterr().err
    assert emulate_main([str(good), "--listen", "127.0.0.1:0", "--drop", "1.5"]) == 2
    assert "--drop: must be a number in [0, 1]" in capsys.readouterr().err  # names the flag typed


def test_cli_serves_on_loopback_for_a_duration(tmp_path, capsys):
    from sim.scenario_file import save_scenario

    good = tmp_path / "good.json"
    save_scenario(scenario(), good)
    assert emulate_main([str(good), "--listen", "127.0.0.1:0", "--duration", "0.3",
                         "--baud", "115200"]) == 0
    out = capsys.readouterr().out
    assert "emulated robot on socket://127.0.0.1:" in out
    assert "sent " in out


def test_a_pc_that_connects_late_still_gets_hello(tmp_path):
    sc = scenario()
    with RobotEmulator(sc, PtyTransport(tmp_path / "robot"), baudrate=BAUD, time_scale=SPEED,
                       seed=6, lockstep=True) as emu:
        # the power-up HELLO and several sensor frames went out before anyone listened
        assert emu.wait_for(lambda e: e.stats.frames_sent >= 10, HANG_S)
        helloed = threading.Event()
        session, states = start_session(emu.address, sc, on_hello=lambda _h: helloed.set())
        try:
            states.wait("connected")
            assert helloed.wait(3.0)
            assert session.robot_description == p.hello_from_robot_params(sc.nav_params().robot)
            assert session.robot_geometry_note == ""  # the configured robot: nothing to adopt
        finally:
            session.close()


def robot_with_other_geometry(sc: Scenario) -> Scenario:
    """The same world, but the robot on the line has a 25 % wider wheelbase and a 2 cm larger
    radius than the scenario the PC was configured with (a robot rebuilt since)."""
    other = copy.deepcopy(sc)
    robot = sc.nav_params().robot
    other.nav = other.nav.replace_in("robot", wheelbase_m=round(robot.wheelbase_m * 1.25, 4),
                                     radius_m=robot.radius_m + 0.02)
    return other


def test_session_adopts_the_geometry_the_robot_reports(tmp_path):
    sc = scenario()
    real = robot_with_other_geometry(sc)
    path = tmp_path / "session.jsonl"
    made = []

    def factory(params):
        made.append(params)
        return Navigator(params, method=METHOD, fusion="ekf")

    with RobotEmulator(real, TcpTransport(), baudrate=BAUD, time_scale=SPEED, seed=5,
                       lockstep=True) as emu:
        recorder = SessionRecorder(path, sc.nav_params(), METHOD, "ekf")
        session, _ = start_session(emu.address, sc, recorder=recorder, navigator_factory=factory)
        try:
            assert emu.wait_for(lambda e: e.stats.commands_received >= 15, HANG_S)
            robot = session.navigator.params.robot
            assert robot.wheelbase_m == pytest.approx(real.nav_params().robot.wheelbase_m,
                                                      abs=1e-4)
            assert robot.radius_m == pytest.approx(real.nav_params().robot.radius_m, abs=1e-3)
            assert session.robot_geometry_note == ""
            assert len(made) == 1  # adopted once: the repeated HELLOs describe the same robot
        finally:
            session.close()
    recording = load_recording(path)
    robot_events = [e for e in recording.events if e["kind"] == "robot"]
    assert len(robot_events) == 1
    assert robot_events[0]["params"].robot.wheelbase_m == pytest.approx(
        real.nav_params().robot.wheelbase_m, abs=1e-4)
    result = replay(recording)  # rebuilds the navigator at the robot event, as the session did
    assert result.ok, result.mismatches
    assert len(result.records) == len(recording.frames) >= 10


def test_session_without_factory_keeps_the_configured_geometry():
    sc = scenario()
    real = robot_with_other_geometry(sc)
    with RobotEmulator(real, TcpTransport(), baudrate=BAUD, time_scale=SPEED, seed=5,
                       lockstep=True) as emu:
        session, _ = start_session(emu.address, sc)
        try:
            assert emu.wait_for(lambda e: e.stats.commands_received >= 5, HANG_S)
            assert session.robot_description.wheelbase_mm10 == round(
                real.nav_params().robot.wheelbase_m * 1e4)
            assert session.navigator.params.robot == sc.nav_params().robot
            assert "configured geometry is kept" in session.robot_geometry_note
        finally:
            session.close()


def test_a_robot_matching_the_configuration_keeps_its_exact_values(pty_emulator):
    emu, sc = pty_emulator
    made = []
    session, states = start_session(emu.address, sc, navigator_factory=made.append)
    try:
        states.wait("connected")
        assert emu.wait_for(lambda e: e.stats.commands_received >= 5, HANG_S)
        assert session.robot_description is not None
        assert made == []  # same robot to the wire's resolution: no rebuild, no rounding
        assert session.robot_geometry_note == ""
    finally:
        session.close()
