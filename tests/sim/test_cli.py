"""`fusionnav run`: --json, --log, --map on a tiny PGM written here, and bad input -> exit 2."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from nav.types import Pose2D
from sim.cli import LOG_COLUMNS, parse_floats, parse_seeds, run_main
from sim.map_scenario import MapTask, auto_gps_receivers, scenario_from_map
from sim.metrics import METRIC_NAMES
from sim.scenario import CircleObstacle, Scenario
from sim.scenario_file import save_scenario

FREE, OCCUPIED = 254, 0


def write_tiny_map(folder: Path, name: str = "tiny", origin=(0.0, 0.0)) -> Path:
    """A 4 m x 4 m map (40 x 40 px at 0.1 m) with its lower-left corner at origin: walls on the
    border, a 0.4 m block 2.6 m right and 3.2 m up from that corner."""
    rows = cols = 40
    img = [[FREE] * cols for _ in range(rows)]
    for i in range(rows):
        img[i][0] = img[i][cols - 1] = OCCUPIED
        img[0][i] = img[rows - 1][i] = OCCUPIED
    for r in range(6, 10):  # image rows count from the TOP: rows 6..9 = y 3.0..3.4 m
        for c in range(24, 28):
            img[r][c] = OCCUPIED
    pgm = folder / f"{name}.pgm"
    pgm.write_bytes(f"P5\n{cols} {rows}\n255\n".encode() + bytes(v for row in img for v in row))
    yaml = folder / f"{name}.yaml"
    yaml.write_text(f"image: {name}.pgm\nresolution: 0.1\norigin: [{origin[0]}, {origin[1]}, 0.0]\n"
                    "negate: 0\n"
                    "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n")
    return yaml


def write_open_scenario(path: Path, time_limit_s: float = 1.5) -> Path:
    sc = Scenario(name=path.stem, bounds_m=(0.0, 0.0, 10.0, 10.0),
                  obstacles=[CircleObstacle(5.0, 5.2, 0.5)], start=Pose2D(1.0, 5.0, 0.0),
                  goal=(9.0, 5.0), time_limit_s=time_limit_s, method="vfh")
    save_scenario(sc, path)
    return path


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def test_run_json_prints_one_object(tmp_path, capsys):
    path = write_open_scenario(tmp_path / "open.json")
    assert run_main([str(path), "--json", "--seed", "3", "--time-limit", "1.0"]) == 0
    out = capsys.readouterr().out
    data = json.loads(out)  # exactly one JSON document on stdout
    assert set(METRIC_NAMES) <= set(data)
    assert data["steps"] == 10 and data["outcome"] == "timeout" and data["success"] is False
    assert data["method"] == "vfh" and data["seed"] == 3
    assert data["min_human_clearance_m"] is None  # no humans: inf is not JSON


def test_run_human_summary(tmp_path, capsys):
    path = write_open_scenario(tmp_path / "open.json")
    assert run_main([str(path), "--time-limit", "0.5"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("open: timeout after 0.5 s (vfh, ekf, seed 0)")
    assert "path_length_m" in out


def test_run_map_with_log(tmp_path, capsys):
    yaml = write_tiny_map(tmp_path)
    log = tmp_path / "run.csv"
    code = run_main(["--map", str(yaml), "--start", "0.8,2.0,0", "--goal", "3.2,2.0",
                     "--method", "vfh", "--fusion", "odometry", "--time-limit", "2.0",
                     "--robot-radius", "0.15", "--json", "--log", str(log)])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["steps"] == 20 and data["scenario"] == "tiny" and data["fusion"] == "odometry"
    assert data["collisions"] == 0
    # the border wall at x <= 0.1 m is the nearest static obstacle at the start: 0.7 - 0.15
    assert data["min_clearance_m"] <= 0.7 - 0.15 + 1e-9
    with log.open() as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == LOG_COLUMNS
    assert len(rows) == 21
    first = dict(zip(LOG_COLUMNS, rows[1], strict=True))
    assert (float(first["true_x_m"]), float(first["true_y_m"])) == (0.8, 2.0)
    assert first["agpm_mode"] and len(first["sector_bits"]) == 8


def test_fusionnav_dispatch_and_negative_coordinates(tmp_path, capsys):
    import fusionnav_cli

    yaml = write_tiny_map(tmp_path, origin=(-2.0, -2.0))
    code = fusionnav_cli.main(["run", "--map", str(yaml), "--start", "-1.2,0,0", "--goal",
                               "-0.5,-0.1", "--goal-tolerance", "0.3", "--method", "vfh",
                               "--time-limit", "3", "--json"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["scenario"] == "tiny" and data["collisions"] == 0
    assert data["success"] is True
    # it had to cover at least |goal - start| - tolerance = hypot(0.7, 0.1) - 0.3
    assert data["path_length_m"] >= math.hypot(0.7, 0.1) - 0.3
    # nearest wall at the start: the border cells end at x = -1.9: 0.7 m - 0.2 m body radius
    assert data["min_clearance_m"] == pytest.approx(0.5)


def test_map_scenario_bounds_receivers_and_radius(tmp_path):
    yaml = write_tiny_map(tmp_path)
    sc = scenario_from_map(MapTask(str(yaml), (0.8, 2.0, 90.0), (3.2, 2.0), 0.4, 10.0, True))
    assert sc.bounds_m == (0.0, 0.0, 4.0, 4.0)
    assert sc.start.heading_rad == pytest.approx(math.pi / 2)
    assert sc.sim.stop_on_collision and sc.goal_tolerance_m == 0.4
    # receivers inset 10 % of 4 m = 0.4 m from every edge, 2 x 2
    got = [v for r in sc.gps_receivers for v in (r.x_m, r.y_m, r.height_m)]
    assert got == pytest.approx([0.4, 0.4, 2.5, 3.6, 0.4, 2.5, 0.4, 3.6, 2.5, 3.6, 3.6, 2.5])
    long = auto_gps_receivers((0.0, 0.0, 5.0, 15.0))
    # y from 1.5 to 13.5 = 12 m > 6 m spacing: 3 rows (1.5, 7.5, 13.5) of 2
    assert sorted({r.y_m for r in long}) == pytest.approx([1.5, 7.5, 13.5])
    assert len(long) == 6


def test_value_parsers():
    assert parse_floats("1,2.5,-90", 3, "--start") == (1.0, 2.5, -90.0)
    assert list(parse_seeds("0-19")) == list(range(20))
    assert list(parse_seeds("3")) == [0, 1, 2]
    assert parse_seeds("4,9") == [4, 9]


@pytest.mark.parametrize("args, needle", [
    (["--map", "{map}", "--start", "nan,2,0", "--goal", "3,2"], "--start"),
    (["--map", "{map}", "--start", "1,2", "--goal", "3,2"], "--start"),
    (["--map", "{dir}/missing.yaml", "--start", "1,2,0", "--goal", "3,2"], "missing.yaml"),
    (["--map", "{map}", "--start", "1,2,0"], "--goal"),
    (["{scenario}", "--method", "nope"], "unknown method"),
    (["{scenario}", "--fusion", "kalman"], "kalman"),
    (["{scenario}", "--seed", "-4"], "--seed"),
    (["{scenario}", "--time-limit", "inf"], "--time-limit"),
    (["{truncated}"], "invalid JSON"),
    (["{dir}/absent.json"], "not found"),
    ([], "scenario"),
    (["{scenario}", "--bogus"], "--bogus"),
])
def test_run_bad_input_exit_2_one_line(tmp_path, capsys, args, needle):
    yaml = write_tiny_map(tmp_path)
    scenario = write_open_scenario(tmp_path / "open.json")
    truncated = tmp_path / "truncated.json"
    truncated.write_text(scenario.read_text()[:60])
    values = {"map": str(yaml), "dir": str(tmp_path), "scenario": str(scenario),
              "truncated": str(truncated)}
    argv = [a.format(**values) for a in args]
    capsys.readouterr()
    assert run_main(argv) == 2
    line = _one_line_error(capsys)
    assert line.startswith("fusionnav run: error: ")
    assert needle in line
