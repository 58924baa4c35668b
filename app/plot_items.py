"""Plot items that Qt paints by itself: no Python runs when a view is repainted.

pyqtgraph's items (PlotDataItem, BarGraphItem, TextItem, ScatterPlotItem) paint in Python and
do per-update bookkeeping (bounds, finite checks, picture rebuilds, a transform update per
text per paint); a live view redrawn 25 times a second with dozens of them spent most of a
frame there (benchmarks/bench_gui.py, per-view paint costs). These items keep the small
data API the panels use (setData/getData, setOpts/opts["height"], setText/toPlainText) and
draw as QGraphicsPathItems and QGraphicsPixmapItems.

They live in a pyqtgraph ViewBox like any QGraphicsItem (`plot.addItem(item)`); a legend
entry takes a PathCurve too (it reads `opts["pen"]`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRect, QRectF, Qt
from PySide6.QtGui import (
    QColor,
    QFont,
    QFontMetrics,
    QImage,
    QPainter,
    QPainterPath,
    QPen,
    QPixmap,
    QPolygonF,
    QTransform,
)
from PySide6.QtWidgets import (
    QGraphicsItem,
    QGraphicsPathItem,
    QGraphicsPixmapItem,
    QGraphicsTextItem,
)

_CONNECT_MODES = ("all", "finite", "pairs")
# Up to this many points a polyline is built point by point: the same path as
# pg.arrayToQPath(connect="all"), in ~5 us for a 2-point ray instead of ~40 (rays, mark lines
# and outlines are set on every frame).
SHORT_LINE_POINTS = 8


def short_line_path(x: np.ndarray, y: np.ndarray) -> QPainterPath:
    """A polyline through finite points x, y (1-D): moveTo then lineTo's; one point or
    none draws nothing (as arrayToQPath)."""
    xs, ys = x.tolist(), y.tolist()
    path = QPainterPath()
    if len(xs) < 2:
        return path
    path.moveTo(xs[0], ys[0])
    for px, py in zip(xs[1:], ys[1:], strict=True):
        path.lineTo(px, py)
    return path


# 1-2-5 steps for an axis's labelled ticks (times a power of ten)
_NICE_STEPS = (1.0, 2.0, 5.0, 10.0)
MIN_LABEL_GAP_LINES = 1.3  # labelled ticks of a vertical axis: at least this many text lines apart


def nice_step_at_least(step: float) -> float:
    """The smallest 1-2-5 x 10^k that is >= step (> 0)."""
    decade = 10.0 ** math.floor(math.log10(step))
    return next(n * decade for n in _NICE_STEPS if n * decade >= step * (1.0 - 1e-12))


class BoundsCachingAxis(pg.AxisItem):
    """An AxisItem whose boundingRect is worked out again only when it can change: when the
    axis or its linked view is laid out anew, or the grid or tick style changes. Qt asks a
    cached (DeviceCoordinateCache) axis for it a few times on each repaint, and pyqtgraph's
    answer, its rect joined with the linked view's (the grid lines), ran three Python methods
    each time (~35 calls a frame over the live views)."""

    def boundingRect(self) -> QRectF:  # noqa: N802 - Qt override
        view = self.linkedView()
        key = (self.geometry(), None if view is None else view.geometry(), self.grid,
               self.style["tickLength"], self.style["hideOverlappingLabels"])
        if key != getattr(self, "_bounds_key", None):
            self._bounds_key = key
            self._bounds = super().boundingRect()
        return self._bounds


def bounds_caching_axes(left: Any = None) -> dict[str, pg.AxisItem]:
    """axisItems for a PlotWidget: BoundsCachingAxis at the bottom and on the left (`left`:
    another one there, such as a ReadableTicksAxis). Only these two: pyqtgraph shows every
    axis it is given, and the top and right ones stay hidden (never painted)."""
    return {"bottom": BoundsCachingAxis("bottom"),
            "left": left if left is not None else BoundsCachingAxis("left")}


class ReadableTicksAxis(BoundsCachingAxis):
    """An AxisItem whose labelled ticks, on a vertical axis, stay MIN_LABEL_GAP_LINES text
    lines apart. pyqtgraph always labels at least two major ticks, so a plot squeezed to a
    few tens of pixels (a laptop's localisation dock) printed "0" over "-20"; here the major
    spacing grows in 1-2-5 steps until the labels fit, and the spacing pyqtgraph chose stays
    as the minor level (grid lines; its labels are dropped when they would crowd)."""

    def tickSpacing(self, minVal: float, maxVal: float, size: float):  # noqa: N802, N803
        levels = super().tickSpacing(minVal, maxVal, size)
        span = abs(maxVal - minVal)
        if self.orientation not in ("left", "right") or not levels or span == 0 or size <= 0:
            return levels
        font = self.style.get("tickFont") or self.font()
        min_gap = MIN_LABEL_GAP_LINES * QFontMetrics(font).height() * span / size  # data units
        major = levels[0][0]
        if major >= min_gap:
            return levels
        return [(nice_step_at_least(min_gap), 0.0), (major, 0.0)]


def cache_axes(plot: pg.PlotWidget) -> None:
    """Keep each axis of `plot` (ticks, labels, its grid lines) as a pixmap that Qt blits
    until the axis changes (a new range, a resize): a live view is repainted 25 times a
    second, and replaying the axes' tick texts was a quarter of its paint."""
    for side in ("left", "bottom", "right", "top"):
        plot.getAxis(side).setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)


def cache_texts(plot: Any) -> None:
    """Keep the static texts of `plot` (a PlotWidget: its title, axis labels, legend labels)
    and its legend's samples as pixmaps that Qt blits until they change (a new text, a
    sample toggled): a live view is repainted 25 times a second, and each QGraphicsTextItem
    laid its text out and drew it again each time (~0.03 ms a text a repaint), each legend
    sample ran its Python paint."""
    for item in plot.scene().items():
        if isinstance(item, (QGraphicsTextItem, pg.ItemSample)):
            item.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)


def paint_only_contents(plot: Any) -> None:
    """Mark the containers of `plot` (a PlotWidget: its PlotItem, ViewBox, title and legend
    LabelItems) as items without contents (QGraphicsItem.ItemHasNoContents), so Qt no longer
    asks them, in Python, for their bounds and paint on every repaint: they paint nothing
    (their children, the curves and texts, are drawn as before), and pyqtgraph's
    boundingRect overrides were ~60 Python calls a frame over the live views. A ViewBox with
    a border pen draws it and keeps its contents."""
    no_contents = QGraphicsItem.GraphicsItemFlag.ItemHasNoContents
    for item in plot.scene().items():
        if (isinstance(item, (pg.PlotItem, pg.LabelItem))
                or (isinstance(item, pg.ViewBox)
                    and (item.border is None or item.border.style() == Qt.PenStyle.NoPen))):
            item.setFlag(no_contents, True)


def cosmetic_pen(pen: Any) -> QPen:
    """A pen from anything pg.mkPen takes (None: no line), its width in pixels (see
    cheap_bounds_pen)."""
    made = QPen(pg.mkPen(pen)) if pen is not None else QPen(Qt.PenStyle.NoPen)
    return cheap_bounds_pen(made)


def cheap_bounds_pen(pen: QPen) -> QPen:
    """`pen` made cosmetic, in the form that keeps a QGraphicsPathItem's boundingRect cheap.

    A path item with a pen of non-zero width takes its bounding rect from its shape, the path
    stroked with the pen's width in the item's own units (Qt's qt_graphicsItem_shapeFromPath),
    again after every setPath: for the map's trails (1 "metre" wide) and the plots' curves
    that was ~1 ms of a frame at "max". A pen of width 0 gives the path's control-point rect
    instead, and Qt draws it exactly as a cosmetic pen of width 1 (one pixel at full
    opacity), so 1-px pens become width 0, and a pen that draws nothing (no style, or a fully
    transparent solid colour) becomes NoPen. Other widths are kept: a narrower cosmetic pen
    is drawn fainter, a wider one wider."""
    made = QPen(pen)
    made.setCosmetic(True)
    if made.style() == Qt.PenStyle.NoPen or (
            made.brush().style() == Qt.BrushStyle.SolidPattern and made.color().alpha() == 0):
        return QPen(Qt.PenStyle.NoPen)
    if made.widthF() == 1.0:
        made.setWidthF(0.0)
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
        self._polygon: QPolygonF | None = None  # the points of the last polyline (see
        self._polygon_xy: np.ndarray | None = None  # _polyline_path) and a view of them
        # what a pyqtgraph legend sample reads (LegendItem.addItem)
        self.opts: dict[str, Any] = {"pen": self.pen(), "name": name, "symbol": None,
                                     "fillLevel": None, "antialias": False}

    def setPen(self, pen: Any) -> None:  # noqa: N802 - Qt name
        made = cheap_bounds_pen(pen) if isinstance(pen, QPen) else cosmetic_pen(pen)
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
        if mode == "all":
            self.setPath(short_line_path(xs, ys) if xs.size <= SHORT_LINE_POINTS
                         else self._polyline_path(xs, ys))
            return
        self.setPath(pg.arrayToQPath(xs, ys, connect=mode))

    def _polyline_path(self, xs: np.ndarray, ys: np.ndarray) -> QPainterPath:
        """The polyline through the finite points xs, ys, through this curve's own QPolygonF
        (made again only when the point count changes) that numpy fills in place: the path
        pg.arrayToQPath(connect="all") makes, without its second finite check and a new
        polygon each time (a dozen live curves are set on every frame)."""
        if self._polygon is None or self._polygon.size() != xs.size:
            self._polygon = pg.functions.create_qpolygonf(xs.size)
            self._polygon_xy = pg.functions.ndarray_from_qpolygonf(self._polygon)
        self._polygon_xy[:, 0] = xs
        self._polygon_xy[:, 1] = ys
        path = QPainterPath()
        path.addPolygon(self._polygon)
        return path

    def getData(self) -> tuple[np.ndarray | None, np.ndarray | None]:  # noqa: N802
        """(x, y) as last set; (None, None) when empty (as PlotDataItem.getData)."""
        return self._x, self._y


class PlacedShape(QGraphicsPathItem):
    """A fixed outline, made once in its own coordinates, placed in data coordinates by an
    affine transform (a PathCurve's look and legend entry): moving, turning or stretching it
    sets a QTransform instead of building a path from points. For what moves on every frame
    without changing shape: the robot's body and nose, the estimate's covariance ellipse
    (~0.1 ms a frame each as a PathCurve rebuilt from points)."""

    def __init__(self, pen: Any = "w", name: str | None = None) -> None:
        super().__init__()
        self.setPen(cosmetic_pen(pen))
        self._shape: QPainterPath | None = None  # the outline in its own coordinates
        self._shape_key: Any = None  # what the outline was made from
        self.opts: dict[str, Any] = {"pen": self.pen(), "name": name, "symbol": None,
                                     "fillLevel": None, "antialias": False}

    def place(self, shape_key: Any, make_shape: Any, transform: QTransform) -> None:
        """Show the outline `make_shape()` (a QPainterPath; made again only when
        `shape_key` changes) mapped by `transform` (its coordinates -> data)."""
        if shape_key != self._shape_key or self._shape is None:
            self._shape = make_shape()
            self._shape_key = shape_key
        if self.path().isEmpty():
            self.setPath(self._shape)
        self.setTransform(transform)

    def clear_shape(self) -> None:
        """Draw nothing (until the next place())."""
        self.setPath(QPainterPath())

    def getData(self) -> tuple[np.ndarray | None, np.ndarray | None]:  # noqa: N802
        """The outline's points in data coordinates, a NaN row between its subpaths (as a
        PathCurve with connect="finite"); (None, None) when nothing is drawn."""
        if self.path().isEmpty():
            return None, None
        rows: list[tuple[float, float]] = []
        for polygon in self.path().toSubpathPolygons(self.transform()):
            if rows:
                rows.append((math.nan, math.nan))
            rows.extend((p.x(), p.y()) for p in polygon)
        xy = np.array(rows, dtype=float)
        return xy[:, 0], xy[:, 1]


def polyline_path(points: Any, *more: Any) -> QPainterPath:
    """One QPainterPath of polylines, each an (n, 2) array (a subpath each)."""
    path = QPainterPath()
    for pts in (points, *more):
        xy = np.asarray(pts, dtype=float).tolist()
        path.moveTo(*xy[0])
        for x, y in xy[1:]:
            path.lineTo(x, y)
    return path


def bar_rects(x: np.ndarray, height: np.ndarray, width: float) -> np.ndarray:
    """(n, 4) rows (left, bottom, width, height) of the vertical bars from 0 to `height`
    centred on `x`, `width` wide; bars of zero or non-finite height are left out."""
    drawn = (height != 0.0) & np.isfinite(height)
    h = height[drawn]
    rects = np.empty((h.size, 4))
    rects[:, 0] = x[drawn] - 0.5 * width
    rects[:, 1] = np.minimum(0.0, h)
    rects[:, 2] = width
    rects[:, 3] = np.abs(h)
    return rects


# each rectangle a closed polyline of its 5 corners (the elements QPainterPath.addRect makes:
# a moveTo, then lineTo's round to the start), not joined to the next rectangle
_RECT_CORNER_X = np.array([0.0, 1.0, 1.0, 0.0, 0.0])  # times the width, from the left
_RECT_CORNER_Y = np.array([0.0, 0.0, 1.0, 1.0, 0.0])  # times the height, from the bottom
_RECT_CONNECT = np.array([1, 1, 1, 1, 0], dtype=np.int32)  # 1: joined to the next corner


def rects_path(rects: np.ndarray) -> QPainterPath:
    """One QPainterPath of the (n, 4) (left, bottom, width, height) rectangles, the path n
    addRect calls make, built by numpy in one call (a Python addRect per bar cost ~3 us, 72
    bars twice a frame on the sector chart)."""
    if rects.shape[0] == 0:
        return QPainterPath()
    left, bottom, width, height = (rects[:, k:k + 1] for k in range(4))
    xs = (left + width * _RECT_CORNER_X).ravel()
    ys = (bottom + height * _RECT_CORNER_Y).ravel()
    return pg.arrayToQPath(xs, ys, connect=np.tile(_RECT_CONNECT, rects.shape[0]))


class BarPath(QGraphicsPathItem):
    """Vertical bars from y = 0 to `height` centred on `x`, `width` wide, as one filled path
    (a BarGraphItem's setOpts/opts without its QPicture rebuilt on every update). Bars of
    zero height are not drawn. Qt paints it without Python (see RectBars for many tall
    bars)."""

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
            heights = np.asarray(height, dtype=float).ravel()
            if (x is None and width is None and brush is None
                    and np.array_equal(heights, self.opts["height"], equal_nan=True)):
                return  # the same bars (a sensor's no-echo bars, step after step)
            self.opts["height"] = heights
        if width is not None:
            self.opts["width"] = float(width)
        xs, heights = self.opts["x"], self.opts["height"]
        if xs.shape != heights.shape:
            if heights.size == 1:
                heights = np.full(xs.shape, float(heights[0]))
            else:
                raise ValueError(f"bars: {xs.size} centres but {heights.size} heights")
        self._set_rects(bar_rects(xs, heights, self.opts["width"]))

    def _set_rects(self, rects: np.ndarray) -> None:
        """Draw the (n, 4) (left, bottom, width, height) bars."""
        self.setPath(rects_path(rects))


class RectBars(BarPath):
    """A BarPath whose fill is painted as rectangles (the path stays what the item draws: its
    bounds, and the outline a pen strokes). The raster engine fills axis-aligned rectangles
    directly, where a path of many tall bars went through its scan converter, 3-5x slower
    (the sector chart's 72 occupied and POD bars were a third of its paint); for a few short
    bars (the sensors' 8) the Python paint costs more than it saves. The same bars; an edge
    may land on the next pixel (a rectangle rounds its width, the path its edges).

    The rectangles are kept in one C array of QRectF (pyqtgraph's PrimitiveArray, as its
    BarGraphItem does) that numpy fills and QPainter.drawRects reads as it is: no QRectF
    object made per bar."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self._rect_array = pg.Qt.internals.PrimitiveArray(QRectF, 4)
        super().__init__(*args, **kwargs)

    def rect_count(self) -> int:
        """How many bars are drawn."""
        return len(self._rect_array)

    def _set_rects(self, rects: np.ndarray) -> None:
        self._rect_array.resize(rects.shape[0])
        self._rect_array.ndarray()[:] = rects
        super()._set_rects(rects)

    def paint(self, painter: QPainter, _option: Any, _widget: Any = None) -> None:
        """As QGraphicsPathItem's (the fill, then the pen's outline of the path), the fill
        as rectangles (see the class)."""
        if len(self._rect_array):
            painter.setPen(Qt.PenStyle.NoPen)
            painter.setBrush(self.brush())
            painter.drawRects(*self._rect_array.drawargs())
        pen = self.pen()
        if pen.style() != Qt.PenStyle.NoPen:
            painter.strokePath(self.path(), pen)


class LineSet(QGraphicsItem):
    """Straight segments in data coordinates, each with its own pen, drawn as ONE item that
    Qt keeps as a pixmap (DeviceCoordinateCache) until the segments or the view's scale
    change: for many static lines, such as the network's 90 weighted edges (up to 4 px wide,
    which the raster engine strokes as polygons: a path item each, they were re-stroked
    wherever a node's value repainted the view, ~1 ms on the first frame of each run).

    The cached picture reaches MARGIN_FRACTION of the segments' extent beyond them, room
    for a wide pen's half width in a view down to ~80 px across."""

    MARGIN_FRACTION = 0.05

    def __init__(self) -> None:
        super().__init__()
        self._segments: list[tuple[QPointF, QPointF, QPen]] = []
        self._rect = QRectF()
        self.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)

    def set_segments(self, segments: Any) -> None:
        """`segments`: (start QPointF, end QPointF, pen) each (pens are made cosmetic)."""
        made = [(QPointF(a), QPointF(b), cheap_bounds_pen(pen)) for a, b, pen in segments]
        rect = QRectF()
        for a, b, _pen in made:
            rect = rect.united(QRectF(a, b).normalized())
        margin_x = max(rect.width(), rect.height() * 0.01) * self.MARGIN_FRACTION
        margin_y = max(rect.height(), rect.width() * 0.01) * self.MARGIN_FRACTION
        self.prepareGeometryChange()
        self._segments = made
        self._rect = rect.adjusted(-margin_x, -margin_y, margin_x, margin_y) if made else QRectF()
        self.update()

    def segments(self) -> list[tuple[QPointF, QPointF, QPen]]:
        return list(self._segments)

    def boundingRect(self) -> QRectF:  # noqa: N802 - Qt override
        return QRectF(self._rect)

    def paint(self, painter: QPainter, _option: Any, _widget: Any = None) -> None:
        for a, b, pen in self._segments:
            painter.setPen(pen)
            painter.drawLine(a, b)


LABEL_Z = 10.0  # a plot's text labels lie over its curves and bars (z 0, in insertion order)


class PixelText(QGraphicsPixmapItem):
    """Text at a data position, drawn upright at a fixed pixel size (a TextItem without its
    Python transform update on every paint). `anchor` (0..1, 0..1): the point of the text's
    box placed at the position, (0, 0) = top left, as TextItem's.

    The text is drawn once into a pixmap per distinct string and colour (kept, up to
    PIXMAP_CACHE_SIZE, for values that come back: 0.00..1.00, sensor ranges); a repaint of
    the view blits it (laying a text out again on every paint cost ~60 us a text).
    `background`: a colour filled behind the text (its box and margin), so that a label over
    live data stays readable; None (the default) leaves the box transparent."""

    PIXMAP_CACHE_SIZE = 256
    MARGIN_PX = 4  # around the text, as a TextItem's document margin: anchors land alike

    def __init__(self, text: str = "", color: Any = (200, 200, 200),
                 anchor: tuple[float, float] = (0.0, 0.0), point_size: int | None = None,
                 background: Any = None) -> None:
        super().__init__()
        self.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations, True)
        self.anchor = (float(anchor[0]), float(anchor[1]))
        self._background = None if background is None else pg.mkColor(background)
        self._font = QFont()
        if point_size is not None:
            self._font.setPointSize(int(point_size))
        self._color = pg.mkColor(color)
        self._color_arg: Any = color if isinstance(color, tuple) else None  # what made it
        self._text = ""
        self._pixmaps: dict[tuple[str, int], QPixmap] = {}  # (text, colour rgba) -> drawn
        self._render()
        self.setText(text)

    def setText(self, text: str) -> None:  # noqa: N802 - Qt name
        text = str(text)
        if text != self._text:
            self._text = text
            self._render()

    def set_text_and_color(self, text: str, color: Any = None) -> None:
        """Both at once, drawn once (setColor then setText drew the old text in the new
        colour first: a pixmap nobody sees, each time a sensor label turned "no echo")."""
        text = str(text)
        if color is None or color is self._color_arg or (
                isinstance(color, tuple) and color == self._color_arg):
            made = self._color  # the colour of the last call: no pg.mkColor (~15 us) again
        else:
            made = pg.mkColor(color)
            self._color_arg = color if isinstance(color, tuple) else None
        if text != self._text or made != self._color:
            self._text, self._color = text, made
            self._render()

    def set_anchor(self, anchor: tuple[float, float]) -> None:
        """Which point of the text's box sits at the position (see the class)."""
        anchor = (float(anchor[0]), float(anchor[1]))
        if anchor != self.anchor:
            self.anchor = anchor
            pixmap = self.pixmap()
            self.setOffset(-anchor[0] * pixmap.width(), -anchor[1] * pixmap.height())

    def text(self) -> str:
        return self._text

    def toPlainText(self) -> str:  # noqa: N802 - TextItem's name
        return self._text

    def setColor(self, color: Any) -> None:  # noqa: N802 - TextItem's name
        made = pg.mkColor(color)
        self._color_arg = color if isinstance(color, tuple) else None
        if made != self._color:
            self._color = made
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
        key = (self._text, self._color.rgba())
        pixmap = self._pixmaps.get(key)
        if pixmap is None:
            pixmap = self._draw(self._text)
            if len(self._pixmaps) >= self.PIXMAP_CACHE_SIZE:
                self._pixmaps.clear()
            self._pixmaps[key] = pixmap
        self.setPixmap(pixmap)
        self.setOffset(-self.anchor[0] * pixmap.width(), -self.anchor[1] * pixmap.height())

    def _draw(self, text: str) -> QPixmap:
        flags = int(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignTop)
        rect = QFontMetrics(self._font).boundingRect(QRect(0, 0, 10_000, 10_000), flags, text)
        m = self.MARGIN_PX
        image = QImage(rect.width() + 2 * m + 1, rect.height() + 2 * m,
                       QImage.Format.Format_ARGB32_Premultiplied)
        image.fill(Qt.GlobalColor.transparent)
        if text and self._background is not None:
            image.fill(self._background)
        if text:
            painter = QPainter(image)
            painter.setFont(self._font)
            painter.setPen(self._color)
            painter.drawText(QRect(m, m, rect.width() + 1, rect.height()), flags, text)
            painter.end()
        return QPixmap.fromImage(image)


class MarkerSeries(QGraphicsPathItem):
    """Many filled round markers of a fixed pixel diameter at data positions (a
    ScatterPlotItem(symbol="o", pen=None) series, such as the GPS fixes of a run, without its
    Python paint and setData bookkeeping): one path, in pixels, that Qt paints by itself.

    The item ignores the view's transformations and sits at data (0, 0); its path holds each
    marker at the marker's pixel offset from there, so it is rebuilt when the data change and
    when the view's transform does (a new range, a resize: `attach` connects the ViewBox's
    sigTransformChanged), never on a repaint."""

    SIDES = 12  # a 4-8 px disc drawn as a 12-gon fills the same pixels as a circle

    def __init__(self, size_px: float, brush: Any) -> None:
        super().__init__()
        if not size_px > 0:
            raise ValueError(f"size_px: must be > 0, got {size_px!r}")
        self.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations, True)
        self.setPen(QPen(Qt.PenStyle.NoPen))
        self.setBrush(pg.mkBrush(brush))
        self._size_px = float(size_px)
        self._x = np.zeros(0)
        self._y = np.zeros(0)
        self._view_box: Any = None

    def attach(self, plot: Any) -> None:
        """Add to `plot` (a PlotWidget or PlotItem) and follow its view's transform."""
        plot.addItem(self)
        self._view_box = plot.getViewBox()
        self._view_box.sigTransformChanged.connect(self._rebuild)
        self._rebuild()

    def setData(self, x: Any = None, y: Any = None) -> None:  # noqa: N802 - pyqtgraph name
        x = np.asarray(x if x is not None else [], dtype=float).ravel()
        y = np.asarray(y if y is not None else [], dtype=float).ravel()
        if x.shape != y.shape:
            raise ValueError(f"x, y: need equal lengths, got {x.size} and {y.size}")
        self._x, self._y = x.copy(), y.copy()
        self._rebuild()

    def getData(self) -> tuple[np.ndarray, np.ndarray]:  # noqa: N802 - pyqtgraph name
        return self._x.copy(), self._y.copy()

    def size_px(self) -> float:
        return self._size_px

    def pixel_offsets(self) -> np.ndarray | None:
        """(N, 2) each shown marker's centre in pixels from data (0, 0) (y down, as the
        device's), or None before the item is in a shown view."""
        parent, scene = self.parentItem(), self.scene()
        if parent is None or scene is None or not scene.views():
            return None
        t = parent.deviceTransform(scene.views()[0].viewportTransform())
        keep = np.isfinite(self._x) & np.isfinite(self._y)
        x, y = self._x[keep], self._y[keep]
        return np.column_stack([t.m11() * x + t.m21() * y, t.m12() * x + t.m22() * y])

    def _rebuild(self, *_args: Any) -> None:
        centres = self.pixel_offsets()
        if centres is None or centres.shape[0] == 0:
            self.setPath(QPainterPath())
            return
        r = 0.5 * self._size_px
        angles = np.linspace(0.0, 2.0 * np.pi, self.SIDES + 1)
        px = (centres[:, 0:1] + r * np.cos(angles)[None, :]).ravel()
        py = (centres[:, 1:2] + r * np.sin(angles)[None, :]).ravel()
        connect = np.tile(np.concatenate([np.ones(self.SIDES, dtype=np.int32),
                                          np.zeros(1, dtype=np.int32)]), centres.shape[0])
        self.setPath(pg.arrayToQPath(px, py, connect=connect))


class PixelMarkers:
    """Markers of a fixed pixel size at data positions (a small ScatterPlotItem's
    setData(pos=...), getData, setBrush (one or one per marker), setSize, setVisible), each a
    QGraphicsPathItem in `plot` with pyqtgraph's `symbol` shape ("o", "s", "d", "x", "star",
    ...). legend_sample() gives what a pyqtgraph legend shows for them."""

    def __init__(self, plot: Any, size_px: float, symbol: str = "o", pen: Any = None,
                 brush: Any = None, z: float = 0.0, name: str | None = None) -> None:
        from pyqtgraph.graphicsItems.ScatterPlotItem import Symbols

        if symbol not in Symbols:
            raise ValueError(f"symbol: must be one of {sorted(Symbols)}, got {symbol!r}")
        self._plot = plot
        self.symbol = symbol
        self._shape = Symbols[symbol]
        self._pen = cosmetic_pen(pen)
        self._brush = pg.mkBrush(brush) if brush is not None else pg.mkBrush(None)
        self._size_px = float(size_px)
        self._z = float(z)
        self._visible = True
        self.name = name
        self._markers: list[QGraphicsPathItem] = []
        self._pos = np.zeros((0, 2))
        self._path = self._symbol_path()

    def _symbol_path(self) -> QPainterPath:
        return QTransform.fromScale(self._size_px, self._size_px).map(self._shape)

    def setData(self, x: Any = None, y: Any = None, pos: Any = None) -> None:  # noqa: N802
        """Markers at `pos` (N, 2), or at x, y; empty clears."""
        if pos is None:
            pos = np.column_stack([np.asarray(x if x is not None else [], dtype=float),
                                   np.asarray(y if y is not None else [], dtype=float)])
        points = np.asarray(pos, dtype=float).reshape(-1, 2)
        while len(self._markers) < points.shape[0]:
            marker = QGraphicsPathItem(self._path)
            marker.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations, True)
            marker.setPen(self._pen)
            marker.setBrush(self._brush)
            marker.setZValue(self._z)
            self._plot.addItem(marker)
            self._markers.append(marker)
        for i, marker in enumerate(self._markers):
            shown = i < points.shape[0]
            if shown:
                marker.setPos(QPointF(points[i, 0], points[i, 1]))
            marker.setVisible(shown and self._visible)
        self._pos = points

    def getData(self) -> tuple[np.ndarray, np.ndarray]:  # noqa: N802
        return self._pos[:, 0].copy(), self._pos[:, 1].copy()

    def setSize(self, size_px: float) -> None:  # noqa: N802
        self._size_px = float(size_px)
        self._path = self._symbol_path()
        for marker in self._markers:
            marker.setPath(self._path)

    def setBrush(self, brushes: Any) -> None:  # noqa: N802
        """One brush for every marker, or a list with one per marker."""
        if isinstance(brushes, (list, tuple)):
            if len(brushes) != self._pos.shape[0]:
                raise ValueError(f"brushes: need {self._pos.shape[0]}, got {len(brushes)}")
            for marker, brush in zip(self._markers, brushes, strict=False):
                if marker.brush() != brush:
                    marker.setBrush(brush)
            return
        self._brush = pg.mkBrush(brushes)
        for marker in self._markers:
            marker.setBrush(self._brush)

    def brushes(self) -> list[Any]:
        """The brush of each shown marker."""
        return [marker.brush() for marker in self._markers[: self._pos.shape[0]]]

    def size_px(self) -> float:
        return self._size_px

    def isVisible(self) -> bool:  # noqa: N802 - Qt name
        return self._visible

    def setVisible(self, visible: bool) -> None:  # noqa: N802 - Qt name
        self._visible = bool(visible)
        for i, marker in enumerate(self._markers):
            marker.setVisible(self._visible and i < self._pos.shape[0])

    def legend_sample(self) -> Any:
        """A legend entry's sample for these markers (LegendItem.addItem(sample, name)):
        it draws the symbol, and a click on it shows or hides the markers."""
        return marker_legend_sample(self, self.symbol, self._size_px, self._pen, self._brush)


def marker_legend_sample(target: Any, symbol: str, size_px: float, pen: Any, brush: Any) -> Any:
    """A pyqtgraph legend sample drawing `symbol` (as a scatter's entry), whose click shows
    or hides `target` (anything with isVisible/setVisible)."""

    class Proxy(pg.ScatterPlotItem):  # what ItemSample reads: opts, isVisible, setVisible
        def isVisible(self) -> bool:  # noqa: N802 - Qt name
            return target.isVisible()

        def setVisible(self, visible: bool) -> None:  # noqa: N802 - Qt name
            target.setVisible(visible)

    proxy = Proxy(symbol=symbol, size=size_px, pen=pen, brush=brush)
    sample = pg.ItemSample(proxy)
    sample._proxy = proxy  # kept alive with the sample
    return sample


class DiscPath(QGraphicsPathItem):
    """Filled discs of their true radius at data positions (humans), one QPainterPath
    (a pxMode=False ScatterPlotItem rebuilt its points and symbols on every step)."""

    def __init__(self, pen: Any = None, brush: Any = None) -> None:
        super().__init__()
        self.setPen(cosmetic_pen(pen))
        self.setBrush(pg.mkBrush(brush) if brush is not None else pg.mkBrush(None))
        self._pos = np.zeros((0, 2))
        self._radii = np.zeros(0)

    def set_discs(self, positions: Any, radii_m: Any) -> None:
        """Discs at `positions` (N, 2) [m] with `radii_m` (N,) [m]."""
        pos = np.asarray(positions, dtype=float).reshape(-1, 2)
        radii = np.asarray(radii_m, dtype=float).ravel()
        if radii.shape[0] != pos.shape[0]:
            raise ValueError(f"discs: {pos.shape[0]} positions but {radii.shape[0]} radii")
        path = QPainterPath()
        for (x, y), r in zip(pos.tolist(), radii.tolist(), strict=True):
            path.addEllipse(QPointF(x, y), r, r)
        self.setPath(path)
        self._pos, self._radii = pos, radii

    def discs(self) -> tuple[np.ndarray, np.ndarray]:
        """(positions (N, 2), radii (N,)) as drawn."""
        return self._pos.copy(), self._radii.copy()

    def legend_sample(self) -> Any:
        return marker_legend_sample(self, "o", 10, self.pen(), self.brush())


class MarkLine:
    """A labelled vertical (`vertical`) or horizontal line across a span of the other axis
    (an InfiniteLine whose setValue moved a TextItem label through Python each step): a
    PathCurve and a PixelText, added to `plot`. value()/setValue as InfiniteLine's;
    set_span(lo, hi) when the other axis's range changes; the label sits at `position`
    (0..1) along the span, over the plot's other items, on `background` if one is given (see
    PixelText)."""

    def __init__(self, plot: Any, pen: Any, vertical: bool, label: str = "",
                 color: Any = (200, 200, 200), position: float = 0.5,
                 anchor: tuple[float, float] = (0.0, 1.0), background: Any = None) -> None:
        self.vertical = bool(vertical)
        self.position = float(position)
        self.line = PathCurve(pen=pen)
        self.label = PixelText(label, color=color, anchor=anchor, background=background)
        self.label.setZValue(LABEL_Z)  # over the plot's live curves and bars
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

    def setVisible(self, visible: bool) -> None:  # noqa: N802 - Qt's name
        self.line.setVisible(visible)
        self.label.setVisible(visible)

    def isVisible(self) -> bool:  # noqa: N802 - Qt's name
        return self.label.isVisible()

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


class CellImage(QGraphicsPixmapItem):
    """A grid of cell values drawn through a colour table as one pixmap over a world
    rectangle (an ImageItem without its per-paint Python and re-levelling). set_cells(cells,
    rect): `cells` (rows = y, cols = x; row 0 at the lowest y), values between `levels`
    mapped onto the table's entries as ImageItem maps them; `image` keeps the cells shown."""

    def __init__(self, lut: np.ndarray, levels: tuple[float, float]) -> None:
        super().__init__()
        self.lut = np.ascontiguousarray(lut, dtype=np.ubyte)
        if self.lut.ndim != 2 or self.lut.shape[1] != 4:
            raise ValueError(f"lut: need (n, 4) RGBA rows, got shape {self.lut.shape}")
        lo, hi = float(levels[0]), float(levels[1])
        if not hi > lo:
            raise ValueError(f"levels: need low < high, got {levels!r}")
        self.levels = (lo, hi)
        self.image: np.ndarray | None = None

    def colour_indices(self, cells: np.ndarray) -> np.ndarray:
        """The table entry of each cell: (v - low) * n / (high - low), floored, clipped."""
        lo, hi = self.levels
        n = self.lut.shape[0]
        scaled = np.nan_to_num((np.asarray(cells, dtype=float) - lo) * (n / (hi - lo)))
        return np.clip(np.floor(scaled), 0, n - 1).astype(np.intp)

    def set_cells(self, cells: np.ndarray, rect: tuple[float, float, float, float]) -> None:
        """Show `cells` (rows, cols) over rect = (x, y, width, height) [m]."""
        values = np.asarray(cells, dtype=float)
        if values.ndim != 2 or values.size == 0:
            self.clear()
            return
        rows, cols = values.shape
        rgba = np.ascontiguousarray(self.lut[self.colour_indices(values)])
        image = QImage(rgba.data, cols, rows, 4 * cols, QImage.Format.Format_RGBA8888)
        self.setPixmap(QPixmap.fromImage(image))  # copies: rgba may go
        x, y, width, height = (float(v) for v in rect)
        self.setTransform(QTransform.fromScale(width / cols, height / rows))
        self.setPos(x, y)
        self.image = values

    def clear(self) -> None:
        self.setPixmap(QPixmap())
        self.image = None
