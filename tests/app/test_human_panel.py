"""The Human panel: the selected human's behaviour, speed, zones and group, edited through
the map editor (undoable, validated), and the personal-zone rings drawn around it."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture
def window(main_window, load_bundled):
    main_window.load_scenario(load_bundled("walking_humans"))
    return main_window


def _selection_radii(window, cx, cy):
    x, y = window.map_view.selection_item.getData()
    keep = np.isfinite(x) & np.isfinite(y)
    return np.hypot(x[keep] - cx, y[keep] - cy)


def test_selecting_a_human_shows_its_fields_and_its_zone_rings(window):
    panel, editor = window.human_panel, window.editor
    assert not panel.behaviour.isEnabled()
    editor.selection = ("humans", 1)
    h = window.controller.scenario.humans[1]
    assert panel.behaviour.isEnabled() and panel.title.text() == "human 1"
    assert panel.behaviour.currentText() == "path"
    assert panel.speed.value() == pytest.approx(h.speed_m_s)
    assert panel.personal.value() == pytest.approx(1.2)
    assert panel.group.text() == "none"
    hx, hy = h.position_at(0.0)
    radii = _selection_radii(window, hx, hy)
    # rings at the body plus the intimate 0.45 m and the personal 1.2 m zone
    for ring in (0.25 + 0.45, 0.25 + 1.2):
        assert np.any(np.abs(radii - ring) < 1e-6)


def test_edits_go_through_the_editor_and_undo(window):
    panel, editor = window.human_panel, window.editor
    scenario = window.controller.scenario
    editor.selection = ("humans", 0)
    panel.behaviour.setCurrentText("social")
    assert scenario.humans[0].behaviour == "social"
    panel.personal.setValue(2.0)
    panel.personal.editingFinished.emit()
    assert scenario.humans[0].personal_zone_m == pytest.approx(2.0)
    hx, hy = scenario.humans[0].position_at(0.0)
    assert np.any(np.abs(_selection_radii(window, hx, hy) - 2.25) < 1e-6)  # the ring follows
    panel.group.setValue(3)
    assert scenario.humans[0].group == 3
    assert window.controller.modified
    editor.undo_stack.undo()
    editor.undo_stack.undo()
    assert scenario.humans[0].group is None
    assert scenario.humans[0].personal_zone_m == pytest.approx(1.2)
    assert panel.personal.value() == pytest.approx(1.2)  # the panel shows the undone value
    editor.undo_stack.undo()
    assert scenario.humans[0].behaviour == "path" and panel.behaviour.currentText() == "path"


def test_a_rejected_value_changes_nothing_and_says_why(window):
    panel, editor = window.human_panel, window.editor
    scenario = window.controller.scenario
    editor.selection = ("humans", 2)
    depth = editor.undo_stack.count()
    panel.intimate.setValue(2.0)  # above the personal zone (1.2 m)
    panel.intimate.editingFinished.emit()
    assert scenario.humans[2].intimate_zone_m == pytest.approx(0.45)
    assert editor.undo_stack.count() == depth
    assert "humans[2].personal_zone_m" in panel.message.text()
    assert panel.intimate.value() == pytest.approx(0.45)


def test_another_selection_disables_the_panel(window):
    panel, editor = window.human_panel, window.editor
    editor.selection = ("humans", 0)
    editor.selection = ("start",)
    assert panel.index is None and not panel.speed.isEnabled()
