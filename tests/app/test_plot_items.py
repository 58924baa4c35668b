"""app/plot_items.py: the Qt-painted live items draw exactly the values they are given.

What is checked is what Qt will paint: the item's QPainterPath, pixmap, position and
transform, with the expected numbers worked out by hand here."""

from __future__ import annotations

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from tests.app.test_panels import make_record  # noqa: E402


def _rects(path) -> list[tuple[float, float, float, float]]:
    """(x centre, bottom, width, height) of each closed subpath of a path of rectangles."""
    out = []
    for polygon in path.toSubpathPolygons():
        r = polygon.boundingRect()
        out.append((r.center().x(), r.top(), r.width(), r.height()))
    return out


def test_path_curve_draws_its_points_and_breaks_at_nan(qtbot):
    from app.plot_items import PathCurve

    curve = PathCurve(pen="r")
    assert curve.getData() == (None, None)
    x = np.array([0.0, 1.0, np.nan, 2.0, 3.0])
    y = np.array([0.0, 1.0, np.nan, 0.0, 2.0])
    curve.setData(x, y)
    polygons = curve.path().toSubpathPolygons()
    assert len(polygons) == 2  # the NaN splits the line in two
    assert [(p.x(), p.y()) for p in (polygons[1].at(0), polygons[1].at(1))] == [(2.0, 0.0),
                                                                                (3.0, 2.0)]
    x[0] = 99.0  # the caller's buffer may change: the item kept its own copy
    assert curve.getData()[0][0] == 0.0
    curve.setData([], [])
    assert curve.getData() == (None, None) and curve.path().isEmpty()
    with pytest.raises(ValueError, match="equal lengths"):
        curve.setData([0.0, 1.0], [0.0])
    with pytest.raises(ValueError, match="connect"):
        PathCurve(connect="sometimes")


def test_path_curve_reuses_its_polygon_and_draws_each_new_set_of_points(qtbot):
    """A long polyline goes through the curve's own reused polygon: each setData draws its
    own points (none left from the last, longer or shorter, set), the path
    pg.arrayToQPath would make."""
    import pyqtgraph as pg

    from app.plot_items import PathCurve

    curve = PathCurve(pen="r")
    for n, offset in ((12, 0.0), (12, 5.0), (30, 1.0), (10, 2.0)):
        x = np.arange(n, dtype=float)
        y = np.sin(x) + offset
        curve.setData(x, y)
        points = curve.path().toSubpathPolygons()
        assert len(points) == 1 and points[0].size() == n
        assert [p.x() for p in points[0]] == x.tolist()
        assert [p.y() for p in points[0]] == y.tolist()  # doubles kept exactly
        assert curve.path() == pg.arrayToQPath(x, y, connect="all")


def test_bar_path_draws_one_rectangle_per_nonzero_height(qtbot):
    from app.plot_items import BarPath

    bars = BarPath(x=[0.0, 1.0, 2.0, 3.0], height=[0.5, 0.0, 2.0, -1.0], width=0.5)
    # bar k: centred on x_k, 0.5 wide, from 0 to its height (below 0 for a negative one)
    assert _rects(bars.path()) == [(0.0, 0.0, 0.5, 0.5), (2.0, 0.0, 0.5, 2.0),
                                   (3.0, -1.0, 0.5, 1.0)]
    assert list(bars.opts["height"]) == [0.5, 0.0, 2.0, -1.0]
    with pytest.raises(ValueError, match="4 centres but 2 heights"):
        bars.setOpts(height=[1.0, 2.0])


def test_histogram_bars_drawn_are_the_records_pod(qtbot):
    from app.panels import HistogramPanel

    panel = HistogramPanel()
    qtbot.addWidget(panel)
    record = make_record()
    panel.set_step(record)
    pod = np.asarray(record.telemetry.pod)
    drawn = _rects(panel.pod_bars.path())
    # one bar per sector with POD > 0 (sectors 10..13), centred at (k + 0.5) * 5 deg,
    # 4 deg wide (0.8 of a sector), as tall as the sector's POD
    nonzero = np.flatnonzero(pod)
    assert [round(c, 6) for c, _b, _w, _h in drawn] == [(k + 0.5) * 5.0 for k in nonzero]
    assert [h for _c, _b, _w, h in drawn] == pytest.approx(pod[nonzero].tolist())
    assert {round(w, 9) for _c, _b, w, _h in drawn} == {4.0}
    # occupied sectors (SPOD > threshold 500: 11 and 12) shaded to 1.1 x the scale (2000)
    occupied = _rects(panel.occupied_bars.path())
    assert [round(c, 6) for c, *_ in occupied] == [57.5, 62.5]
    assert [h for *_, h in occupied] == pytest.approx([2200.0, 2200.0])


def test_sensor_bars_drawn_are_the_ranges(qtbot):
    from app.panels import SensorsPanel

    panel = SensorsPanel()
    qtbot.addWidget(panel)
    panel.set_step(make_record())
    # sonar 0.5, 1.0, inf, invalid, 0.3, 3.0, 1.7, 0.9: solid bars for the ranges only
    solid = _rects(panel.sonar.bars.path())
    assert [round(c) for c, *_ in solid] == [0, 1, 4, 5, 6, 7]
    assert [h for *_, h in solid] == pytest.approx([0.5, 1.0, 0.3, 3.0, 1.7, 0.9])
    # no echo (sensor 2) and invalid (sensor 3) drawn to the maximum range, 3 m
    assert [(round(c), h) for c, _b, _w, h in _rects(panel.sonar.no_echo_bars.path())] == [
        (2, 3.0)]
    assert [(round(c), h) for c, _b, _w, h in _rects(panel.sonar.invalid_bars.path())] == [
        (3, 3.0)]


def test_pixel_text_anchors_its_box_and_reuses_drawn_texts(qtbot):
    from app.plot_items import PixelText

    text = PixelText("12.5", color=(255, 0, 0), anchor=(0.5, 1.0))
    pixmap = text.pixmap()
    assert not pixmap.isNull()
    # anchor (0.5, 1): the box's bottom centre sits at the item's position
    assert text.offset().x() == pytest.approx(-0.5 * pixmap.width())
    assert text.offset().y() == pytest.approx(-pixmap.height())
    assert text.toPlainText() == "12.5"
    first = pixmap.cacheKey()
    text.setText("0.40")
    assert text.pixmap().cacheKey() != first
    text.setText("12.5")
    assert text.pixmap().cacheKey() == first  # drawn once, shown again
    text.setColor((0, 0, 255))
    assert text.pixmap().cacheKey() != first and text.color().getRgb()[:3] == (0, 0, 255)
    image = text.pixmap().toImage()
    colours = {image.pixelColor(x, y).getRgb()[:3] for x in range(image.width())
               for y in range(image.height()) if image.pixelColor(x, y).alpha() > 200}
    assert colours and all(b > r and b > g for r, g, b in colours)  # drawn in blue
    # text and colour together: one new pixmap (the new text in the new colour), not two
    drawn = len(text._pixmaps)
    text.set_text_and_color("no\necho", (140, 140, 140))
    assert len(text._pixmaps) == drawn + 1
    assert text.toPlainText() == "no\necho" and text.color().getRgb()[:3] == (140, 140, 140)
    text.set_text_and_color("no\necho")  # no colour given: the colour stays
    assert len(text._pixmaps) == drawn + 1 and text.color().getRgb()[:3] == (140, 140, 140)
    # the same colour tuple again is not converted again; another one is, and setColor with
    # a QColor between two equal tuples is not mistaken for "the same colour"
    text.set_text_and_color("0.40", (140, 140, 140))
    assert text.color().getRgb()[:3] == (140, 140, 140)
    text.set_text_and_color("0.40", (10, 20, 30))
    assert text.color().getRgb()[:3] == (10, 20, 30)
    from PySide6.QtGui import QColor

    text.setColor(QColor(1, 2, 3))
    text.set_text_and_color("0.40", (10, 20, 30))
    assert text.color().getRgb()[:3] == (10, 20, 30)


def test_cell_image_maps_values_like_image_item_and_covers_its_rect(qtbot):
    from app.plot_items import CellImage

    lut = np.zeros((16, 4), dtype=np.ubyte)
    lut[:, 0] = np.arange(16) * 16  # entry k: red 16 k, opaque
    lut[:, 3] = 255
    image = CellImage(lut, levels=(0.0, 15.0))
    # (v - 0) * 16 / 15, floored, clipped to 0..15: 0 -> 0, 7.5 -> 8, 14 -> 14, 15 -> 15
    assert image.colour_indices(np.array([0.0, 7.5, 14.0, 15.0, -3.0, 40.0])).tolist() == [
        0, 8, 14, 15, 0, 15]
    cells = np.array([[0.0, 15.0, 7.5], [14.0, 1.0, 2.0]])  # row 0 = lowest y
    image.set_cells(cells, (10.0, 20.0, 3.0, 1.0))  # 3 m x 1 m: cells 1 m x 0.5 m
    rect = image.sceneBoundingRect()
    assert (rect.left(), rect.top(), rect.width(), rect.height()) == pytest.approx(
        (10.0, 20.0, 3.0, 1.0))
    drawn = image.pixmap().toImage()
    reds = [[drawn.pixelColor(c, r).red() for c in range(3)] for r in range(2)]
    assert reds == [[0, 240, 128], [224, 16, 32]]
    assert image.image is not None
    image.clear()
    assert image.pixmap().isNull() and image.image is None
    with pytest.raises(ValueError, match="levels"):
        CellImage(lut, levels=(5.0, 5.0))


def test_pixel_markers_sit_at_their_positions_and_hide_from_the_legend(qtbot):
    import pyqtgraph as pg

    from app.plot_items import PixelMarkers

    plot = pg.PlotWidget()
    qtbot.addWidget(plot)
    markers = PixelMarkers(plot, 10, "s", brush="c", name="receivers")
    markers.setData(pos=[(1.0, 2.0), (3.0, -1.0)])
    shown = [m for m in markers._markers if m.isVisible()]
    assert [(m.pos().x(), m.pos().y()) for m in shown] == [(1.0, 2.0), (3.0, -1.0)]
    # a square 10 px a side, whatever the zoom
    assert shown[0].path().boundingRect().width() == pytest.approx(10.0)
    x, y = markers.getData()
    assert x.tolist() == [1.0, 3.0] and y.tolist() == [2.0, -1.0]
    markers.setData(pos=[(5.0, 5.0)])
    assert sum(m.isVisible() for m in markers._markers) == 1
    sample = markers.legend_sample()
    sample.item.setVisible(False)  # what a click on the legend entry does
    assert not markers.isVisible() and not any(m.isVisible() for m in markers._markers)
    markers.setData(pos=[(1.0, 1.0), (2.0, 2.0)])  # hidden markers stay hidden when moved
    assert not any(m.isVisible() for m in markers._markers)
    sample.item.setVisible(True)
    assert sum(m.isVisible() for m in markers._markers) == 2
    with pytest.raises(ValueError, match="symbol"):
        PixelMarkers(plot, 5, "blob")


def test_mark_line_spans_the_range_and_carries_its_label(qtbot):
    import pyqtgraph as pg

    from app.plot_items import MarkLine

    plot = pg.PlotWidget()
    qtbot.addWidget(plot)
    line = MarkLine(plot, "g", vertical=True, label="target", position=0.9)
    line.set_span(0.0, 2200.0)
    line.setValue(60.0)
    assert line.value() == 60.0
    x, y = line.line.getData()
    assert x.tolist() == [60.0, 60.0] and y.tolist() == [0.0, 2200.0]
    assert (line.label.pos().x(), line.label.pos().y()) == pytest.approx((60.0, 1980.0))
    assert line.label.toPlainText() == "target"


def test_peak_decimation_keeps_each_buckets_extremes():
    from app.plot_items import peak_decimated

    x = np.arange(10.0)
    y = np.array([0.0, 5.0, 1.0, -2.0, 3.0, 3.0, 9.0, 0.0, 4.0, 1.0])
    assert peak_decimated(x, y, 20) == (x, y)  # short enough: unchanged
    # at most 4 points: buckets of ceil(10 / 2) = 5 samples, each as its (min, max)
    dx, dy = peak_decimated(x, y, 4)
    assert dx.tolist() == [0.0, 0.0, 5.0, 5.0]
    assert dy.tolist() == [-2.0, 5.0, 0.0, 9.0]


def test_histogram_scale_keeps_still_while_the_top_wavers():
    from app.panels.histogram_panel import scale_for

    assert scale_for(1600.0, None) == 2000.0
    assert scale_for(2500.0, 2000.0) == 5000.0  # grows at once
    assert scale_for(1800.0, 5000.0) == 5000.0  # 1800 >= 0.3 x 5000: kept
    # below 1500 it shrinks, to room for twice the top: 2 x 1400 = 2800 still needs 5000
    assert scale_for(1400.0, 5000.0) == 5000.0
    assert scale_for(900.0, 5000.0) == 2000.0  # 2 x 900 = 1800 -> 2000
    assert scale_for(1900.0, 2000.0) == 2000.0  # so a peak back at 1900 keeps it
    assert scale_for(400.0, 5000.0) == 1000.0  # 2 x 400 = 800 -> 1000
    assert scale_for(5000.0, 5000.0) == 5000.0
    # a top wavering between 1400 and 2100 (default.json) no longer flips the axis
    scale = None
    scales = []
    for top in (1600.0, 2100.0, 1400.0, 2100.0, 1400.0, 2100.0):
        scale = scale_for(top, scale)
        scales.append(scale)
    assert scales == [2000.0, 5000.0, 5000.0, 5000.0, 5000.0, 5000.0]


def test_localization_ranges_outlive_a_reset_until_another_scenario(qtbot):
    from app.panels import LocalizationPanel

    panel = LocalizationPanel()
    qtbot.addWidget(panel)
    for index in range(120):  # 12 s: the time axis reaches 20 s (12 x 1.05 -> 20)
        panel.set_step(make_record(index=index, time_s=0.1 * index))
    grown = panel._ranges
    assert grown[0] == 20.0
    panel.clear()  # a reset: the next run is drawn on the same axes
    panel.set_step(make_record(index=0, time_s=0.0))
    assert panel._ranges == grown
    assert panel.position_plot.getViewBox().viewRange()[0][1] == pytest.approx(20.0, rel=0.05)
    panel.forget_ranges()  # another scenario: from the data alone again
    assert panel._ranges[0] == 2.0


def test_disc_path_draws_discs_of_their_true_radius(qtbot):
    from app.plot_items import DiscPath

    discs = DiscPath(brush=(148, 103, 189))
    discs.set_discs([(1.0, 2.0), (4.0, 0.5)], [0.25, 0.5])
    boxes = [p.boundingRect() for p in discs.path().toSubpathPolygons()]
    # a disc of radius r about (x, y): its box spans x +- r, y +- r
    drawn = [v for b in boxes for v in (b.center().x(), b.center().y(), b.width())]
    assert drawn == pytest.approx([1.0, 2.0, 0.5, 4.0, 0.5, 1.0], abs=1e-6)
    positions, radii = discs.discs()
    assert positions.tolist() == [[1.0, 2.0], [4.0, 0.5]] and radii.tolist() == [0.25, 0.5]
    with pytest.raises(ValueError, match="2 positions but 1 radii"):
        discs.set_discs([(0.0, 0.0), (1.0, 1.0)], [0.3])


def _green_pixels(image, cx: float, cy: float, radius_px: int) -> int:
    from PySide6.QtGui import QColor

    count = 0
    for i in range(int(cx) - radius_px, int(cx) + radius_px + 1):
        for j in range(int(cy) - radius_px, int(cy) + radius_px + 1):
            color = QColor(image.pixel(i, j))
            count += color.green() > 150 and color.red() < 100
    return count


def test_marker_series_draws_a_fixed_size_dot_at_each_point_and_follows_the_range(qtbot):
    import pyqtgraph as pg
    from PySide6.QtCore import QPointF

    from app.plot_items import MarkerSeries

    plot = pg.PlotWidget()
    qtbot.addWidget(plot)
    plot.resize(220, 220)
    plot.hideAxis("left")
    plot.hideAxis("bottom")
    plot.setRange(xRange=(0.0, 10.0), yRange=(0.0, 10.0), padding=0.0)
    markers = MarkerSeries(6, brush=(60, 210, 90))
    markers.attach(plot)
    markers.setData([2.0, 5.0, np.nan], [2.0, 8.0, 1.0])  # a NaN point is not drawn
    plot.show()
    qtbot.waitExposed(plot)
    view_box = plot.getViewBox()

    def dots_at(points):
        image = plot.viewport().grab().toImage()
        centres = [view_box.mapViewToDevice(QPointF(x, y)) for x, y in points]
        return [_green_pixels(image, c.x(), c.y(), 5) for c in centres], image

    counts, image = dots_at([(2.0, 2.0), (5.0, 8.0)])
    # a disc 6 px across: pi x 3^2 = 28 px, give or take the raster's edge
    assert all(20 <= n <= 40 for n in counts), counts
    everywhere = _green_pixels(image, image.width() // 2, image.height() // 2, 100)
    assert everywhere == sum(counts)  # nothing drawn anywhere else (the NaN point)
    # the pixel offsets are the data positions' in the view, from data (0, 0)
    origin = view_box.mapViewToDevice(QPointF(0.0, 0.0))
    first = view_box.mapViewToDevice(QPointF(2.0, 2.0))
    assert markers.pixel_offsets()[0].tolist() == pytest.approx(
        [first.x() - origin.x(), first.y() - origin.y()], abs=1e-6)
    # a new range moves the dots (the path is rebuilt), still 6 px across
    plot.setRange(xRange=(0.0, 20.0), yRange=(0.0, 20.0), padding=0.0)
    qtbot.wait(1)
    counts, _ = dots_at([(2.0, 2.0), (5.0, 8.0)])
    assert all(20 <= n <= 40 for n in counts), counts
    x, y = markers.getData()
    assert x[:2].tolist() == [2.0, 5.0] and y.tolist() == [2.0, 8.0, 1.0]
    with pytest.raises(ValueError, match="equal lengths"):
        markers.setData([1.0], [1.0, 2.0])


def test_a_short_line_is_the_same_path_as_array_to_qpath(qtbot):
    import pyqtgraph as pg

    from app.plot_items import SHORT_LINE_POINTS, PathCurve

    def elements(path):
        return [(path.elementAt(i).x, path.elementAt(i).y, int(path.elementAt(i).type.value))
                for i in range(path.elementCount())]

    curve = PathCurve()
    for n in (1, 2, 5, SHORT_LINE_POINTS, SHORT_LINE_POINTS + 1):
        x = np.linspace(-1.0, 2.0, n)
        y = x ** 2 - 0.5
        curve.setData(x, y)
        assert elements(curve.path()) == elements(pg.arrayToQPath(x, y, connect="all")), n
    curve.setData([0.0, 3.0], [0.0, 4.0])  # a ray: move to the origin, one line to (3, 4)
    assert elements(curve.path()) == [(0.0, 0.0, 0), (3.0, 4.0, 1)]
    assert curve.path().length() == pytest.approx(5.0)
    x, y = np.array([0.0, np.nan, 1.0, 2.0]), np.array([0.0, 1.0, 1.0, 0.0])
    curve.setData(x, y)  # a NaN still breaks the line: the long way, as "finite"
    assert elements(curve.path()) == elements(pg.arrayToQPath(x, y, connect="finite"))
    assert (1.0, 1.0, 0) in elements(curve.path())  # a new subpath after the NaN


def test_nice_step_at_least_picks_the_next_1_2_5_step():
    from app.plot_items import nice_step_at_least

    assert nice_step_at_least(13.0) == pytest.approx(20.0)
    assert nice_step_at_least(20.0) == pytest.approx(20.0)
    assert nice_step_at_least(21.0) == pytest.approx(50.0)
    assert nice_step_at_least(0.07) == pytest.approx(0.1)
    assert nice_step_at_least(3.0) == pytest.approx(5.0)


def test_a_squeezed_vertical_axis_keeps_its_labels_a_text_line_apart(qtbot):
    import pyqtgraph as pg
    from PySide6.QtGui import QFontMetrics

    from app.plot_items import MIN_LABEL_GAP_LINES, ReadableTicksAxis

    axis = ReadableTicksAxis("left")
    line_px = QFontMetrics(axis.font()).height()
    # +/-25 deg over 30 px: pyqtgraph's own major spacing (10 or 20) puts labels 6-12 px apart
    plain = pg.AxisItem("left").tickSpacing(-25.0, 25.0, 30.0)[0][0]
    assert plain * 30.0 / 50.0 < MIN_LABEL_GAP_LINES * line_px  # would overlap
    levels = axis.tickSpacing(-25.0, 25.0, 30.0)
    major = levels[0][0]
    assert major * 30.0 / 50.0 >= MIN_LABEL_GAP_LINES * line_px
    assert levels[1][0] == plain  # pyqtgraph's spacing stays as the minor level
    # a tall axis keeps pyqtgraph's spacing unchanged; a horizontal one is never changed
    assert axis.tickSpacing(-25.0, 25.0, 400.0) == pg.AxisItem("left").tickSpacing(-25.0, 25.0, 400.0)
    bottom = ReadableTicksAxis("bottom")
    assert bottom.tickSpacing(-25.0, 25.0, 30.0) == pg.AxisItem("bottom").tickSpacing(-25.0, 25.0, 30.0)


def test_covariance_transform_maps_the_unit_circle_onto_the_2_sigma_ellipse():
    """Sigma = [[0.04, 0.01], [0.01, 0.02]] m^2 at (3, 4): every mapped point p satisfies
    (p - c)^T Sigma^-1 (p - c) = 2^2, and the ellipse reaches 2 sqrt(0.04) = 0.4 m across x
    and 2 sqrt(0.02) = 0.2828 m across y from its centre (as covariance_ellipse's points)."""
    from PySide6.QtCore import QPointF
    from PySide6.QtGui import QTransform

    from app.map_shapes import circle_points, covariance_ellipse, covariance_transform

    cov = np.array([[0.04, 0.01], [0.01, 0.02]])
    transform = QTransform(*covariance_transform(3.0, 4.0, cov))
    unit = circle_points(0.0, 0.0, 1.0, 720)
    mapped = np.array([(p.x(), p.y()) for p in (transform.map(QPointF(*u)) for u in unit)])
    d = mapped - (3.0, 4.0)
    inv = np.linalg.inv(cov)
    np.testing.assert_allclose(np.einsum("ni,ij,nj->n", d, inv, d), 4.0, rtol=1e-9)
    assert np.abs(d[:, 0]).max() == pytest.approx(0.4, rel=1e-4)
    assert np.abs(d[:, 1]).max() == pytest.approx(2 * np.sqrt(0.02), rel=1e-4)
    old = covariance_ellipse(3.0, 4.0, cov, n=720) - (3.0, 4.0)
    assert np.abs(old).max(axis=0) == pytest.approx(np.abs(d).max(axis=0), rel=1e-4)
    assert covariance_transform(0.0, 0.0, np.array([[np.nan, 0], [0, 1]])) is None
    # a covariance of zero: a dot, still an invertible transform
    assert QTransform(*covariance_transform(1.0, 2.0, np.zeros((2, 2)))).isInvertible()


def test_map_robot_and_ellipse_are_placed_at_the_records_pose(qtbot):
    """The robot's outline: 25 points at its radius around the true pose, then the nose line
    from the centre to radius along the heading; the ellipse follows the estimate's
    covariance; both are gone after clear_live."""
    import math

    from app.map_view import MapView
    from app.resources import default_scenario_path
    from sim.engine import Simulation
    from sim.scenario_file import load_scenario

    view = MapView()
    qtbot.addWidget(view)
    scenario = load_scenario(default_scenario_path())
    view.set_scenario(scenario, fit=True)
    sim = Simulation(scenario, seed=0)
    for _ in range(40):
        record = sim.step()
    view.set_step(record)
    pose, r = record.true_pose, view.robot_params.radius_m
    x, y = view.robot_true_item.getData()
    assert len(x) == 25 + 1 + 2 and math.isnan(x[25])
    np.testing.assert_allclose(np.hypot(x[:25] - pose.x_m, y[:25] - pose.y_m), r, atol=1e-9)
    assert (x[-2], y[-2]) == pytest.approx((pose.x_m, pose.y_m))
    assert (x[-1], y[-1]) == pytest.approx((pose.x_m + r * math.cos(pose.heading_rad),
                                            pose.y_m + r * math.sin(pose.heading_rad)))
    est = record.telemetry.pose
    ex, ey = view.robot_est_item.getData()
    assert (ex[-2], ey[-2]) == pytest.approx((est.x_m, est.y_m))
    cx, cy = view.cov_item.getData()
    cov = np.asarray(record.telemetry.pose_covariance)[:2, :2]
    d = np.column_stack([cx - est.x_m, cy - est.y_m])
    np.testing.assert_allclose(np.einsum("ni,ij,nj->n", d, np.linalg.inv(cov), d), 4.0,
                               rtol=1e-6)
    view.clear_live()
    assert view.robot_true_item.getData() == (None, None)
    assert view.cov_item.getData() == (None, None)


def test_bar_path_keeps_its_path_for_the_same_heights(qtbot):
    """A sensor's no-echo bars stay the same step after step: setOpts with the heights it
    already draws builds no new path; other heights do, and draw them."""
    from app.plot_items import BarPath

    bars = BarPath(x=[0.0, 1.0, 2.0], height=[0.0, 3.0, 0.0], width=0.5)
    built = []
    set_path = bars.setPath
    bars.setPath = lambda path: (built.append(path), set_path(path))
    bars.setOpts(height=np.array([0.0, 3.0, 0.0]))
    assert built == []
    bars.setOpts(height=[3.0, 3.0, 0.0])
    assert len(built) == 1
    assert len(bars.path().toSubpathPolygons()) == 2  # two bars of height 3
    assert list(bars.opts["height"]) == [3.0, 3.0, 0.0]


def test_pixel_text_background_fills_its_box_and_none_leaves_it_clear(qtbot):
    from app.plot_items import PixelText

    boxed = PixelText("500", color=(200, 200, 200), background=(0, 0, 0, 180))
    clear = PixelText("500", color=(200, 200, 200))
    corner_boxed = boxed.pixmap().toImage().pixelColor(0, 0)  # in the margin, off the glyphs
    corner_clear = clear.pixmap().toImage().pixelColor(0, 0)
    assert corner_boxed.alpha() == 180 and corner_boxed.getRgb()[:3] == (0, 0, 0)
    assert corner_clear.alpha() == 0
    assert boxed.pixmap().size() == clear.pixmap().size()  # the same box: anchors land alike
    # the glyphs are still drawn over the fill
    image = boxed.pixmap().toImage()
    assert max(image.pixelColor(x, y).red() for x in range(image.width())
               for y in range(image.height())) > 150
    assert PixelText("", background=(0, 0, 0)).pixmap().toImage().pixelColor(0, 0).alpha() == 0


def _rendered(item_or_items, size=(160, 120), x_range=(0.0, 10.0)):
    """The image a PlotWidget of `size` shows with `item_or_items` in it (x over `x_range`,
    y 0..6)."""
    import pyqtgraph as pg
    from PySide6.QtGui import QImage
    from PySide6.QtWidgets import QApplication

    plot = pg.PlotWidget()
    plot.resize(*size)
    plot.hideAxis("left")
    plot.hideAxis("bottom")
    plot.setRange(xRange=x_range, yRange=(0.0, 6.0), padding=0.0)
    for item in item_or_items:
        plot.addItem(item)
    plot.show()
    QApplication.processEvents()
    image = QImage(plot.viewport().size(), QImage.Format.Format_ARGB32_Premultiplied)
    image.fill(0)
    plot.viewport().render(image)
    plot.close()
    return image


def _pixels(image) -> np.ndarray:
    """(h, w) ARGB32 values of a QImage."""
    from PySide6.QtGui import QImage

    image = image.convertToFormat(QImage.Format.Format_ARGB32)
    rows = np.frombuffer(image.constBits(), dtype=np.uint32).reshape(image.height(), -1)
    return rows[:, :image.width()].copy()


def _alike_within_a_pixel(a: np.ndarray, b: np.ndarray) -> bool:
    """Every pixel of `a` that differs from `b` equals one of `b`'s 4 neighbours there (an
    edge rounded to the next pixel)."""
    padded = np.pad(b, 1, mode="edge")
    h, w = a.shape
    neighbours = [padded[1 + dy:1 + dy + h, 1 + dx:1 + dx + w]
                  for dy, dx in ((0, 0), (-1, 0), (1, 0), (0, -1), (0, 1))]
    return bool(np.all(np.any([a == n for n in neighbours], axis=0)))


@pytest.mark.parametrize("pen", [None, (200, 200, 200), "dashed"])
@pytest.mark.parametrize("x_range", [(0.0, 10.0), (-0.37, 9.81)])
def test_rect_bars_paint_the_bars_of_their_path(qtbot, pen, x_range):
    """RectBars fills its bars as rectangles (the raster engine's fast path) and strokes the
    path's outline: the picture is the one a plain path item of the same path, pen and brush
    paints, but for a bar edge that may round to the next pixel (a rectangle rounds its
    width, the path its edges)."""
    import pyqtgraph as pg
    from PySide6.QtCore import Qt
    from PySide6.QtWidgets import QGraphicsPathItem

    from app.plot_items import RectBars

    if pen == "dashed":
        pen = pg.mkPen((140, 140, 140), width=1.5, style=Qt.PenStyle.DashLine)
    heights = [1.0, 0.0, 5.5, 2.25, 0.0, 4.0, 3.3, 0.7, 6.0]
    bars = RectBars(x=np.arange(9) + 0.5, height=heights, width=0.8,
                   brush=pg.mkBrush(100, 160, 255, 160), pen=pen)
    assert bars.rect_count() == 7  # the zero-height bars are not drawn
    reference = QGraphicsPathItem(bars.path())
    reference.setPen(bars.pen())
    reference.setBrush(bars.brush())
    drawn = _pixels(_rendered([bars], x_range=x_range))
    expected = _pixels(_rendered([reference], x_range=x_range))
    assert _alike_within_a_pixel(drawn, expected) and _alike_within_a_pixel(expected, drawn)
    # and the bars are there: the tall bar's column (x 2.5, at mid height) is filled, the
    # empty one's (x 1.5) shows the background
    background = _pixels(_rendered([], x_range=x_range))
    col = {x: int(round((x - x_range[0]) / (x_range[1] - x_range[0]) * 160)) for x in (1.5, 2.5)}
    assert drawn[60, col[2.5]] != background[60, col[2.5]]
    assert drawn[60, col[1.5]] == background[60, col[1.5]]


def test_cheap_bounds_pen_draws_a_one_pixel_pen_alike_and_keeps_other_widths(qtbot):
    """A 1-px cosmetic pen becomes width 0 (Qt draws both as one pixel, so the picture is the
    same, and the item's bounds are its path's instead of a stroke of it); a see-through pen
    draws nothing either way and becomes NoPen; other widths stay (0.5 draws fainter)."""
    import pyqtgraph as pg
    from PySide6.QtCore import Qt
    from PySide6.QtGui import QPainterPath, QPen
    from PySide6.QtWidgets import QGraphicsPathItem

    from app.plot_items import cheap_bounds_pen

    path = QPainterPath()
    path.moveTo(0.5, 0.5)
    for x, y in ((3.0, 5.0), (6.0, 1.0), (9.5, 5.5)):
        path.lineTo(x, y)
    thin = cheap_bounds_pen(pg.mkPen((255, 120, 0), width=1, style=Qt.PenStyle.DashLine))
    assert thin.widthF() == 0.0 and thin.isCosmetic() and thin.style() == Qt.PenStyle.DashLine
    for width in (0.5, 1.5, 3.0):
        assert cheap_bounds_pen(pg.mkPen("r", width=width)).widthF() == width
    assert cheap_bounds_pen(QPen(pg.mkColor(0, 0, 0, 0))).style() == Qt.PenStyle.NoPen

    def item(pen):
        made = QGraphicsPathItem(path)
        made.setPen(pen)
        return made

    one_px = pg.mkPen((255, 120, 0), width=1, style=Qt.PenStyle.DashLine)
    one_px.setCosmetic(True)
    assert _rendered([item(thin)]) == _rendered([item(one_px)])
    assert item(thin).boundingRect() == path.controlPointRect()


def test_static_plot_texts_and_legend_samples_are_cached(qtbot):
    """A live panel's plot titles and axis labels, and the map's legend labels and samples,
    are drawn once into pixmaps Qt blits (DeviceCoordinateCache): a repaint does not lay
    their text out again. The texts are still the ones given."""
    import pyqtgraph as pg
    from PySide6.QtWidgets import QGraphicsItem, QGraphicsTextItem

    from app.map_view import MapView
    from app.panels._common import make_plot

    cached = QGraphicsItem.CacheMode.DeviceCoordinateCache
    plot = make_plot("Position error", "time [s]", "error [m]")
    qtbot.addWidget(plot)
    texts = [i for i in plot.scene().items() if isinstance(i, QGraphicsTextItem)]
    shown = {t.toPlainText().strip() for t in texts}
    assert {"Position error", "time [s]", "error [m]"} <= shown
    assert all(t.cacheMode() == cached for t in texts)
    view = MapView()
    qtbot.addWidget(view)
    samples = [i for i in view.scene().items() if isinstance(i, pg.ItemSample)]
    labels = [i for i in view.legend.scene().items() if isinstance(i, QGraphicsTextItem)]
    assert len(samples) == len(view.legend.items) >= 10
    assert "true trail" in {t.toPlainText() for t in labels}
    assert all(i.cacheMode() == cached for i in samples + labels)


def test_line_set_draws_its_segments_as_path_items_would_from_one_cached_item(qtbot):
    """LineSet: segments with their own pens (cosmetic, 1-px ones as width 0), one item Qt
    keeps as a pixmap; the picture is the one separate path items of the same lines paint
    (but for the last bit of a colour's rounding through the pixmap)."""
    import pyqtgraph as pg
    from PySide6.QtCore import QPointF
    from PySide6.QtGui import QPainterPath
    from PySide6.QtWidgets import QGraphicsItem, QGraphicsPathItem

    from app.plot_items import LineSet, cheap_bounds_pen

    lines = [((1.0, 1.0), (9.0, 5.0), pg.mkPen((60, 140, 255, 200), width=4.0)),
             ((1.0, 5.0), (9.0, 1.0), pg.mkPen((255, 60, 60, 120), width=1.0)),
             ((5.0, 0.5), (5.0, 5.5), pg.mkPen((230, 230, 230), width=2.25))]
    edges = LineSet()
    edges.set_segments([(QPointF(*a), QPointF(*b), pen) for a, b, pen in lines])
    assert edges.cacheMode() == QGraphicsItem.CacheMode.DeviceCoordinateCache
    assert [pen.widthF() for _a, _b, pen in edges.segments()] == [4.0, 0.0, 2.25]
    assert all(pen.isCosmetic() for _a, _b, pen in edges.segments())
    references = []
    for a, b, pen in lines:
        path = QPainterPath(QPointF(*a))
        path.lineTo(QPointF(*b))
        item = QGraphicsPathItem(path)
        item.setPen(cheap_bounds_pen(pen))
        references.append(item)
    def channels(image):
        pixels = _pixels(image)
        return pixels.view(np.uint8).reshape(*pixels.shape, 4).astype(int)

    drawn = channels(_rendered([edges]))
    expected = channels(_rendered(references))
    background = channels(_rendered([]))
    assert np.abs(drawn - expected).max() <= 2
    assert (drawn != background).any(axis=-1).sum() > 200  # the lines are there
    emptied = LineSet()
    emptied.set_segments([(QPointF(0.0, 0.0), QPointF(1.0, 1.0), pg.mkPen("w"))])
    assert emptied.boundingRect().contains(QPointF(1.0, 1.0))
    emptied.set_segments([])
    assert emptied.boundingRect().isEmpty()


def test_bounds_caching_axis_answers_as_pyqtgraph_after_each_layout_and_grid_change(qtbot):
    """The cached bounds are the AxisItem's own, again after a resize (a new layout), a
    grid switched on or off and a new tick length."""
    import pyqtgraph as pg

    from app.plot_items import BoundsCachingAxis, bounds_caching_axes

    plot = pg.PlotWidget(axisItems=bounds_caching_axes())
    qtbot.addWidget(plot)
    plot.resize(300, 200)
    plot.show()
    qtbot.waitExposed(plot)
    axes = [plot.getAxis(side) for side in ("left", "bottom")]
    assert all(isinstance(axis, BoundsCachingAxis) for axis in axes)
    # as a plain PlotWidget's: the left and bottom axes shown, the top and right ones hidden
    assert [plot.getAxis(side).isVisible() for side in ("left", "bottom", "top", "right")] == [
        True, True, False, False]

    def alike() -> bool:
        return all(axis.boundingRect() == pg.AxisItem.boundingRect(axis) for axis in axes)

    assert alike()
    before = axes[1].boundingRect()
    plot.showGrid(x=True, y=True)  # the grid lines: the bounds take in the view
    assert alike() and axes[1].boundingRect() != before
    plot.resize(420, 260)
    qtbot.wait(10)
    assert alike()
    plot.showGrid(x=False, y=False)
    axes[0].setStyle(tickLength=-12)
    assert alike()
