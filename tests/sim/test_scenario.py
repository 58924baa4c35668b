"""Scenario model, JSON round trip, validation errors and the bundled library."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest

from nav.types import Pose2D
from sim.library import DEFAULT_FOLDER, write_library
from sim.rosmap import write_pgm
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
from sim.scenario_file import load_scenario, save_scenario, scenario_from_dict, scenario_to_dict
from sim.world import World


def _full() -> Scenario:
    sc = Scenario(
        name="t", description="all kinds", bounds_m=(0.0, 0.0, 12.0, 10.0),
        obstacles=[CircleObstacle(3.0, 3.0, 0.5), PolygonObstacle([(5, 5), (6, 5), (5.5, 6)]),
                   WallObstacle(8.0, 1.0, 8.0, 4.0, 0.15)],
        humans=[Human([(1.0, 8.0), (4.0, 8.0)], 0.7, "pingpong", 0.3)],
        traps=[TrapPrefab("box", 9.0, 7.0, 30.0, 2.0, 1.5, 0.1)],
        gps_receivers=[GpsReceiver(0.5, 0.5, 2.5), GpsReceiver(11.5, 0.5, 2.4),
                       GpsReceiver(6.0, 9.5, 2.6)],
        start=Pose2D(1.0, 1.0, math.radians(45.0)), goal=(11.0, 9.0), goal_tolerance_m=0.4,
        time_limit_s=90.0, method="vfh", fusion="reset")
    sc.nav = sc.nav.replace_in("robot", radius_m=0.25, pir_fov_rad=math.radians(70.0))
    sc.nav = sc.nav.replace_in("vfh", threshold=300.0)
    sc.sim = type(sc.sim)(gps_rate_hz=1.0, compass_bias_rad=math.radians(-1.5))
    return sc


def test_round_trip(tmp_path):
    sc = _full()
    save_scenario(sc, tmp_path / "a.json")
    loaded = load_scenario(tmp_path / "a.json")
    assert loaded == sc
    data = json.loads((tmp_path / "a.json").read_text())
    # Only fields that differ from the defaults; radians written as degrees.
    assert data["nav"] == {"robot": {"radius_m": 0.25, "pir_fov_deg": 70.0},
                           "vfh": {"threshold": 300.0}}
    assert data["sim"] == {"compass_bias_deg": -1.5, "gps_rate_hz": 1.0}
    assert data["start"] == {"x_m": 1.0, "y_m": 1.0, "heading_deg": 45.0}
    assert not list(tmp_path.glob("*.tmp"))  # atomic write leaves no temp file


def test_deepcopy_snapshot_is_independent():
    sc = _full()
    snap = copy.deepcopy(sc)
    sc.obstacles[0].radius_m = 0.9
    assert snap != sc and snap.obstacles[0].radius_m == 0.5


def test_nav_params_gets_receivers():
    nav = _full().nav_params()
    assert nav.localization.gps_receivers_m == ((0.5, 0.5, 2.5), (11.5, 0.5, 2.4),
                                                (6.0, 9.5, 2.6))
    assert nav.robot.radius_m == 0.25


def _base() -> dict:
    return scenario_to_dict(_full())


def _write(tmp_path: Path, data, name="bad.json") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["obstacles"][0].update(radius_m=-1.0), "obstacles[0].radius_m: must be > 0"),
    (lambda d: d["obstacles"][0].update(radius_m=1e9), "obstacles[0].radius_m: must be <= 1000"),
    (lambda d: d["obstacles"][0].update(radius_m="big"), "obstacles[0].radius_m: must be a num"),
    (lambda d: d["obstacles"][0].update(colour="red"), "obstacles[0].colour: unknown field"),
    (lambda d: d["obstacles"][1].update(points=[[0, 0], [1, 1], [0, 1], [1, 0]]),
     "obstacles[1].points: must form a simple polygon"),
    (lambda d: d["obstacles"][2].update(type="blob"), "obstacles[2].type: must be circle"),
    (lambda d: d["humans"][0].update(mode="run"), "humans[0].mode: must be one of"),
    (lambda d: d["humans"][0].update(path=[]), "humans[0].path: must list at least 1 point"),
    (lambda d: d["traps"][0].update(kind="W"), "traps[0].kind: must be one of"),
    (lambda d: d.update(bounds_m=[10, 0, 0, 10]), "bounds_m: must satisfy xmin < xmax"),
    (lambda d: d.update(version=2), "version 2 is newer than this FusionNav supports (1)"),
    (lambda d: d.update(format="other"), "format: must be 'fusionnav-scenario'"),
    (lambda d: d.update(extra=1), "extra: unknown field"),
    (lambda d: d.pop("goal"), "goal: missing"),
    (lambda d: d["goal"].update(x_m=99.0), "goal: (99, 9) lies outside bounds_m"),
    (lambda d: d.update(nav={"robot": {"radius_m": 0.0}}), "nav.robot.radius_m: must be"),
    (lambda d: d.update(nav={"robot": {"pir_fov_rad": 1.0}}), "nav.robot.pir_fov_rad: unknown"),
    (lambda d: d.update(nav={"engine": {}}), "nav.engine: unknown section"),
    (lambda d: d.update(nav={"localization": {"gps_receivers_m": []}}),
     "nav.localization.gps_receivers_m: unknown field"),
    (lambda d: d.update(sim={"gps_rate_hz": 0.0}), "sim.gps_rate_hz: must be a number in (0, 1000]"),
    (lambda d: d.update(sim={"physics_substeps": 2.5}), "sim.physics_substeps: must be an int"),
    (lambda d: d.update(fusion="magic"), "fusion: must be one of"),
    (lambda d: d.update(method_params=[]), "method_params: must be an object, got list"),
    (lambda d: d.update(method_params={"nope": {}}), "method_params.nope: unknown method 'nope'"),
    (lambda d: d.update(method_params={"vfh": {}}), "method_params.vfh: vfh has no parameters"),
    (lambda d: d.update(method_params={"paper": {"brake": 1}}),
     "method_params.paper.brake: unknown field"),
    (lambda d: d.update(method_params={"paper": {"brake_straight": 1}}),
     "method_params.paper.brake_straight: must be true or false, got 1"),
    (lambda d: d.update(method_params={"paper": {"human_speed": {"enabled": "no"}}}),
     "method_params.paper.human_speed.enabled: must be true or false"),
    (lambda d: d.update(method_params={"paper": {"human_speed": {"hold_s": -1.0}}}),
     "method_params.paper: human_speed.hold_s: must be"),
    (lambda d: d.update(method_params={"paper": {"human_speed": 3}}),
     "method_params.paper.human_speed: must be an object, got int"),
])
def test_bad_values_name_file_and_field(tmp_path, mutate, message):
    data = _base()
    mutate(data)
    path = _write(tmp_path, data, "fig11.json")
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert str(err.value).startswith("fig11.json: ")
    assert message in str(err.value)


def test_nan_rejected(tmp_path):
    text = json.dumps(_base()).replace('"radius_m": 0.5', '"radius_m": NaN')
    with pytest.raises(ScenarioError, match=r"obstacles\[0\].radius_m: must be finite"):
        load_scenario(_write(tmp_path, text))


def test_truncated_json_gives_line_and_column(tmp_path):
    text = json.dumps(_base(), indent=2)
    with pytest.raises(ScenarioError, match=r"bad.json: invalid JSON at line \d+, column \d+"):
        load_scenario(_write(tmp_path, text[: len(text) // 2]))


def test_from_dict_without_file_and_defaults():
    data = {"format": "fusionnav-scenario", "version": 1, "name": "m",
            "bounds_m": [0, 0, 4, 3], "start": {"x_m": 1, "y_m": 1, "heading_deg": 90},
            "goal": {"x_m": 3, "y_m": 2}}
    sc = scenario_from_dict(data)
    assert sc.start == Pose2D(1.0, 1.0, math.pi / 2)
    assert (sc.goal_tolerance_m, sc.time_limit_s, sc.method, sc.fusion) == (0.3, 120.0,
                                                                            "paper", "ekf")
    assert sc.obstacles == [] and sc.raster is None and sc.gps_receivers == []
    data["start"]["heading_deg"] = "north"
    with pytest.raises(ScenarioError, match=r"^start.heading_deg: must be a number"):
        scenario_from_dict(data)


def test_missing_file_and_wrong_top_type(tmp_path):
    with pytest.raises(ScenarioError, match="nope.json: file not found"):
        load_scenario(tmp_path / "nope.json")
    with pytest.raises(ScenarioError, match="must be an object"):
        load_scenario(_write(tmp_path, "[1, 2]"))


def test_save_rejects_invalid_and_keeps_old_file(tmp_path):
    path = tmp_path / "keep.json"
    save_scenario(_full(), path)
    before = path.read_text()
    bad = _full()
    bad.obstacles[0].radius_m = math.nan
    with pytest.raises(ScenarioError, match="keep.json: obstacles.0..radius_m: must be finite"):
        save_scenario(bad, path)
    assert path.read_text() == before


def test_raster_reference_is_relative(tmp_path):
    maps = tmp_path / "maps"
    maps.mkdir()
    write_pgm(maps / "m.pgm", np.array([[254, 0], [254, 254]], dtype=np.uint8))
    (maps / "m.yaml").write_text("image: m.pgm\nresolution: 0.5\norigin: [0.0, 0.0, 0.0]\n")
    data = _base()
    data["raster"] = {"ros_map": "maps/m.yaml"}
    path = _write(tmp_path, data, "s.json")
    sc = load_scenario(path)
    assert sc.raster is not None and sc.raster.occupied.tolist() == [[False, False],
                                                                     [False, True]]
    out = tmp_path / "sub"
    out.mkdir()
    save_scenario(sc, out / "copy.json")
    assert json.loads((out / "copy.json").read_text())["raster"] == {"ros_map": "../maps/m.yaml"}
    assert load_scenario(out / "copy.json") == sc
    data["raster"] = {"ros_map": "maps/missing.yaml"}
    with pytest.raises(ScenarioError, match="s.json: raster.ros_map: missing.yaml: file not found"):
        load_scenario(_write(tmp_path, data, "s.json"))


def test_library_files_load_and_compile(tmp_path):
    files = sorted(DEFAULT_FOLDER.glob("*.json"))
    names = {f.stem for f in files}
    assert {"fig11_obstacle", "fig12_human_obstacle", "fig7_trap", "corridor", "furnished_room",
            "cluttered_field", "walking_humans", "default", "barn_example"} <= names
    for f in files:
        sc = load_scenario(f)
        assert len(sc.gps_receivers) >= 3 and all(2.0 <= r.height_m <= 3.0
                                                  for r in sc.gps_receivers)
        world = World.from_scenario(sc)
        # Start and goal are free for the default robot radius.
        assert not world.circle_collides((sc.start.x_m, sc.start.y_m), sc.nav.robot.radius_m)
        assert not world.circle_collides(sc.goal, sc.nav.robot.radius_m)
    # The generator reproduces the committed files exactly.
    write_library(tmp_path)
    for f in files:
        assert (tmp_path / f.name).read_text() == f.read_text()


def test_method_params_load_save_and_reach_the_navigator(tmp_path):
    from nav.methods.human_brake import PaperParams
    from nav.methods.human_speed import HumanSpeedParams
    from nav.methods.paper_star import PaperStarParams
    from sim.engine import Simulation

    data = _base()
    data["method_params"] = {"paper": {"human_speed": {"enabled": False}},
                             "paper*": {"human_speed": {"hold_s": 0.5}, "follow_path": False}}
    sc = load_scenario(_write(tmp_path, data, "params.json"))
    literal = PaperParams(human_speed=HumanSpeedParams(enabled=False))
    assert sc.method_params == {
        "paper": literal,
        "paper*": PaperStarParams(human_speed=HumanSpeedParams(hold_s=0.5), follow_path=False)}
    # saved as the changed fields only, nested; loads back equal
    out = scenario_to_dict(sc)
    assert out["method_params"] == {"paper": {"human_speed": {"enabled": False}},
                                    "paper*": {"follow_path": False,
                                               "human_speed": {"hold_s": 0.5}}}
    assert scenario_from_dict(json.loads(json.dumps(out))).method_params == sc.method_params
    assert "method_params" not in scenario_to_dict(scenario_from_dict(_base()))
    # the simulation hands the scenario's method its own parameters, the others their defaults
    assert Simulation(sc, method="paper").navigator._method.method_params == literal
    assert Simulation(sc, method="paper").navigator._method._human_brake is None
    assert Simulation(sc, method="dwa").navigator._method.method_params == \
        Simulation(scenario_from_dict(_base()), method="dwa").navigator._method.method_params
