"""Issue 11, one test per finding: bad input ends in one line and exit 2, never a traceback or a
hang; unrunnable worlds are refused; batches keep finished work."""

from __future__ import annotations

import csv
import json
import os
import stat
from pathlib import Path

import pytest

import fusionnav_cli
from nav.types import Pose2D
from sim.batch import ERROR_OUTCOME, ROW_KEYS, ResultsTable
from sim.cli import batch_main, parse_seeds, run_main
from sim.map_scenario import MapTask, scenario_from_map
from sim.polygon import polygon_is_simple
from sim.rosmap import load_ros_map
from sim.scenario import (
    CircleObstacle,
    Scenario,
    ScenarioError,
)
from sim.scenario_file import load_scenario, save_scenario, scenario_to_dict
from tests.sim.test_cli import write_open_scenario, write_tiny_map

REPO = Path(__file__).resolve().parents[2]
FIG11 = REPO / "resources" / "scenarios" / "fig11_obstacle.json"


def one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def scenario_text(**changes) -> dict:
    sc = Scenario(name="probe", bounds_m=(0.0, 0.0, 10.0, 10.0),
                  obstacles=[CircleObstacle(5.0, 5.2, 0.5)], start=Pose2D(1.0, 5.0, 0.0),
                  goal=(9.0, 5.0), time_limit_s=0.5, method="vfh")
    data = scenario_to_dict(sc)
    data.update(changes)
    return data


# -- 1. tracebacks instead of one line ----------------------------------------------------------
def test_an_integer_too_large_for_a_float_is_one_line(tmp_path, capsys):
    path = tmp_path / "huge.json"
    text = json.dumps(scenario_text()).replace('"x_m": 1.0', '"x_m": 1' + "0" * 400)
    assert "0" * 400 in text
    path.write_text(text)
    with pytest.raises(ScenarioError, match=r"huge.json: start.x_m: must be a finite number, "
                                            r"got an integer of 401 digits"):
        load_scenario(path)
    assert run_main([str(path)]) == 2
    assert "start.x_m" in one_line(capsys.readouterr().err)


def test_deeply_nested_json_is_one_line_in_run_batch_and_emulate(tmp_path, capsys):
    path = tmp_path / "deep.json"
    path.write_text('{"format": "fusionnav-scenario", "name": ' + "[" * 100_000
                    + "]" * 100_000 + "}")
    for argv in (["run", str(path)], ["batch", str(path), "--out", str(tmp_path / "r.csv")],
                 ["emulate", str(path), "--duration", "0.1"]):
        assert fusionnav_cli.main(argv) == 2
        line = one_line(capsys.readouterr().err)
        assert "deep.json: JSON nested deeper than 32 levels" in line, line


def test_a_p2_pgm_value_with_30_digits_is_refused(tmp_path):
    (tmp_path / "m.pgm").write_text("P2\n2 2\n255\n0 0 0 " + "9" * 30 + "\n")
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")
    with pytest.raises(ScenarioError, match=r"m.yaml: image: m.pgm: P2 PGM value 4 .* outside"):
        load_ros_map(tmp_path / "m.yaml")


@pytest.mark.parametrize("header", ["resolution: 1" + "0" * 400, "origin: [1" + "0" * 400 + ", 0, 0]",
                                    "origin: [0, 0, 1" + "0" * 400 + "]"])
def test_map_header_numbers_too_large_for_a_float_are_refused(tmp_path, header):
    (tmp_path / "m.pgm").write_bytes(b"P5\n2 2\n255\n" + bytes(4))
    key = header.split(":")[0]
    lines = {"image": "image: m.pgm", "resolution": "resolution: 0.1",
             "origin": "origin: [0, 0, 0]"}
    lines[key] = header
    (tmp_path / "m.yaml").write_text("\n".join(lines.values()) + "\n")
    with pytest.raises(ScenarioError, match=rf"m.yaml: {key}: must be"):
        load_ros_map(tmp_path / "m.yaml")


# -- 2. parameters without bounds ---------------------------------------------------------------
@pytest.mark.parametrize(("sim", "field"), [
    ({"physics_substeps": 10**9}, "sim.physics_substeps: must be an integer in 1..100"),
    ({"sonar_rays_per_cone": 10**8}, "sim.sonar_rays_per_cone: must be an integer in 1..64"),
    ({"wheelbase_error": -1}, "sim.wheelbase_error: must be a number in [-0.5, 0.5], got -1"),
    ({"control_rate_hz": 1e9}, "sim.control_rate_hz: must be a number in [0.1, 1000]"),
])
def test_parameters_out_of_range_are_refused_on_load(tmp_path, capsys, sim, field):
    path = tmp_path / "p.json"
    path.write_text(json.dumps(scenario_text(sim=sim)))
    assert run_main([str(path)]) == 2
    assert f"p.json: {field}" in one_line(capsys.readouterr().err)


def test_nav_parameters_out_of_range_name_the_file_field_in_degrees(tmp_path):
    path = tmp_path / "n.json"
    path.write_text(json.dumps(scenario_text(nav={"vfh": {"sector_deg": 0.001},
                                                  "robot": {"sonar_cone_deg": 200}})))
    with pytest.raises(ScenarioError, match=r"n.json: nav.robot.sonar_cone_deg: must be a "
                                            r"number in \(0, 180\] deg, got 200"):
        load_scenario(path)


# -- 3. worlds that cannot be run ---------------------------------------------------------------
def test_a_start_inside_an_obstacle_is_refused(tmp_path, capsys):
    path = tmp_path / "inside.json"
    data = scenario_text()
    data["start"] = {"x_m": 5.0, "y_m": 5.2, "heading_deg": 0.0}  # the circle's centre
    path.write_text(json.dumps(data))
    assert run_main([str(path)]) == 2
    assert "inside.json: start: (5, 5.2) lies inside an obstacle" in one_line(
        capsys.readouterr().err)


def test_a_robot_radius_that_makes_the_start_collide_is_refused(capsys):
    assert run_main([str(FIG11), "--robot-radius", "50"]) == 2
    assert "--robot-radius: must be a number in [0.01, 5] m" in one_line(capsys.readouterr().err)
    # fig11 starts at (1, 4), 1 m from the floor's edge: a 3 m robot overlaps it
    assert run_main([str(FIG11), "--robot-radius", "3"]) == 2
    line = one_line(capsys.readouterr().err)
    assert "fig11_obstacle.json: nav.robot.radius_m: a robot of radius 3 m at the start (1, 4)" \
        in line and "nearest 1 m" in line
    assert batch_main([str(FIG11), "--robot-radius", "3", "--out", "/nonexistent/r.csv"]) == 2
    assert "nav.robot.radius_m" in one_line(capsys.readouterr().err)


def test_a_map_start_in_an_occupied_cell_is_refused(tmp_path, capsys):
    yaml = write_tiny_map(tmp_path)  # border walls: the cell at (0.05, 2) is occupied
    assert run_main(["--map", str(yaml), "--start", "0.05,2,0", "--goal", "2,2"]) == 2
    assert "tiny.yaml: start: (0.05, 2) lies inside an obstacle" in one_line(
        capsys.readouterr().err)


def test_a_goal_inside_an_obstacle_is_refused_unless_the_tolerance_reaches_free_room(
        tmp_path, capsys):
    yaml = write_tiny_map(tmp_path)  # a 0.4 m block over x 2.4..2.8, y 3.0..3.4
    common = ["--map", str(yaml), "--start", "1,1,0", "--goal", "2.6,3.2", "--time-limit", "0.2"]
    # tolerance 0.3 m: the farthest points looked at, 0.3 m from the block's centre, are 0.1 m
    # from its edge, too close for the default 0.2 m robot
    assert run_main(common + ["--goal-tolerance", "0.3"]) == 2
    line = one_line(capsys.readouterr().err)
    assert "tiny.yaml: goal: (2.6, 3.2) lies inside an obstacle or off the floor" in line
    assert "tolerance of 0.3 m" in line
    # tolerance 1 m: (2.6, 3.2 + 0.75) is 0.55 m above the block, room enough: the run goes on
    assert run_main(common + ["--goal-tolerance", "1"]) == 0
    # a goal in the border wall, the tolerance reaching only into the wall and the floor's edge
    assert run_main(["--map", str(yaml), "--start", "1,1,0", "--goal", "0.05,2",
                     "--goal-tolerance", "0.1"]) == 2
    assert "goal: (0.05, 2) lies inside an obstacle" in one_line(capsys.readouterr().err)


# -- 4. polygon check: right answers on big polygons (speed: benchmarks/bench_polygon.py) ------
def test_a_10000_vertex_star_is_simple_and_one_swap_breaks_it():
    import math

    n = 10_000
    star = [((1 + 9 * (i % 2)) * math.cos(2 * math.pi * i / n),
             (1 + 9 * (i % 2)) * math.sin(2 * math.pi * i / n)) for i in range(n)]
    assert polygon_is_simple(star)
    broken = list(star)
    broken[10], broken[5000] = broken[5000], broken[10]  # two long edges across the centre
    assert not polygon_is_simple(broken)


# -- 5. batches lose work -----------------------------------------------------------------------
def test_an_unusable_out_is_found_before_the_first_run(tmp_path, capsys, monkeypatch):
    import sim.batch

    ran = []
    monkeypatch.setattr(sim.batch, "run_job", lambda job: ran.append(job) or {})
    scenario = write_open_scenario(tmp_path / "open.json")
    folder = tmp_path / "results"
    folder.mkdir()
    cases = [(folder, "is a folder"), (tmp_path / "missing" / "r.csv", "does not exist")]
    if os.geteuid() != 0:  # root writes into a read-only folder: nothing to prove there
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o500)
        cases.append((locked / "r.csv", "cannot write"))
    for out, needle in cases:
        assert batch_main([str(scenario), "--out", str(out), "--workers", "1"]) == 2
        assert needle in one_line(capsys.readouterr().err)
    assert ran == []
    assert not list(tmp_path.rglob("*.tmp")), "a temporary file was left behind"


def test_a_run_that_raises_is_an_error_row_and_the_batch_goes_on(tmp_path, capsys,
                                                                monkeypatch):
    import sim.batch

    real = sim.batch.run_job

    def flaky(job):
        if job.seed == 1:
            raise RuntimeError("sensor model exploded")
        return real(job)

    monkeypatch.setattr(sim.batch, "run_job", flaky)
    scenario = write_open_scenario(tmp_path / "open.json", time_limit_s=0.3)
    out = tmp_path / "r.csv"
    assert batch_main([str(scenario), "--seeds", "3", "--workers", "1", "--out", str(out),
                       "--quiet"]) == 0
    rows = list(csv.DictReader(out.open()))
    assert [r["seed"] for r in rows] == ["0", "1", "2"]
    assert rows[1]["outcome"] == ERROR_OUTCOME
    assert rows[1]["error"] == "RuntimeError: sensor model exploded"
    assert rows[0]["outcome"] == rows[2]["outcome"] == "timeout" and not rows[0]["error"]
    summary = list(csv.DictReader((tmp_path / "r.summary.csv").open()))
    assert summary[0]["runs"] == "2" and summary[0]["errors"] == "1"
    assert "1 runs raised" in capsys.readouterr().err


def test_a_huge_seed_range_is_refused_at_once(tmp_path, capsys):
    assert len(parse_seeds("0-99999")) == 100_000  # a range object: nothing built
    assert batch_main([str(FIG11), "--seeds", "0-1000000000", "--out",
                       str(tmp_path / "r.csv")]) == 2
    assert "--seeds: 1000000001 seeds is more than one batch runs" in one_line(
        capsys.readouterr().err)
    assert not (tmp_path / "r.csv").exists()


def test_the_table_on_disk_is_valid_after_every_row(tmp_path):
    out = tmp_path / "r.csv"
    table = ResultsTable(out)
    for seed in range(3):
        row = dict.fromkeys(ROW_KEYS, "x") | {"seed": seed, "outcome": "timeout"}
        table.add(row)
        rows = list(csv.DictReader(out.open()))
        assert [r["seed"] for r in rows] == [str(s) for s in range(seed + 1)]
    table.close()


# -- 6. train never writes into the package; --json is strict JSON ------------------------------
def test_train_writes_to_the_user_folder_not_the_package(tmp_path, monkeypatch, capsys):
    shipped = REPO / "resources" / "network_weights.npz"
    before = shipped.read_bytes()
    monkeypatch.setenv("FUSIONNAV_DATA_DIR", str(tmp_path / "data"))
    assert fusionnav_cli.main(["train", "--epochs", "3", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["weights"] == str(tmp_path / "data" / "network_weights.npz")
    assert shipped.read_bytes() == before
    from nav.neural import load_network
    from nav.params import NetworkParams

    user = load_network(NetworkParams(weights_file="user"))  # what a scenario can ask for
    assert user.weights()["w_hidden"].shape == (5, 10)


def test_train_json_never_prints_nan(tmp_path, capsys):
    # every row "train": no held-back patterns, so the held-back accuracy is 0/0 = NaN
    rows = (REPO / "resources" / "training_set.csv").read_text().splitlines()
    (tmp_path / "all.csv").write_text("\n".join([rows[0]] + [r.replace("heldout", "train")
                                                             for r in rows[1:]]) + "\n")
    assert fusionnav_cli.main(["train", "--epochs", "2", "--json", "--training-set",
                               str(tmp_path / "all.csv"), "--out", str(tmp_path / "w.npz")]) == 0

    def refuse(name):
        raise AssertionError(f"{name} in --json output")

    summary = json.loads(capsys.readouterr().out, parse_constant=refuse)
    assert summary["heldout_accuracy"] is None


@pytest.mark.parametrize(("argv", "needle"), [
    (["--seed", "-1"], "--seed: must be an integer in 0..2**63-1"),
    (["--epochs", "1" + "0" * 30], "--epochs: must be an integer in 1..10000000"),
])
def test_train_bad_numbers_are_one_line(argv, needle, capsys, tmp_path):
    assert fusionnav_cli.main(["train", *argv, "--out", str(tmp_path / "w.npz")]) == 2
    assert needle in one_line(capsys.readouterr().err)


def test_a_training_target_with_a_non_ascii_digit_is_one_line(tmp_path, capsys):
    rows = (REPO / "resources" / "training_set.csv").read_text().splitlines()
    cells = rows[1].split(",")
    cells[10] = "\u0663"  # ARABIC-INDIC DIGIT THREE: str.isdigit() is True, int() is 3
    (tmp_path / "t.csv").write_text("\n".join([rows[0], ",".join(cells)]) + "\n")
    assert fusionnav_cli.main(["train", "--training-set", str(tmp_path / "t.csv"),
                               "--out", str(tmp_path / "w.npz")]) == 2
    assert "t.csv: row 2, column target: must be an integer 0..7" in one_line(
        capsys.readouterr().err)


# -- 7. saves keep the file's mode; run --log is atomic -----------------------------------------
@pytest.mark.parametrize("mode", [0o644, 0o640, 0o604])
def test_a_save_keeps_the_previous_files_mode(tmp_path, mode):
    path = tmp_path / "s.json"
    path.write_text("old")
    path.chmod(mode)
    save_scenario(load_scenario(FIG11), path)
    assert stat.S_IMODE(path.stat().st_mode) == mode
    assert load_scenario(path).name == "fig11_obstacle"


def test_a_new_file_gets_the_umask_mode_not_0600(tmp_path):
    old = os.umask(0o022)
    try:
        save_scenario(load_scenario(FIG11), tmp_path / "new.json")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "new.json").stat().st_mode) == 0o644


def test_an_interrupted_run_keeps_the_old_log(tmp_path, capsys, monkeypatch):
    import sim.engine

    log = tmp_path / "run.csv"
    log.write_text("the previous log\n")
    real_run = sim.engine.Simulation.run

    def interrupted(self, time_limit_s=None, on_step=None):
        def step(record):
            on_step(record)
            if record.index == 3:
                raise KeyboardInterrupt

        return real_run(self, time_limit_s, step)

    monkeypatch.setattr(sim.engine.Simulation, "run", interrupted)
    scenario = write_open_scenario(tmp_path / "open.json")
    assert fusionnav_cli.main(["run", str(scenario), "--log", str(log)]) == 130
    assert one_line(capsys.readouterr().err) == "fusionnav run: interrupted"
    assert log.read_text() == "the previous log\n"
    assert not list(tmp_path.glob(".*.tmp"))


# -- 9. small ------------------------------------------------------------------------------------
def test_a_heading_error_quotes_degrees(tmp_path):
    path = tmp_path / "h.json"
    data = scenario_text()
    data["start"]["heading_deg"] = 7000.0
    path.write_text(json.dumps(data))
    with pytest.raises(ScenarioError, match=r"h.json: start.heading_deg: must be in "
                                            r"\[-3600, 3600\] deg, got 7000$"):
        load_scenario(path)


def test_map_bounds_errors_name_the_map(tmp_path):
    yaml = write_tiny_map(tmp_path)
    with pytest.raises(ScenarioError, match=r"^tiny.yaml: start: \(50, 2\) lies outside "
                                            r"bounds_m \[0, 0, 4, 4\]"):
        scenario_from_map(MapTask(str(yaml), (50.0, 2.0, 0.0), (2.0, 2.0)))


def test_a_scenario_file_as_first_argument_opens_the_app(monkeypatch, tmp_path):
    import app.main

    seen = []
    monkeypatch.setattr(app.main, "main", lambda argv: seen.append(argv) or 0)
    assert fusionnav_cli.main(["my.json"]) == 0
    assert seen == [["my.json"]]
    assert fusionnav_cli.main(["fly"]) == 2


def test_run_takes_one_method(capsys):
    assert run_main([str(FIG11), "--method", "paper,vfh"]) == 2
    assert "--method: run takes one, got 2 (paper, vfh)" in one_line(capsys.readouterr().err)


# -- the boundary --------------------------------------------------------------------------------
def test_an_internal_error_is_one_line_naming_the_traceback_file(monkeypatch, capsys):
    import sim.cli

    def broken(argv):
        raise RuntimeError("a bug")

    monkeypatch.setattr(sim.cli, "run_main", broken)
    assert fusionnav_cli.main(["run", "x.json"]) == 1
    line = one_line(capsys.readouterr().err)
    assert line.startswith("fusionnav run: internal error: RuntimeError: a bug (traceback in ")
    path = Path(line.split("traceback in ")[1].split(";")[0])
    assert "RuntimeError: a bug" in path.read_text()
    path.unlink()
    assert fusionnav_cli.main(["run", "x.json", "--debug"]) == 1
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "internal error" in err
    Path(err.split("traceback in ")[1].split(";")[0]).unlink()


def test_ctrl_c_inside_a_compiled_kernel_is_still_an_interrupt(monkeypatch, capsys, tmp_path):
    """numba turns a SIGINT that lands mid-kernel into SystemError caused by the interrupt."""
    import sim.batch
    import sim.cli

    def kernel_interrupted(argv):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("CPUDispatcher(...) returned a result with an exception set") \
                from exc

    monkeypatch.setattr(sim.cli, "run_main", kernel_interrupted)
    assert fusionnav_cli.main(["run", "x.json"]) == 130
    assert one_line(capsys.readouterr().err) == "fusionnav run: interrupted"
    # a serial batch stops instead of recording the interrupted run as an error row
    monkeypatch.setattr(sim.batch, "run_job", lambda job: kernel_interrupted([]))
    scenario = write_open_scenario(tmp_path / "open.json")
    out = tmp_path / "r.csv"
    assert batch_main([str(scenario), "--seeds", "3", "--workers", "1", "--out", str(out),
                       "--quiet"]) == 130
    assert list(csv.DictReader(out.open())) == []


@pytest.mark.parametrize(("entry", "needle"), [
    ({"start": [10**400, 0, 0]}, "index.json: [0].start: must be 3 numbers"),
    ({"start": [True, 1, 0]}, "index.json: [0].start: must be 3 numbers"),
    ({"goal": "1,2"}, "index.json: [0].goal: must be 2 numbers"),
    ({"goal_tolerance_m": -1}, "tiny.yaml: goal_tolerance_m: must be > 0"),
])
def test_a_barn_index_with_bad_numbers_is_one_line(tmp_path, capsys, entry, needle):
    write_tiny_map(tmp_path)
    task = {"map": "tiny.yaml", "start": [1, 1, 0], "goal": [2, 2]} | entry
    (tmp_path / "index.json").write_text(json.dumps([task]))
    assert batch_main([str(tmp_path / "index.json"), "--out", str(tmp_path / "r.csv")]) == 2
    assert needle in one_line(capsys.readouterr().err)


def test_emulate_refuses_bad_places_and_numbers(tmp_path, capsys):
    import socket

    keep = tmp_path / "notes.txt"
    keep.write_text("mine")
    cases = [(["--link", str(tmp_path / "no" / "link")], "--link: folder"),
             (["--link", str(tmp_path)], "is a folder"),
             (["--link", str(keep)], "exists and is not a link"),
             (["--duration", "nan"], "--duration: must be a number in (0, 1e+07]"),
             (["--duration", "-5"], "--duration: must be a number in (0, 1e+07]"),
             (["--duration", "1e308"], "--duration: must be a number in (0, 1e+07]")]
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen(1)
        port = busy.getsockname()[1]
        cases.append((["--listen", f"127.0.0.1:{port}"], f"--listen 127.0.0.1:{port}: "))
        for argv, needle in cases:
            assert fusionnav_cli.main(["emulate", str(FIG11), *argv, "--duration", "0.05"]
                                      if "--duration" not in argv else
                                      ["emulate", str(FIG11), *argv]) == 2, argv
            assert needle in one_line(capsys.readouterr().err), argv
    assert keep.read_text() == "mine"
