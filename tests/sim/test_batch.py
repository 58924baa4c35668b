"""Batch runs: job expansion, serial == parallel rows, Dask executor, summary, bad input."""

from __future__ import annotations

import csv
import json
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest

from sim.batch import (
    ROW_KEYS,
    expand_sources,
    make_jobs,
    run_batch,
    summarize,
    summary_path,
)
from sim.cli import batch_main
from tests.sim.test_cli import write_open_scenario, write_tiny_map


def _rows_of(path: Path) -> list[dict]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


def _index(folder: Path) -> Path:
    yaml = write_tiny_map(folder)
    index = folder / "index.json"
    index.write_text(json.dumps([{"map": yaml.name, "start": [0.8, 2.0, 0.0], "goal": [3.2, 2.0],
                                  "goal_tolerance_m": 0.5, "time_limit_s": 1.0}]))
    return index


def test_jobs_cover_sources_methods_fusions_seeds(tmp_path):
    folder = tmp_path / "suite"
    folder.mkdir()
    write_open_scenario(folder / "a.json")
    write_open_scenario(folder / "b.json")
    index = _index(tmp_path)
    tasks = expand_sources([str(folder), str(index)])
    assert [Path(t.scenario_path).name for t in tasks[:2]] == ["a.json", "b.json"]
    assert tasks[2].map_task.stop_on_collision  # BARN rule: a touch is a failure
    assert tasks[2].map_task.map_path == str(tmp_path / "tiny.yaml")
    jobs = make_jobs(tasks, [0, 1, 2], ["vfh", "paper"], ["ekf"])
    assert len(jobs) == 3 * 2 * 1 * 3
    assert [j.index for j in jobs] == list(range(18))
    assert (jobs[4].method, jobs[4].seed) == ("paper", 1)


def test_two_workers_give_the_same_rows_as_serial(tmp_path):
    scenario = write_open_scenario(tmp_path / "open.json", time_limit_s=1.0)
    jobs = make_jobs(expand_sources([str(scenario)]), [0, 1], ["vfh", "paper"], ["ekf"])
    serial = run_batch(jobs)
    with ProcessPoolExecutor(max_workers=2) as pool:
        parallel = run_batch(jobs, executor=pool)
    assert parallel == serial
    assert [(r["method"], r["seed"]) for r in serial] == [("vfh", 0), ("vfh", 1),
                                                          ("paper", 0), ("paper", 1)]
    assert serial[0]["steps"] == 10 and serial[0]["outcome"] == "timeout"


def test_batch_cli_writes_rows_and_summary(tmp_path, capsys):
    scenario = write_open_scenario(tmp_path / "open.json", time_limit_s=1.0)
    index = _index(tmp_path)
    out = tmp_path / "results.csv"
    with ProcessPoolExecutor(max_workers=2) as pool:
        code = batch_main([str(scenario), str(index), "--seeds", "0-1", "--methods", "vfh",
                           "--fusion", "ekf,odometry", "--out", str(out), "--summary",
                           "--time-limit", "0.5"], executor=pool)
    assert code == 0
    captured = capsys.readouterr()
    assert "8/8" in captured.err  # progress bar reached the end
    rows = _rows_of(out)
    assert len(rows) == 2 * 2 * 2 and tuple(rows[0]) == ROW_KEYS
    assert {r["fusion"] for r in rows} == {"ekf", "odometry"}
    assert all(r["steps"] == "5" for r in rows)  # --time-limit 0.5 s at 10 Hz
    summary = _rows_of(summary_path(out))
    assert [(s["method"], s["fusion"], s["runs"]) for s in summary] == [
        ("vfh", "ekf", "4"), ("vfh", "odometry", "4")]
    assert "vfh" in captured.out and "success" in captured.out


def test_summary_by_hand():
    rows = [dict(method="paper", fusion="ekf", success=True, time_s=10.0, path_length_m=5.0,
                 collisions=0, min_clearance_m=0.3),
            dict(method="paper", fusion="ekf", success=False, time_s=60.0, path_length_m=9.0,
                 collisions=2, min_clearance_m=0.1),
            dict(method="paper", fusion="ekf", success=True, time_s=20.0, path_length_m=7.0,
                 collisions=1, min_clearance_m=math.inf),
            dict(method="vfh", fusion="ekf", success=False, time_s=60.0, path_length_m=3.0,
                 collisions=0, min_clearance_m=0.2)]
    paper, vfh = summarize(rows)
    assert paper["runs"] == 3 and paper["success_rate"] == pytest.approx(2 / 3)
    assert paper["mean_time_s"] == 15.0 and paper["mean_path_length_m"] == 6.0  # successes
    assert paper["mean_collisions"] == 1.0
    assert paper["mean_min_clearance_m"] == pytest.approx(0.2)  # finite values only
    assert paper["min_min_clearance_m"] == 0.1
    assert vfh["success_rate"] == 0.0 and math.isnan(vfh["mean_time_s"])


def test_dask_local_cluster_runs_a_tiny_batch(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    scenario = write_open_scenario(tmp_path / "open.json", time_limit_s=0.5)
    jobs = make_jobs(expand_sources([str(scenario)]), [0, 1], ["vfh"])
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        out = tmp_path / "dask.csv"
        code = batch_main([str(scenario), "--seeds", "2", "--methods", "vfh", "--out", str(out),
                           "--scheduler", cluster.scheduler_address, "--quiet"])
        assert code == 0
    serial = run_batch(jobs)
    rows = _rows_of(out)
    assert [r["seed"] for r in rows] == ["0", "1"]
    assert [float(r["path_length_m"]) for r in rows] == [r["path_length_m"] for r in serial]


@pytest.mark.parametrize("args, needle", [
    (["{scenario}", "--seeds", "5-2"], "--seeds"),
    (["{scenario}", "--seeds", "a-b"], "--seeds"),
    (["{scenario}", "--seeds", "0"], "--seeds"),
    (["{scenario}", "--methods", "paper,nope"], "unknown method"),
    (["{scenario}", "--fusion", "ekf,gps"], "gps"),
    (["{scenario}", "--workers", "zero"], "--workers"),
    (["{truncated}"], "invalid JSON"),
    (["{dir}/nothing_here.json"], "not found"),
    (["{badindex}"], "[0].start"),
    (["{missingmap}"], "missing.yaml"),
    (["{scenario}", "--scheduler", "tcp://127.0.0.1:1", "--scheduler-timeout", "0.3"],
     "--scheduler"),
])
def test_batch_bad_input_exit_2_one_line(tmp_path, capsys, args, needle):
    scenario = write_open_scenario(tmp_path / "open.json")
    truncated = tmp_path / "truncated.json"
    truncated.write_text(scenario.read_text()[:50])
    bad_index = tmp_path / "bad" / "index.json"
    bad_index.parent.mkdir()
    bad_index.write_text(json.dumps([{"map": "x.yaml", "start": [0, "nan?"], "goal": [1, 1]}]))
    missing_map = tmp_path / "mm" / "index.json"
    missing_map.parent.mkdir()
    missing_map.write_text(json.dumps([{"map": "missing.yaml", "start": [0, 0, 0],
                                        "goal": [1, 1]}]))
    values = {"scenario": str(scenario), "truncated": str(truncated), "dir": str(tmp_path),
              "badindex": str(bad_index), "missingmap": str(missing_map)}
    argv = [a.format(**values) for a in args] + ["--out", str(tmp_path / "r.csv"), "--quiet"]
    capsys.readouterr()
    assert batch_main(argv) == 2
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("fusionnav batch: error: ") and needle in lines[0]
    assert not (tmp_path / "r.csv").exists()


def test_scheduler_without_dask_is_a_clear_error(tmp_path, capsys, monkeypatch):
    import sys

    scenario = write_open_scenario(tmp_path / "open.json")
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # as if the extra is missing
    capsys.readouterr()
    code = batch_main([str(scenario), "--scheduler", "tcp://127.0.0.1:8786", "--quiet",
                       "--out", str(tmp_path / "r.csv")])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "cluster" in err and "dask.distributed" in err
