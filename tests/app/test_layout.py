"""The main window on a laptop screen: it fits 1280x720 with every panel reachable, never
grows by itself, keeps long labels from widening it, and keeps its dock layout per user."""

from __future__ import annotations

import pytest
from PySide6.QtCore import QSettings

from app.dock_layout import dock_content
from app.panels._common import ElidedLabel

LAPTOP = (1280, 720)


@pytest.fixture
def window(main_window, load_bundled, qtbot):
    main_window.load_scenario(load_bundled("default"))
    main_window.resize(1280, 680)  # 720 less a window manager's title bar
    main_window.show()
    qtbot.waitExposed(main_window)
    return main_window


def test_the_minimum_size_fits_1280x720_with_every_dock_open(window, qtbot):
    for dock in window.docks.values():
        dock.show()  # Training and Parameters too (they start hidden)
    qtbot.wait(10)
    hint = window.minimumSizeHint()
    assert hint.width() <= LAPTOP[0] and hint.height() <= LAPTOP[1] - 40
    assert window.minimumSize().width() <= LAPTOP[0]


def test_the_window_does_not_grow_during_a_run(window, qtbot):
    size = window.size()
    controller = window.controller
    for _ in range(40):
        controller.step()
        qtbot.wait(1)
    window.show_message("a very long message " * 40)
    controller.stop()
    for dock in window.docks.values():
        dock.show()
    qtbot.wait(20)
    assert window.size() == size


def test_every_dock_is_reachable_from_the_view_menu(window):
    titles = {a.text() for a in window.view_menu.actions()}
    for name, dock in window.docks.items():
        assert dock.windowTitle() in titles, name
        assert dock_content(dock) is not None
    assert "Reset layout" in titles
    # Tabs: on a short screen the docks of a column share tab groups instead of stacking.
    tabbed = {dock.objectName() for dock in window.docks.values()
              if window.tabifiedDockWidgets(dock)}
    assert "dock_NetworkPanel" in tabbed and "dock_SensorsPanel" in tabbed


def test_dock_tabs_show_their_whole_names_and_scroll(window, qtbot):
    """At 1280x720 the left column's four tabbed docks read "A...", "Me...", "Robot conn...",
    "Hu..."; the tab bars now keep every name whole and scroll instead, also those Qt makes
    later (a dock tabbed onto another after start, a reset layout)."""
    from PySide6.QtCore import Qt
    from PySide6.QtWidgets import QTabBar

    def dock_tab_bars():
        return [bar for bar in window.findChildren(QTabBar)
                if bar.parent() is window and bar.count() > 1]

    bars = dock_tab_bars()
    assert bars
    names = {bar.tabText(i) for bar in bars for i in range(bar.count())}
    assert {"AGPM", "Metrics", "Robot connection", "Human"} <= names
    for bar in bars:
        assert bar.elideMode() == Qt.TextElideMode.ElideNone and bar.usesScrollButtons()
    agpm = next(bar for bar in bars if "AGPM" in [bar.tabText(i) for i in range(bar.count())])
    qtbot.wait(10)
    # the whole name fits its tab: the tab is at least as wide as the text
    metrics = agpm.fontMetrics()
    for i in range(agpm.count()):
        assert agpm.tabRect(i).width() >= metrics.horizontalAdvance(agpm.tabText(i)), i
    # a tab group made after start (Training tabbed onto Localisation) gets the same
    training, localisation = window.docks["TrainingPanel"], window.docks["LocalizationPanel"]
    training.show()
    window.tabifyDockWidget(localisation, training)
    qtbot.wait(10)
    new = [bar for bar in dock_tab_bars() if "Training" in
           [bar.tabText(i) for i in range(bar.count())]]
    assert new and all(bar.elideMode() == Qt.TextElideMode.ElideNone for bar in new)


def test_a_long_label_is_elided_not_widening(qtbot):
    label = ElidedLabel("")
    qtbot.addWidget(label)
    width_short = label.minimumSizeHint().width()
    label.setText("weights: max |w| hidden 30.82, output 12.5, trained 50000 epochs " * 3)
    assert label.minimumSizeHint().width() == width_short
    label.resize(120, 20)
    assert label.elided_text().endswith("…")
    assert label.text().startswith("weights: max |w|")
    assert label.toolTip() == label.text()


def test_dock_layout_is_restored_per_user_and_reset_from_the_view_menu(
        qtbot, dialogs, tmp_path, load_bundled):
    from app.main_window import MainWindow

    settings = QSettings(str(tmp_path / "layout.ini"), QSettings.Format.IniFormat)
    first = MainWindow(dialogs=dialogs, recovery_file=tmp_path / "r.json",
                       autosave_interval_ms=0, settings=settings)
    qtbot.addWidget(first)
    first.show()
    first.docks["AgpmPanel"].hide()
    first.docks["ParametersPanel"].show()
    first.close()  # saves the layout
    second = MainWindow(dialogs=dialogs, recovery_file=tmp_path / "r.json",
                        autosave_interval_ms=0,
                        settings=QSettings(str(tmp_path / "layout.ini"),
                                           QSettings.Format.IniFormat))
    qtbot.addWidget(second)
    second.show()
    assert not second.docks["AgpmPanel"].isVisible()
    assert second.docks["ParametersPanel"].isVisible()
    reset = next(a for a in second.view_menu.actions() if a.text() == "Reset layout")
    reset.trigger()
    assert second.docks["AgpmPanel"].isVisible()
    assert not second.docks["ParametersPanel"].isVisible()
    second.controller.modified = False
    second.cleanup()


def test_the_first_window_fills_the_screens_free_area_up_to_the_maximum(main_window):
    from app.dock_layout import MAX_WINDOW_PX, WINDOW_FRAME_PX, fit_to_screen

    free = main_window.screen().availableGeometry()
    fit_to_screen(main_window)
    # (the offscreen screen is 800 px wide, less than the window's minimum width: Qt keeps that)
    assert main_window.width() == max(min(MAX_WINDOW_PX[0], free.width()),
                                      main_window.minimumSizeHint().width())
    assert main_window.height() == min(MAX_WINDOW_PX[1], free.height() - WINDOW_FRAME_PX)
    assert main_window.x() >= free.x() and main_window.y() >= free.y()


def test_on_a_big_screen_the_plots_get_the_taller_rows(main_window, load_bundled, qtbot):
    from app.dock_layout import arrange_default

    main_window.load_scenario(load_bundled("default"))
    main_window.resize(1920, 1040)
    main_window.show()
    qtbot.waitExposed(main_window)
    arrange_default(main_window, main_window.docks, "roomy")
    qtbot.wait(20)
    docks = main_window.docks
    # left column shares 0.28 / 0.42 / 0.30: the localisation plots get the most height
    assert docks["LocalizationPanel"].height() > docks["AgpmPanel"].height()
    assert docks["LocalizationPanel"].height() > docks["MetricsPanel"].height()
    # right column 0.36 / 0.33 / 0.31: the polar histogram is not the squashed one
    assert docks["HistogramPanel"].height() >= docks["SensorsPanel"].height()
