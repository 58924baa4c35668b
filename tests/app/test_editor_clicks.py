"""The editor through real mouse events on the map: a click selects what is under it (every kind
of object), Delete removes what is selected, a double-click finishes a polygon without a
repeated vertex, and the unsaved-changes mark follows the undo stack's clean state."""

from __future__ import annotations

import pytest
from PySide6.QtCore import QPoint, QPointF, Qt

from app.map_editor import TOOL_HINTS, cleaned_polygon


@pytest.fixture
def window(main_window, load_bundled, qtbot):
    main_window.load_scenario(load_bundled("default"))
    main_window.show()
    qtbot.waitExposed(main_window)
    main_window.legend_action.setChecked(False)  # the legend lies over the bottom of the map
    main_window.map_view.fit_bounds()
    return main_window


def pixel(window, x_m: float, y_m: float) -> QPoint:
    """The map viewport's pixel that shows world point (x_m, y_m)."""
    view = window.map_view
    scene = view.view_box.mapViewToScene(QPointF(x_m, y_m))
    return view.mapFromScene(scene)


def click(qtbot, window, x_m: float, y_m: float) -> None:
    qtbot.mouseClick(window.map_view.viewport(), Qt.MouseButton.LeftButton,
                     pos=pixel(window, x_m, y_m))


def double_click(widget, pos: QPoint) -> None:
    """What a window system delivers for a double-click under Qt 6: press, release, press,
    double-click, release (QTest.mouseDClick sends the double-click event alone)."""
    from PySide6.QtCore import QEvent
    from PySide6.QtGui import QMouseEvent
    from PySide6.QtWidgets import QApplication

    left, none = Qt.MouseButton.LeftButton, Qt.MouseButton.NoButton
    for kind, held in ((QEvent.Type.MouseButtonPress, left), (QEvent.Type.MouseButtonRelease, none),
                       (QEvent.Type.MouseButtonPress, left), (QEvent.Type.MouseButtonDblClick, left),
                       (QEvent.Type.MouseButtonRelease, none)):
        event = QMouseEvent(kind, QPointF(pos), QPointF(widget.mapToGlobal(pos)), left, held,
                            Qt.KeyboardModifier.NoModifier)
        QApplication.sendEvent(widget, event)


# (world point on the object in default.json, the reference a click there must select)
CLICKS = [
    ((5.0, 1.0), ("humans", 0)),  # human 0 stands at its first waypoint at t = 0
    ((9.5, 2.0), ("humans", 1)),
    ((0.5, 0.5), ("gps_receivers", 0)),
    ((11.5, 9.5), ("gps_receivers", 2)),
    ((1.0, 5.0), ("start",)),
    ((11.0, 8.5), ("goal",)),
    ((3.5, 3.0), ("obstacles", 0)),  # circle centre
    ((3.75, 7.0), ("obstacles", 1)),  # inside the polygon
    ((10.0, 6.5), ("obstacles", 2)),  # on the wall
    ((7.5 + 0.75, 5.0 + 1.1), ("traps", 0)),  # on the U trap's upper side wall
]


@pytest.mark.parametrize(("xy", "expected"), CLICKS)
def test_a_click_selects_the_object_under_the_pointer(window, qtbot, xy, expected):
    window.editor.selection = ("obstacles", 1)  # something else selected before
    click(qtbot, window, *xy)
    assert window.editor.selection == expected
    # ...and it is drawn as selected: the selection outline surrounds the point clicked.
    x, y = window.map_view.selection_item.getData()
    assert x is not None and len(x) > 0
    assert min(x[x == x]) - 0.01 <= xy[0] <= max(x[x == x]) + 0.01
    assert min(y[y == y]) - 0.01 <= xy[1] <= max(y[y == y]) + 0.01


def test_a_click_on_empty_floor_clears_the_selection(window, qtbot):
    window.editor.selection = ("obstacles", 0)
    click(qtbot, window, 6.0, 8.0)
    assert window.editor.selection is None
    x, _y = window.map_view.selection_item.getData()
    assert x is None or len(x) == 0


def test_delete_removes_what_the_click_selected_not_the_box_before(window, qtbot):
    scenario = window.controller.scenario
    window.editor.selection = ("obstacles", 1)  # the box
    click(qtbot, window, 9.5, 2.0)  # human 1
    window.editor.delete()
    assert len(scenario.humans) == 1
    assert len(scenario.obstacles) == 3  # the box is still there
    assert scenario.humans[0].path[0] == pytest.approx((5.0, 1.0))


def test_polygon_finished_by_a_double_click_has_no_repeated_vertex(window, qtbot, tmp_path):
    window.editor.set_tool("polygon")
    viewport = window.map_view.viewport()
    corners = [(6.0, 8.0), (7.0, 8.0), (7.0, 9.0)]
    for xy in corners:
        click(qtbot, window, *xy)
    last = (6.0, 9.0)
    double_click(viewport, pixel(window, *last))
    scenario = window.controller.scenario
    assert len(scenario.obstacles) == 4
    points = scenario.obstacles[-1].points
    assert len(points) == 4
    for got, want in zip(points, [*corners, last], strict=True):
        assert got == pytest.approx(want, abs=0.03)  # one pixel is about 0.02 m here
    # The scenario saves (the repeated vertex made this fail with "must form a simple polygon").
    assert window.file_actions.save_as(tmp_path / "with_polygon.json")
    # Nothing of the double-click is left over: the next polygon starts where it is clicked.
    click(qtbot, window, 8.0, 8.5)
    assert window.editor._polygon_pts == [pytest.approx((8.0, 8.5), abs=0.03)]


def test_cleaned_polygon_drops_repeats_and_a_closing_vertex():
    pts = [(0.0, 0.0), (1.0, 0.0), (1.0, 0.0), (1.0, 1.0), (1.0, 1.01), (0.0, 1.0), (0.0, 0.0)]
    assert cleaned_polygon(pts, min_gap_m=0.05) == [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0),
                                                    (0.0, 1.0)]


def test_a_crossed_polygon_is_refused_with_a_message(window, qtbot):
    messages: list[str] = []
    window.editor.sigMessage.connect(messages.append)
    window.editor.set_tool("polygon")
    for xy in [(6.0, 8.0), (7.0, 9.0), (7.0, 8.0), (6.0, 9.0)]:  # a bow tie
        window.editor.click(*xy)
    assert not window.editor.finish_polygon()
    assert len(window.controller.scenario.obstacles) == 3
    assert "cross" in messages[-1]


def test_return_in_select_mode_says_nothing_about_polygons(window, qtbot):
    window.editor.set_tool("select")
    window.show_message("")
    window.editor.finish_polygon()
    assert "polygon" not in window.status_message.text()


def test_every_tool_says_how_it_is_used(window):
    for tool, action in window.tool_actions.items():
        assert TOOL_HINTS[tool] in action.toolTip()
        assert len(TOOL_HINTS[tool].split()) >= 5  # more than the tool's name
    window.tool_actions["polygon"].trigger()
    assert "double-click" in window.status_message.text()


def test_unsaved_mark_follows_the_undo_stack_clean_state(window, tmp_path):
    editor, controller = window.editor, window.controller
    window.file_actions.save_as(tmp_path / "saved.json")
    assert not controller.modified and not window.windowTitle().endswith("*")
    editor.move(("obstacles", 0), 0.5, 0.0)
    assert controller.modified and window.windowTitle().endswith("*")
    editor.undo()  # back to the saved state
    assert not controller.modified and not window.windowTitle().endswith("*")
    editor.redo()
    assert controller.modified
    assert window.file_actions.save()
    assert not window.windowTitle().endswith("*")
    editor.undo()  # now the saved state is the moved one: undoing leaves it
    assert controller.modified and window.windowTitle().endswith("*")


def test_parameter_edits_off_the_stack_stay_unsaved_until_saved(window, tmp_path):
    controller = window.controller
    window.file_actions.save_as(tmp_path / "saved.json")
    nav = controller.scenario.nav.replace_in("vfh", threshold=123.0)
    assert controller.set_parameters(nav, controller.scenario.sim)
    assert controller.modified and window.windowTitle().endswith("*")
    assert window.file_actions.save()
    assert not controller.modified and not window.windowTitle().endswith("*")


def test_ros_import_then_save_is_clean_and_quit_asks_after_a_new_edit(window, tmp_path, dialogs):
    from app.resources import scenario_path

    yaml_path = scenario_path("barn_example").with_suffix(".yaml")
    assert window.file_actions.import_ros_map(yaml_path)
    assert window.windowTitle().endswith("*")
    assert window.file_actions.save_as(tmp_path / "with_map.json")
    assert not window.windowTitle().endswith("*")
    window.editor.move(("obstacles", 0), 0.2, 0.0)
    dialogs.answers.append("cancel")
    assert not window.close()  # it asked, and Cancel kept the window
    assert dialogs.questions
