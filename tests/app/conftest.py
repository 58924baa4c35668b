"""Fixtures for the app tests: an offscreen Qt platform, scripted dialogs, a main window."""

from __future__ import annotations

import gc
import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import pytest  # noqa: E402

from app.resources import scenario_path  # noqa: E402


@pytest.fixture(autouse=True)
def garbage_collected_in_the_main_thread():
    """What app.main does with pyqtgraph's GarbageCollector, for the tests: no automatic
    cyclic collection while a test runs (it could run in an emulator or link thread and destroy
    Qt objects there, which deadlocks: a hang seen in test_robot_bridge), a full collection in
    the main thread after it (this fixture is torn down last, after the test's widgets)."""
    gc.disable()
    yield
    gc.collect()
    gc.enable()


@pytest.fixture
def dialogs():
    from app.dialogs import ScriptedDialogs

    return ScriptedDialogs()


@pytest.fixture
def main_window(qtbot, dialogs, tmp_path):
    """The real main window (all panels docked), offscreen, autosave timer off, recovery copy
    in tmp_path; timers stopped and panels disconnected at teardown."""
    from app.main_window import MainWindow

    window = MainWindow(dialogs=dialogs, recovery_file=tmp_path / "recovery.json",
                        autosave_interval_ms=0)
    qtbot.addWidget(window)
    window.resize(1600, 1000)
    yield window
    window.controller.modified = False  # no unsaved-changes prompt at teardown
    window.cleanup()


@pytest.fixture
def load_bundled():
    """load_bundled("fig11_obstacle") -> the Scenario from resources/scenarios."""
    from sim.scenario_file import load_scenario

    def load(name: str):
        return load_scenario(scenario_path(name))

    return load
