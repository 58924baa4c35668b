"""Recordings damaged the way real files are: cut by a crash, blank lines, Infinity, a frame
that does not match the robot (issue 11, item 8)."""

from __future__ import annotations

import json

import pytest

from hardware.recording import RecordingError, load_recording, replay
from tests.hardware.test_recording import write_recording


def test_a_last_line_cut_by_a_crash_replays_up_to_the_line_before(tmp_path):
    path = tmp_path / "run.jsonl"
    commands = write_recording(path, n=12)
    text = path.read_text()
    lines = text.splitlines()
    assert len(lines) == 14  # header, reset, 12 frames
    path.write_text(text[: len(text) - 1 - len(lines[-1]) // 2])  # half of line 14, no "\n"
    recording = load_recording(path)
    assert recording.warnings == ("line 14: cut off mid-line (the recording was interrupted); "
                                  "replaying up to line 13",)
    assert len(recording.frames) == 11
    result = replay(recording)
    assert result.ok and len(result.records) == 11
    assert [r.command for r in result.records] == commands[:11]


def test_blank_lines_are_skipped(tmp_path):
    path = tmp_path / "run.jsonl"
    write_recording(path, n=4)
    lines = path.read_text().splitlines()
    path.write_text("\n".join([lines[0], "", "   "] + lines[1:]) + "\n\n")
    recording = load_recording(path)
    assert not recording.warnings and len(recording.frames) == 4
    assert replay(recording).ok


def _with_frame_change(path, change) -> None:
    lines = path.read_text().splitlines()
    obj = json.loads(lines[3])
    change(obj["frame"])
    lines[3] = json.dumps(obj)  # json.dumps writes Infinity for float("inf"): what a probe does
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize(("change", "message"), [
    (lambda f: f.update(ticks_left=float("inf")), r"line 4: Infinity is not a number in strict"),
    (lambda f: f.update(ticks_left=1.5), r"line 4: frame.ticks_left: must be an integer"),
    (lambda f: f.update(ticks_left=10**400), r"line 4: frame.ticks_left: must fit in 64 bits"),
    (lambda f: f.update(sonar_range_m=[1.0]),
     r"line 4: frame.sonar_range_m: has 1 readings, the robot has 8 sensors"),
    (lambda f: f.update(pir_detected=[True, False, True]),
     r"line 4: frame.pir_detected: has 3 readings, the robot has 2 sensors"),
    (lambda f: f.update(time_s="inf"), r"line 4: frame.time_s: must be a finite number"),
    (lambda f: f.update(compass_heading_rad=True), r"line 4: frame.compass_heading_rad"),
])
def test_bad_frames_name_the_line_and_field(tmp_path, change, message):
    path = tmp_path / "run.jsonl"
    write_recording(path, n=4)
    _with_frame_change(path, change)
    with pytest.raises(RecordingError, match=message):
        load_recording(path)


def test_a_cut_header_is_not_a_recording(tmp_path):
    path = tmp_path / "run.jsonl"
    path.write_text('{"format": "fusionnav-robot-rec')
    with pytest.raises(RecordingError, match="line 1: not valid JSON"):
        load_recording(path)
