"""LiveLabel (app/panels/_common.py): drawn as a QLabel-style label would be, cheaply.

The label caches where its text goes (baseline, colour) and the lines as cut to its width;
these tests check the pixels against Qt's own aligned drawText, and that the caches follow a
new text, a new width and a new font."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QRect, Qt
from PySide6.QtGui import QFont, QImage, QPainter


def _pixels(image: QImage) -> np.ndarray:
    image = image.convertToFormat(QImage.Format.Format_RGB32)
    ptr = image.constBits()
    return np.frombuffer(ptr, np.uint8, image.sizeInBytes()).reshape(
        image.height(), image.bytesPerLine() // 4, 4)[:, : image.width(), :3].copy()


def _reference(label, lines: list[str], one_line: bool) -> np.ndarray:
    """What the label drew before it cached anything: the background, then each line with
    Qt's aligned drawText in the contents rectangle (one line centred vertically)."""
    image = QImage(label.size(), QImage.Format.Format_RGB32)
    painter = QPainter(image)
    painter.fillRect(image.rect(), label.palette().brush(label.backgroundRole()))
    painter.setFont(label.font())
    painter.setPen(label.palette().color(label.foregroundRole()))
    rect = label.contentsRect()
    if one_line:
        painter.drawText(rect, int(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignVCenter),
                         lines[0])
    else:
        step = label.fontMetrics().lineSpacing()
        for i, line in enumerate(lines):
            painter.drawText(QRect(rect.adjusted(0, i * step, 0, 0)),
                             int(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignTop), line)
    painter.end()
    return _pixels(image)


def _shown(label, qtbot) -> None:
    qtbot.addWidget(label)
    label.show()
    qtbot.waitExposed(label)


@pytest.mark.parametrize("lines", [1, 2])
def test_live_label_draws_its_lines_where_an_aligned_draw_text_does(qtbot, lines):
    from app.panels._common import LiveLabel

    label = LiveLabel("x", lines=lines)
    label.setFixedWidth(260)
    _shown(label, qtbot)
    text = "t = 12.3 s   fused error 0.012 m"
    if lines == 2:
        text += "\ndead-reckoning error 0.31 m"
    label.setText(text)
    drawn = _pixels(label.grab().toImage())
    expected = _reference(label, text.split("\n"), one_line=lines == 1)
    assert drawn.shape == expected.shape
    assert np.array_equal(drawn, expected)
    assert drawn.std() > 5  # there is text on it


def test_live_label_cuts_again_after_a_new_text_width_and_font(qtbot):
    from app.panels._common import LiveLabel

    label = LiveLabel("short")
    label.setFixedWidth(120)
    _shown(label, qtbot)
    assert label.elided_lines() == ["short"]
    long_text = "a reading far too long for one hundred and twenty pixels"
    label.setText(long_text)
    cut = label.elided_lines()[0]
    assert cut.endswith("…") and long_text.startswith(cut[:-1])
    label.setFixedWidth(1000)  # room for all of it now
    qtbot.waitUntil(lambda: label.width() == 1000)
    assert label.elided_lines() == [long_text]
    label.setFixedWidth(120)
    qtbot.waitUntil(lambda: label.width() == 120)
    font = QFont(label.font())
    font.setPointSize(font.pointSize() * 2)  # a bigger font: fewer characters fit
    label.setFont(font)
    bigger = label.elided_lines()[0]
    assert len(bigger) < len(cut)
    drawn = _pixels(label.grab().toImage())
    assert np.array_equal(drawn, _reference(label, [bigger], one_line=True))


def test_rich_live_label_shows_each_new_text(qtbot):
    """The rich label keeps one document and lays it out again only for a new text: each new
    text is what is drawn (the pixels change with it and come back with the old one)."""
    from app.panels._common import LiveLabel

    label = LiveLabel("x", lines=2, rich=True)
    label.setFixedWidth(300)
    _shown(label, qtbot)
    label.setText("<b>Output 5</b> (Table 1)")
    first = _pixels(label.grab().toImage())
    label.setText("<b>Output 6</b> (Table 1)")
    second = _pixels(label.grab().toImage())
    assert not np.array_equal(first, second)
    label.setText("<b>Output 5</b> (Table 1)")
    assert np.array_equal(_pixels(label.grab().toImage()), first)
    assert label.text() == "<b>Output 5</b> (Table 1)"


def test_live_label_follows_new_margins(qtbot):
    """Margins set after the label was drawn (a Lamp sets its own) move the text."""
    from app.panels._common import LiveLabel

    label = LiveLabel("GPS fix (1.10, 1.90) m")
    label.setFixedWidth(220)
    _shown(label, qtbot)
    label.grab()  # drawn once with no margins
    label.setContentsMargins(12, 0, 0, 0)
    drawn = _pixels(label.grab().toImage())
    assert np.array_equal(drawn, _reference(label, label.elided_lines(), one_line=True))
