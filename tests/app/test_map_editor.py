"""Map editor: every tool edits the real scenario, every edit undoes and redoes, the world follows."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.map_editor import EditError, rotated, translated
from sim.scenario import CircleObstacle, PolygonObstacle, WallObstacle
from sim.world import World


@pytest.fixture
def window(main_window, load_bundled):
    main_window.load_scenario(load_bundled("fig11_obstacle"))
    return main_window


def world_circles(scenario) -> np.ndarray:
    return World.from_scenario(scenario).circles


def test_add_move_undo_redo_a_circle_changes_the_world_and_back(window):
    editor, scenario = window.editor, window.controller.scenario
    n0 = len(scenario.obstacles)
    circles0 = world_circles(scenario).copy()
    shapes0 = window.map_view.static_shape_count
    # Circle tool: press at the centre, release 0.5 m away -> radius 0.5 m.
    editor.set_tool("circle")
    assert editor.press(5.0, 7.0)
    editor.drag(5.3, 7.4)
    assert editor.release(5.3, 7.4)
    assert len(scenario.obstacles) == n0 + 1
    added = scenario.obstacles[-1]
    assert (added.x_m, added.y_m, added.radius_m) == pytest.approx((5.0, 7.0, 0.5))
    assert window.map_view.static_shape_count == shapes0 + 1
    circles1 = world_circles(scenario)
    assert circles1.shape[0] == circles0.shape[0] + 1
    assert [5.0, 7.0, 0.5] in np.round(circles1, 9).tolist()
    # Select tool: drag it by (+1.0, -0.5).
    editor.set_tool("select")
    assert editor.press(5.1, 7.1)
    editor.drag(6.1, 6.6)
    assert editor.release(6.1, 6.6)
    moved = scenario.obstacles[-1]
    assert (moved.x_m, moved.y_m) == pytest.approx((6.0, 6.5))
    assert [6.0, 6.5, 0.5] in np.round(world_circles(scenario), 9).tolist()
    # Undo the move, then the add: the world is what it was.
    editor.undo()
    assert (scenario.obstacles[-1].x_m, scenario.obstacles[-1].y_m) == pytest.approx((5.0, 7.0))
    editor.undo()
    assert len(scenario.obstacles) == n0
    assert np.array_equal(world_circles(scenario), circles0)
    assert window.map_view.static_shape_count == shapes0
    # Redo both.
    editor.redo()
    editor.redo()
    assert (scenario.obstacles[-1].x_m, scenario.obstacles[-1].y_m) == pytest.approx((6.0, 6.5))


def test_wall_box_and_polygon_tools(window):
    editor, scenario = window.editor, window.controller.scenario
    n0 = len(scenario.obstacles)
    editor.set_tool("wall")
    editor.press(2.0, 1.0)
    editor.release(2.0, 3.0)
    wall = scenario.obstacles[-1]
    assert isinstance(wall, WallObstacle)
    assert (wall.x0_m, wall.y0_m, wall.x1_m, wall.y1_m) == (2.0, 1.0, 2.0, 3.0)
    editor.set_tool("box")
    editor.press(6.0, 1.0)
    editor.release(7.0, 2.5)
    box = scenario.obstacles[-1]
    assert isinstance(box, PolygonObstacle)
    assert box.points == [(6.0, 1.0), (7.0, 1.0), (7.0, 2.5), (6.0, 2.5)]
    editor.set_tool("polygon")
    for xy in ((3.0, 6.0), (4.0, 6.0), (3.5, 7.0)):
        editor.click(*xy)
    assert editor.click(3.5, 7.0, double=True)
    tri = scenario.obstacles[-1]
    assert tri.points == [(3.0, 6.0), (4.0, 6.0), (3.5, 7.0)]
    assert len(scenario.obstacles) == n0 + 3
    # A tiny drag creates nothing.
    editor.set_tool("wall")
    editor.press(1.0, 1.0)
    assert not editor.release(1.01, 1.0)
    assert len(scenario.obstacles) == n0 + 3


def test_rotate_a_wall_about_its_midpoint_and_delete_with_undo(window):
    editor, scenario = window.editor, window.controller.scenario
    ref = editor.add("obstacles", WallObstacle(1.0, 1.0, 3.0, 1.0, 0.1))
    editor.rotate(ref, 90.0)
    wall = scenario.obstacles[ref[1]]
    # Midpoint (2, 1); +90 deg CCW turns (1, 1)-(3, 1) into (2, 0)-(2, 2).
    assert (wall.x0_m, wall.y0_m, wall.x1_m, wall.y1_m) == pytest.approx((2.0, 0.0, 2.0, 2.0))
    editor.delete(ref)
    assert wall not in scenario.obstacles
    editor.undo()
    assert scenario.obstacles[ref[1]] is wall


def test_pure_edit_geometry():
    poly = PolygonObstacle(points=[(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)])
    assert translated(poly, 1.0, -1.0).points == [(1.0, -1.0), (3.0, -1.0), (3.0, 1.0), (1.0, 1.0)]
    turned = rotated(poly, math.pi / 2)  # about the centre (1, 1): the square maps onto itself
    assert np.allclose(turned.points, [(2.0, 0.0), (2.0, 2.0), (0.0, 2.0), (0.0, 0.0)])
    circle = CircleObstacle(1.0, 2.0, 0.3)
    assert translated(circle, 0.5, 0.5) == CircleObstacle(1.5, 2.5, 0.3)
    assert poly.points[0] == (0.0, 0.0)  # edits copy, never mutate


def test_traps_humans_paths_gps_start_goal(window):
    editor, scenario = window.editor, window.controller.scenario
    editor.set_tool("trap_V")
    editor.click(5.0, 7.0)
    assert scenario.traps[-1].kind == "V"
    assert (scenario.traps[-1].x_m, scenario.traps[-1].y_m) == (5.0, 7.0)
    segments_with_trap = World.from_scenario(scenario).segments.shape[0]
    editor.undo()
    assert World.from_scenario(scenario).segments.shape[0] < segments_with_trap
    editor.set_tool("human")
    editor.click(2.0, 7.0)
    human_ref = ("humans", len(scenario.humans) - 1)
    assert editor.selection == human_ref
    editor.set_tool("human_path")
    editor.click(4.0, 7.0)
    human = scenario.humans[-1]
    assert human.path == [(2.0, 7.0), (4.0, 7.0)]
    assert human.mode == "pingpong"
    # The human walks its path: after 2 s at 0.5 m/s it is 1 m along.
    assert human.position_at(2.0) == pytest.approx((3.0, 7.0))
    editor.set_tool("gps")
    editor.click(5.0, 1.0)
    assert (scenario.gps_receivers[-1].x_m, scenario.gps_receivers[-1].y_m) == (5.0, 1.0)
    # The new receiver reaches the navigator's localisation parameters after the reset.
    receivers = window.controller.session.nav_params.localization.gps_receivers_m
    assert receivers[-1][:2] == (5.0, 1.0)
    # Drag the start marker by (0.5, 0.5); set the goal with its tool.
    start = scenario.start
    editor.set_tool("select")
    assert editor.press(start.x_m, start.y_m)
    editor.release(start.x_m + 0.5, start.y_m + 0.5)
    assert (scenario.start.x_m, scenario.start.y_m) == pytest.approx((start.x_m + 0.5, start.y_m + 0.5))
    editor.set_tool("goal")
    editor.click(8.0, 2.0)
    assert scenario.goal == (8.0, 2.0)
    assert window.controller.session.goal_xy == (8.0, 2.0)
    editor.undo()
    assert scenario.goal != (8.0, 2.0)


def test_an_edit_resets_the_run_and_editing_is_refused_while_running(window):
    editor, controller = window.editor, window.controller
    for _ in range(5):
        controller.step()
    assert controller.state == "paused"
    editor.add("obstacles", CircleObstacle(5.0, 8.0, 0.2))
    assert controller.state == "idle"
    assert len(controller.timeline) == 0
    controller.run()
    n = len(controller.scenario.obstacles)
    with pytest.raises(EditError, match="pause or reset"):
        editor.add("obstacles", CircleObstacle(5.0, 9.0, 0.2))
    assert len(controller.scenario.obstacles) == n
    controller.pause()


def test_dragging_one_of_many_obstacles_redraws_only_the_dragged_one(window):
    editor, scenario, view = window.editor, window.controller.scenario, window.map_view
    for i in range(50):
        scenario.obstacles.append(CircleObstacle(0.5 + 0.15 * i, 0.5, 0.05))
    window.controller.notify_scenario_edited()
    total = view.static_shape_count
    editor.set_tool("select")
    target = scenario.obstacles[-1]
    assert editor.press(target.x_m, target.y_m)
    assert view.static_shape_count == total - 1  # left out of the batch while dragged
    editor.drag(target.x_m + 1.0, target.y_m + 1.0)
    rect = view.drag_item.path().boundingRect()
    assert rect.center().x() == pytest.approx(target.x_m + 1.0, abs=1e-6)
    assert rect.center().y() == pytest.approx(target.y_m + 1.0, abs=1e-6)
    editor.release(target.x_m + 1.0, target.y_m + 1.0)
    assert view.static_shape_count == total
    assert view.drag_item.path().isEmpty()


def _viewport_pos(view, x_m: float, y_m: float):
    from PySide6.QtCore import QPointF

    scene = view.view_box.mapViewToScene(QPointF(x_m, y_m))
    return view.mapFromScene(scene)


def test_real_mouse_click_and_drag_on_the_map(window, qtbot):
    """Mouse events on the viewport reach the editor through the ViewBox, in world metres."""
    from PySide6.QtCore import Qt

    view, scenario = window.map_view, window.controller.scenario
    window.show()
    qtbot.waitExposed(window)
    view.fit_bounds()
    window.tool_actions["gps"].trigger()
    n = len(scenario.gps_receivers)
    qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton, pos=_viewport_pos(view, 4.0, 6.0))
    assert len(scenario.gps_receivers) == n + 1
    added = scenario.gps_receivers[-1]
    assert (added.x_m, added.y_m) == pytest.approx((4.0, 6.0), abs=0.1)  # within a pixel or two
    # Drag the new receiver 2 m to the right with the select tool.
    window.tool_actions["select"].trigger()
    vp = view.viewport()
    qtbot.mousePress(vp, Qt.MouseButton.LeftButton, pos=_viewport_pos(view, added.x_m, added.y_m))
    for k in range(1, 6):
        qtbot.mouseMove(vp, pos=_viewport_pos(view, added.x_m + 0.4 * k, added.y_m))
    qtbot.mouseRelease(vp, Qt.MouseButton.LeftButton,
                       pos=_viewport_pos(view, added.x_m + 2.0, added.y_m))
    moved = scenario.gps_receivers[-1]
    assert moved.x_m == pytest.approx(added.x_m + 2.0, abs=0.1)
    assert moved.y_m == pytest.approx(added.y_m, abs=0.1)


def test_drag_a_human_waypoint_and_undo(window):
    editor, scenario = window.editor, window.controller.scenario
    from sim.scenario import Human

    ref = editor.add("humans", Human(path=[(2.0, 7.0), (4.0, 7.0)], speed_m_s=0.5,
                                     mode="pingpong"))
    editor.selection = ref
    editor.set_tool("select")
    assert editor.press(4.0, 7.0)  # the second waypoint of the selected human
    editor.release(4.5, 8.0)
    assert scenario.humans[ref[1]].path == [(2.0, 7.0), (4.5, 8.0)]
    editor.undo()
    assert scenario.humans[ref[1]].path == [(2.0, 7.0), (4.0, 7.0)]


def test_shift_drag_turns_a_box_about_its_centre_in_one_undoable_step(window):
    from sim.scenario import PolygonObstacle

    editor, scenario, view = window.editor, window.controller.scenario, window.map_view
    box = [(6.0, 6.0), (8.0, 6.0), (8.0, 7.0), (6.0, 7.0)]  # centre (7, 6.5)
    ref = editor.add("obstacles", PolygonObstacle(points=list(box)))
    editor.set_tool("select")
    # Press on the box's right edge (east of the centre), sweep a quarter turn to the north.
    assert editor.press(7.9, 6.5, rotate=True)
    editor.drag(7.0 + 0.6, 6.5 + 0.6)  # 45 deg: the preview shows the turned outline
    preview = view.drag_item.path().boundingRect()
    assert preview.width() == pytest.approx((2.0 + 1.0) / math.sqrt(2.0), abs=0.05)  # 2x1 at 45°
    editor.release(7.0, 6.5 + 0.9)
    turned = scenario.obstacles[ref[1]].points
    # 90 deg CCW about (7, 6.5): (x, y) -> (7 - (y - 6.5), 6.5 + (x - 7))
    expected = [(7.0 - (y - 6.5), 6.5 + (x - 7.0)) for x, y in box]
    assert np.allclose(turned, expected, atol=1e-9)
    editor.undo()
    assert np.allclose(scenario.obstacles[ref[1]].points, box)
    # Without Shift the same gesture moves the box instead.
    assert editor.press(7.9, 6.5)
    editor.release(7.9, 7.4)
    assert np.allclose(scenario.obstacles[ref[1]].points, [(x, y + 0.9) for x, y in box])


def test_shift_drag_points_the_start_heading_at_the_pointer(window):
    editor, scenario = window.editor, window.controller.scenario
    start = scenario.start
    editor.set_tool("select")
    assert editor.press(start.x_m, start.y_m, rotate=True)
    editor.release(start.x_m - 1.0, start.y_m + 1.0)  # north-west
    assert scenario.start.heading_rad == pytest.approx(math.radians(135.0), abs=1e-9)
    assert (scenario.start.x_m, scenario.start.y_m) == (start.x_m, start.y_m)
    editor.undo()
    assert scenario.start == start


def test_real_shift_drag_on_the_map_rotates(window, qtbot):
    from PySide6.QtCore import QEvent, QPointF, Qt
    from PySide6.QtGui import QMouseEvent
    from PySide6.QtWidgets import QApplication

    from sim.scenario import WallObstacle

    view, editor, scenario = window.map_view, window.editor, window.controller.scenario
    ref = editor.add("obstacles", WallObstacle(5.0, 8.0, 7.0, 8.0, 0.1))  # centre (6, 8)
    window.show()
    qtbot.waitExposed(window)
    view.fit_bounds()
    window.tool_actions["select"].trigger()
    vp, shift = view.viewport(), Qt.KeyboardModifier.ShiftModifier
    qtbot.mousePress(vp, Qt.MouseButton.LeftButton, shift, pos=_viewport_pos(view, 6.9, 8.0))
    for k in range(1, 7):  # QTest moves carry no modifiers: send Shift-held moves directly
        a = math.radians(15.0 * k)
        pos = QPointF(_viewport_pos(view, 6.0 + 0.9 * math.cos(a), 8.0 + 0.9 * math.sin(a)))
        QApplication.sendEvent(vp, QMouseEvent(QEvent.Type.MouseMove, pos,
                                               QPointF(vp.mapToGlobal(pos.toPoint())),
                                               Qt.MouseButton.NoButton,
                                               Qt.MouseButton.LeftButton, shift))
    qtbot.mouseRelease(vp, Qt.MouseButton.LeftButton, shift, pos=_viewport_pos(view, 6.0, 8.9))
    wall = scenario.obstacles[ref[1]]
    assert (wall.x0_m, wall.x1_m) == pytest.approx((6.0, 6.0), abs=0.05)  # now north-south
    assert sorted((wall.y0_m, wall.y1_m)) == pytest.approx([7.0, 9.0], abs=0.05)
