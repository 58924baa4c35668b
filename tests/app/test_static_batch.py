"""The map's static obstacle batch: built by kind with numpy (100,000 obstacles in a fraction of
a second), drawn as one path, or as one image above IMAGE_BATCH_OUTLINES outlines."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.map_shapes import IMAGE_BATCH_OUTLINES, batch_circle_vertices, outlines_of, static_batch_xy
from app.map_view import MapView
from sim.scenario import CircleObstacle, PolygonObstacle, Scenario, TrapPrefab, WallObstacle


def split_outlines(x: np.ndarray, y: np.ndarray) -> list[np.ndarray]:
    pts = np.column_stack([x, y])
    breaks = np.flatnonzero(np.isnan(x))
    out, start = [], 0
    for b in breaks:
        out.append(pts[start:b])
        start = b + 1
    return out


def test_the_batch_has_each_outline_closed_and_where_the_object_is():
    obstacles = [CircleObstacle(1.0, 2.0, 0.2), CircleObstacle(5.0, 5.0, 1.5),
                 WallObstacle(0.0, 0.0, 2.0, 0.0, 0.2),
                 PolygonObstacle(points=[(3.0, 3.0), (4.0, 3.0), (4.0, 4.0)]),
                 PolygonObstacle(points=[(6.0, 1.0), (7.0, 1.0), (7.0, 2.0), (6.0, 2.0)])]
    traps = [TrapPrefab(kind="U", x_m=8.0, y_m=8.0, heading_deg=0.0, width_m=2.0, depth_m=1.6,
                        thickness_m=0.1)]
    x, y, count = static_batch_xy(obstacles, traps)
    outlines = split_outlines(x, y)
    assert count == len(outlines) == 5 + len(outlines_of(traps[0]))
    for outline in outlines:
        np.testing.assert_allclose(outline[0], outline[-1])  # closed
    small = [o for o in outlines if o.shape[0] == 12 + 1]  # r < 0.3 m: a 12-gon
    assert len(small) == 1
    np.testing.assert_allclose(np.hypot(small[0][:, 0] - 1.0, small[0][:, 1] - 2.0), 0.2)
    big = [o for o in outlines if o.shape[0] == 32 + 1]
    np.testing.assert_allclose(np.hypot(big[0][:, 0] - 5.0, big[0][:, 1] - 5.0), 1.5)
    # The wall: the same rectangle outlines_of gives (0.1 m either side of the segment),
    # counter-clockwise like every outline of the batch.
    wall = next(o for o in outlines if o.shape[0] == 5 and np.allclose(o[:, 1].max(), 0.1))
    assert sorted(map(tuple, np.round(wall[:4], 9))) == sorted(
        map(tuple, np.round(outlines_of(obstacles[2])[0][:4], 9)))
    triangle = next(o for o in outlines if o.shape[0] == 4)
    np.testing.assert_allclose(triangle, outlines_of(obstacles[3])[0])
    for outline in outlines:
        assert signed_area(outline) > 0.0
    # Leaving one out (while it is dragged) drops exactly its outline.
    _x, _y, fewer = static_batch_xy(obstacles, traps, exclude=("obstacles", 3))
    assert fewer == count - 1


def signed_area(outline: np.ndarray) -> float:
    """The shoelace sum of a closed outline: > 0 counter-clockwise."""
    x, y = outline[:, 0], outline[:, 1]
    return 0.5 * float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


def test_overlapping_obstacles_drawn_either_way_round_fill_their_overlap(qtbot):
    """The batch is filled by winding number: a clockwise outline over a counter-clockwise
    one cancelled it, and the overlap showed as a hole (a wall across a circle, a box drawn
    clockwise over a circle)."""
    from PySide6.QtCore import QPointF

    from app.map_shapes import xy_path

    clockwise_box = PolygonObstacle(points=[(0.0, 0.0), (0.0, 2.0), (2.0, 2.0), (2.0, 0.0)])
    cases = [([clockwise_box, CircleObstacle(2.0, 1.0, 0.8)], (1.6, 1.0)),
             ([WallObstacle(1.0, -1.0, 1.0, 3.0, 0.2), CircleObstacle(1.0, 1.0, 0.5)],
              (1.0, 1.0)),
             ([WallObstacle(0.0, 1.0, 4.0, 1.0, 0.2), clockwise_box], (1.0, 1.0))]
    for obstacles, (x_m, y_m) in cases:
        x, y, _count = static_batch_xy(obstacles, [])
        assert xy_path(x, y).contains(QPointF(x_m, y_m)), obstacles


def test_the_image_painted_a_chunk_at_a_time_is_the_whole_paths_fill(qtbot):
    """Above IMAGE_BATCH_OUTLINES the batch is painted into its image a chunk of outlines at
    a time (a drawPath of all of them held the GIL for ~0.3 s): pixel for pixel what one
    path of them all gives, overlaps between chunks included."""
    from PySide6.QtCore import Qt
    from PySide6.QtGui import QBrush, QImage, QPainter, QTransform

    from app.map_shapes import static_batch, xy_path
    from app.map_view import OBSTACLE_FILL

    rng = np.random.default_rng(4)
    obstacles = []
    for k in range(IMAGE_BATCH_OUTLINES + 500):  # dense: many overlaps, many across chunks
        x, y = rng.uniform(0.0, 30.0, 2)
        if k % 3 == 0:
            obstacles.append(CircleObstacle(float(x), float(y), float(rng.uniform(0.05, 0.6))))
        elif k % 3 == 1:
            a = float(rng.uniform(0.0, math.pi))
            obstacles.append(WallObstacle(float(x), float(y), float(x + math.cos(a)),
                                          float(y + math.sin(a)), 0.1))
        else:
            w, h = rng.uniform(0.1, 0.8, 2)
            corners = [(x, y), (x + w, y), (x + w, y + h), (x, y + h)]
            obstacles.append(PolygonObstacle(points=[(float(a), float(b)) for a, b in (
                corners if k % 2 else corners[::-1])]))
    batch = static_batch(obstacles, [], OBSTACLE_FILL)
    assert batch.image is not None and batch.count == len(obstacles)
    x, y, _count = static_batch_xy(obstacles, [])
    whole = QImage(batch.image.size(), QImage.Format.Format_ARGB32_Premultiplied)
    whole.fill(Qt.GlobalColor.transparent)
    painter = QPainter(whole)
    scale = batch.scale_px_per_m
    painter.setTransform(QTransform(scale, 0.0, 0.0, scale, -batch.origin_m[0] * scale,
                                    -batch.origin_m[1] * scale))
    painter.setBrush(QBrush(OBSTACLE_FILL))
    painter.setPen(Qt.PenStyle.NoPen)
    painter.drawPath(xy_path(x, y))
    painter.end()
    assert batch.image.convertToFormat(QImage.Format.Format_ARGB32_Premultiplied) == whole


def test_small_circles_get_fewer_vertices():
    assert list(batch_circle_vertices(np.array([0.05, 0.29, 0.3, 0.99, 1.0, 4.0]))) == [
        12, 12, 20, 20, 32, 32]


@pytest.mark.parametrize("n", [IMAGE_BATCH_OUTLINES - 1, IMAGE_BATCH_OUTLINES + 1])
def test_a_very_large_world_is_drawn_as_one_image_at_the_right_place(qtbot, n):
    # n circles of 0.1 m on a 0.5 m lattice; one 1 m box at (40, 40) to look for in the image.
    side = math.ceil(math.sqrt(n))
    circles = [CircleObstacle(0.5 + 0.5 * (i % side), 0.5 + 0.5 * (i // side), 0.1)
               for i in range(n - 1)]
    box = PolygonObstacle(points=[(40.0, 40.0), (41.0, 40.0), (41.0, 41.0), (40.0, 41.0)])
    scenario = Scenario(bounds_m=(0.0, 0.0, 45.0, 45.0), obstacles=[*circles, box])
    view = MapView()
    qtbot.addWidget(view)
    view.set_scenario(scenario, fit=True)
    assert view.static_shape_count == n
    if n <= IMAGE_BATCH_OUTLINES:
        assert not view.static_batch_is_image
        assert view.obstacles_item.path().elementCount() > 0
        return
    assert view.static_batch_is_image
    assert view.obstacles_item.path().elementCount() == 0
    item = view.batch_image_item
    image = item.pixmap().toImage()

    def alpha_at(x_m: float, y_m: float) -> int:
        local = item.mapFromParent(x_m, y_m)  # image pixel of the world point
        return image.pixelColor(int(local.x()), int(local.y())).alpha()

    assert alpha_at(40.5, 40.5) > 100  # inside the box: filled
    assert alpha_at(38.0, 38.0) == 0  # empty floor between the lattice and the box
    assert alpha_at(0.75, 0.75) == 0  # between four circles
    assert alpha_at(0.5, 0.5) > 100  # the first circle's centre


def test_beam_segments_run_from_each_mount_to_the_reading_and_hit_only_where_finite():
    from app.map_shapes import beam_segments, concat_with_breaks

    # robot at (1, 2) heading +90 deg; sensors at -90, 0, +90 deg mounted 0.1 m out; readings
    # 0.5 m, no echo (inf: out to the 2 m maximum), 3 m (clipped to 2 m) and one invalid (NaN)
    angles = [-math.pi / 2, 0.0, math.pi / 2, math.pi]
    ranges = [0.5, math.inf, 3.0, math.nan]
    segments, hits = beam_segments(1.0, 2.0, math.pi / 2, angles, ranges, 2.0, 0.1)
    assert segments.shape == (4, 2, 2)
    # world angles 0, 90, 180, 270 deg: mounts (1.1, 2), (1, 2.1), (0.9, 2), (1, 1.9)
    expected = [((1.1, 2.0), (1.6, 2.0)), ((1.0, 2.1), (1.0, 4.1)),
                ((0.9, 2.0), (-1.1, 2.0)), ((1.0, 1.9), (1.0, -0.1))]
    for got, (start, end) in zip(segments, expected, strict=True):
        assert got[0] == pytest.approx(start, abs=1e-12)
        assert got[1] == pytest.approx(end, abs=1e-12)
    # hits only for the finite readings: the 0.5 m echo and the clipped 3 m one
    assert hits.shape == (2, 2)
    assert hits[0] == pytest.approx((1.6, 2.0)) and hits[1] == pytest.approx((-1.1, 2.0))
    # joined for one path: 3 points a segment (start, end, NaN break)
    x, y = concat_with_breaks(segments)
    assert x.size == 12 and np.isnan(x[2::3]).all() and np.isnan(y[2::3]).all()
    assert x[0:2] == pytest.approx((1.1, 1.6)) and y[3:5] == pytest.approx((2.1, 4.1))
    # the same as joining them one by one
    xl, yl = concat_with_breaks(list(segments))
    assert np.array_equal(x, xl, equal_nan=True) and np.array_equal(y, yl, equal_nan=True)
