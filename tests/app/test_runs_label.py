"""RunsLabel: coloured names shaped once, numbers reshaped, groups flowed into the lines."""

from __future__ import annotations

import numpy as np
from PySide6.QtGui import QFontMetrics, QImage

from app.panels.runs_label import GROUP_SEPARATOR, RUN_SEPARATOR, RunsLabel

RED = (230, 60, 60)


def _pixels(label: RunsLabel) -> np.ndarray:
    image = label.grab().toImage().convertToFormat(QImage.Format.Format_RGB32)
    ptr = image.constBits()
    return np.frombuffer(ptr, np.uint8, image.sizeInBytes()).reshape(
        image.height(), image.bytesPerLine() // 4, 4)[:, : image.width(), :3].copy()


def _shown(qtbot, width: int, lines: int = 2) -> RunsLabel:
    label = RunsLabel("x", lines=lines)
    label.setFixedWidth(width)
    qtbot.addWidget(label)
    label.show()
    qtbot.waitExposed(label)
    return label


def test_text_is_the_plain_text_and_a_coloured_name_is_shaped_once(qtbot):
    label = _shown(qtbot, 400)
    label.set_runs(((("t =", None), ("1.0", None)), (("threshold", RED), ("2", None))))
    assert label.text() == "t = 1.0" + GROUP_SEPARATOR + "threshold 2"
    first = _pixels(label)
    name = label._piece("threshold", True)[0]
    label.set_runs(((("t =", None), ("1.1", None)), (("threshold", RED), ("2", None))))
    second = _pixels(label)
    assert not np.array_equal(first, second)  # the new number is drawn
    assert label._piece("threshold", True)[0] is name  # the name was not shaped again
    # the coloured name is drawn in its colour
    assert (np.abs(second.astype(int) - np.array(RED[::-1])).sum(axis=2) < 40).any()
    label.set_runs(((("t =", None), ("1.0", None)), (("threshold", RED), ("2", None))))
    assert np.array_equal(_pixels(label), first)


def test_the_same_runs_do_not_repaint(qtbot):
    label = _shown(qtbot, 300)
    label.set_runs(((("a", None),),))
    qtbot.wait(5)
    painted = []
    label.paintEvent = lambda event: painted.append(1)  # noqa: ARG005
    label.set_runs(((("a", None),),))
    qtbot.wait(5)
    assert painted == []


def test_groups_flow_to_the_next_line_whole_and_are_cut_after_the_last_line(qtbot):
    label = _shown(qtbot, 200, lines=2)
    metrics = QFontMetrics(label.font())
    bold = label.font()
    bold.setBold(True)
    word = "abcdefgh"
    w = metrics.horizontalAdvance(word)
    gap = metrics.horizontalAdvance(GROUP_SEPARATOR)
    space = metrics.horizontalAdvance(RUN_SEPARATOR)
    width = label.contentsRect().width()
    per_line = 1 + int((width - w) // (w + gap))  # groups of one word that fit on a line
    groups = tuple(((word, None),) for _ in range(3 * per_line))
    label.set_runs(groups)
    flow = label.flowed()
    assert [line for _x, line, *_ in flow] == [0] * per_line + [1] * per_line
    assert [x for x, line, *_ in flow if line == 0] == [k * (w + gap) for k in range(per_line)]
    # a run after the first of its group sits a space after it, in the bold font's advance
    label.set_runs(((("POD", RED), ("2", None)),))
    at = {text: (x, is_bold) for x, _line, text, is_bold, _color in label.flowed()}
    assert at["POD"] == (0.0, True)
    assert at["2"] == (QFontMetrics(bold).horizontalAdvance("POD") + space, False)
