"""Property-based fuzzing of the inputs a user controls (issue 11): scenario files, ROS map
headers and command lines. Every case must end cleanly: exit status 0 or 2, never a traceback,
an error that is one line naming the file and the field (or the flag), within a wall-clock
deadline per case.

Sized to run in seconds in the normal suite. A longer run on demand:
    FUSIONNAV_FUZZ_EXAMPLES=2000 python -m pytest tests/sim/test_fuzz_inputs.py -q
(the number of cases per test; the default is DEFAULT_EXAMPLES).
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
from dataclasses import fields
from datetime import timedelta
from pathlib import Path

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import fusionnav_cli
from nav.params import NavParams, display_name
from nav.types import Pose2D
from sim.params import SimParams
from sim.rosmap import load_ros_map
from sim.scenario import (
    CircleObstacle,
    GpsReceiver,
    Human,
    PolygonObstacle,
    Scenario,
    ScenarioError,
    TrapPrefab,
    WallObstacle,
)
from sim.scenario_file import scenario_to_dict

DEFAULT_EXAMPLES = {"scenario": 40, "map": 60, "cli": 40}


def examples(kind: str) -> int:
    return int(os.environ.get("FUSIONNAV_FUZZ_EXAMPLES", DEFAULT_EXAMPLES[kind]))


FUZZ = dict(suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                   HealthCheck.data_too_large], print_blob=True)

HUGE_INT = 10**400  # an integer no float can hold
NASTY = [HUGE_INT, -HUGE_INT, 10**30, 1e308, -1e308, 1e9, 10**9, 0, -1, -0.0, 0.5, 3, True,
         False, None, "", "x", "\u0663", [], {}, [1, 2], [[0, 0]], {"type": "circle"},
         math.nan, math.inf, -math.inf]


def nasty_json() -> st.SearchStrategy:
    deep = st.integers(1, 60).map(lambda d: json.loads("[" * d + "]" * d))
    plausible = st.one_of(st.floats(0.0, 10.0), st.integers(0, 100))  # often in range: runs
    return st.one_of(plausible, plausible, st.sampled_from(NASTY), st.integers(), st.floats(),
                     deep, st.text(max_size=6), st.lists(st.floats(-20, 20), max_size=4))


# -- scenario files -----------------------------------------------------------------------------
def _params_dict(params) -> dict:
    out = {}
    for f in fields(params):
        if f.name == "gps_receivers_m":
            continue  # filled from gps_receivers
        value = getattr(params, f.name)
        if f.name.endswith("_rad"):
            value = ([math.degrees(v) for v in value] if isinstance(value, tuple)
                     else math.degrees(value))
        out[display_name(f.name)] = list(value) if isinstance(value, tuple) else value
    return out


def base_scenario() -> dict:
    """A valid scenario with one of everything and EVERY parameter written out, so the fuzzer
    reaches each of them."""
    sc = Scenario(
        name="fuzz", bounds_m=(0.0, 0.0, 10.0, 8.0),
        obstacles=[CircleObstacle(5.0, 4.0, 0.5), PolygonObstacle([(7, 1), (8, 1), (8, 2)]),
                   WallObstacle(2.0, 6.0, 4.0, 6.0, 0.1)],
        humans=[Human([(3.0, 1.0), (3.0, 3.0)], 0.5, "pingpong")],
        traps=[TrapPrefab("U", 7.5, 6.0, 0.0, 1.5, 1.0, 0.1)],
        gps_receivers=[GpsReceiver(0.5, 0.5), GpsReceiver(9.5, 0.5), GpsReceiver(5.0, 7.5)],
        start=Pose2D(1.0, 4.0, 0.0), goal=(9.0, 4.0), time_limit_s=0.3, method="paper")
    data = scenario_to_dict(sc)
    nav = NavParams()
    data["nav"] = {s: _params_dict(getattr(nav, s)) for s in
                   ("robot", "vfh", "network", "steering", "agpm", "localization")}
    data["sim"] = _params_dict(SimParams())
    return data


BASE = base_scenario()


def _paths(value, prefix=()) -> list[tuple]:
    out = [prefix] if prefix else []
    if isinstance(value, dict):
        for k, v in value.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(value, list) and len(value) <= 8:
        for i, v in enumerate(value):
            out += _paths(v, prefix + (i,))
    return out


PATHS = _paths(BASE)


@st.composite
def mutated_scenario(draw) -> tuple[dict, list[tuple]]:
    data = copy.deepcopy(BASE)
    touched = []
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(PATHS))
        parent = data
        try:
            for key in path[:-1]:
                parent = parent[key]
            op = draw(st.sampled_from(["replace", "replace", "replace", "delete", "extra"]))
            if op == "replace":
                parent[path[-1]] = draw(nasty_json())
            elif op == "delete":
                del parent[path[-1]]
            elif isinstance(parent, dict):
                parent["zz_unknown"] = 1
                path = path[:-1] + ("zz_unknown",)
        except (KeyError, IndexError, TypeError):
            continue  # an earlier mutation removed or replaced the container
        touched.append(path)
    return data, touched


FIELD_IN_ERROR = re.compile(r"^fusionnav run: error: fuzz\.json: (?P<field>[\w.\[\]]+): ")
FILE_LEVEL = re.compile(r"^fusionnav run: error: fuzz\.json: (JSON nested deeper|invalid JSON|"
                        r"must be an object)")


@settings(max_examples=examples("scenario"), deadline=timedelta(seconds=20), **FUZZ)
@given(case=mutated_scenario())
def test_any_mutated_scenario_runs_or_is_refused_naming_its_field(case, tmp_path_factory,
                                                                   capsys):
    data, touched = case
    folder = tmp_path_factory.mktemp("scenario")
    path = folder / "fuzz.json"
    path.write_text(json.dumps(data))  # NaN/Infinity written as JSON allows in Python
    code = fusionnav_cli.main(["run", str(path), "--time-limit", "0.2"])
    err = capsys.readouterr().err
    event(f"exit status {code}")  # --hypothesis-show-statistics: how many ran, how many refused
    assert "Traceback" not in err, err
    assert code in (0, 2), err
    if code == 0:
        return
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    line = lines[0]
    if FILE_LEVEL.match(line):
        return
    match = FIELD_IN_ERROR.match(line)
    assert match, f"no field named: {line}"
    top = re.split(r"[.\[]", match["field"])[0]
    # the field mutated, or what it contradicts: start/goal (bounds, obstacles), nav (radius)
    assert top in {str(p[0]) for p in touched} | {"start", "goal", "nav", "method"}, \
        (line, touched)


# -- ROS map headers ----------------------------------------------------------------------------
YAML_BASE = {"image": "m.pgm", "resolution": "0.1", "origin": "[0.0, 0.0, 0.0]", "negate": "0",
             "occupied_thresh": "0.65", "free_thresh": "0.196", "mode": "trinary"}
YAML_NASTY = ["1" + "0" * 400, "-1", "0", "nan", "inf", "1e400", "[1, 2]", "[", "[1, 2, 3]",
              "[0, 0, 1" + "0" * 400 + "]", "yes", "", "x", "m.png", "/", "0.5", "'q'", "2",
              "raw", "scale", "[nan, 0, 0]", "9" * 5000]
PGM_TOKENS = ["4", "0", "-3", "1" + "0" * 30, "65535", "65536", "256", "x", "4294967297"]


@st.composite
def map_files(draw) -> tuple[dict, bytes]:
    meta = dict(YAML_BASE)
    for _ in range(draw(st.integers(0, 3))):
        key = draw(st.sampled_from(sorted(YAML_BASE) + ["junk line"]))
        if draw(st.booleans()) and key in meta:
            del meta[key]
        else:
            meta[key] = draw(st.one_of(st.sampled_from(YAML_NASTY), st.text(max_size=8)))
    if draw(st.booleans()):  # a good 4 x 4 image: the header keys decide
        return meta, b"P5\n4 4\n255\n" + draw(st.binary(min_size=16, max_size=16))
    magic = draw(st.sampled_from([b"P5", b"P2", b"P6", b"\x89PNG\r\n\x1a\n", b""]))
    width, height, maxval = (draw(st.sampled_from(PGM_TOKENS)) for _ in range(3))
    header = magic + f"\n{width} {height}\n{maxval}\n".encode()
    if magic == b"P2":
        values = draw(st.lists(st.sampled_from(["0", "255", "7", "1" + "0" * 30, "-1", "q"]),
                               max_size=20))
        body = " ".join(values).encode()
    else:
        body = draw(st.binary(max_size=40))
    return meta, header + body


@settings(max_examples=examples("map"), deadline=timedelta(seconds=10), **FUZZ)
@given(case=map_files())
def test_any_mutated_map_loads_or_is_refused_naming_its_field(case, tmp_path_factory):
    meta, image = case
    folder = tmp_path_factory.mktemp("map")
    (folder / "m.pgm").write_bytes(image)
    text = "\n".join(f"{k}: {v}" if k != "junk line" else str(v) for k, v in meta.items())
    (folder / "m.yaml").write_text(text + "\n")
    try:
        layer = load_ros_map(folder / "m.yaml")
        event("loaded")
    except ScenarioError as exc:
        event("refused")
        message = str(exc)
        assert "\n" not in message and message.startswith("m.yaml: "), message
        assert exc.field, message  # names the key (or "line N") that is wrong
        return
    assert layer.occupied.ndim == 2 and layer.resolution_m > 0


# -- command lines ------------------------------------------------------------------------------
NUMBERS = ["0", "1", "-1", "0.5", "2", "nan", "inf", "-inf", "1e308", "1" + "0" * 30, "abc", "",
           "\u0663", "1,2", "3,4,5"]
FLAGS = {
    "run": {"--seed": NUMBERS, "--time-limit": NUMBERS + ["0.2"], "--robot-radius": NUMBERS,
            "--method": ["paper", "vfh", "paper,vfh", "nope", ""],
            "--fusion": ["ekf", "reset", "magic", "ekf,reset"],
            "--start": ["1,4,0", "-1,2", "nan,1,1", "1,1,1e400"], "--goal": ["9,4", "1"],
            "--goal-tolerance": NUMBERS, "--map": ["MAP", "MISSING", "FOLDER"],
            "--log": ["OUT", "FOLDER", "MISSING_DIR"], "--json": None},
    "batch": {"--seeds": ["1", "0-1", "2,3", "-1", "0-1000000000", "abc", "", "1" + "0" * 30,
                          "5-2"],
              "--methods": ["paper", "vfh,paper", "nope", ","], "--fusion": ["ekf", "x"],
              "--workers": ["1", "2", "0", "-3", "x", "1" + "0" * 30],
              "--time-limit": NUMBERS, "--robot-radius": NUMBERS,
              "--out": ["OUT", "FOLDER", "MISSING_DIR"], "--summary": None, "--resume": None,
              "--scheduler-timeout": NUMBERS},
    "train": {"--epochs": ["2", "0", "-1", "1e3", "10000001", "nan", "x"],
              "--learning-rate": NUMBERS, "--momentum": ["0.5", "1", "-0.1", "nan", "0"],
              "--seed": ["0", "-1", "1" + "0" * 30, "x"],
              "--training-set": ["MISSING", "FOLDER", "SCENARIO"],
              "--out": ["OUT_NPZ", "FOLDER", "MISSING_DIR"], "--json": None},
    "emulate": {"--baud": ["9600", "0", "-1", "nan", "1e9", "x"], "--speed": NUMBERS,
                "--drop": NUMBERS, "--flip": NUMBERS, "--delay-ms": NUMBERS,
                "--disconnect-after": NUMBERS, "--reconnect-after": NUMBERS,
                "--seed": NUMBERS, "--listen": ["127.0.0.1:0", "0.0.0.0:1", "x", "127.0.0.1:99999",
                                                "127.0.0.1:-1", "[::1]:0"],
                "--link": ["LINK", "FOLDER", "MISSING_DIR"], "--pty": None},
}
POSITIONAL = ["SCENARIO", "MISSING", "FOLDER", "DEEP", "MAP"]


@st.composite
def command_lines(draw) -> tuple[str, list[str]]:
    command = draw(st.sampled_from(sorted(FLAGS)))
    argv = [command]
    if command != "train" and draw(st.integers(0, 5)) > 0:
        argv.append(draw(st.sampled_from(POSITIONAL)))
    for _ in range(draw(st.integers(0, 4))):
        flag = draw(st.sampled_from(sorted(FLAGS[command]) + ["--bogus"]))
        argv.append(flag)
        values = FLAGS[command].get(flag)
        if values is not None:
            argv.append(draw(st.sampled_from(values)))
    if draw(st.integers(0, 9)) == 0:
        argv.insert(draw(st.integers(1, len(argv))), draw(st.sampled_from(["-", "--", "junk"])))
    return command, argv


def _materialise(argv: list[str], folder: Path) -> list[str]:
    from tests.sim.test_cli import write_open_scenario, write_tiny_map

    names = {"SCENARIO": lambda: str(write_open_scenario(folder / "open.json", 0.3)),
             "MAP": lambda: str(write_tiny_map(folder)),
             "MISSING": lambda: str(folder / "missing.json"),
             "FOLDER": lambda: str(folder),
             "DEEP": lambda: _deep(folder / "deep.json"),
             "OUT": lambda: str(folder / "out.csv"), "OUT_NPZ": lambda: str(folder / "w.npz"),
             "LINK": lambda: str(folder / "robot-link"),
             "MISSING_DIR": lambda: str(folder / "no" / "such" / "file")}
    return [names[a]() if a in names else a for a in argv]


def _deep(path: Path) -> str:
    path.write_text('{"format": "fusionnav-scenario", "x": ' + "[" * 5000 + "]" * 5000 + "}")
    return str(path)


@settings(max_examples=examples("cli"), deadline=timedelta(seconds=60), **FUZZ)
@given(case=command_lines())
def test_any_command_line_exits_0_or_2_with_one_line(case, tmp_path_factory, capsys,
                                                     monkeypatch):
    command, argv = case
    folder = tmp_path_factory.mktemp("cli")
    monkeypatch.setenv("FUSIONNAV_DATA_DIR", str(folder / "data"))
    real = _materialise(argv, folder)
    if command == "train":  # a valid default run trains 50 000 epochs: the fuzzed flags follow
        real[1:1] = ["--epochs", "2"]
    if command == "emulate":
        real += ["--duration", "0.05"]  # the last --duration wins: the emulator always stops
    if command == "batch" and "--out" not in real:
        real += ["--out", str(folder / "r.csv")]
    if command == "batch" and "--workers" not in real:
        real += ["--workers", "1"]
    code = fusionnav_cli.main(real)
    err = capsys.readouterr().err
    event(f"{command}: exit status {code}")
    assert "Traceback" not in err, (real, err)
    assert code in (0, 2), (real, err)
    if code == 0:
        return
    lines = [ln for ln in err.replace("\r", "\n").splitlines() if ln.strip()]
    last = lines[-1]
    assert last.startswith((f"fusionnav {command}: error:", "fusionnav: ")), (real, err)
    assert not any("rror" in ln for ln in lines[:-1]), (real, err)  # one error line
    flags = [a for a in real if a.startswith("-")]
    files = [Path(a).name for a in real if not a.startswith("-") and a]
    assert any(token in last for token in flags + files
               + ["required", "unrecognized", "subcommand", "expected one argument",
                  "not allowed with", "either a scenario"]), (real, last)
