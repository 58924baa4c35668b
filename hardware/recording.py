"""Record a robot session to JSON lines, and replay it through the navigator.

File layout (one JSON object per line, UTF-8):

    {"format": "fusionnav-robot-recording", "version": 2, "method": ..., "fusion": ...,
     "params": {<NavParams as nested objects>}, "navigator_seed": int | null,
     "network": {"w_hidden": [[...]], "b_hidden": [...], "w_out": [[...]], "b_out": [...]} | null}
    {"kind": "reset", "index": i, "pose": [x_m, y_m, heading_rad], "goal": [x_m, y_m]}
    {"kind": "frame", "index": i, "frame": {...SensorFrame...}, "command": {...MotionCommand...}}
    {"kind": "goal", "index": i, "goal": [x_m, y_m], "reset_pose": [x, y, h] | null}
    {"kind": "robot", "index": i, "robot": {<RobotParams>}, "reset_pose": [x, y, h],
     "gps_counter_clock_hz": float}   (the clock key is optional: absent = keep the one in force)

Ranges of math.inf are written as the string "inf" (strict JSON has no infinity). Events apply in
file order; "goal" and "robot" take effect before frame `index`. "network" holds the weights the
session's navigator used (null: a method without a network); JSON floats round-trip exactly, so a
custom network replays bit for bit. A "robot" event is the robot's own description (its HELLO)
replacing the robot section of the parameters: the navigator was rebuilt with it and restarted at
reset_pose. Version 1 files (no "network", no "robot" events) are still read; their network is
the one their params name.

The navigator is deterministic, so a replay feeds the recorded frames to a fresh navigator with
the recorded configuration, rebuilds the telemetry and checks every command matches the recorded
one.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, fields, replace
from typing import IO, Any

import numpy as np

from nav.neural import SteeringNetwork
from nav.params import (
    AgpmParams,
    LocalizationParams,
    NavParams,
    NetworkParams,
    RobotParams,
    SteeringParams,
    VfhParams,
)
from nav.types import MotionCommand, Pose2D, SensorFrame
from sim.engine import StepRecord

FORMAT = "fusionnav-robot-recording"
VERSION = 2
READABLE_VERSIONS = (1, 2)
_SECTIONS = {"robot": RobotParams, "vfh": VfhParams, "network": NetworkParams,
             "steering": SteeringParams, "agpm": AgpmParams, "localization": LocalizationParams}


class RecordingError(ValueError):
    """A recording cannot be read: "line N: field: why"."""


# ---------------------------------------------------------------------------------------------
# Value <-> JSON


def _range_out(value: float) -> float | str:
    return "inf" if value == math.inf else float(value)


def _range_in(value: Any, where: str) -> float:
    if value == "inf":
        return math.inf
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RecordingError(f"{where}: must be a number or \"inf\", got {value!r}")
    return float(value)


def _integer(value: Any, where: str) -> int:
    """An integer field (encoder ticks, GPS counts): ints only, never 1.5, true or Infinity."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise RecordingError(f"{where}: must be an integer, got {str(value)[:40]}")
    if not -(2**63) <= value < 2**63:  # counters are at most 64 bits wide
        raise RecordingError(f"{where}: must fit in 64 bits, got an integer of "
                             f"{len(str(abs(value)))} digits")
    return value


def check_frame_layout(frame: SensorFrame, robot: RobotParams, receivers: int,
                       where: str) -> None:
    """A frame must carry one reading per sensor of the robot in force (and per GPS receiver)."""
    for name, count in (("sonar_range_m", len(robot.sonar_angles_rad)),
                        ("sonar_valid", len(robot.sonar_angles_rad)),
                        ("ir_range_m", len(robot.ir_angles_rad)),
                        ("ir_valid", len(robot.ir_angles_rad)),
                        ("pir_detected", len(robot.pir_angles_rad))):
        got = len(getattr(frame, name))
        if got != count:
            raise RecordingError(f"{where}.{name}: has {got} readings, the robot has {count} "
                                 "sensors")
    if frame.gps_counts is not None and receivers and len(frame.gps_counts) != receivers:
        raise RecordingError(f"{where}.gps_counts: has {len(frame.gps_counts)} counts, the "
                             f"configuration has {receivers} receivers")


def frame_to_dict(frame: SensorFrame) -> dict[str, Any]:
    return {
        "time_s": frame.time_s, "ticks_left": frame.ticks_left, "ticks_right": frame.ticks_right,
        "sonar_range_m": [_range_out(r) for r in frame.sonar_range_m],
        "ir_range_m": [_range_out(r) for r in frame.ir_range_m],
        "sonar_valid": list(frame.sonar_valid), "ir_valid": list(frame.ir_valid),
        "pir_detected": list(frame.pir_detected),
        "compass_heading_rad": frame.compass_heading_rad,
        "gps_counts": None if frame.gps_counts is None else list(frame.gps_counts),
    }


_FRAME_KEYS = ("time_s", "ticks_left", "ticks_right", "sonar_range_m", "ir_range_m", "sonar_valid",
               "ir_valid", "pir_detected", "compass_heading_rad", "gps_counts")


def frame_from_dict(d: Any, where: str) -> SensorFrame:
    if not isinstance(d, dict):
        raise RecordingError(f"{where}: must be an object")
    for key in _FRAME_KEYS:  # report the first missing field in the documented order
        if key not in d:
            raise RecordingError(f"{where}.{key}: missing")
    try:
        gps = d["gps_counts"]
        time_s = _range_in(d["time_s"], f"{where}.time_s")
        if not math.isfinite(time_s):
            raise RecordingError(f"{where}.time_s: must be a finite number, got {time_s!r}")
        for key in ("ticks_left", "ticks_right"):
            _integer(d[key], f"{where}.{key}")
        if gps is not None:
            if not isinstance(gps, list):
                raise RecordingError(f"{where}.gps_counts: must be a list or null")
            for i, c in enumerate(gps):
                if c is not None:
                    _integer(c, f"{where}.gps_counts[{i}]")
        compass = d["compass_heading_rad"]
        if compass is not None and (isinstance(compass, bool)
                                    or not isinstance(compass, (int, float))
                                    or not math.isfinite(compass)):
            raise RecordingError(f"{where}.compass_heading_rad: must be a finite number or "
                                 f"null, got {compass!r}")
        for key in ("sonar_range_m", "ir_range_m", "sonar_valid", "ir_valid", "pir_detected"):
            if not isinstance(d[key], list):
                raise RecordingError(f"{where}.{key}: must be a list")
        return SensorFrame(
            time_s=time_s,
            ticks_left=int(d["ticks_left"]), ticks_right=int(d["ticks_right"]),
            sonar_range_m=tuple(_range_in(r, f"{where}.sonar_range_m") for r in d["sonar_range_m"]),
            ir_range_m=tuple(_range_in(r, f"{where}.ir_range_m") for r in d["ir_range_m"]),
            sonar_valid=tuple(bool(v) for v in d["sonar_valid"]),
            ir_valid=tuple(bool(v) for v in d["ir_valid"]),
            pir_detected=tuple(bool(v) for v in d["pir_detected"]),
            compass_heading_rad=(None if d["compass_heading_rad"] is None
                                 else float(d["compass_heading_rad"])),
            gps_counts=None if gps is None else tuple(None if c is None else int(c) for c in gps))
    except RecordingError:
        raise
    except (TypeError, ValueError, OverflowError) as exc:
        raise RecordingError(f"{where}: malformed ({exc})") from None


def command_to_dict(command: MotionCommand) -> dict[str, Any]:
    return asdict(command)


def command_from_dict(d: Any, where: str) -> MotionCommand:
    try:
        return MotionCommand(float(d["left_m_s"]), float(d["right_m_s"]), float(d["v_m_s"]),
                             float(d["omega_rad_s"]), bool(d.get("stop", False)))
    except KeyError as exc:
        raise RecordingError(f"{where}.{exc.args[0]}: missing") from None
    except (TypeError, ValueError, AttributeError, OverflowError):
        raise RecordingError(f"{where}: must be a motion command object") from None


def _tuplify(value: Any) -> Any:
    return tuple(_tuplify(v) for v in value) if isinstance(value, list) else value


def nav_params_to_dict(params: NavParams) -> dict[str, Any]:
    return asdict(params)


def _section_from_dict(cls: type, values: Any, where: str) -> Any:
    """One parameter section (a frozen dataclass) from an object; unknown fields are errors."""
    if not isinstance(values, dict):
        raise RecordingError(f"{where}: must be an object")
    known = {f.name for f in fields(cls)}
    for key in values:
        if key not in known:
            raise RecordingError(f"{where}.{key}: unknown field")
    try:
        return cls(**{k: _tuplify(v) for k, v in values.items()})
    except TypeError as exc:  # e.g. a field given the wrong kind of value for the constructor
        raise RecordingError(f"{where}: {exc}") from None


def _validated(params: NavParams, where: str) -> NavParams:
    try:
        params.validate()
    except ValueError as exc:
        raise RecordingError(f"{where}.{exc}") from None
    return params


def nav_params_from_dict(d: Any, where: str = "params") -> NavParams:
    """NavParams from nested objects; unknown sections/fields and invalid values are errors."""
    if not isinstance(d, dict):
        raise RecordingError(f"{where}: must be an object")
    sections = {}
    for name, values in d.items():
        cls = _SECTIONS.get(name)
        if cls is None:
            raise RecordingError(f"{where}.{name}: unknown section")
        sections[name] = _section_from_dict(cls, values, f"{where}.{name}")
    return _validated(NavParams(**sections), where)


def network_to_dict(network: SteeringNetwork | None) -> dict[str, Any] | None:
    if network is None:
        return None
    return {name: array.tolist() for name, array in network.weights().items()}


def network_from_dict(d: Any, where: str = "network") -> SteeringNetwork | None:
    """The recorded weights (None for null); shape and finiteness are checked by the network."""
    if d is None:
        return None
    if not isinstance(d, dict):
        raise RecordingError(f"{where}: must be an object or null")
    names = ("w_hidden", "b_hidden", "w_out", "b_out")
    unknown = sorted(set(d) - set(names))
    if unknown:
        raise RecordingError(f"{where}.{unknown[0]}: unknown field")
    missing = [n for n in names if n not in d]
    if missing:
        raise RecordingError(f"{where}.{missing[0]}: missing")
    try:
        arrays = [np.asarray(d[n], dtype=float) for n in names]
        return SteeringNetwork(*arrays, source=where)
    except (TypeError, ValueError) as exc:
        raise RecordingError(f"{where}: {exc}") from None


def _finite_number(value: Any) -> bool:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an integer too large for a float
        return False


def _pair(value: Any, where: str) -> tuple[float, float]:
    if (not isinstance(value, list) or len(value) != 2
            or not all(_finite_number(v) for v in value)):
        raise RecordingError(f"{where}: must be [x_m, y_m], got {str(value)[:60]}")
    return (float(value[0]), float(value[1]))


def _pose(value: Any, where: str) -> Pose2D:
    if (not isinstance(value, list) or len(value) != 3
            or not all(_finite_number(v) for v in value)):
        raise RecordingError(f"{where}: must be [x_m, y_m, heading_rad], got {str(value)[:60]}")
    return Pose2D(float(value[0]), float(value[1]), float(value[2]))


# ---------------------------------------------------------------------------------------------
# Writing


class SessionRecorder:
    """Appends a session to a JSON-lines file; flushes every line (a crash loses at most one)."""

    def __init__(self, path: str | os.PathLike, params: NavParams, method: str, fusion: str,
                 navigator_seed: int | None = None,
                 network: SteeringNetwork | None = None) -> None:
        self.path = os.fspath(path)
        self._file: IO[str] | None = open(self.path, "w", encoding="utf-8")  # noqa: SIM115
        self._write({"format": FORMAT, "version": VERSION, "method": method, "fusion": fusion,
                     "params": nav_params_to_dict(params), "navigator_seed": navigator_seed,
                     "network": network_to_dict(network)})
        self._index = 0

    def _write(self, obj: dict[str, Any]) -> None:
        if self._file is None:
            return
        self._file.write(json.dumps(obj, allow_nan=False) + "\n")
        self._file.flush()

    def write_reset(self, pose: Pose2D, goal_xy: tuple[float, float]) -> None:
        self._write({"kind": "reset", "index": self._index,
                     "pose": [pose.x_m, pose.y_m, pose.heading_rad], "goal": list(goal_xy)})

    def write_frame(self, index: int, frame: SensorFrame, command: MotionCommand) -> None:
        self._index = index + 1
        self._write({"kind": "frame", "index": index, "frame": frame_to_dict(frame),
                     "command": command_to_dict(command)})

    def write_goal(self, goal_xy: tuple[float, float], index: int,
                   reset_pose: Pose2D | None = None) -> None:
        pose = None if reset_pose is None else [reset_pose.x_m, reset_pose.y_m,
                                                reset_pose.heading_rad]
        self._write({"kind": "goal", "index": index, "goal": list(goal_xy), "reset_pose": pose})

    def write_robot(self, robot: RobotParams, index: int, reset_pose: Pose2D,
                    gps_counter_clock_hz: float | None = None) -> None:
        """The navigator was rebuilt for `robot` (the robot's HELLO) and reset at reset_pose."""
        event = {"kind": "robot", "index": index, "robot": asdict(robot),
                 "reset_pose": [reset_pose.x_m, reset_pose.y_m, reset_pose.heading_rad]}
        if gps_counter_clock_hz is not None:
            event["gps_counter_clock_hz"] = float(gps_counter_clock_hz)
        self._write(event)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


# ---------------------------------------------------------------------------------------------
# Reading and replay


@dataclass(frozen=True)
class Recording:
    method: str
    fusion: str
    params: NavParams
    navigator_seed: int | None
    events: tuple[dict[str, Any], ...]  # parsed: {"kind", "index", and typed values}
    network: SteeringNetwork | None = None  # the recorded weights (None: not recorded)
    warnings: tuple[str, ...] = ()  # e.g. a last line cut off by a crash (replayed without it)

    @property
    def frames(self) -> list[tuple[SensorFrame, MotionCommand]]:
        return [(e["frame"], e["command"]) for e in self.events if e["kind"] == "frame"]


def load_recording(path: str | os.PathLike) -> Recording:
    """Parse and validate a recording; RecordingError("line N: field: why") when malformed."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except IsADirectoryError:
        raise RecordingError(f"{os.path.basename(path)}: is a folder, not a recording") from None
    except OSError as exc:
        raise RecordingError(f"{os.fspath(path)}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise RecordingError(f"{os.fspath(path)}: not a UTF-8 text file") from None
    numbered = [(n, line) for n, line in enumerate(text.splitlines(), start=1) if line.strip()]
    if not numbered:
        raise RecordingError(f"{os.fspath(path)}: empty file, not a recording")
    warnings: list[str] = []
    objects = []
    for k, (n, line) in enumerate(numbered):
        try:
            obj = json.loads(line, parse_constant=_refuse_constant)
        except json.JSONDecodeError as exc:
            last = k == len(numbered) - 1
            if last and k > 0 and not text.endswith("\n"):
                # the recorder writes whole lines; a crash mid-write leaves only this one cut
                warnings.append(f"line {n}: cut off mid-line (the recording was interrupted); "
                                f"replaying up to line {numbered[k - 1][0]}")
                break
            raise RecordingError(f"line {n}: not valid JSON ({exc.msg}); "
                                 "the file may be truncated") from None
        except RecursionError:
            raise RecordingError(f"line {n}: JSON nested too deeply") from None
        except ValueError as exc:  # NaN / Infinity: the recorder writes strict JSON only
            raise RecordingError(f"line {n}: {exc}") from None
        if not isinstance(obj, dict):
            raise RecordingError(f"line {n}: must be a JSON object")
        objects.append((n, obj))
    header = objects[0][1]
    if header.get("format") != FORMAT:
        raise RecordingError(f"line 1: format: must be {FORMAT!r}, got {header.get('format')!r}")
    version = header.get("version")
    if isinstance(version, bool) or version not in READABLE_VERSIONS:
        raise RecordingError(f"line 1: version: {version!r} is not supported "
                             f"(this build reads versions "
                             f"{', '.join(str(v) for v in READABLE_VERSIONS)})")
    for key in ("method", "fusion"):
        if not isinstance(header.get(key), str):
            raise RecordingError(f"line 1: {key}: must be a string")
    params = nav_params_from_dict(header.get("params"), "line 1: params")
    seed = header.get("navigator_seed")
    if seed is not None and (not isinstance(seed, int) or seed < 0):
        raise RecordingError("line 1: navigator_seed: must be an integer >= 0 or null")
    network = network_from_dict(header.get("network"), "line 1: network")
    robot_params = params  # the parameters in force, as "robot" events replace the robot
    events = []
    for n, obj in objects[1:]:
        kind = obj.get("kind")
        where = f"line {n}"
        index = obj.get("index")
        if not isinstance(index, int) or index < 0:
            raise RecordingError(f"{where}: index: must be an integer >= 0")
        if kind == "frame":
            frame = frame_from_dict(obj.get("frame"), f"{where}: frame")
            check_frame_layout(frame, robot_params.robot,
                               len(robot_params.localization.gps_receivers_m), f"{where}: frame")
            events.append({"kind": kind, "index": index, "frame": frame,
                           "command": command_from_dict(obj.get("command"), f"{where}: command")})
        elif kind == "reset":
            events.append({"kind": kind, "index": index,
                           "pose": _pose(obj.get("pose"), f"{where}: pose"),
                           "goal": _pair(obj.get("goal"), f"{where}: goal")})
        elif kind == "goal":
            pose = obj.get("reset_pose")
            events.append({"kind": kind, "index": index,
                           "goal": _pair(obj.get("goal"), f"{where}: goal"),
                           "reset_pose": None if pose is None
                           else _pose(pose, f"{where}: reset_pose")})
        elif kind == "robot" and version >= 2:
            robot = _section_from_dict(RobotParams, obj.get("robot"), f"{where}: robot")
            changed = replace(robot_params, robot=robot)
            if "gps_counter_clock_hz" in obj:
                clock = obj["gps_counter_clock_hz"]
                if isinstance(clock, bool) or not isinstance(clock, (int, float)):
                    raise RecordingError(f"{where}: gps_counter_clock_hz: must be a number")
                changed = changed.replace_in("localization", gps_counter_clock_hz=float(clock))
            robot_params = _validated(changed, f"{where}: params")
            events.append({"kind": kind, "index": index, "params": robot_params,
                           "reset_pose": _pose(obj.get("reset_pose"), f"{where}: reset_pose")})
        else:
            raise RecordingError(f"{where}: kind: unknown event {kind!r}")
    if not any(e["kind"] == "reset" for e in events):
        raise RecordingError("recording: has no reset event (no start pose and goal)")
    return Recording(header["method"], header["fusion"], params, seed, tuple(events), network,
                     tuple(warnings))


def _refuse_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number in strict JSON (the recorder writes \"inf\")")


@dataclass(frozen=True)
class ReplayResult:
    records: list[StepRecord]  # one per recorded frame, telemetry rebuilt
    mismatches: list[int]  # frame indices whose replayed command differs from the recorded one

    @property
    def ok(self) -> bool:
        return not self.mismatches


def replay(recording: Recording, navigator=None, tolerance: float = 1e-12) -> ReplayResult:
    """Re-run the navigator on the recorded frames; compare commands (abs tolerance, m/s, rad/s).

    navigator: default a fresh nav.navigator.Navigator built from the recorded configuration
    (with the recorded network), rebuilt at each "robot" event. A navigator passed in cannot be
    rebuilt: a recording with "robot" events then raises RecordingError.
    """
    if navigator is not None and any(e["kind"] == "robot" for e in recording.events):
        raise RecordingError("recording: the robot described itself mid-session (a \"robot\" "
                             "event); replay it with navigator=None so it can be rebuilt")
    if navigator is None:
        navigator = _fresh_navigator(recording, recording.params)
    records: list[StepRecord] = []
    mismatches: list[int] = []
    goal_xy: tuple[float, float] | None = None
    for event in recording.events:
        kind = event["kind"]
        if kind == "reset":
            goal_xy = event["goal"]
            navigator.reset(event["pose"], goal_xy)
        elif kind == "goal":
            goal_xy = event["goal"]
            setter = getattr(navigator, "set_goal", None)
            if event["reset_pose"] is None and callable(setter):
                setter(goal_xy)
            else:
                navigator.reset(event["reset_pose"], goal_xy)
        elif kind == "robot":
            navigator = _fresh_navigator(recording, event["params"])
            if goal_xy is not None:  # before the first reset there is nothing to restart
                navigator.reset(event["reset_pose"], goal_xy)
        else:
            frame, recorded = event["frame"], event["command"]
            command, telemetry = navigator.step(frame)
            if not _same_command(command, recorded, tolerance):
                mismatches.append(event["index"])
            reached = bool(getattr(telemetry, "goal_reached", False))
            records.append(StepRecord(
                index=event["index"], time_s=frame.time_s, true_pose=None, frame=frame,
                command=command, telemetry=telemetry, human_positions=np.zeros((0, 2)),
                collided=False, collisions=0, outcome="success" if reached else "running",
                done=reached))
    return ReplayResult(records, mismatches)


def _fresh_navigator(recording: Recording, params: NavParams):
    from nav.navigator import Navigator

    rng = (None if recording.navigator_seed is None
           else np.random.default_rng(recording.navigator_seed))
    return Navigator(params, method=recording.method, fusion=recording.fusion,
                     network=recording.network, rng=rng)


def _same_command(a: MotionCommand, b: MotionCommand, tolerance: float) -> bool:
    return a.stop == b.stop and all(
        abs(getattr(a, name) - getattr(b, name)) <= tolerance
        for name in ("left_m_s", "right_m_s", "v_m_s", "omega_rad_s"))
