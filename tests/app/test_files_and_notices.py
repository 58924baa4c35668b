"""File dialogs start in the documents folder, a shipped example opens as an untitled copy,
every action that resets a run says so, old messages go, and hidden panels wait their turn."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.resources import scenario_path


@pytest.fixture
def docs(monkeypatch, tmp_path) -> Path:
    folder = tmp_path / "Documents"
    folder.mkdir()
    monkeypatch.setattr("app.file_actions.documents_dir", lambda: folder)
    return folder


def test_file_dialogs_start_in_the_documents_folder(main_window, dialogs, docs, load_bundled):
    fa = main_window.file_actions
    main_window.load_scenario(load_bundled("fig11_obstacle"))
    assert not fa.save_as()  # the scripted dialog answers Cancel
    assert not fa.open_scenario()
    assert not fa.import_ros_map()
    assert not fa.export_csv()
    assert not fa.export_png()
    asked = [where for _title, where in dialogs.asked]
    assert len(asked) == 5
    for where in asked:
        assert Path(where) == docs or Path(where).parent == docs, where
    assert Path(asked[0]).name == "fig11_obstacle.json"


def test_a_shipped_example_opens_as_an_untitled_copy(main_window, dialogs, docs, tmp_path):
    shipped = scenario_path("default")
    before = shipped.read_bytes()
    fa = main_window.file_actions
    assert fa.open_scenario(shipped)
    assert fa.current_path is None
    assert "copy of the example" in main_window.windowTitle()
    main_window.editor.move(("obstacles", 0), 0.5, 0.0)
    assert not fa.save()  # Ctrl+S asks where (the scripted dialog cancels) ...
    assert dialogs.asked[-1][0] == "Save scenario as"
    assert Path(dialogs.asked[-1][1]) == docs / "default.json"
    assert shipped.read_bytes() == before  # ... and the example is untouched
    dialogs.paths.append(str(tmp_path / "mine.json"))
    assert fa.save()
    assert fa.current_path == tmp_path / "mine.json"
    assert shipped.read_bytes() == before


def test_changing_the_method_says_the_run_was_reset(main_window, load_bundled):
    main_window.load_scenario(load_bundled("fig11_obstacle"))
    for _ in range(3):
        main_window.controller.step()
    main_window.run_toolbar.method_combo.setCurrentText("vfh")
    assert main_window.status_message.text() == "method vfh: the run was reset (3 steps cleared)"
    assert len(main_window.controller.timeline) == 0


def test_saving_weights_says_the_run_was_reset(main_window, load_bundled, tmp_path, qtbot):
    from nav.neural import SteeringNetwork

    main_window.load_scenario(load_bundled("fig11_obstacle"))
    main_window.controller.step()
    panel = main_window.panels["TrainingPanel"]
    panel.network = SteeringNetwork.load_default()
    panel.result = type("R", (), {"epochs_run": 1, "final_mse": 0.1, "stopped": False})()
    assert panel.save_weights(tmp_path / "w.npz") is not None
    assert main_window.status_message.text() == (
        "network weights w.npz in use: the run was reset (1 steps cleared)")


def test_a_message_is_cleared_after_its_time(main_window, qtbot):
    main_window.show_message("EMERGENCY STOP", timeout_ms=20)
    assert main_window.status_message.text() == "EMERGENCY STOP"
    qtbot.waitUntil(lambda: main_window.status_message.text() == "", timeout=2000)


def test_first_step_reads_step_1_at_the_metrics_time(main_window, load_bundled):
    main_window.load_scenario(load_bundled("fig11_obstacle"))
    main_window.controller.step()
    assert main_window.timeline_widget.label.text().startswith("step 1 / 1   t = 0.1 s")
    assert main_window.status_time.text() == "t = 0.1 s"


def test_a_panel_behind_a_tab_is_drawn_when_its_tab_is_shown(main_window, load_bundled, qtbot):
    window = main_window
    window.load_scenario(load_bundled("fig11_obstacle"))
    window.show()
    qtbot.waitExposed(window)
    network, sensors = window.docks["NetworkPanel"], window.docks["SensorsPanel"]
    if not window.tabifiedDockWidgets(network):
        window.tabifyDockWidget(network, sensors)
    network.raise_()
    qtbot.waitUntil(lambda: window.panels["SensorsPanel"].visibleRegion().isEmpty(), timeout=2000)
    binding = window.bindings["SensorsPanel"]
    before = binding.updates
    for _ in range(3):
        window.controller.step()
    assert binding.updates == before  # hidden: not redrawn
    sensors.raise_()
    qtbot.waitUntil(lambda: binding.last_index == 2, timeout=2000)  # caught up at once
    assert window.bindings["NetworkPanel"].last_index == 2
