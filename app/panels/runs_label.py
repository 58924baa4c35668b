"""RunsLabel: a LiveLabel of coloured words and plain numbers, each piece shaped once.

The histogram panel's summary ("t = 12.3 s   POD SPOD   threshold 2 ...", its names in
their curves' colours) was rich text: a QTextDocument parsed and shaped the whole HTML again on
every step (~0.3 ms a frame at "max", almost all text shaping) although only the numbers
change. Here the text is a sequence of groups of runs; each run's text is shaped once into a
QStaticText (the coloured names are shaped once for the whole session, a new number when it
appears) and the groups flow into the reserved lines at the label's width.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import QPointF, Qt
from PySide6.QtGui import QColor, QFontMetrics, QPainter, QStaticText

from app.panels._common import LiveLabel

# A run: (text, (r, g, b)) drawn bold in that colour, or (text, None) in the label's colour.
Run = tuple[str, Any]
RUN_SEPARATOR = " "  # between the runs of a group
GROUP_SEPARATOR = "   "  # between groups (the rich text's " &nbsp; ")
MAX_CACHED_PIECES = 256  # shaped pieces kept; the numbers of a long run come and go


class RunsLabel(LiveLabel):
    """Groups of runs, flowed left to right; a group that does not fit on the line starts the
    next one (a group wider than the label is cut at its edge), at most `lines` lines.
    text() is the plain text (groups joined by three spaces, runs by one)."""

    def __init__(self, text: str = "", lines: int = 1, parent: Any = None) -> None:
        self._groups: tuple[tuple[Run, ...], ...] = ()
        self._pieces: dict[tuple[str, bool], tuple[QStaticText, float]] = {}
        self._flow_key: Any = None
        self._flow: list[tuple[float, int, str, bool, QColor | None]] = []
        super().__init__(text, lines=lines, parent=parent)

    def setText(self, text: str) -> None:  # noqa: N802 - the QLabel name
        """Plain text, one run per line of it (as a LiveLabel shows it)."""
        self.set_runs(tuple(((line, None),) for line in str(text).split("\n")), str(text))

    def set_runs(self, groups: Any, plain: str | None = None) -> None:
        """Show `groups` (a tuple of tuples of (text, (r, g, b) or None)); repaints only when
        they change."""
        groups = tuple(tuple(group) for group in groups)
        if groups == self._groups:
            return
        self._groups = groups
        self._text = plain if plain is not None else GROUP_SEPARATOR.join(
            RUN_SEPARATOR.join(t for t, _c in g) for g in groups)
        self.update()

    def groups(self) -> tuple[tuple[Run, ...], ...]:
        return self._groups

    def _forget_placement(self) -> None:
        super()._forget_placement()
        self._pieces = {}  # a new font: shaped again
        self._flow_key = None

    def _piece(self, text: str, bold: bool) -> tuple[QStaticText, float]:
        key = (text, bold)
        piece = self._pieces.get(key)
        if piece is None:
            if len(self._pieces) >= MAX_CACHED_PIECES:
                self._pieces.clear()
            font = self._bold_font() if bold else self.font()
            static = QStaticText(text)
            static.setTextFormat(Qt.TextFormat.PlainText)
            static.prepare(font=font)
            piece = (static, float(QFontMetrics(font).horizontalAdvance(text)))
            self._pieces[key] = piece
        return piece

    def _bold_font(self) -> Any:
        font = self.font()
        font.setBold(True)
        return font

    def flowed(self) -> list[tuple[float, int, str, bool, QColor | None]]:
        """Where each run goes: (x from the left edge [px], line, text, bold, colour)."""
        return [(x, line, text, bold, color)
                for x, line, text, bold, color, _at, _static in self._flowed()]

    def _flowed(self) -> list[tuple[Any, ...]]:
        """flowed() with each run's top-left point in the widget and its shaped text."""
        rect = self._text_placement()[0]
        key = (self._groups, rect)
        if key == self._flow_key:
            return self._flow
        metrics = self.fontMetrics()
        space = float(metrics.horizontalAdvance(RUN_SEPARATOR))
        gap = float(metrics.horizontalAdvance(GROUP_SEPARATOR))
        line_px = metrics.lineSpacing()
        flow: list[tuple[Any, ...]] = []
        line, x = 0, 0.0
        for group in self._groups:
            placed = []
            width = 0.0
            for i, (text, rgb) in enumerate(group):
                bold = rgb is not None
                static, advance = self._piece(text, bold)
                if i:
                    width += space
                placed.append((width, text, bold, None if rgb is None else QColor(*rgb), static))
                width += advance
            start = x + gap if x > 0.0 else 0.0
            if x > 0.0 and start + width > rect.width():
                line, start = line + 1, 0.0
            if line >= self.lines:
                break
            top = rect.top() + line * line_px
            flow.extend((start + dx, line, text, bold, color,
                         QPointF(rect.left() + start + dx, top), static)
                        for dx, text, bold, color, static in placed)
            x = start + width
        # the plain runs, then the bold ones: one font change a paint, not one a run
        flow.sort(key=lambda run: run[3])
        self._flow_key, self._flow = key, flow
        return flow

    def paintEvent(self, _event: Any) -> None:  # noqa: N802 - Qt override
        painter = QPainter(self)
        rect, color, _baseline, _step = self._text_placement()
        painter.setClipRect(rect)
        font_bold = None
        pen = None
        for _x, _line, _text, bold, run_color, at, static in self._flowed():
            if bold is not font_bold:
                painter.setFont(self._bold_font() if bold else self.font())
                font_bold = bold
            wanted = run_color if run_color is not None else color
            if wanted is not pen:
                painter.setPen(wanted)
                pen = wanted
            painter.drawStaticText(at, static)
