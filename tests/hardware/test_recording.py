"""Recording files: write, load, replay (commands must match); bad files give clear errors."""

from __future__ import annotations

import json
import math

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


def write_recording(path, n=12, goal_change_at=None):
    params = NavParams()
    navigator = Navigator(params, method="vfh", fusion="ekf")
    recorder = SessionRecorder(path, params, "vfh", "ekf")
    navigator.reset(START, GOAL)
    recorder.write_reset(START, GOAL)
    commands = []
    for i, frame in enumerate(frames(n)):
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
    (lambda lines: lines[:-1] + [lines[-1][:30]], "line 14: not valid JSON"),
    (lambda lines: [lines[0].replace("fusionnav-robot-recording", "other")] + lines[1:],
     "line 1: format"),
    (lambda lines: [lines[0].replace('"version": 1', '"version": 9')] + lines[1:],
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
