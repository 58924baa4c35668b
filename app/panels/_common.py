"""Small helpers shared by the live panels: colours, number formatting, a change cache.

No navigation here: panels only show what a StepRecord / NavTelemetry carries.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QEvent, QPointF, QSize, Qt
from PySide6.QtGui import QAbstractTextDocumentLayout, QColor, QPainter, QPalette, QTextDocument
from PySide6.QtWidgets import QLabel, QSizePolicy, QToolTip, QWidget

from app.plot_items import (
    PixelText,
    ReadableTicksAxis,
    bounds_caching_axes,
    cache_axes,
    cache_texts,
    paint_only_contents,
)
from nav.methods import UnknownMethodError, method_class

# One palette for all panels, readable on pyqtgraph's default dark background.
COLOR_POD = (100, 160, 255)
COLOR_SPOD = (255, 165, 40)
COLOR_THRESHOLD = (230, 60, 60)
COLOR_TARGET = (60, 210, 90)
COLOR_STEER = (235, 90, 235)
COLOR_HEADING = (200, 200, 200)
COLOR_OCCUPIED = (230, 60, 60, 70)
COLOR_BIT_ON = (230, 60, 60, 200)
COLOR_INVALID = (230, 60, 60)
COLOR_NO_ECHO = (140, 140, 140)
COLOR_FUSED = (255, 165, 40)
COLOR_DR = (100, 160, 255)
COLOR_GPS = (60, 210, 90)

_TOOLTIP_EVENT = QEvent.Type.ToolTip

AGPM_COLORS = {"goal": "#2ca02c", "avoid-trap": "#ff9f1a", "escape-trap": "#d62728"}


def deg(angle_rad: float) -> float:
    return math.degrees(angle_rad)


def signed_deg_text(angle_deg: float) -> str:
    """'+45 deg', '-10 deg', '0 deg': Table 1 style (sign = turn direction, + = CCW)."""
    rounded = round(angle_deg, 1)
    if rounded == 0:
        return "0 deg"
    text = f"{rounded:+.1f}".rstrip("0").rstrip(".")
    return f"{text} deg"


def fmt_float(value: float | None, digits: int = 2, unit: str = "") -> str:
    """A number with a unit, '—' for None, 'inf'/'NaN' spelled out."""
    if value is None:
        return "—"
    suffix = f" {unit}" if unit else ""
    if math.isnan(value):
        return "NaN"
    if math.isinf(value):
        return ("inf" if value > 0 else "-inf") + suffix
    return f"{value:.{digits}f}{suffix}"


def fmt_xy(point: tuple[float, float] | None, digits: int = 2) -> str:
    if point is None:
        return "—"
    return f"({point[0]:.{digits}f}, {point[1]:.{digits}f}) m"


def nice_ceiling(value: float) -> float:
    """Smallest 1, 2 or 5 x 10^k that is >= value (value > 0)."""
    exponent = math.floor(math.log10(value))
    for mantissa in (1.0, 2.0, 5.0, 10.0):
        candidate = mantissa * 10.0**exponent
        if candidate >= value * (1 - 1e-12):
            return candidate
    return 10.0 ** (exponent + 1)


def make_plot(title: str = "", x_label: str = "", y_label: str = "",
              parent: Any = None) -> pg.PlotWidget:
    """A PlotWidget with labelled axes, no mouse-menu clutter, grid on, axes and texts cached."""
    plot = pg.PlotWidget(parent=parent,
                         axisItems=bounds_caching_axes(left=ReadableTicksAxis("left")))
    cache_axes(plot)
    if title:
        plot.setTitle(title, size="9pt")  # small: panels share a laptop screen
    plot.setMenuEnabled(False)
    plot.showGrid(x=True, y=True, alpha=0.25)
    for axis in ("left", "bottom"):
        plot.getAxis(axis).enableAutoSIPrefix(False)  # "[m] (x0.001)" reads badly
    if x_label:
        plot.setLabel("bottom", x_label)
    if y_label:
        plot.setLabel("left", y_label)
    cache_texts(plot)
    paint_only_contents(plot)
    return plot


class ChangeCache:
    """Remembers the last value drawn per key, so panels redraw only what changed."""

    def __init__(self) -> None:
        self._last: dict[str, Any] = {}

    def changed(self, key: str, value: Any) -> bool:
        """True (and remembers `value`) when it differs from the last one seen for `key`."""
        missing = object()
        old = self._last.get(key, missing)
        if old is not missing and _same(old, value):
            return False
        self._last[key] = np.array(value, copy=True) if isinstance(value, np.ndarray) else value
        return True

    def clear(self) -> None:
        self._last.clear()


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape
                and bool(np.array_equal(a, b, equal_nan=a.dtype.kind == "f")))
    try:
        return bool(a == b) and type(a) is type(b)
    except (TypeError, ValueError):
        return False



class ElidedLabel(QLabel):
    """A one-line plain-text label that shortens its text with "…" to the width it is given
    instead of asking for more (so a long message never widens a dock or the window); the
    full text stays in text() and the tooltip."""

    MIN_WIDTH_PX = 24

    def __init__(self, text: str = "", parent: Any = None) -> None:
        super().__init__(parent)
        self.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        self.setTextFormat(Qt.TextFormat.PlainText)
        self.setText(text)

    def setText(self, text: str) -> None:  # noqa: N802 - Qt override
        super().setText(text)
        self.setToolTip(text)

    def minimumSizeHint(self) -> QSize:  # noqa: N802 - Qt override
        return QSize(self.MIN_WIDTH_PX, super().minimumSizeHint().height())

    def elided_text(self) -> str:
        """The text as drawn at the current width."""
        return self.fontMetrics().elidedText(self.text(), Qt.TextElideMode.ElideRight,
                                             max(0, self.contentsRect().width()))

    def paintEvent(self, _event: Any) -> None:  # noqa: N802 - Qt override
        painter = QPainter(self)
        painter.setPen(self.palette().color(self.foregroundRole()))
        painter.drawText(self.contentsRect(),
                         int(self.alignment() | Qt.AlignmentFlag.AlignVCenter), self.elided_text())


def set_style_sheet(widget: QWidget, style_sheet: str) -> None:
    """Set a widget's style sheet only when it differs: Qt re-polishes the widget on every
    setStyleSheet call, even with the same text (a lamp re-set each step cost a frame's
    worth of styling)."""
    if widget.styleSheet() != style_sheet:
        widget.setStyleSheet(style_sheet)


def set_text_item(item: Any, text: str, color: Any = None) -> None:
    """A text item's (pyqtgraph TextItem, app.plot_items.PixelText) colour and text set only
    when they change: each change lays its text out again and repaints the plot. A PixelText
    takes both at once (it draws the new text once, in its new colour); for a TextItem the
    colour goes first."""
    if isinstance(item, PixelText):
        item.set_text_and_color(text, color)
        return
    if color is not None and getattr(item, "_live_color", None) != color:
        item._live_color = color
        item.setColor(color)
    if item.toPlainText() != text:
        item.setText(text)


class LiveLabel(QWidget):
    """Text that changes on every step, drawn without laying its panel out again.

    A QLabel asks its layout for a new geometry on every setText (and a word-wrapped or rich
    one lays the text out to answer), so a panel whose labels change every step re-laid out
    the whole dock 25 times a second. This widget reserves `lines` lines of height, takes
    whatever width it is given (never widens a dock), and a new text only repaints it.
    Plain text is cut with "…" per line; `rich` text (HTML) is wrapped to the width and cut
    at the reserved height. text() gives the text as set (the full text is the tooltip)."""

    MIN_WIDTH_PX = 24

    def __init__(self, text: str = "", lines: int = 1, rich: bool = False,
                 parent: Any = None) -> None:
        super().__init__(parent)
        if not (isinstance(lines, int) and lines >= 1):
            raise ValueError(f"lines: must be an integer >= 1, got {lines!r}")
        self.lines = lines
        self.rich = bool(rich)
        self._text = ""
        self._document: QTextDocument | None = None  # the rich text laid out at the width
        self._document_text: str | None = None  # the text in _document
        self._elided: list[str] = []  # the lines as cut to the width, for _elided_key
        self._elided_key: tuple[str, int] | None = None
        self._placement: tuple[Any, ...] | None = None  # where and in what colour text goes
        # Preferred over a hint of MIN_WIDTH_PX: it takes the room it is given, asks for none,
        # and a fixed width set on it holds (an Ignored policy let a layout overrun it).
        self.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Fixed)
        # An opaque background (filled by Qt, not in Python), so a new text repaints this
        # widget alone: a see-through one had Qt repaint what lies under it first (its panel,
        # the status bar, the window).
        self.setAutoFillBackground(True)
        self.setText(text)

    def text(self) -> str:
        return self._text

    def setText(self, text: str) -> None:  # noqa: N802 - the QLabel name, for drop-in use
        text = str(text)
        if text == self._text:
            return
        self._text = text
        self.update()

    def event(self, event: Any) -> bool:
        if event.type() == _TOOLTIP_EVENT and not super().toolTip():
            QToolTip.showText(event.globalPos(), self._plain_text(), self)
            return True
        return super().event(event)

    def _plain_text(self) -> str:
        if not self.rich:
            return self._text
        document = QTextDocument()
        document.setHtml(self._text)
        return document.toPlainText()

    def sizeHint(self) -> QSize:  # noqa: N802 - Qt override
        margins = self.contentsMargins()
        height = self.fontMetrics().lineSpacing() * self.lines + 2 + margins.top() + margins.bottom()
        return QSize(self.MIN_WIDTH_PX, height)

    def minimumSizeHint(self) -> QSize:  # noqa: N802 - Qt override
        return self.sizeHint()

    def resizeEvent(self, event: Any) -> None:  # noqa: N802 - Qt override
        self._forget_placement()
        super().resizeEvent(event)

    def changeEvent(self, event: Any) -> None:  # noqa: N802 - Qt override
        self._forget_placement()  # a new font, palette, style or margins
        super().changeEvent(event)

    def _forget_placement(self) -> None:
        self._placement = None
        self._elided_key = None
        self._document = None

    def elided_lines(self) -> list[str]:
        """The plain text as drawn at the current width: at most `lines` lines, each cut."""
        width = max(0, self._text_placement()[0].width())
        key = (self._text, width)
        if self._elided_key != key:
            metrics = self.fontMetrics()
            self._elided = [metrics.elidedText(line, Qt.TextElideMode.ElideRight, width)
                            for line in self._text.split("\n")[: self.lines]]
            self._elided_key = key
        return self._elided

    def _text_placement(self) -> tuple[Any, ...]:
        """(contents rect, text colour, first baseline point, line step): kept until the
        size, font, palette or margins change."""
        rect = self.contentsRect()  # (new margins send no event a widget always sees)
        if self._placement is None or self._placement[0] != rect:
            self._document = None  # the rich text is laid out again at the new width
            metrics = self.fontMetrics()
            # one line sits in the middle, as a QLabel's does; more start at the top
            top = (rect.top() + (rect.height() - metrics.height()) // 2 if self.lines == 1
                   else rect.top())
            self._placement = (rect, self.palette().color(self.foregroundRole()),
                               QPointF(rect.left(), top + metrics.ascent()),
                               QPointF(0.0, metrics.lineSpacing()))
        return self._placement

    def paintEvent(self, _event: Any) -> None:  # noqa: N802 - Qt override
        # Painted every frame while a run runs (about a dozen of these a frame): Qt fills the
        # background, the text goes to a baseline point (a rectangle with alignment flags lays
        # the text out again) and the placement is worked out once per size.
        painter = QPainter(self)
        rect, color, baseline, step = self._text_placement()
        if not self.rich:
            painter.setPen(color)
            for line in self.elided_lines():
                painter.drawText(baseline, line)
                baseline = baseline + step
            return
        painter.setClipRect(rect)
        document = self._document
        if document is None:  # one document, laid out again only for a new text (or size)
            document = QTextDocument()
            document.setDefaultFont(self.font())
            document.setDocumentMargin(0)
            document.setTextWidth(rect.width())
            self._document, self._document_text = document, None
        if self._document_text != self._text:
            document.setHtml(self._text)
            self._document_text = self._text
        context = QAbstractTextDocumentLayout.PaintContext()
        context.palette.setColor(QPalette.ColorRole.Text, color)
        painter.translate(rect.topLeft())
        document.documentLayout().draw(painter, context)


class Lamp(LiveLabel):
    """A one-line LiveLabel on a coloured, rounded background: a status lamp or a mode badge
    whose text and colours change while a run runs. A QLabel restyled by a style sheet was
    re-polished (palette, font and style changes) and asked its dock for a new layout, and the
    main window then laid out every dock again, at "max" about once a frame; this one only
    repaints. `widest`: the longest text it shows (its preferred width; a longer one is cut)."""

    RADIUS_PX = 4

    def __init__(self, text: str = "", background: str = "#444444", foreground: str = "#bbbbbb",
                 bold: bool = False, widest: str = "", parent: Any = None) -> None:
        super().__init__(text, parent=parent)
        self._background = QColor(background)
        self._foreground = QColor(foreground)
        if bold:
            font = self.font()
            font.setBold(True)
            self.setFont(font)
        self.setContentsMargins(8, 2, 8, 2)
        self._widest = widest or text

    def set_colors(self, background: str, foreground: str = "white") -> None:
        """The lamp's colours (any QColor name); repaints only when they change."""
        colors = (QColor(background), QColor(foreground))
        if colors != (self._background, self._foreground):
            self._background, self._foreground = colors
            self.update()

    def colors(self) -> tuple[str, str]:
        """(background, foreground) as #rrggbb names."""
        return self._background.name(), self._foreground.name()

    def sizeHint(self) -> QSize:  # noqa: N802 - Qt override
        margins = self.contentsMargins()
        width = (self.fontMetrics().horizontalAdvance(self._widest) + margins.left()
                 + margins.right() + 2)
        return QSize(max(self.MIN_WIDTH_PX, width), super().sizeHint().height())

    def paintEvent(self, _event: Any) -> None:  # noqa: N802 - Qt override
        painter = QPainter(self)
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        painter.setPen(Qt.PenStyle.NoPen)
        painter.setBrush(self._background)
        painter.drawRoundedRect(self.rect(), self.RADIUS_PX, self.RADIUS_PX)
        painter.setPen(self._foreground)
        painter.drawText(self.contentsRect(), int(Qt.AlignmentFlag.AlignLeft
                                                  | Qt.AlignmentFlag.AlignVCenter),
                         self.elided_lines()[0])


def method_uses(method: str, capability: str) -> bool:
    """Does the named method have `capability` ("uses_network", "uses_agpm": class flags of
    nav.methods)? An unknown name, or none, is assumed to have it, so its fields are shown."""
    try:
        return bool(getattr(method_class(method), capability))
    except UnknownMethodError:
        return True
