"""Recording files: write, load, replay (commands must match); bad files give clear errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hardware.recording import (
    RecordingError,
    SessionRecorder,
    frame_from_dict,
    frame_to_dict,
    load_recording,
    nav_params_from_dict,
    replay,
)
from nav.navigator import Navigator
from nav.neural import SteeringNetwork
from nav.params import NavParams
from nav.types import Pose2D, SensorFrame

START = Pose2D(1.0, 2.0, 0.0)
GOAL = (5.0, 2.0)


def frames(n: int) -> list[SensorFrame]:
    """A robot creeping forward toward a wall that gets nearer (ranges shrink 0.05 m a step)."""
    out = []
    for k in range(n):
        ticks = 300 * k  # about 0.1 m per step with the default geometry
        front = 2.5 - 0.05 * k
        sonar = (math.inf, math.inf, 3.0, front + 0.2, front, front + 0.2, math.inf, math.inf)
        out.append(SensorFrame(0.1 * k, ticks, ticks, sonar, (math.inf,) * 8,
                               compass_heading_rad=0.0,
                               gps_counts=(5000, None, 7000) if k % 5 == 0 else None))
    return out


def write_recording(path, n=12, goal_change_at=None, method="vfh", network=None, stream=None):
    """Record a session of `stream` (default frames(n)) as RobotSession would; its commands."""
    params = NavParams()
    navigator = Navigator(params, method=method, fusion="ekf", network=network)
    recorder = SessionRecorder(path, params, method, "ekf", network=navigator.network)
    navigator.reset(START, GOAL)
    recorder.write_reset(START, GOAL)
    commands = []
    for i, frame in enumerate(frames(n) if stream is None else stream):
        if i == goal_change_at:
            navigator.set_goal((5.0, 4.0))
            recorder.write_goal((5.0, 4.0), i)
        command, _ = navigator.step(frame)
        recorder.write_frame(i, frame, command)
        commands.append(command)
    recorder.close()
    return commands


def test_round_trip_and_replay_rebuilds_telemetry(tmp_path):
    path = tmp_path / "run.jsonl"
    commands = write_recording(path, goal_change_at=6)
    recording = load_recording(path)
    assert [c for _, c in recording.frames] == commands
    assert recording.frames[0][0].sonar_range_m[0] == math.inf  # "inf" survives strict JSON
    assert "Infinity" not in path.read_text()
    result = replay(recording)
    assert result.ok
    assert [r.command for r in result.records] == commands
    assert result.records[5].telemetry.goal == GOAL
    assert result.records[6].telemetry.goal == (5.0, 4.0)


def test_replay_reports_commands_that_do_not_match(tmp_path):
    path = tmp_path / "run.jsonl"
    write_recording(path)
    lines = path.read_text().splitlines()
    tampered = json.loads(lines[5])
    assert tampered["kind"] == "frame"
    tampered["command"]["left_m_s"] += 0.01
    lines[5] = json.dumps(tampered)
    path.write_text("\n".join(lines) + "\n")
    result = replay(load_recording(path))
    assert result.mismatches == [tampered["index"]]
    assert not result.ok


def test_frame_dict_round_trip_is_exact():
    frame = frames(6)[5]
    assert frame_from_dict(json.loads(json.dumps(frame_to_dict(frame))), "f") == frame


@pytest.mark.parametrize("mutate, message", [
    # a cut line in the middle is damage, not a crash (a crash cuts only the last line)
    (lambda lines: lines[:5] + [lines[5][:30]] + lines[6:], "line 6: not valid JSON"),
    (lambda lines: [lines[0].replace("fusionnav-robot-recording", "other")] + lines[1:],
     "line 1: format"),
    (lambda lines: [lines[0].replace('"version": 2', '"version": 9')] + lines[1:],
     "line 1: version"),
    (lambda lines: [lines[0]] + lines[2:], "no reset event"),
    (lambda lines: lines[:3] + [json.dumps({"kind": "teleport", "index": 3})],
     "line 4: kind"),
    (lambda lines: lines[:2] + [json.dumps({"kind": "frame", "index": 0, "frame": {},
                                            "command": {}})], "line 3: frame.time_s: missing"),
    (lambda lines: [], "empty file"),
])
def test_bad_recordings_name_the_problem(tmp_path, mutate, message):
    path = tmp_path / "run.jsonl"
    write_recording(path)
    path.write_text("\n".join(mutate(path.read_text().splitlines())))
    with pytest.raises(RecordingError, match=message):
        load_recording(path)


def test_missing_file_and_bad_params_are_clear(tmp_path):
    with pytest.raises(RecordingError, match="cannot read"):
        load_recording(tmp_path / "nope.jsonl")
    with pytest.raises(RecordingError, match=r"params\.vfh\.nonsense: unknown field"):
        nav_params_from_dict({"vfh": {"nonsense": 1}})
    with pytest.raises(RecordingError, match=r"params\.vfh\.window_cells"):
        nav_params_from_dict({"vfh": {"window_cells": 4}})
    params = NavParams().replace_in("vfh", threshold=321.0)
    from dataclasses import asdict

    assert nav_params_from_dict(json.loads(json.dumps(asdict(params)))) == params


def wall_frames(n: int) -> list[SensorFrame]:
    """A robot standing 0.5 m before a wall: the network is consulted every step."""
    sonar = (math.inf, math.inf, 0.9, 0.6, 0.5, 0.6, 0.9, math.inf)
    return [SensorFrame(0.1 * k, 0, 0, sonar, (math.inf,) * 8, compass_heading_rad=0.0)
            for k in range(n)]


def test_a_custom_network_is_recorded_and_replays_bit_for_bit(tmp_path):
    custom = SteeringNetwork.initial(np.random.default_rng(7))  # turns left where the shipped
    path = tmp_path / "run.jsonl"                                # network turns right
    commands = write_recording(path, method="vfh-nn", network=custom, stream=wall_frames(8))
    recording = load_recording(path)
    for name, array in custom.weights().items():
        assert np.array_equal(recording.network.weights()[name], array)
    result = replay(recording)
    assert result.ok and [r.command for r in result.records] == commands
    assert commands[-1].omega_rad_s > 0.0  # the custom network's left turn
    # The same file without its weights replays with the shipped network: every command the
    # network shaped (a turn; the first steps see no wall yet in the grid) differs.
    lines = path.read_text().splitlines()
    header = json.loads(lines[0])
    header["network"] = None
    path.write_text("\n".join([json.dumps(header)] + lines[1:]) + "\n")
    turned = [i for i, c in enumerate(commands) if c.omega_rad_s != 0.0]
    assert len(turned) >= 4
    assert replay(load_recording(path)).mismatches == turned


def test_version_1_recordings_still_load_and_replay(tmp_path):
    path = tmp_path / "run.jsonl"
    commands = write_recording(path)
    lines = path.read_text().splitlines()
    header = json.loads(lines[0])
    del header["network"]
    header["version"] = 1
    path.write_text("\n".join([json.dumps(header)] + lines[1:]) + "\n")
    recording = load_recording(path)
    assert recording.network is None
    assert [r.command for r in replay(recording).records] == commands


@pytest.mark.parametrize("network, message", [
    ({"w_hidden": [[0.0] * 10] * 4, "b_hidden": [0.0] * 5, "w_out": [[0.0] * 5] * 8,
      "b_out": [0.0] * 8}, "line 1: network.*w_hidden"),
    ({"w_hidden": [[0.0] * 10] * 5, "b_hidden": [0.0] * 5, "w_out": [[0.0] * 5] * 8},
     r"line 1: network\.b_out: missing"),
    ([1, 2], "line 1: network: must be an object or null"),
])
def test_bad_recorded_networks_name_the_problem(tmp_path, network, message):
    path = tmp_path / "run.jsonl"
    write_recording(path)
    lines = path.read_text().splitlines()
    header = json.loads(lines[0])
    header["network"] = network
    path.write_text("\n".join([json.dumps(header)] + lines[1:]) + "\n")
    with pytest.raises(RecordingError, match=message):
        load_recording(path)


def test_robot_events_rebuild_the_navigator_and_bad_ones_are_named(tmp_path):
    from dataclasses import asdict, replace

    path = tmp_path / "run.jsonl"
    params = NavParams()
    wide = replace(params.robot, wheelbase_m=params.robot.wheelbase_m * 1.25)
    recorder = SessionRecorder(path, params, "vfh", "ekf")
    recorder.write_robot(wide, 0, START)
    recorder.write_reset(START, GOAL)
    navigator = Navigator(replace(params, robot=wide), method="vfh", fusion="ekf")
    navigator.reset(START, GOAL)
    for i, frame in enumerate(frames(6)):
        recorder.write_frame(i, frame, navigator.step(frame)[0])
    recorder.close()
    recording = load_recording(path)
    assert recording.events[0]["params"].robot == wide
    assert replay(recording).ok
    with pytest.raises(RecordingError, match="a .robot. event"):
        replay(recording, navigator=Navigator(params, method="vfh", fusion="ekf"))
    lines = path.read_text().splitlines()
    bad = json.loads(lines[1])
    bad["robot"] = dict(asdict(wide), wheelbase_m=-1.0)
    path.write_text("\n".join([lines[0], json.dumps(bad)] + lines[2:]) + "\n")
    with pytest.raises(RecordingError, match=r"line 2: params\.robot\.wheelbase_m"):
        load_recording(path)


def test_a_robot_event_carries_the_gps_clock_the_hello_announced(tmp_path):
    """The frames' GPS counts become ranges with this clock (r = count x 340 / CL), so a replay
    must use the robot's clock, not the configured one; an event without it keeps the old."""
    path = tmp_path / "run.jsonl"
    params = NavParams()
    recorder = SessionRecorder(path, params, "vfh", "ekf")
    recorder.write_robot(params.robot, 0, START, gps_counter_clock_hz=2_000_000)
    recorder.write_robot(params.robot, 0, START)
    recorder.write_reset(START, GOAL)
    recorder.close()
    first, second = load_recording(path).events[:2]
    assert first["params"].localization.gps_counter_clock_hz == 2_000_000.0
    assert second["params"].localization.gps_counter_clock_hz == 2_000_000.0  # kept
    lines = path.read_text().splitlines()
    bad = json.loads(lines[1])
    bad["gps_counter_clock_hz"] = "fast"
    path.write_text("\n".join([lines[0], json.dumps(bad)] + lines[2:]) + "\n")
    with pytest.raises(RecordingError, match="line 2: gps_counter_clock_hz: must be a number"):
        load_recording(path)
    bad["gps_counter_clock_hz"] = 0
    path.write_text("\n".join([lines[0], json.dumps(bad)] + lines[2:]) + "\n")
    with pytest.raises(RecordingError, match="gps_counter_clock_hz"):
        load_recording(path)
