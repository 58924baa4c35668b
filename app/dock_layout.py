"""Where the main window's docks go, and how their layout is kept per user.

Every dock is made by `make_dock` (a panel inside a scroll area, so a panel taller or wider than
its dock scrolls instead of growing the window) and placed by `arrange_default`, which reads one
table per screen class: on a screen shorter than COMPACT_SCREEN_HEIGHT_PX (a 1366x768 or
1280x720 laptop) more panels share a dock area as tabs. A dock this table does not name (a panel
added later) joins the last tab group of the area it was added to, so it is reachable without
making the window larger.

The layout the user makes (dock positions, tabs, sizes, window geometry) is saved in QSettings
on close and restored on start; View > Reset layout goes back to the default arrangement.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import QByteArray, QEvent, QObject, Qt
from PySide6.QtWidgets import QDockWidget, QFrame, QMainWindow, QScrollArea, QTabBar, QWidget

LAYOUT_VERSION = 4  # bump when the default arrangement changes: older saved layouts are ignored
COMPACT_SCREEN_HEIGHT_PX = 950
MAX_WINDOW_PX = (2560, 1600)  # the first window fills the screen's free area up to this size
WINDOW_FRAME_PX = 40  # title bar and frame a window manager adds around the window
LEFT, RIGHT, BOTTOM = (Qt.DockWidgetArea.LeftDockWidgetArea, Qt.DockWidgetArea.RightDockWidgetArea,
                       Qt.DockWidgetArea.BottomDockWidgetArea)

# (area, column of tab groups from top to bottom; the first name of a group is the tab shown)
ROOMY_ARRANGEMENT: tuple[tuple[Qt.DockWidgetArea, tuple[tuple[str, ...], ...]], ...] = (
    (LEFT, (("AgpmPanel",), ("LocalizationPanel",),
            ("MetricsPanel", "ConnectionPanel", "HumanPanel"))),
    (RIGHT, (("HistogramPanel", "MethodPanel"), ("NetworkPanel",), ("SensorsPanel",))),
    (BOTTOM, (("TrainingPanel", "ParametersPanel"),)),
)
COMPACT_ARRANGEMENT: tuple[tuple[Qt.DockWidgetArea, tuple[tuple[str, ...], ...]], ...] = (
    (LEFT, (("AgpmPanel", "MetricsPanel", "ConnectionPanel", "HumanPanel"),
            ("LocalizationPanel",))),
    (RIGHT, (("HistogramPanel", "MethodPanel"), ("NetworkPanel", "SensorsPanel"))),
    (BOTTOM, (("TrainingPanel", "ParametersPanel"),)),
)
HIDDEN_AT_START = ("TrainingPanel", "ParametersPanel")  # editing tools, opened from View
# Column widths [px] (left, right) by screen class; the map takes the rest.
COLUMN_WIDTHS_PX = {"compact": (270, 400), "roomy": (360, 560)}
# Share of a column's height each tab group gets, top to bottom (the rows of the tables above):
# the plots that need height (localisation errors, the polar histogram) get more than a list.
ROW_HEIGHT_FRACTIONS = {
    "roomy": {LEFT: (0.28, 0.42, 0.30), RIGHT: (0.36, 0.33, 0.31)},
    "compact": {LEFT: (0.5, 0.5), RIGHT: (0.45, 0.55)},
}


def make_dock(window: QMainWindow, name: str, title: str, widget: QWidget) -> QDockWidget:
    """A dock named `dock_<name>` holding `widget` in a frameless, resizable scroll area."""
    scroll = QScrollArea()
    scroll.setObjectName(f"scroll_{name}")
    scroll.setWidgetResizable(True)
    scroll.setFrameShape(QFrame.Shape.NoFrame)
    scroll.setWidget(widget)
    dock = QDockWidget(title, window)
    dock.setObjectName(f"dock_{name}")
    dock.setWidget(scroll)
    return dock


class _WholeTabNames(QObject):
    """Event filter on a main window: each tab bar the window makes for tabbed docks shows its
    tabs' whole names and scrolls (arrow buttons) when they do not fit. The style's default
    elides them: four docks sharing the 270 px column of a 1280x720 window read "A...",
    "Me...", "Robot conn..." and "Hu...", and a user could not tell AGPM from Metrics."""

    def eventFilter(self, obj, event):  # noqa: N802 - Qt override
        if event.type() == QEvent.Type.ChildPolished:
            child = event.child()
            if isinstance(child, QTabBar):
                show_whole_tab_names(child)
        return False


def show_whole_tab_names(tab_bar: QTabBar) -> None:
    tab_bar.setElideMode(Qt.TextElideMode.ElideNone)
    tab_bar.setUsesScrollButtons(True)


def keep_dock_tab_names_whole(window: QMainWindow) -> None:
    """The window's dock tab bars, those there now and those Qt makes later (each new tab
    group, a restored layout), show whole tab names (see _WholeTabNames)."""
    for tab_bar in window.findChildren(QTabBar, options=Qt.FindChildOption.FindDirectChildrenOnly):
        show_whole_tab_names(tab_bar)
    keeper = _WholeTabNames(window)  # parented: lives and dies with the window
    window.installEventFilter(keeper)


def dock_content(dock: QDockWidget) -> QWidget | None:
    """The panel inside a dock made by make_dock (or the dock's widget itself)."""
    widget = dock.widget()
    return widget.widget() if isinstance(widget, QScrollArea) else widget


def screen_class(window: QWidget) -> str:
    """"compact" on a screen shorter than COMPACT_SCREEN_HEIGHT_PX, else "roomy"."""
    screen = window.screen()
    if screen is None:
        return "compact"
    return "compact" if screen.availableGeometry().height() < COMPACT_SCREEN_HEIGHT_PX else "roomy"


def fit_to_screen(window: QWidget) -> None:
    """Size the window to the screen's free area (at most MAX_WINDOW_PX) and centre it there."""
    width, height = MAX_WINDOW_PX
    screen = window.screen()
    if screen is None:
        window.resize(width, height)
        return
    free = screen.availableGeometry()
    width = min(width, free.width())
    height = min(height, free.height() - WINDOW_FRAME_PX)
    window.resize(width, height)
    window.move(free.x() + (free.width() - width) // 2,
                free.y() + max(0, (free.height() - WINDOW_FRAME_PX - height) // 2))


def arrange_default(window: QMainWindow, docks: dict[str, QDockWidget],
                    kind: str | None = None) -> None:
    """Place every dock as the default arrangement for the screen class says."""
    kind = kind or screen_class(window)
    arrangement = COMPACT_ARRANGEMENT if kind == "compact" else ROOMY_ARRANGEMENT
    # The side columns own the bottom corners: a bottom dock spans only the map's width.
    window.setCorner(Qt.Corner.BottomLeftCorner, LEFT)
    window.setCorner(Qt.Corner.BottomRightCorner, RIGHT)
    named: set[str] = set()
    last_group_head: dict[Qt.DockWidgetArea, QDockWidget] = {}
    for area, column in arrangement:
        for group in column:
            present = [docks[n] for n in group if n in docks]
            named.update(group)
            if not present:
                continue
            head = present[0]
            window.addDockWidget(area, head, Qt.Orientation.Vertical)
            for other in present[1:]:
                window.tabifyDockWidget(head, other)
            last_group_head[area] = head
    for name, dock in docks.items():
        if name in named:
            continue
        area = window.dockWidgetArea(dock)
        head = last_group_head.get(area)
        if head is not None and head is not dock:
            window.tabifyDockWidget(head, dock)
    for _area, column in arrangement:
        for group in column:
            present = [docks[n] for n in group if n in docks]
            if present:
                present[0].raise_()  # the group's first tab is the one shown
    for name in HIDDEN_AT_START:
        if name in docks:
            docks[name].hide()
    left_px, right_px = COLUMN_WIDTHS_PX[kind]
    for area, width in ((LEFT, left_px), (RIGHT, right_px)):
        in_area = [d for d in docks.values() if window.dockWidgetArea(d) == area]
        if in_area:
            window.resizeDocks(in_area, [width] * len(in_area), Qt.Orientation.Horizontal)
    _share_column_heights(window, docks, arrangement, ROW_HEIGHT_FRACTIONS[kind])


def _share_column_heights(window: QMainWindow, docks: dict[str, QDockWidget], arrangement,
                          fractions: dict[Qt.DockWidgetArea, tuple[float, ...]]) -> None:
    """Give each tab group of a side column its share of the window's height."""
    height = max(window.height(), 1)
    for area, column in arrangement:
        shares = fractions.get(area)
        if shares is None:
            continue
        heads, sizes = [], []
        for group, share in zip(column, shares, strict=False):
            present = [docks[n] for n in group if n in docks and not docks[n].isHidden()]
            if present:
                heads.append(present[0])
                sizes.append(max(1, int(share * height)))
        if len(heads) > 1:
            window.resizeDocks(heads, sizes, Qt.Orientation.Vertical)


BOTTOM_DOCK_HEIGHT_FRACTION = 0.33  # a bottom dock opened from View gets this much height


def give_height_when_shown(window: QMainWindow, dock: QDockWidget) -> None:
    """A bottom dock (Training, Parameters) opened from the View menu takes a useful share of
    the height, instead of the two rows of its size hint."""

    def on_visible(visible: bool) -> None:
        if visible and window.dockWidgetArea(dock) == BOTTOM and not dock.isFloating():
            height = int(window.height() * BOTTOM_DOCK_HEIGHT_FRACTION)
            if dock.height() < height * 0.8:
                window.resizeDocks([dock], [height], Qt.Orientation.Vertical)

    dock.visibilityChanged.connect(on_visible)


def save_layout(settings: Any, window: QMainWindow) -> None:
    """Write the window geometry and dock state to `settings` (a QSettings)."""
    settings.setValue("layout/version", LAYOUT_VERSION)
    settings.setValue("layout/geometry", window.saveGeometry())
    settings.setValue("layout/state", window.saveState(LAYOUT_VERSION))
    settings.sync()


def restore_layout(settings: Any, window: QMainWindow) -> bool:
    """Apply a layout saved by save_layout. False (nothing changed) when there is none, or it
    was saved by another layout version."""
    try:
        version = int(settings.value("layout/version", 0))
    except (TypeError, ValueError):
        return False
    geometry, state = settings.value("layout/geometry"), settings.value("layout/state")
    if version != LAYOUT_VERSION or not isinstance(state, QByteArray):
        return False
    if isinstance(geometry, QByteArray):
        window.restoreGeometry(geometry)
    return bool(window.restoreState(state, LAYOUT_VERSION))
