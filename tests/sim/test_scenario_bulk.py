"""Big scenario files: obstacles read and checked in bulk (sim.scenario_file._plain_obstacles,
sim.scenario._obstacles_pass_in_bulk) give the objects and the errors of the one-by-one path,
and json_text lays a file out an obstacle a line."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from sim.errors import ScenarioError
from sim.scenario import (
    CircleObstacle,
    PolygonObstacle,
    Scenario,
    WallObstacle,
    _obstacles_pass_in_bulk,
    validate_scenario,
)
from sim.scenario_file import (
    _obstacle_from_dict,
    _plain_obstacles,
    json_text,
    load_scenario,
    save_scenario,
    scenario_to_dict,
)


def _many(n: int) -> list[dict]:
    """n obstacles of the three kinds, side by side along x (ints among the floats)."""
    out = []
    for i in range(n):
        x = 1.0 + 0.5 * i
        if i % 3 == 0:
            out.append({"type": "circle", "x_m": x, "y_m": 2, "radius_m": 0.1})
        elif i % 3 == 1:
            out.append({"type": "polygon", "points": [[x, 3.0], [x + 0.2, 3.0], [x + 0.2, 3.2],
                                                      [x, 3.2]]})
        else:
            out.append({"type": "wall", "x0_m": x, "y0_m": 4.0, "x1_m": x + 0.3, "y1_m": 4})
    return out


def _file(tmp_path, obstacles, text_edit=None):
    data = scenario_to_dict(Scenario(bounds_m=(0.0, 0.0, 200.0, 10.0)))
    data["obstacles"] = obstacles
    text = json.dumps(data)
    if text_edit is not None:
        text = text_edit(text)
    path = tmp_path / "big.json"
    path.write_text(text)
    return path


def test_bulk_read_builds_what_one_by_one_builds(tmp_path):
    obstacles = _many(300)
    assert _plain_obstacles(obstacles) is not None  # the bulk path is the one taken
    loaded = load_scenario(_file(tmp_path, obstacles)).obstacles
    one_by_one = [_obstacle_from_dict(d, f"obstacles[{i}]") for i, d in enumerate(obstacles)]
    assert loaded == one_by_one
    assert type(loaded[0].y_m) is float and loaded[0].y_m == 2.0  # an int in the file
    assert loaded[2].thickness_m == 0.1  # the default thickness
    assert loaded[1].points[2] == (1.7, 3.2)
    assert isinstance(loaded[1].points, list) and isinstance(loaded[1].points[0], tuple)


@pytest.mark.parametrize("index, change, message", [
    (150, {"radius_m": -1.0}, "obstacles[150].radius_m: must be > 0"),
    (150, {"x_m": True}, "obstacles[150].x_m: must be a number, got True"),
    (150, {"x_m": 10**400}, "obstacles[150].x_m: must be a finite number"),
    (150, {"x_m": 20_000.0}, "obstacles[150].x_m: must be <= 10000"),
    (150, {"colour": "red"}, "obstacles[150].colour: unknown field"),
    (151, {"points": [[0, 0], [1, 1], [0, 1], [1, 0]]},
     "obstacles[151].points: must form a simple polygon"),
    (151, {"points": [[0, 0, 0], [1, 1], [0, 1]]}, "obstacles[151].points[0]: must be a point"),
    (152, {"x1_m": 77.0, "y1_m": 4.0}, "obstacles[152]: wall must have nonzero length"),
    (152, {"thickness_m": 0.0}, "obstacles[152].thickness_m: must be > 0"),
])
def test_a_bad_obstacle_among_many_is_named(tmp_path, index, change, message):
    obstacles = _many(300)
    obstacles[index].update(change)
    with pytest.raises(ScenarioError, match=r"^big\.json: " + re.escape(message)):
        load_scenario(_file(tmp_path, obstacles))


def test_a_nan_literal_among_many_is_named(tmp_path):
    obstacles = _many(300)
    obstacles[99]["radius_m"] = 12345.678  # a marker replaced by the NaN literal below
    path = _file(tmp_path, obstacles, lambda text: text.replace("12345.678", "NaN"))
    with pytest.raises(ScenarioError, match=r"obstacles\[99\]\.radius_m: must be finite"):
        load_scenario(path)


def test_validation_of_many_in_memory_names_the_first_problem():
    good = [CircleObstacle(1.0 + i, 2.0, 0.1) for i in range(50)]
    sc = Scenario(bounds_m=(0.0, 0.0, 100.0, 10.0), obstacles=list(good))
    assert _obstacles_pass_in_bulk(sc.obstacles)
    validate_scenario(sc)
    # numpy numbers are numbers too (the one-by-one path accepts them)
    sc.obstacles[3] = CircleObstacle(np.float64(4.0), np.int64(2), np.float32(0.1))
    assert not _obstacles_pass_in_bulk(sc.obstacles)  # checked one by one
    validate_scenario(sc)
    sc.obstacles[7] = CircleObstacle(8.0, math.nan, 0.1)
    sc.obstacles[9] = CircleObstacle(8.0, 2.0, -0.1)
    with pytest.raises(ScenarioError, match=r"obstacles\[7\]\.y_m: must be finite"):
        validate_scenario(sc)
    sc.obstacles[7] = good[7]
    with pytest.raises(ScenarioError, match=r"obstacles\[9\]\.radius_m: must be > 0"):
        validate_scenario(sc)
    sc.obstacles[9] = WallObstacle(np.array([1.0, 2.0]), 0.0, 1.0, 0.0)
    with pytest.raises(ScenarioError, match=r"obstacles\[9\]\.x0_m: must be a number"):
        validate_scenario(sc)
    sc.obstacles[9] = PolygonObstacle([(0.0, 0.0), (1.0, 0.0)])
    with pytest.raises(ScenarioError, match=r"obstacles\[9\]\.points: must list at least 3"):
        validate_scenario(sc)


def test_json_text_layout_reads_back_the_same():
    value = {"name": "x", "bounds_m": [0.0, 0.0, 12.0, 10.0], "empty": {}, "none": [],
             "obstacles": [{"type": "circle", "x_m": 0.1, "y_m": 2.5, "radius_m": 1e-7},
                           {"type": "polygon", "points": [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]}],
             "nav": {"robot": {"radius_m": 0.25, "angles": [-10.0, 10.0]}}}
    text = json_text(value)
    assert json.loads(text) == value
    assert text.splitlines() == [
        "{",
        '  "name": "x",',
        '  "bounds_m": [0.0, 0.0, 12.0, 10.0],',
        '  "empty": {},',
        '  "none": [],',
        '  "obstacles": [',
        '    {"type": "circle", "x_m": 0.1, "y_m": 2.5, "radius_m": 1e-07},',
        '    {"type": "polygon", "points": [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]}',
        "  ],",
        '  "nav": {',
        '    "robot": {',
        '      "radius_m": 0.25,',
        '      "angles": [-10.0, 10.0]',
        "    }",
        "  }",
        "}",
    ]
    with pytest.raises(ValueError):
        json_text({"x": math.inf})
    with pytest.raises(TypeError, match="keys must be strings"):
        json_text({1: 2})


def test_a_saved_file_lists_an_obstacle_a_line(tmp_path):
    sc = Scenario(bounds_m=(0.0, 0.0, 200.0, 10.0),
                  obstacles=[_obstacle_from_dict(d, "o") for d in _many(30)])
    path = tmp_path / "s.json"
    save_scenario(sc, path)
    lines = path.read_text().splitlines()
    assert sum(line.lstrip().startswith('{"type": ') for line in lines) == 30
    assert load_scenario(path).obstacles == sc.obstacles
