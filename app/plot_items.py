"""Plot items that Qt paints by itself: no Python runs when a view is repainted.

pyqtgraph's items (PlotDataItem, BarGraphItem, TextItem, ScatterPlotItem) paint in Python and
do per-update bookkeeping (bounds, finite checks, picture rebuilds, a transform update per
text per paint); a live view redrawn 25 times a second with dozens of them spent most of a
frame there (benchmarks/bench_gui.py, per-view paint costs). These items keep the small
data API the panels use (setData/getData, setOpts/opts["height"], setText/toPlainText) and
draw as one QGraphicsPathItem, QGraphicsPixmapItem or QGraphicsEllipseItem each.

They live in a pyqtgraph ViewBox like any QGraphicsItem (`plot.addItem(item)`); a legend
entry takes a PathCurve too (it reads `opts["pen"]`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRect, QRectF, Qt
from PySide6.QtGui import QColor, QFont, QFontMetrics, QImage, QPainter, QPainterPath, QPen, QPixmap
from PySide6.QtWidgets import (
    QGraphicsEllipseItem,
    QGraphicsItem,
    QGraphicsPathItem,
    QGraphicsPixmapItem,
)

_CONNECT_MODES = ("all", "finite", "pairs")


def cosmetic_pen(pen: Any) -> QPen:
    """A pen from anything pg.mkPen takes (None: no line), its width in pixels."""
    made = QPen(pg.mkPen(pen)) if pen is not None else QPen(QColor(0, 0, 0, 0))
    made.setCosmetic(True)
    return made


class PathCurve(QGraphicsPathItem):
    """A polyline through (x, y) in data coordinates, one QPainterPath (a PlotDataItem's
    setData/getData without its per-paint Python). `connect`: "all" (NaN points break the
    line, as PlotDataItem's default does), "finite" (NaN rows separate shapes) or "pairs"
    (each two points a segment). A `brush` fills the closed shapes."""

    def __init__(self, pen: Any = "w", brush: Any = None, connect: str = "all",
                 name: str | None = None) -> None:
        super().__init__()
        if connect not in _CONNECT_MODES:
            raise ValueError(f"connect: must be one of {_CONNECT_MODES}, got {connect!r}")
        self._connect = connect
        self.setPen(cosmetic_pen(pen))
        self.setBrush(pg.mkBrush(brush) if brush is not None else pg.mkBrush(None))
        self._x: np.ndarray | None = None
        self._y: np.ndarray | None = None
        # what a pyqtgraph legend sample reads (LegendItem.addItem)
        self.opts: dict[str, Any] = {"pen": self.pen(), "name": name, "symbol": None,
                                     "fillLevel": None, "antialias": False}

    def setPen(self, pen: Any) -> None:  # noqa: N802 - Qt name
        made = pen if isinstance(pen, QPen) else cosmetic_pen(pen)
        made.setCosmetic(True)
        super().setPen(made)
        if hasattr(self, "opts"):
            self.opts["pen"] = made

    def setData(self, x: Any = None, y: Any = None, connect: str | None = None) -> None:  # noqa: N802
        """New points (equal-length 1-D x and y; empty or None clears)."""
        mode = self._connect if connect is None else connect
        if mode not in _CONNECT_MODES:
            raise ValueError(f"connect: must be one of {_CONNECT_MODES}, got {mode!r}")
        if x is None or y is None or len(x) == 0:
            self._x = self._y = None
            self.setPath(QPainterPath())
            return
        xs = np.array(x, dtype=float).ravel()  # a copy: callers may reuse their buffers
        ys = np.array(y, dtype=float).ravel()
        if xs.shape != ys.shape:
            raise ValueError(f"x, y: need equal lengths, got {xs.size} and {ys.size}")
        self._x, self._y = xs, ys
        finite = np.isfinite(xs) & np.isfinite(ys)
        if mode == "all" and not finite.all():
            mode = "finite"  # a NaN breaks the line instead of spoiling the path
        if not finite.any():
            self.setPath(QPainterPath())
            return
        self.setPath(pg.arrayToQPath(xs, ys, connect=mode))

    def getData(self) -> tuple[np.ndarray | None, np.ndarray | None]:  # noqa: N802
        """(x, y) as last set; (None, None) when empty (as PlotDataItem.getData)."""
        return self._x, self._y


class BarPath(QGraphicsPathItem):
    """Vertical bars from y = 0 to `height` centred on `x`, `width` wide, as one filled path
    (a BarGraphItem's setOpts/opts without its QPicture rebuilt on every update). Bars of
    zero height are not drawn."""

    def __init__(self, x: Any = (0.0,), height: Any = (0.0,), width: float = 1.0,
                 brush: Any = None, pen: Any = None) -> None:
        super().__init__()
        self.setPen(cosmetic_pen(pen))
        self.opts: dict[str, Any] = {"x": np.zeros(0), "height": np.zeros(0), "width": 1.0}
        self.setOpts(x=x, height=height, width=width, brush=brush)

    def setOpts(self, x: Any = None, height: Any = None, width: Any = None,  # noqa: N802
                brush: Any = None) -> None:
        """Change any of the bar centres, heights (both (n,)), width, fill brush."""
        if brush is not None:
            self.setBrush(pg.mkBrush(brush))
        if x is not None:
            self.opts["x"] = np.asarray(x, dtype=float).ravel()
        if height is not None:
            self.opts["height"] = np.asarray(height, dtype=float).ravel()
        if width is not None:
            self.opts["width"] = float(width)
        xs, heights = self.opts["x"], self.opts["height"]
        if xs.shape != heights.shape:
            if heights.size == 1:
                heights = np.full(xs.shape, float(heights[0]))
            else:
                raise ValueError(f"bars: {xs.size} centres but {heights.size} heights")
        half = 0.5 * self.opts["width"]
        path = QPainterPath()
        for centre, h in zip(xs.tolist(), heights.tolist(), strict=True):
            if h != 0.0 and np.isfinite(h):
                path.addRect(QRectF(centre - half, min(0.0, h), 2.0 * half, abs(h)))
        self.setPath(path)


class PixelText(QGraphicsPixmapItem):
    """Text at a data position, drawn upright at a fixed pixel size (a TextItem without its
    Python transform update on every paint). `anchor` (0..1, 0..1): the point of the text's
    box placed at the position, (0, 0) = top left, as TextItem's.

    The text is drawn once into a pixmap per distinct string (kept, up to
    PIXMAP_CACHE_SIZE, for values that come back: 0.00..1.00, sensor ranges); a repaint of
    the view blits it (laying a text out again on every paint cost ~60 us a text)."""

    PIXMAP_CACHE_SIZE = 256

    def __init__(self, text: str = "", color: Any = (200, 200, 200),
                 anchor: tuple[float, float] = (0.0, 0.0), point_size: int | None = None) -> None:
        super().__init__()
        self.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations, True)
        self.anchor = (float(anchor[0]), float(anchor[1]))
        self._font = QFont()
        if point_size is not None:
            self._font.setPointSize(int(point_size))
        self._color = pg.mkColor(color)
        self._text = ""
        self._pixmaps: dict[str, QPixmap] = {}
        self._render()
        self.setText(text)

    def setText(self, text: str) -> None:  # noqa: N802 - Qt name
        text = str(text)
        if text != self._text:
            self._text = text
            self._render()

    def text(self) -> str:
        return self._text

    def toPlainText(self) -> str:  # noqa: N802 - TextItem's name
        return self._text

    def setColor(self, color: Any) -> None:  # noqa: N802 - TextItem's name
        made = pg.mkColor(color)
        if made != self._color:
            self._color = made
            self._pixmaps.clear()
            self._render()

    def color(self) -> QColor:
        return QColor(self._color)

    def font(self) -> QFont:
        return QFont(self._font)

    def setFont(self, font: QFont) -> None:  # noqa: N802 - Qt name
        self._font = QFont(font)
        self._pixmaps.clear()
        self._render()

    def _render(self) -> None:
        pixmap = self._pixmaps.get(self._text)
        if pixmap is None:
            pixmap = self._draw(self._text)
            if len(self._pixmaps) >= self.PIXMAP_CACHE_SIZE:
                self._pixmaps.clear()
            self._pixmaps[self._text] = pixmap
        self.setPixmap(pixmap)
        self.setOffset(-self.anchor[0] * pixmap.width(), -self.anchor[1] * pixmap.height())

    def _draw(self, text: str) -> QPixmap:
        flags = int(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignTop)
        rect = QFontMetrics(self._font).boundingRect(QRect(0, 0, 10_000, 10_000), flags, text)
        image = QImage(max(1, rect.width() + 2), max(1, rect.height()),
                       QImage.Format.Format_ARGB32_Premultiplied)
        image.fill(Qt.GlobalColor.transparent)
        if text:
            painter = QPainter(image)
            painter.setFont(self._font)
            painter.setPen(self._color)
            painter.drawText(QRect(1, 0, rect.width() + 1, rect.height()), flags, text)
            painter.end()
        return QPixmap.fromImage(image)


class PixelDots:
    """Round markers of a fixed pixel size at data positions, one brush per dot (a small
    ScatterPlotItem: setData(pos=...), getData, setBrush(list), setSize), each dot a
    QGraphicsEllipseItem in `plot`."""

    def __init__(self, plot: Any, size_px: float, pen: Any = None, brush: Any = None,
                 z: float = 0.0) -> None:
        self._plot = plot
        self._pen = QPen(pg.mkPen(pen)) if pen is not None else QPen(QColor(0, 0, 0, 0))
        self._pen.setCosmetic(True)
        self._brush = pg.mkBrush(brush) if brush is not None else pg.mkBrush(None)
        self._size_px = float(size_px)
        self._z = float(z)
        self._dots: list[QGraphicsEllipseItem] = []
        self._pos = np.zeros((0, 2))

    def setData(self, x: Any = None, y: Any = None, pos: Any = None) -> None:  # noqa: N802
        """Dots at `pos` (N, 2), or at x, y; empty clears."""
        if pos is None:
            pos = np.column_stack([np.asarray(x if x is not None else [], dtype=float),
                                   np.asarray(y if y is not None else [], dtype=float)])
        points = np.asarray(pos, dtype=float).reshape(-1, 2)
        while len(self._dots) < points.shape[0]:
            dot = QGraphicsEllipseItem()
            dot.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations, True)
            dot.setPen(self._pen)
            dot.setBrush(self._brush)
            dot.setZValue(self._z)
            self._plot.addItem(dot)
            self._dots.append(dot)
        for i, dot in enumerate(self._dots):
            if i < points.shape[0]:
                dot.setPos(QPointF(points[i, 0], points[i, 1]))
                dot.setVisible(True)
            else:
                dot.setVisible(False)
        self._pos = points
        self.setSize(self._size_px)

    def getData(self) -> tuple[np.ndarray, np.ndarray]:  # noqa: N802
        return self._pos[:, 0].copy(), self._pos[:, 1].copy()

    def setSize(self, size_px: float) -> None:  # noqa: N802
        self._size_px = float(size_px)
        half = 0.5 * self._size_px
        for dot in self._dots:
            dot.setRect(QRectF(-half, -half, 2.0 * half, 2.0 * half))

    def setBrush(self, brushes: Any) -> None:  # noqa: N802
        """One brush for every dot, or a list with one per dot."""
        if isinstance(brushes, (list, tuple)):
            if len(brushes) != self._pos.shape[0]:
                raise ValueError(f"brushes: need {self._pos.shape[0]}, got {len(brushes)}")
            for dot, brush in zip(self._dots, brushes, strict=False):
                if dot.brush() != brush:
                    dot.setBrush(brush)
            return
        self._brush = pg.mkBrush(brushes)
        for dot in self._dots:
            dot.setBrush(self._brush)

    def brushes(self) -> list[Any]:
        """The brush of each shown dot."""
        return [dot.brush() for dot in self._dots[: self._pos.shape[0]]]

    def size_px(self) -> float:
        return self._size_px


class MarkLine:
    """A labelled vertical (`vertical`) or horizontal line across a span of the other axis
    (an InfiniteLine whose setValue moved a TextItem label through Python each step): a
    PathCurve and a PixelText, added to `plot`. value()/setValue as InfiniteLine's;
    set_span(lo, hi) when the other axis's range changes; the label sits at `position`
    (0..1) along the span."""

    def __init__(self, plot: Any, pen: Any, vertical: bool, label: str = "",
                 color: Any = (200, 200, 200), position: float = 0.5,
                 anchor: tuple[float, float] = (0.0, 1.0)) -> None:
        self.vertical = bool(vertical)
        self.position = float(position)
        self.line = PathCurve(pen=pen)
        self.label = PixelText(label, color=color, anchor=anchor)
        plot.addItem(self.line)
        plot.addItem(self.label)
        self._value = 0.0
        self._span = (0.0, 1.0)
        self._draw()

    def value(self) -> float:
        return self._value

    def setValue(self, value: float) -> None:  # noqa: N802 - InfiniteLine's name
        if float(value) != self._value:
            self._value = float(value)
            self._draw()

    def set_span(self, lo: float, hi: float) -> None:
        if (float(lo), float(hi)) != self._span:
            self._span = (float(lo), float(hi))
            self._draw()

    def _draw(self) -> None:
        lo, hi = self._span
        along = lo + self.position * (hi - lo)
        if self.vertical:
            self.line.setData([self._value, self._value], [lo, hi])
            self.label.setPos(self._value, along)
        else:
            self.line.setData([lo, hi], [self._value, self._value])
            self.label.setPos(along, self._value)


def peak_decimated(x: np.ndarray, y: np.ndarray, max_points: int) -> tuple[np.ndarray, np.ndarray]:
    """x, y cut to at most ~`max_points` points keeping each bucket's lowest and highest y
    (pyqtgraph's "peak" downsampling): a long series drawn at a plot's pixel width looks the
    same and costs a fraction. Shorter series come back as they are."""
    n = x.size
    if n <= max_points or max_points < 4:
        return x, y
    bucket = int(np.ceil(n / (max_points // 2)))
    m = (n // bucket) * bucket
    yb = y[:m].reshape(-1, bucket)
    xb = x[:m].reshape(-1, bucket)
    lo, hi = yb.min(axis=1), yb.max(axis=1)  # a NaN in a bucket breaks the line there
    xs = np.repeat(xb[:, 0], 2)
    ys = np.column_stack([lo, hi]).ravel()
    return np.concatenate([xs, x[m:]]), np.concatenate([ys, y[m:]])
