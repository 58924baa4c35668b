"""`fusionnav drive` end to end against the emulator (pty and TCP), its exit codes, Ctrl-C, and
the read-only telemetry stream it serves.

The emulator runs in lockstep (its clock waits for the PC's answer), so outcomes are bound by
robot time and robot events; wall-clock timeouts only guard against a hang.
"""

from __future__ import annotations

import json
import math
import os
import queue
import signal
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hardware import drive_cli
from hardware import protocol as p
from hardware.emulator import PtyTransport, RobotEmulator, TcpTransport
from hardware.link import SerialLink
from hardware.session import RobotSession
from hardware.telemetry import (
    TelemetryClient,
    TelemetryError,
    TelemetryServer,
    from_jsonable,
    to_jsonable,
)
from nav.navigator import Navigator
from nav.types import Pose2D
from sim.scenario import Scenario, WallObstacle
from sim.scenario_file import save_scenario

BAUD = 115200
SPEED = 5.0
HANG_S = 60.0
ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def open_floor(tmp_path) -> tuple[Scenario, Path]:
    """No obstacles; 2.5 m from start to goal: the paper method drives straight there."""
    sc = Scenario(name="open floor", start=Pose2D(1.0, 1.0, 0.0), goal=(3.5, 1.0),
                  time_limit_s=60.0)
    path = tmp_path / "open.json"
    save_scenario(sc, path)
    return sc, path


def emulator(sc, transport, **kwargs) -> RobotEmulator:
    return RobotEmulator(sc, transport, baudrate=BAUD, time_scale=SPEED, seed=1, lockstep=True,
                         **kwargs)


@pytest.mark.parametrize("transport", ["pty", "tcp"])
def test_drive_arrives_and_exits_0(open_floor, tmp_path, transport, capsys):
    sc, path = open_floor
    tr = PtyTransport(tmp_path / "robot") if transport == "pty" else TcpTransport()
    record = tmp_path / "drive.jsonl"
    with emulator(sc, tr) as emu:
        code = drive_cli.main(["--port", emu.address, "--baud", str(BAUD), "--goal", "3.5,1.0",
                               "--scenario", str(path), "--record", str(record)])
        pose = emu.robot.true_pose
        assert emu.wait_for(lambda e: e.stats.stops_received >= 1, HANG_S)  # the exit's STOP
    out = capsys.readouterr().out
    assert code == drive_cli.EXIT_ARRIVED, out
    assert math.hypot(pose.x_m - 3.5, pose.y_m - 1.0) < 0.5  # the true robot is there
    assert "arrived after" in out and "STOP sent" in out
    progress = [line for line in out.splitlines() if line.startswith("t ")]
    assert progress and "frames" in progress[-1] and "crc 0" in progress[-1]
    assert "robot: protocol v2" in out
    lines = record.read_text().splitlines()
    assert json.loads(lines[0])["format"] == "fusionnav-robot-recording"
    assert sum('"kind": "frame"' in line for line in lines) >= 20


def test_drive_time_limit_exits_3(open_floor, capsys):
    sc, path = open_floor
    with emulator(sc, TcpTransport()) as emu:
        code = drive_cli.main(["--port", emu.address, "--baud", str(BAUD), "--goal", "3.5,1.0",
                               "--scenario", str(path), "--time-limit", "1.0"])
        robot_time_s = emu.time_s
    assert code == drive_cli.EXIT_TIME_LIMIT
    assert "time limit 1 s reached" in capsys.readouterr().out
    assert robot_time_s < 5.0  # it stopped near 1 s of robot time, not at the goal


def test_drive_link_lost_exits_4(open_floor, capsys):
    sc, path = open_floor
    with emulator(sc, TcpTransport()) as emu:
        # Unplug one robot second into the drive (robot time, from the emulator's own loop).
        emu.on_cycle = lambda e: e.unplug() if e.time_s >= 1.0 and not e.stats.disconnects else None
        code = drive_cli.main(["--port", emu.address, "--baud", str(BAUD), "--goal", "3.5,1.0",
                               "--scenario", str(path)])
    assert code == drive_cli.EXIT_LINK_LOST
    assert "link lost" in capsys.readouterr().out


@pytest.mark.parametrize("argv, expect", [
    (["--port", "loop://", "--goal", "1"], "goal: expected X,Y"),
    (["--port", "loop://", "--goal", "1,nan"], "goal: must be finite"),
    (["--port", "loop://", "--goal", "1,1", "--time-limit", "-3"], "time-limit"),
    (["--port", "loop://", "--goal", "1,1", "--scenario", "/nonexistent.json"], "nonexistent"),
    (["--port", "loop://", "--goal", "1,1", "--telemetry", "10.0.0.1:5000"], "not a loopback"),
    (["--port", "loop://", "--goal", "1,1", "--record", "/no/such/dir/x.jsonl"], "record"),
])
def test_drive_bad_arguments_exit_2_with_one_line(argv, expect, capsys):
    assert drive_cli.main(argv) == drive_cli.EXIT_USAGE
    err = capsys.readouterr().err.strip()
    assert expect in err and len(err.splitlines()) == 1


def test_drive_with_no_robot_exits_4(capsys):
    code = drive_cli.main(["--port", "socket://127.0.0.1:9", "--goal", "1,1",
                           "--connect-timeout", "0.5", "--quiet"])
    assert code == drive_cli.EXIT_LINK_LOST
    assert "no sensor frame from the robot" in capsys.readouterr().out


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def default_sigint() -> None:
    """In the child before it starts: SIGINT as a terminal's foreground program has it. A test
    run started in the background by a non-interactive shell inherits SIGINT ignored, and
    Python then installs no KeyboardInterrupt handler: the Ctrl-C below would do nothing."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_sends_stop_and_exits_130_and_monitors_attach_and_detach(open_floor):
    """A separate `fusionnav drive` process: a monitor attaches to its telemetry, detaches,
    attaches again; Ctrl-C stops the robot (STOP reaches the emulator) and exits 130."""
    sc, path = open_floor
    # A wall across the whole floor at x = 6 m: the robot can never arrive, so the run is still
    # going when Ctrl-C comes, however long a machine takes to get there.
    far = Scenario(name="far", start=Pose2D(1.0, 1.0, 0.0), goal=(30.0, 1.0),
                   bounds_m=(0.0, 0.0, 40.0, 10.0), time_limit_s=600.0,
                   obstacles=[WallObstacle(6.0, 0.0, 6.0, 10.0, 0.2)])
    save_scenario(far, path)
    port = free_port()
    with emulator(far, TcpTransport()) as emu:
        proc = subprocess.Popen(
            [sys.executable, str(ROOT / "fusionnav_cli.py"), "drive", "--port", emu.address,
             "--baud", str(BAUD), "--goal", "30,1", "--scenario", str(path),
             "--telemetry", f"127.0.0.1:{port}"],
            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            env={**os.environ, "PYTHONPATH": str(ROOT)}, preexec_fn=default_sigint)
        try:
            assert emu.wait_for(lambda e: e.stats.commands_received >= 5 or proc.poll() is not None,
                                HANG_S), "the drive process never commanded the robot"
            assert proc.poll() is None, proc.communicate()
            for _attach in range(2):
                steps: queue.Queue = queue.Queue()
                hellos: queue.Queue = queue.Queue()
                client = TelemetryClient(f"127.0.0.1:{port}", on_step=steps.put,
                                         on_hello=hellos.put).start()
                assert hellos.get(timeout=HANG_S)["goal"] == [30.0, 1.0]
                got = [steps.get(timeout=HANG_S) for _ in range(3)]
                client.close()
                indices = [s.record.index for s in got]
                assert indices == sorted(indices) and len(set(indices)) == 3
                assert got[0].record.telemetry.grid_window.shape == (33, 33)
            stops = emu.stats.stops_received
            proc.send_signal(signal.SIGINT)
            out, err = proc.communicate(timeout=HANG_S)
            assert proc.returncode == drive_cli.EXIT_INTERRUPTED, (out, err)
            assert "interrupted; STOP sent" in out
            assert emu.wait_for(lambda e: e.stats.stops_received > stops, HANG_S)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()


# -- the telemetry stream ----------------------------------------------------------------------


def test_a_session_step_crosses_the_stream_unchanged(open_floor):
    sc, _ = open_floor
    sent: queue.Queue = queue.Queue()
    got: queue.Queue = queue.Queue()
    states: queue.Queue = queue.Queue()
    with emulator(sc, TcpTransport()) as emu, TelemetryServer(goal_xy=sc.goal) as server:
        client = TelemetryClient(server.address, on_step=got.put,
                                 on_state=lambda s, r: states.put(s)).start()

        def on_step(record):
            sent.put(record)
            server.publish_step(record)

        session = RobotSession(SerialLink(emu.address, BAUD),
                               Navigator(sc.nav_params(), method="paper", fusion="ekf"), sc.goal,
                               start_pose=sc.start, on_step=on_step,
                               on_state=server.publish_state)
        try:
            session.start()
            while True:  # skip steps published before the client was registered
                step = got.get(timeout=HANG_S)
                original = sent.get(timeout=HANG_S)
                while original.index < step.record.index:
                    original = sent.get(timeout=HANG_S)
                if original.index == step.record.index:
                    break
        finally:
            session.close()
            client.close()
    assert to_jsonable(step.record) == to_jsonable(original)
    tel, tel0 = step.record.telemetry, original.telemetry
    assert np.array_equal(tel.grid_window, tel0.grid_window)
    assert tel.grid_window.dtype == tel0.grid_window.dtype
    assert tel.pose == tel0.pose and step.record.frame == original.frame
    assert isinstance(step.record.frame.sonar_range_m, tuple)
    assert 0.0 <= step.latency_s < HANG_S
    assert "running" in list(states.queue)


def test_from_jsonable_refuses_unknown_types_and_fields():
    with pytest.raises(TelemetryError, match="unknown object type 'os.system'"):
        from_jsonable({"__type__": "os.system"})
    with pytest.raises(TelemetryError, match="Pose2D fields differ"):
        from_jsonable({"__type__": "Pose2D", "x_m": 1.0})
    with pytest.raises(TelemetryError, match="cannot send a set"):
        to_jsonable({1, 2})
    assert from_jsonable(to_jsonable(Pose2D(1.0, 2.0, math.inf))) == Pose2D(1.0, 2.0, math.inf)


def test_a_monitor_cannot_command_and_garbage_does_not_hurt_the_server():
    with TelemetryServer() as server:
        host, port = server.address.split(":")
        with socket.create_connection((host, int(port)), timeout=HANG_S) as sock:
            first = sock.makefile("rb").readline()
            assert json.loads(first)["format"] == "fusionnav-telemetry"
            # Bytes a monitor sends (even a valid STOP frame) mean nothing to the stream.
            sock.sendall(p.encode(p.Stop(), 0) + b"garbage\n" * 100)
            server.publish_state("running", "test")
            line = sock.makefile("rb").readline()
            assert json.loads(line)["state"] == "running"
        assert server.steps_published == 0


def test_a_client_refuses_a_stream_that_is_not_telemetry():
    states: queue.Queue = queue.Queue()
    with socket.socket() as srv:
        srv.bind(("127.0.0.1", 0))
        srv.listen(1)
        client = TelemetryClient(f"127.0.0.1:{srv.getsockname()[1]}",
                                 on_state=lambda s, r: states.put((s, r))).start()
        conn, _ = srv.accept()
        conn.sendall(b"HTTP/1.1 200 OK\r\n\r\n<html>\n")
        assert states.get(timeout=HANG_S) == ("detached", "not a FusionNav telemetry stream")
        conn.close()
        client.close()
    with pytest.raises(TelemetryError, match="cannot attach to 127.0.0.1:9"):
        TelemetryClient("127.0.0.1:9").start()


def test_a_client_that_never_reads_is_dropped_without_slowing_the_publisher(monkeypatch):
    import hardware.telemetry as telemetry

    monkeypatch.setattr(telemetry, "MAX_BACKLOG_BYTES", 50_000)
    with TelemetryServer() as server:
        host, port = server.address.split(":")
        sock = socket.create_connection((host, int(port)), timeout=HANG_S)
        try:
            sock.makefile("rb").readline()  # the header: the server has registered us
            for i in range(5000):  # up to 50 MB, far beyond any socket buffer; we never read
                server.publish_state("running", "x" * 10_000 + str(i))
                if server.clients_dropped:
                    break
            assert server.clients_dropped == 1 and server.client_count == 0
        finally:
            sock.close()
