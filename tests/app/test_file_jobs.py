"""File work in the background (app/file_jobs.py): the File menu reads and writes scenarios,
ROS maps and CSV tables in a worker thread, the window takes no edits meanwhile, and each
job's outcome (the scenario shown, the file saved, the error reported) comes in the GUI thread.

A job is held at a `threading.Event` where the test must look at the window while it runs.
"""

from __future__ import annotations

import csv
import json
import threading
from pathlib import Path

import pytest
from PySide6.QtGui import QAction

from app.dialogs import ScriptedDialogs
from app.file_jobs import FileJobs

WAIT_MS = 10_000


def _menu_action(window, text: str) -> QAction:
    (action,) = [a for a in window.findChildren(QAction) if a.text() == text]
    return action


@pytest.fixture
def held_reads(monkeypatch):
    """sim.scenario_file.load_scenario, in a worker thread, waits for the returned Event (set
    it to let the read go on); in the test's own thread it reads at once."""
    import sim.scenario_file as scenario_file

    release = threading.Event()
    real_load = scenario_file.load_scenario

    def held(path, *args, **kwargs):
        if threading.current_thread() is not threading.main_thread():
            assert release.wait(WAIT_MS / 1000), "the test never released the read"
        return real_load(path, *args, **kwargs)

    monkeypatch.setattr(scenario_file, "load_scenario", held)
    return release


# -- FileJobs itself ---------------------------------------------------------------------------
def test_a_job_runs_in_the_worker_and_its_outcome_in_the_gui_thread(qtbot):
    dialogs = ScriptedDialogs()
    jobs = FileJobs(dialogs)
    release = threading.Event()
    seen: dict[str, object] = {}

    def work():
        seen["work_thread"] = threading.current_thread().name
        assert release.wait(WAIT_MS / 1000)
        return 6 * 7

    def done(result):
        seen["result"] = result
        seen["done_thread"] = threading.current_thread()

    busy: list[bool] = []
    jobs.sigBusyChanged.connect(busy.append)
    assert jobs.start("Opening big.json", work, done, seen.setdefault)
    assert jobs.busy and jobs.title == "Opening big.json" and busy == [True]
    assert dialogs.notices[0].text == "Opening big.json" and not dialogs.notices[0].closed
    # one job at a time: a second is refused and never runs
    assert not jobs.start("Saving other.json", lambda: seen.setdefault("second", 1), done,
                          seen.setdefault)
    release.set()
    qtbot.waitUntil(lambda: not jobs.busy, timeout=WAIT_MS)
    assert seen["result"] == 42
    assert seen["work_thread"].startswith("fusionnav-file")
    assert seen["done_thread"] is threading.main_thread()
    assert "second" not in seen
    assert dialogs.notices[0].closed and busy == [True, False]
    jobs.shutdown()


def test_a_failed_job_hands_its_exception_to_failed_once_even_after_wait(qtbot):
    jobs = FileJobs(ScriptedDialogs())
    failures: list[BaseException] = []

    def work():
        raise OSError("disk full")

    assert jobs.start("Saving a.json", work, lambda _r: pytest.fail("not done"), failures.append)
    jobs.wait()  # handled now, in this thread ...
    assert [str(e) for e in failures] == ["disk full"] and not jobs.busy
    qtbot.wait(50)  # ... and the queued end of the job that follows changes nothing
    assert len(failures) == 1
    jobs.shutdown()


# -- the File menu -----------------------------------------------------------------------------
def test_file_open_reads_in_the_background_and_the_map_takes_no_edits_meanwhile(
        main_window, dialogs, held_reads, load_bundled, tmp_path, qtbot):
    from sim.scenario_file import save_scenario

    main_window.load_scenario(load_bundled("fig11_obstacle"))
    wanted = load_bundled("fig7_trap")
    path = tmp_path / "trap.json"
    save_scenario(wanted, path)
    dialogs.paths.append(str(path))
    _menu_action(main_window, "&Open...").trigger()
    jobs = main_window.file_actions.jobs
    assert jobs.busy  # the action returned while the file is still being read
    assert not main_window.map_view.isEnabled()
    assert not main_window.edit_toolbar.isEnabled()
    before = len(main_window.controller.scenario.obstacles)
    _menu_action(main_window, "Delete selection").trigger()
    assert main_window.status_message.text() == "edit: opening trap.json is not finished yet"
    _menu_action(main_window, "&Save").trigger()  # refused too: one file job at a time
    assert main_window.status_message.text() == "save: opening trap.json is not finished yet"
    assert len(main_window.controller.scenario.obstacles) == before
    held_reads.set()
    qtbot.waitUntil(lambda: not jobs.busy, timeout=WAIT_MS)
    scenario = main_window.controller.scenario
    assert len(scenario.obstacles) == len(wanted.obstacles)
    assert scenario.goal == wanted.goal
    assert main_window.file_actions.current_path == path
    assert main_window.windowTitle() == "FusionNav - trap.json"
    assert main_window.status_message.text() == "opened trap.json"
    assert main_window.map_view.isEnabled() and main_window.edit_toolbar.isEnabled()
    assert dialogs.notices[-1].text == "Opening trap.json" and dialogs.notices[-1].closed


def test_a_bad_file_opened_in_the_background_is_reported_and_changes_nothing(
        main_window, dialogs, load_bundled, tmp_path, qtbot):
    main_window.load_scenario(load_bundled("fig11_obstacle"))
    shown = main_window.controller.scenario
    bad = tmp_path / "bad.json"
    bad.write_text('{"obstacles": [{"type": "circle", "x": 1, "y": 2, "radius": -1}]}')
    dialogs.paths.append(str(bad))
    _menu_action(main_window, "&Open...").trigger()
    qtbot.waitUntil(lambda: not main_window.file_actions.jobs.busy, timeout=WAIT_MS)
    assert main_window.controller.scenario is shown
    assert len(dialogs.errors) == 1 and dialogs.errors[0].startswith("open: ")
    assert "bad.json" in dialogs.errors[0]
    assert main_window.map_view.isEnabled()


def test_file_save_writes_in_the_background_what_the_scenario_was(
        main_window, dialogs, load_bundled, tmp_path, qtbot):
    from sim.scenario_file import load_scenario

    main_window.load_scenario(load_bundled("fig11_obstacle"))
    main_window.editor.move(("obstacles", 0), 0.5, 0.0)
    moved = main_window.controller.scenario.obstacles[0]
    target = tmp_path / "mine.json"
    dialogs.paths.append(str(target))
    _menu_action(main_window, "&Save").trigger()  # no file yet: Save asks where
    assert main_window.windowTitle() == "FusionNav - mine.json"  # saved from here on ...
    qtbot.waitUntil(lambda: not main_window.file_actions.jobs.busy, timeout=WAIT_MS)
    assert main_window.status_message.text() == "saved mine.json"  # ... once written
    assert not main_window.controller.modified
    assert main_window.editor.undo_stack.isClean()
    assert load_scenario(target).obstacles[0] == moved


def test_a_failed_background_save_leaves_the_scenario_unsaved_with_its_old_file(
        main_window, dialogs, load_bundled, tmp_path, qtbot, monkeypatch):
    import sim.scenario_file as scenario_file

    fa = main_window.file_actions
    first = tmp_path / "first.json"
    main_window.load_scenario(load_bundled("fig11_obstacle"))
    assert fa.save_as(first)
    main_window.editor.move(("obstacles", 0), 0.5, 0.0)

    def refuse(_scenario, path):
        raise OSError(f"[Errno 28] No space left on device: '{Path(path).name}'")

    monkeypatch.setattr(scenario_file, "save_scenario", refuse)
    dialogs.paths.append(str(tmp_path / "second.json"))
    _menu_action(main_window, "Save &as...").trigger()
    qtbot.waitUntil(lambda: not fa.jobs.busy, timeout=WAIT_MS)
    assert dialogs.errors == ["save: [Errno 28] No space left on device: 'second.json'"]
    assert fa.current_path == first  # still the file it had
    assert main_window.controller.modified and main_window.windowTitle().endswith("*")
    assert not main_window.editor.undo_stack.isClean()
    assert not (tmp_path / "second.json").exists()


def test_closing_the_window_waits_for_a_save_being_written(main_window, dialogs, load_bundled,
                                                           tmp_path):
    from sim.scenario_file import load_scenario

    main_window.load_scenario(load_bundled("fig11_obstacle"))
    main_window.editor.move(("obstacles", 0), 0.25, 0.0)
    target = tmp_path / "closing.json"
    dialogs.paths.append(str(target))
    assert main_window.file_actions.save(background=True)
    main_window.close()
    assert dialogs.questions == []  # saved: nothing to ask about
    assert load_scenario(target).obstacles[0] == main_window.controller.scenario.obstacles[0]


def test_the_run_exported_as_csv_in_the_background_is_the_trace(main_window, dialogs,
                                                                load_bundled, tmp_path, qtbot):
    main_window.load_scenario(load_bundled("fig11_obstacle"))
    for _ in range(12):
        main_window.controller.step()
    target = tmp_path / "run.csv"
    dialogs.paths.append(str(target))
    _menu_action(main_window, "Export run as CSV...").trigger()
    qtbot.waitUntil(lambda: not main_window.file_actions.jobs.busy, timeout=WAIT_MS)
    assert main_window.status_message.text() == "exported 12 steps to run.csv"
    with open(target, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    assert len(rows) == 13  # the header and a row a step
    assert [int(r[0]) for r in rows[1:]] == [int(i) for i in
                                            main_window.controller.timeline.trace[:, 0]]


def test_a_recovery_copy_restored_in_the_background_is_unsaved(main_window, dialogs,
                                                               load_bundled, qtbot):
    fa = main_window.file_actions
    main_window.load_scenario(load_bundled("fig7_trap"))
    main_window.controller.modified = True
    assert fa.autosave_now() == fa.recovery_file
    json.loads(fa.recovery_file.read_text())  # a whole JSON document
    main_window.load_scenario(load_bundled("fig11_obstacle"))
    _menu_action(main_window, "Restore recovery copy").trigger()
    qtbot.waitUntil(lambda: not fa.jobs.busy, timeout=WAIT_MS)
    assert len(main_window.controller.scenario.obstacles) == len(
        load_bundled("fig7_trap").obstacles)
    assert main_window.controller.modified
    assert main_window.status_message.text() == "restored the recovery copy: save it to keep it"


@pytest.fixture
def recorded_builds(main_window, monkeypatch):
    """Every session the controller builds and every obstacle batch the map builds, with
    the name of the thread that built it: {"sessions": [(thread, seed)], "batches": [...]}."""
    import app.map_view as map_view
    from sim.engine import Simulation

    builds: dict[str, list] = {"sessions": [], "batches": []}

    def factory(scenario, **kwargs):
        builds["sessions"].append((threading.current_thread().name, kwargs["seed"]))
        return Simulation(scenario, **kwargs)

    real_batch = map_view.static_batch

    def batch(*args, **kwargs):
        builds["batches"].append(threading.current_thread().name)
        return real_batch(*args, **kwargs)

    main_window.controller._factory = factory
    monkeypatch.setattr(map_view, "static_batch", batch)
    return builds


def test_a_large_world_opened_in_the_background_is_built_there_too(
        main_window, dialogs, recorded_builds, tmp_path, qtbot):
    """The session (world, robot, navigator) and the map's obstacle image of a world read
    in the file thread are built there as well; the GUI thread only shows them."""
    from app.map_shapes import IMAGE_BATCH_OUTLINES
    from sim.scenario import CircleObstacle, Scenario
    from sim.scenario_file import save_scenario

    n = IMAGE_BATCH_OUTLINES + 1  # drawn as one image
    circles = [CircleObstacle(1.0 + 0.5 * (i % 100), 1.0 + 0.5 * (i // 100), 0.1)
               for i in range(n)]
    path = tmp_path / "large.json"
    save_scenario(Scenario(bounds_m=(0.0, 0.0, 52.0, 30.0), obstacles=circles), path)
    recorded_builds["sessions"].clear()
    recorded_builds["batches"].clear()
    dialogs.paths.append(str(path))
    _menu_action(main_window, "&Open...").trigger()
    qtbot.waitUntil(lambda: not main_window.file_actions.jobs.busy, timeout=WAIT_MS)
    assert len(main_window.controller.scenario.obstacles) == n
    assert [(thread.split("_")[0], seed) for thread, seed in recorded_builds["sessions"]] == [
        ("fusionnav-file", 0)]
    assert [thread.split("_")[0] for thread in recorded_builds["batches"]] == [
        "fusionnav-file"]
    assert main_window.map_view.static_batch_is_image
    assert main_window.map_view.static_shape_count == n
    main_window.controller.step()  # the session built there runs here
    assert len(main_window.controller.timeline) == 1


def test_a_seed_changed_while_the_file_is_read_builds_the_session_anew(
        main_window, dialogs, held_reads, recorded_builds, load_bundled, tmp_path, qtbot):
    from sim.scenario_file import save_scenario

    path = tmp_path / "trap.json"
    save_scenario(load_bundled("fig7_trap"), path)
    recorded_builds["sessions"].clear()
    dialogs.paths.append(str(path))
    _menu_action(main_window, "&Open...").trigger()
    main_window.controller.set_seed(7)  # the toolbar takes input while the file is read
    held_reads.set()
    qtbot.waitUntil(lambda: not main_window.file_actions.jobs.busy, timeout=WAIT_MS)
    # built in the file thread with the seed of the time, then again here with the new one
    assert [(thread.split("_")[0], seed) for thread, seed in recorded_builds["sessions"]] == [
        ("fusionnav-file", 0), ("MainThread", 7)]
    assert main_window.controller.session.seed == 7
