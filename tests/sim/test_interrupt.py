"""Ctrl-C on real subprocesses: a batch keeps its finished rows and `--resume` completes the
same table a clean batch writes; run and train stop with status 130 and no traceback.

SIGINT goes to the whole process group, as a terminal's Ctrl-C does (so pool workers get it
too). Every wait is on an event (rows in the table, bytes on stderr), with a generous timeout.
"""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sim.scenario import WallObstacle
from sim.scenario_file import load_scenario, save_scenario
from tests.sim.test_cli import write_open_scenario

REPO = Path(__file__).resolve().parents[2]
WAIT_S = 120.0  # generous: the machine may be loaded; the waits end on events, not on time

pytestmark = pytest.mark.skipif(sys.platform.startswith("win"), reason="POSIX signals")


def start(args: list[str], **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, str(REPO / "fusionnav_cli.py"), *args], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, **kwargs)


def wait_for(condition, what: str) -> None:
    deadline = time.monotonic() + WAIT_S
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def data_rows(path: Path) -> int:
    try:
        return max(0, len(path.read_text().splitlines()) - 1)
    except FileNotFoundError:
        return 0


def interrupt(proc: subprocess.Popen) -> tuple[str, str]:
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=WAIT_S)
    return out, err


def write_long_scenario(path: Path) -> Path:
    """An open 100 m hall with the goal 94 m away and a 60 s limit: every run is 600 steps
    (~60 ms on a fast machine) and ends in a timeout."""
    from nav.types import Pose2D
    from sim.scenario import CircleObstacle, Scenario

    save_scenario(Scenario(name=path.stem, bounds_m=(0.0, 0.0, 100.0, 10.0),
                           obstacles=[CircleObstacle(5.0, 5.2, 0.5)],
                           start=Pose2D(1.0, 5.0, 0.0), goal=(95.0, 5.0), time_limit_s=60.0,
                           method="vfh"), path)
    return path


def test_ctrl_c_keeps_finished_rows_and_resume_gives_the_clean_table(tmp_path):
    from sim.cli import batch_main

    scenario = write_long_scenario(tmp_path / "long.json")
    # 24 runs of 600 steps: the batch is still running when the Ctrl-C lands, even on a fast
    # machine (runs of 20 steps took ~3 ms each there: the batch had ended before the signal)
    # or a loaded one that stalls this test between seeing two rows and sending the signal
    base = ["batch", str(scenario), "--seeds", "0-23", "--quiet"]
    clean = tmp_path / "clean.csv"
    assert batch_main([*base[1:], "--workers", "1", "--out", str(clean)]) == 0

    out = tmp_path / "r.csv"
    proc = start([*base, "--workers", "2", "--out", str(out)])
    wait_for(lambda: data_rows(out) >= 2, "two finished rows")
    _, err = interrupt(proc)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert "interrupted:" in err and "--resume" in err
    kept = list(csv.DictReader(out.open()))
    assert 2 <= len(kept) < 24  # the finished rows are there, whole
    assert all(r["outcome"] == "timeout" for r in kept)
    summary = list(csv.DictReader((tmp_path / "r.summary.csv").open()))
    assert summary[0]["runs"] == str(len(kept))  # the summary of what finished

    assert batch_main([*base[1:], "--workers", "2", "--out", str(out), "--resume"]) == 0
    assert out.read_text() == clean.read_text()
    assert (tmp_path / "r.summary.csv").read_text() == (tmp_path / "clean.summary.csv").read_text()


def test_serial_ctrl_c_then_resume_in_process(tmp_path, capsys, monkeypatch):
    import sim.batch
    from sim.cli import batch_main

    scenario = write_open_scenario(tmp_path / "open.json", time_limit_s=1.0)
    base = [str(scenario), "--seeds", "0-4", "--workers", "1", "--quiet"]
    assert batch_main([*base, "--out", str(tmp_path / "clean.csv")]) == 0
    real = sim.batch.run_job

    def ctrl_c_at_seed_3(job):
        if job.seed == 3:
            raise KeyboardInterrupt
        return real(job)

    monkeypatch.setattr(sim.batch, "run_job", ctrl_c_at_seed_3)
    out = tmp_path / "r.csv"
    assert batch_main([*base, "--out", str(out)]) == 130
    assert [r["seed"] for r in csv.DictReader(out.open())] == ["0", "1", "2"]
    monkeypatch.setattr(sim.batch, "run_job", real)
    assert batch_main([*base, "--out", str(out), "--resume"]) == 0
    assert out.read_text() == (tmp_path / "clean.csv").read_text()


def test_ctrl_c_on_run_exits_130_and_keeps_the_old_log(tmp_path):
    # the goal walled in: the run cannot end by arriving before the Ctrl-C lands (an open world
    # let a fast run finish and rename its log between two polls)
    scenario = write_open_scenario(tmp_path / "open.json", time_limit_s=100_000.0)
    walled = load_scenario(scenario)
    walled.obstacles += [WallObstacle(8.0, 4.0, 10.0, 4.0, 0.1),
                         WallObstacle(10.0, 4.0, 10.0, 6.0, 0.1),
                         WallObstacle(10.0, 6.0, 8.0, 6.0, 0.1), WallObstacle(8.0, 6.0, 8.0, 4.0, 0.1)]
    save_scenario(walled, scenario)
    log = tmp_path / "run.csv"
    log.write_text("the previous log\n")
    proc = start(["run", str(scenario), "--log", str(log)])
    wait_for(lambda: any(p.stat().st_size > 0 for p in tmp_path.glob(".run.csv.*.tmp")),
             "the run to write its log")
    _, err = interrupt(proc)
    assert proc.returncode == 130, err
    assert err.strip() == "fusionnav run: interrupted"
    assert log.read_text() == "the previous log\n"
    assert not list(tmp_path.glob(".*.tmp"))


def test_ctrl_c_on_train_exits_130_without_a_traceback(tmp_path):
    # 100 000 epochs take half a minute; the bar is first drawn after 1000 (epochs // 100)
    proc = start(["train", "--epochs", "100000", "--out", str(tmp_path / "w.npz")],
                 bufsize=0)
    seen = []

    def progress() -> bool:
        seen.append(proc.stderr.read(1))
        return seen[-1] == "]"  # the progress bar was drawn once: training is under way

    wait_for(progress, "the progress bar")
    _, err = interrupt(proc)
    assert proc.returncode == 130
    assert err.strip().splitlines()[-1] == "fusionnav train: interrupted"
    assert "Traceback" not in err
    assert not (tmp_path / "w.npz").exists()
