"""The real main window, offscreen: run, panels, files, parameters, errors, closing."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtGui import QKeySequence

from app.resources import scenario_path
from sim.scenario import CircleObstacle
from sim.scenario_file import load_scenario, scenario_to_dict

STEP_PANELS = ("HistogramPanel", "NetworkPanel", "SensorsPanel", "AgpmPanel",
               "LocalizationPanel", "MetricsPanel")


def test_all_panels_are_docked_with_a_view_menu_entry(main_window):
    for name in STEP_PANELS + ("ParametersPanel", "TrainingPanel"):
        assert name in main_window.docks, name
    titles = [a.text() for a in main_window.view_menu.actions()]
    assert "Polar histogram" in titles and "Parameters" in titles


def test_step_moves_the_robot_and_every_panel_gets_the_step(main_window, load_bundled):
    window = main_window
    window.load_scenario(load_bundled("default"))
    start = window.controller.scenario.start
    for _ in range(25):
        window.run_toolbar.action_step.trigger()  # the N shortcut's action
    last = window.controller.timeline.last
    assert last.index == 24
    assert math.hypot(last.true_pose.x_m - start.x_m, last.true_pose.y_m - start.y_m) > 0.1
    for name in STEP_PANELS:
        assert window.bindings[name].last_index == 24, name
    assert window.map_view.last_record is last
    assert window.status_time.text() == f"t = {last.end_time_s:.1f} s"  # the metrics' clock


def test_run_control_shortcuts(main_window, load_bundled):
    """Space run/pause, N step, R reset, Esc stop. (The offscreen platform never activates a
    window, so key events cannot reach shortcuts: check the bindings, then trigger them.)"""
    bar = main_window.run_toolbar
    assert bar.action_toggle.shortcut() == QKeySequence(Qt.Key.Key_Space)
    assert bar.action_step.shortcut() == QKeySequence("N")
    assert bar.action_reset.shortcut() == QKeySequence("R")
    assert bar.action_stop.shortcut() == QKeySequence("Esc")
    main_window.load_scenario(load_bundled("fig11_obstacle"))
    controller = main_window.controller
    bar.action_toggle.trigger()
    assert controller.state == "running"
    bar.action_stop.trigger()
    assert controller.state == "paused"
    bar.action_step.trigger()
    assert len(controller.timeline) >= 1
    bar.action_reset.trigger()
    assert controller.state == "idle" and len(controller.timeline) == 0


def test_fig11_run_at_max_speed_reaches_the_goal(main_window, load_bundled, qtbot):
    window = main_window
    window.load_scenario(load_bundled("fig11_obstacle"))
    window.run_toolbar.set_speed(None)  # max
    window.run_toolbar.action_run.trigger()
    assert window.controller.state == "running"
    qtbot.waitUntil(lambda: window.controller.state == "finished", timeout=60_000)
    last = window.controller.timeline.last
    assert last.outcome == "success"
    gx, gy = window.controller.scenario.goal
    assert math.hypot(last.true_pose.x_m - gx, last.true_pose.y_m - gy) <= \
        window.controller.scenario.goal_tolerance_m
    assert window.status_outcome.text() == "success"
    assert window.bindings["MetricsPanel"].last_index == last.index


def test_save_and_reopen_a_scenario(main_window, load_bundled, tmp_path):
    window = main_window
    window.load_scenario(load_bundled("fig11_obstacle"))
    window.editor.add("obstacles", CircleObstacle(6.5, 6.0, 0.35))
    assert window.controller.modified
    path = tmp_path / "edited.json"
    assert window.file_actions.save_as(path)
    assert not window.controller.modified
    saved = scenario_to_dict(window.controller.scenario)
    window.file_actions.new_scenario()
    assert window.controller.scenario.obstacles == []
    assert window.file_actions.open_scenario(path)
    assert scenario_to_dict(window.controller.scenario) == saved
    assert CircleObstacle(6.5, 6.0, 0.35) in window.controller.scenario.obstacles
    assert window.file_actions.current_path == path
    assert "edited.json" in window.windowTitle()


def test_parameter_change_through_the_parameters_panel_reaches_the_navigator(main_window,
                                                                             load_bundled):
    window = main_window
    window.load_scenario(load_bundled("fig11_obstacle"))
    panel = window.panels["ParametersPanel"]
    panel.editor("vfh.threshold").setText("275")
    assert panel.apply() is not None  # emits sigParametersChanged(nav, sim)
    assert window.controller.scenario.nav.vfh.threshold == pytest.approx(275.0)
    record = window.controller.step()
    assert record.telemetry.pod_threshold == pytest.approx(275.0)
    # Binary sectors follow the new threshold: spod > 275.
    assert np.array_equal(record.telemetry.pod_binary, record.telemetry.spod > 275.0)


def test_a_method_parameter_set_in_the_panel_reaches_the_running_method(main_window,
                                                                       load_bundled):
    window = main_window
    window.load_scenario(load_bundled("fig12_human_obstacle"))
    panel = window.panels["ParametersPanel"]
    toolbar = window.run_toolbar
    toolbar.method_combo.setCurrentText("dwa")  # the toolbar's choice resets the run
    assert panel.method == "dwa"
    assert panel.tabs.tabText(panel.tabs.count() - 1) == "Method: dwa"
    toolbar.method_combo.setCurrentText("paper")
    assert panel.tabs.tabText(panel.tabs.count() - 1) == "Method: paper"
    panel.editor("method.human_speed.enabled").setChecked(False)
    assert panel.apply() is not None
    scenario = window.controller.scenario
    assert scenario.method_params["paper"].human_speed.enabled is False
    assert window.controller.modified
    assert window.controller.session.navigator._method.method_params == \
        scenario.method_params["paper"]
    # saved with the scenario: only the changed field
    assert scenario_to_dict(scenario)["method_params"] == {
        "paper": {"human_speed": {"enabled": False}}}


def test_malformed_scenario_file_shows_an_error_and_keeps_the_old_scenario(main_window,
                                                                           load_bundled,
                                                                           dialogs, tmp_path):
    window = main_window
    window.load_scenario(load_bundled("fig11_obstacle"))
    before = window.controller.scenario
    bad = tmp_path / "broken.json"
    text = scenario_path("fig11_obstacle").read_text().replace('"radius_m": 0.6',
                                                               '"radius_m": -1')
    assert '"radius_m": -1' in text
    bad.write_text(text)
    assert not window.file_actions.open_scenario(bad)
    assert window.controller.scenario is before
    assert dialogs.errors and "broken.json" in dialogs.errors[-1]
    assert "radius" in dialogs.errors[-1]
    assert window.status_message.text().startswith("error:")
    truncated = tmp_path / "truncated.json"
    truncated.write_text('{"format": "fusionnav-scenario", "version": 1, "obst')
    assert not window.file_actions.open_scenario(truncated)
    assert "invalid JSON" in dialogs.errors[-1]
    assert window.controller.scenario is before
    # The app keeps running.
    assert window.controller.step().index == 0


def test_unsaved_changes_prompt_on_close(main_window, load_bundled, dialogs):
    window = main_window
    window.load_scenario(load_bundled("fig11_obstacle"))
    window.show()
    window.editor.add("obstacles", CircleObstacle(6.5, 6.0, 0.35))
    dialogs.answers.append("cancel")
    assert not window.close()
    assert window.isVisible()
    assert dialogs.questions == ["fig11_obstacle"]
    dialogs.answers.append("discard")
    assert window.close()


def test_autosave_writes_a_loadable_recovery_copy(main_window, load_bundled, tmp_path):
    window = main_window
    window.load_scenario(load_bundled("fig11_obstacle"))
    assert window.file_actions.autosave_now() is None  # nothing changed: nothing written
    window.editor.add("obstacles", CircleObstacle(3.0, 7.0, 0.4))
    path = window.file_actions.autosave_now()
    assert path == window.file_actions.recovery_file and path.exists()
    recovered = load_scenario(path)
    assert CircleObstacle(3.0, 7.0, 0.4) in recovered.obstacles
    # After a crash the copy is restored as an unsaved scenario.
    window.controller.modified = False
    window.file_actions.new_scenario()
    assert window.file_actions.restore_recovery()
    assert CircleObstacle(3.0, 7.0, 0.4) in window.controller.scenario.obstacles
    assert window.controller.modified and window.file_actions.current_path is None
    # Saving to a real file removes the recovery copy.
    assert window.file_actions.save_as(tmp_path / "kept.json")
    assert not path.exists()


def test_the_autosave_timer_writes_the_recovery_copy_in_its_own_thread(main_window, load_bundled,
                                                                         monkeypatch):
    import threading

    import sim.scenario_file
    from app.file_actions import scenario_snapshot

    window = main_window
    actions = window.file_actions
    window.load_scenario(load_bundled("fig11_obstacle"))
    assert actions.autosave_in_background() is None  # nothing changed: nothing started
    window.editor.add("obstacles", CircleObstacle(3.0, 7.0, 0.4))
    writers = []
    real_save = sim.scenario_file.save_scenario
    release = threading.Event()

    def recording_save(scenario, path):
        writers.append((threading.current_thread().name, len(scenario.obstacles)))
        assert release.wait(10.0)  # held until the GUI thread has tried a second one
        real_save(scenario, path)

    monkeypatch.setattr(sim.scenario_file, "save_scenario", recording_save)
    future = actions.autosave_in_background()
    assert future is not None and not future.done()
    assert actions.autosave_in_background() is None  # one copy at a time
    release.set()
    actions.wait_for_autosave()
    assert future.done() and future.result() is None
    n = len(window.controller.scenario.obstacles)
    assert writers == [(writers[0][0], n)] and writers[0][0].startswith("fusionnav-autosave")
    assert writers[0][0] != threading.current_thread().name
    assert CircleObstacle(3.0, 7.0, 0.4) in load_scenario(actions.recovery_file).obstacles
    # The snapshot's lists are its own: an edit after it changes nothing in what is written.
    snapshot = scenario_snapshot(window.controller.scenario)
    window.editor.add("obstacles", CircleObstacle(5.0, 7.0, 0.2))
    assert len(snapshot.obstacles) == n and len(window.controller.scenario.obstacles) == n + 1
    # Discarding the copy waits for one being written: it does not come back afterwards.
    assert actions.autosave_in_background() is not None
    actions.discard_recovery()
    assert not actions.recovery_file.exists()


def test_a_background_autosave_that_fails_says_why(main_window, load_bundled, qtbot, tmp_path):
    from app.file_actions import FileActions

    window = main_window
    window.load_scenario(load_bundled("fig11_obstacle"))
    window.editor.add("obstacles", CircleObstacle(3.0, 7.0, 0.4))
    folder = tmp_path / "a folder"
    folder.mkdir()
    actions = FileActions(window.controller, window.editor, recovery_file=folder,
                          autosave_interval_ms=0)
    messages = []
    actions.sigMessage.connect(messages.append)
    with qtbot.waitSignal(actions.sigMessage, timeout=10_000):
        assert actions.autosave_in_background() is not None
    assert len(messages) == 1 and messages[0].startswith("autosave skipped: ")
    assert "folder" in messages[0]
    actions.stop_autosave()


def test_import_ros_map_as_raster_layer_and_undo(main_window, load_bundled):
    window = main_window
    window.load_scenario(load_bundled("fig11_obstacle"))
    assert window.file_actions.import_ros_map(scenario_path("barn_example").with_suffix(".yaml"))
    raster = window.controller.scenario.raster
    assert raster is not None and raster.occupied.any()
    rows, cols = raster.occupied.shape
    item = window.map_view.raster_item
    assert item.isVisible()
    rect = item.mapRectToParent(item.boundingRect())
    assert rect.width() == pytest.approx(cols * raster.resolution_m)
    assert rect.height() == pytest.approx(rows * raster.resolution_m)
    assert rect.left() == pytest.approx(raster.origin_xy[0])
    window.editor.undo()
    assert window.controller.scenario.raster is None
    assert not item.isVisible()


def test_bad_ros_map_reports_the_error(main_window, load_bundled, dialogs, tmp_path):
    window = main_window
    window.load_scenario(load_bundled("fig11_obstacle"))
    bad = tmp_path / "map.yaml"
    bad.write_text("image: missing.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    assert not window.file_actions.import_ros_map(bad)
    assert "map.yaml" in dialogs.errors[-1]
    assert window.controller.scenario.raster is None


def test_export_csv_has_one_row_per_step_and_png_is_written(main_window, load_bundled, tmp_path):
    window = main_window
    window.load_scenario(load_bundled("fig11_obstacle"))
    for _ in range(12):
        window.controller.step()
    csv_path = tmp_path / "run.csv"
    assert window.file_actions.export_csv(csv_path)
    with open(csv_path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 12
    assert [int(r["index"]) for r in rows] == list(range(12))
    last = window.controller.timeline.last
    assert float(rows[-1]["true_x_m"]) == pytest.approx(last.true_pose.x_m, rel=1e-5)
    assert float(rows[-1]["est_y_m"]) == pytest.approx(last.telemetry.pose.y_m, rel=1e-5, abs=1e-6)
    png_path = tmp_path / "map.png"
    assert window.file_actions.export_png(png_path, width_px=800)
    assert png_path.stat().st_size > 1000


def test_main_without_a_display_prints_one_line_and_exits_2(monkeypatch, capsys):
    from app.main import display_available, main

    assert not display_available({}, "linux")
    assert display_available({"QT_QPA_PLATFORM": "offscreen"}, "linux")
    assert display_available({"DISPLAY": ":0"}, "linux")
    assert not display_available({"QT_QPA_PLATFORM": "xcb"}, "linux")
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    assert main([]) == 2
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    assert "fusionnav run --help" in out[0]


def test_missing_x11_libraries_are_named_instead_of_a_qt_plugin_dump():
    from app.main import missing_x11_libraries

    def nothing(_name):
        return None

    x11 = {"DISPLAY": ":0"}
    assert missing_x11_libraries(x11, "linux", nothing) == ["libxcb-cursor0", "libxkbcommon-x11-0"]
    assert missing_x11_libraries(x11, "linux", lambda name: f"lib{name}.so") == []
    assert missing_x11_libraries({"QT_QPA_PLATFORM": "offscreen", "DISPLAY": ":0"}, "linux",
                                 nothing) == []
    assert missing_x11_libraries({"WAYLAND_DISPLAY": "w", "DISPLAY": ":0"}, "linux", nothing) == []
    assert missing_x11_libraries(x11, "darwin", nothing) == []


def test_the_map_legend_can_be_hidden_from_the_view_menu(main_window):
    legend = main_window.map_view.legend
    assert legend.isVisible() and main_window.legend_action.isChecked()
    main_window.legend_action.setChecked(False)
    assert not legend.isVisible()
    main_window.legend_action.setChecked(True)
    assert legend.isVisible()
