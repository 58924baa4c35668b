"""Robot mode shows what the robot knows: its own certainty grid, estimate and trails; the
edited scenario only as a labelled reference overlay; a robot restart starts a new session."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from PySide6.QtCore import QObject, Signal

from app.connection_panel import MODE_ROBOT, MODE_SIMULATION
from app.map_layers import KnownGrid
from sim.engine import Simulation


class FakeBridge(QObject):
    """The signals the controller takes from a RobotBridge, driven by the test."""

    sigStep = Signal(object)
    sigLinkState = Signal(str, str)
    sigHello = Signal(object)

    def go(self) -> None:
        pass

    def pause(self) -> None:
        pass

    def emergency_stop(self) -> None:
        pass


def robot_records(scenario, n: int) -> list:
    """n steps of a simulated run as a robot would send them: no true pose, no humans."""
    sim = Simulation(scenario, seed=0)
    return [dataclasses.replace(sim.step(), true_pose=None, human_positions=np.zeros((0, 2)))
            for _ in range(n)]


@pytest.fixture
def robot_window(main_window, load_bundled, monkeypatch):
    window = main_window
    window.load_scenario(load_bundled("default"))
    bridge = FakeBridge()
    with monkeypatch.context() as patch:  # the panel keeps its real bridge for its cleanup
        patch.setattr(window.connection_panel, "bridge", bridge)
        window._on_mode(MODE_ROBOT)
    yield window, bridge
    window._on_mode(MODE_SIMULATION)


def test_robot_mode_draws_the_robots_grid_not_the_edited_scenario(robot_window):
    window, bridge = robot_window
    view = window.map_view
    assert view.layers_shown() == {"scenario": False, "known_grid": True,
                                   "reference_label": False}
    # An edit of the scenario (a moved circle) is not drawn around the robot.
    window.controller.scenario.obstacles[0].x_m += 1.0
    window.controller.notify_scenario_edited()
    assert not view.obstacles_item.isVisible()
    records = robot_records(window.controller.scenario, 12)
    for record in records:
        bridge.sigStep.emit(record)
    assert len(window.controller.timeline) == 12
    # The robot's grid: the last window is where its telemetry says it is.
    tel = records[-1].telemetry
    grid = view.known_grid
    col = int(round((tel.grid_window_origin_m[0] - grid.origin_xy[0]) / grid.cell_m))
    row = int(round((tel.grid_window_origin_m[1] - grid.origin_xy[1]) / grid.cell_m))
    rows, cols = tel.grid_window.shape
    np.testing.assert_array_equal(grid.cells[row:row + rows, col:col + cols], tel.grid_window)
    assert view.known_item.image is not None
    # Its estimate and trails are drawn; the true pose (unknown) is not.
    xs, _ = view.robot_est_item.getData()
    assert xs is not None and len(xs) > 0
    xt, _ = view.robot_true_item.getData()
    assert xt is None or len(xt) == 0
    fx, _ = view.trail_fused.getData()
    assert len(fx) == 12
    # The reference overlay is optional and says what it is.
    window.reference_action.setChecked(True)
    assert view.layers_shown() == {"scenario": True, "known_grid": True,
                                   "reference_label": True}
    assert "reference map" in view.reference_label.textItem.toPlainText()
    window.reference_action.setChecked(False)
    assert not view.obstacles_item.isVisible()


def test_back_in_simulation_mode_the_scenario_is_drawn_again(robot_window):
    window, _bridge = robot_window
    window._on_mode(MODE_SIMULATION)
    assert window.map_view.layers_shown() == {"scenario": True, "known_grid": False,
                                              "reference_label": False}


def test_a_robot_restart_starts_a_new_session_on_the_timeline(robot_window):
    window, bridge = robot_window
    controller = window.controller
    notices: list[str] = []
    controller.sigNotice.connect(notices.append)
    records = robot_records(controller.scenario, 8)
    bridge.sigHello.emit(object())
    for record in records:
        bridge.sigStep.emit(record)
    # The robot's clock goes back (47.9 s -> 23 s in the report) while its count goes on.
    later = dataclasses.replace(records[3], index=20)
    bridge.sigStep.emit(later)
    assert len(controller.timeline) == 1 and controller.timeline.last is later
    assert controller.robot_sessions == 2
    assert "clock went back" in notices[-1]
    # A second HELLO on the connection: the robot restarted.
    bridge.sigHello.emit(object())
    assert len(controller.timeline) == 0 and controller.robot_sessions == 3
    assert "HELLO again" in notices[-1]


def test_known_grid_grows_to_hold_every_window_and_newer_values_win():
    grid = KnownGrid()
    grid.paste(np.full((3, 3), 5.0), (1.0, 2.0), 0.5)
    assert grid.cells.shape == (3, 3) and grid.origin_xy == (1.0, 2.0)
    # One cell left and one below the first window: the grid grows down-left by 1 + margin.
    grid.paste(np.full((3, 3), 9.0), (0.5, 1.5), 0.5)
    m = KnownGrid.GROW_MARGIN_CELLS
    assert grid.origin_xy == pytest.approx((0.5 - m * 0.5, 1.5 - m * 0.5))
    r0 = c0 = m  # where (0.5, 1.5) is now
    assert grid.cells[r0, c0] == 9.0  # the new window's corner
    assert grid.cells[r0 + 3, c0 + 3] == 5.0  # the old window's far corner survives
    assert grid.cells[r0 + 1, c0 + 1] == 9.0  # the overlap takes the newer value
