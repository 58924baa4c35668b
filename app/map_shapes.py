"""The pure geometry of what the map draws: outlines of obstacles and trap prefabs, the static
batch's NaN-separated point arrays, the estimate's covariance ellipse, sonar cones, IR beams and
laser scan segments, and the QPainterPaths built from them (and a very large batch's image).

Separate from app/map_view.py because none of it holds or changes a Qt item: each function maps
numbers to arrays (or one path, or one image), so the editor, the benchmark, the tests and the
file thread use it without a MapView, and the widget module keeps only what draws.

Coordinates are world metres, x right, y up.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtGui import QBrush, QColor, QImage, QPainter, QPainterPath, QTransform

IMAGE_BATCH_OUTLINES = 5_000  # more static outlines than this are drawn as one image
IMAGE_BATCH_MAX_PX = 2048  # its longer side (a 50 m world: 2.4 cm a pixel)
IMAGE_CHUNK_OUTLINES = 2_000  # outlines painted into the image a drawPath at a time

CIRCLE_VERTICES = 32  # circles are drawn as regular 32-gons
MIN_ELLIPSE_AXIS_M = 1e-4  # covariance_transform's shortest axis


# -- geometry for drawing -------------------------------------------------------------------
def circle_points(x_m: float, y_m: float, radius_m: float, n: int = CIRCLE_VERTICES) -> np.ndarray:
    """Shape (n + 1, 2): a closed regular n-gon approximating the circle."""
    t = np.linspace(0.0, 2.0 * math.pi, n + 1)
    return np.column_stack([x_m + radius_m * np.cos(t), y_m + radius_m * np.sin(t)])


def wall_points(x0: float, y0: float, x1: float, y1: float, thickness_m: float) -> np.ndarray:
    """Shape (5, 2): the closed rectangle of a thick wall centred on the segment p0-p1."""
    dx, dy = x1 - x0, y1 - y0
    length = math.hypot(dx, dy)
    if length < 1e-12:
        nx, ny = 0.0, 1.0
    else:
        nx, ny = -dy / length, dx / length
    h = 0.5 * max(thickness_m, 0.0)
    return np.array([[x0 + nx * h, y0 + ny * h], [x1 + nx * h, y1 + ny * h],
                     [x1 - nx * h, y1 - ny * h], [x0 - nx * h, y0 - ny * h],
                     [x0 + nx * h, y0 + ny * h]])


def polygon_points(points: Iterable[Sequence[float]]) -> np.ndarray:
    """Shape (N + 1, 2): the polygon's vertices, closed."""
    arr = np.asarray(list(points), dtype=float).reshape(-1, 2)
    if arr.shape[0] == 0:
        return arr
    return np.vstack([arr, arr[:1]])


def trap_wall_list(trap: Any) -> list[tuple[float, float, float, float]]:
    """The trap prefab's walls as (x0, y0, x1, y1) segments (sim.traps is the geometry's owner)."""
    from sim.traps import trap_walls

    return [(w.x0_m, w.y0_m, w.x1_m, w.y1_m) for w in trap_walls(trap)]


def outlines_of(obj: Any) -> list[np.ndarray]:
    """Closed outlines (each (N, 2)) of one scenario object: obstacle, trap prefab."""
    if hasattr(obj, "radius_m") and hasattr(obj, "x_m") and not hasattr(obj, "kind"):
        return [circle_points(obj.x_m, obj.y_m, obj.radius_m)]
    if hasattr(obj, "points"):
        return [polygon_points(obj.points)]
    if hasattr(obj, "x0_m"):
        return [wall_points(obj.x0_m, obj.y0_m, obj.x1_m, obj.y1_m, obj.thickness_m)]
    if hasattr(obj, "kind") and hasattr(obj, "depth_m"):
        return [wall_points(*w, obj.thickness_m) for w in trap_wall_list(obj)]
    raise TypeError(f"obstacle: cannot draw a {type(obj).__name__}")


def concat_with_breaks(shapes: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) arrays of all shapes joined with NaN breaks (for connect='finite'). Shapes of
    one length may come as one (k, n, 2) array (joined in one numpy pass)."""
    if isinstance(shapes, np.ndarray) and shapes.ndim == 3:
        k, n, _ = shapes.shape
        padded = np.full((k, n + 1, 2), np.nan)
        padded[:, :n] = shapes
        flat = padded.reshape(-1, 2)
        return flat[:, 0], flat[:, 1]
    if len(shapes) == 0:
        return np.zeros(0), np.zeros(0)
    parts = []
    nan_row = np.full((1, 2), np.nan)
    for shape in shapes:
        parts.append(shape)
        parts.append(nan_row)
    joined = np.vstack(parts)
    return joined[:, 0], joined[:, 1]


def shapes_path(shapes: Sequence[np.ndarray]) -> QPainterPath:
    """One QPainterPath with a closed subpath per shape."""
    x, y = concat_with_breaks(shapes)
    if x.size == 0:
        return QPainterPath()
    path = pg.arrayToQPath(x, y, connect="finite")
    path.setFillRule(Qt.FillRule.WindingFill)
    return path


def batch_circle_vertices(radius_m: np.ndarray) -> np.ndarray:
    """Vertices per circle in the static batch: small circles need fewer to look round (a
    100,000-obstacle world draws a third as many points)."""
    r = np.asarray(radius_m, dtype=float)
    return np.where(r < 0.3, 12, np.where(r < 1.0, 20, CIRCLE_VERTICES))


def static_batch_xy(obstacles: Sequence[Any], traps: Sequence[Any],
                    exclude: tuple[str, int] | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """(x, y, outline count) of every obstacle and trap outline, closed, NaN between outlines,
    for one QPainterPath. Vectorised by kind (circles, walls, polygons of one vertex count), so
    100,000 obstacles take a fraction of a second instead of one Python call each.

    Every outline runs counter-clockwise: the path is filled by winding number, and where a
    clockwise outline overlapped a counter-clockwise one (a wall across a circle, a polygon
    drawn the other way round) their windings cancelled and the overlap showed as a hole."""
    skip_obstacle = exclude[1] if exclude is not None and exclude[0] == "obstacles" else -1
    skip_trap = exclude[1] if exclude is not None and exclude[0] == "traps" else -1
    circles: list[tuple[float, float, float]] = []
    walls: list[tuple[float, float, float, float, float]] = []
    polygons: dict[int, list[Any]] = {}
    others: list[np.ndarray] = []
    for i, ob in enumerate(obstacles):
        if i == skip_obstacle:
            continue
        if hasattr(ob, "points"):
            polygons.setdefault(len(ob.points), []).append(ob.points)
        elif hasattr(ob, "x0_m"):
            walls.append((ob.x0_m, ob.y0_m, ob.x1_m, ob.y1_m, ob.thickness_m))
        elif hasattr(ob, "radius_m"):
            circles.append((ob.x_m, ob.y_m, ob.radius_m))
        else:
            others.extend(outlines_of(ob))
    for i, trap in enumerate(traps):
        if i != skip_trap:
            others.extend(outlines_of(trap))
    blocks: list[np.ndarray] = []  # each (K, M, 2): K outlines of M points, the last one NaN
    if circles:
        c = np.asarray(circles, dtype=float)
        counts = batch_circle_vertices(c[:, 2])
        for n in np.unique(counts):
            sel = c[counts == n]
            t = np.linspace(0.0, 2.0 * math.pi, int(n) + 1)
            block = np.full((sel.shape[0], int(n) + 2, 2), np.nan)
            block[:, :-1, 0] = sel[:, :1] + sel[:, 2:3] * np.cos(t)
            block[:, :-1, 1] = sel[:, 1:2] + sel[:, 2:3] * np.sin(t)
            blocks.append(block)
    if walls:
        w = np.asarray(walls, dtype=float)
        dx, dy = w[:, 2] - w[:, 0], w[:, 3] - w[:, 1]
        length = np.hypot(dx, dy)
        safe = np.where(length < 1e-12, 1.0, length)
        nx = np.where(length < 1e-12, 0.0, -dy / safe)
        ny = np.where(length < 1e-12, 1.0, dx / safe)
        h = 0.5 * np.maximum(w[:, 4], 0.0)
        block = np.full((w.shape[0], 6, 2), np.nan)
        # the right side forward, then the left side back: counter-clockwise
        for k, (px, py, sign) in enumerate(((0, 1, -1), (2, 3, -1), (2, 3, 1), (0, 1, 1),
                                            (0, 1, -1))):
            block[:, k, 0] = w[:, px] + sign * nx * h
            block[:, k, 1] = w[:, py] + sign * ny * h
        blocks.append(block)
    for n, group in polygons.items():
        pts = np.asarray(group, dtype=float).reshape(len(group), n, 2)
        clockwise = _twice_signed_area(pts) < 0.0
        pts[clockwise] = pts[clockwise, ::-1]
        block = np.full((len(group), n + 2, 2), np.nan)
        block[:, :n] = pts
        block[:, n] = pts[:, 0]
        blocks.append(block)
    parts = [b.reshape(-1, 2) for b in blocks]
    nan_row = np.full((1, 2), np.nan)
    for outline in others:
        parts.extend((_counter_clockwise(outline), nan_row))
    count = sum(b.shape[0] for b in blocks) + len(others)
    if not parts:
        return np.zeros(0), np.zeros(0), 0
    joined = np.vstack(parts)
    return joined[:, 0], joined[:, 1], count


def _twice_signed_area(pts: np.ndarray) -> np.ndarray:
    """The shoelace sum of outlines (..., M, 2), each closed back to its first point:
    > 0 counter-clockwise. A repeated closing point adds nothing."""
    nxt = np.roll(pts, -1, axis=-2)
    return (pts[..., 0] * nxt[..., 1] - nxt[..., 0] * pts[..., 1]).sum(axis=-1)


def _counter_clockwise(outline: np.ndarray) -> np.ndarray:
    """A closed outline (M, 2), reversed if it runs clockwise."""
    pts = np.asarray(outline, dtype=float)
    return pts[::-1] if _twice_signed_area(pts) < 0.0 else pts


def xy_path(x: np.ndarray, y: np.ndarray) -> QPainterPath:
    """One QPainterPath from NaN-separated closed outlines."""
    if x.size == 0:
        return QPainterPath()
    path = pg.arrayToQPath(x, y, connect="finite")
    path.setFillRule(Qt.FillRule.WindingFill)
    return path


@dataclass(frozen=True)
class StaticBatch:
    """The obstacle and trap outlines as the map draws them: one path, or past
    IMAGE_BATCH_OUTLINES (one paint of the path takes far longer than a frame) the path's fill
    painted once into `image`, its pixel (0, 0) at world `origin_m`, `scale_px_per_m`."""

    path: QPainterPath  # empty when drawn as an image
    count: int  # outlines
    image: QImage | None = None
    origin_m: tuple[float, float] = (0.0, 0.0)
    scale_px_per_m: float = 1.0


def static_batch(obstacles: Sequence[Any], traps: Sequence[Any], fill: QColor,
                 exclude: tuple[str, int] | None = None) -> StaticBatch:
    """The batch of every obstacle and trap outline but `exclude`. Any thread: a QImage
    painted with QPainter is not a widget (File > Open builds a large world's in the file
    thread, app/file_actions.py)."""
    x, y, count = static_batch_xy(obstacles, traps, exclude)
    if count <= IMAGE_BATCH_OUTLINES:
        return StaticBatch(xy_path(x, y), count)
    left, top = float(np.nanmin(x)), float(np.nanmin(y))
    width, height = float(np.nanmax(x)) - left, float(np.nanmax(y)) - top
    scale = IMAGE_BATCH_MAX_PX / max(width, height, 1e-9)  # pixels per metre
    image = QImage(max(1, int(width * scale) + 2), max(1, int(height * scale) + 2),
                   QImage.Format.Format_ARGB32_Premultiplied)
    image.fill(Qt.GlobalColor.transparent)
    painter = QPainter(image)
    painter.setTransform(QTransform(scale, 0.0, 0.0, scale, -left * scale, -top * scale))
    painter.setPen(Qt.PenStyle.NoPen)  # fill only: the outlines would double the work
    # Painted a chunk of outlines at a time: one drawPath of 100,000 outlines holds the GIL
    # for ~0.3 s (the GUI thread waits for it when the file thread paints). Each chunk
    # opaque, so where chunks overlap the colour is the same; the fill's alpha after.
    painter.setBrush(QBrush(QColor(fill.red(), fill.green(), fill.blue())))
    ends = np.flatnonzero(np.isnan(x))  # the NaN after each outline
    starts = np.concatenate(([0], ends[IMAGE_CHUNK_OUTLINES - 1::IMAGE_CHUNK_OUTLINES] + 1))
    for a, b in zip(starts, [*starts[1:], x.size], strict=True):
        if b > a:
            painter.drawPath(xy_path(x[a:b], y[a:b]))
    painter.setCompositionMode(QPainter.CompositionMode.CompositionMode_DestinationIn)
    painter.resetTransform()
    painter.fillRect(image.rect(), QColor(0, 0, 0, fill.alpha()))  # alpha x fill's alpha
    painter.end()
    return StaticBatch(QPainterPath(), count, image, (left, top), scale)


def covariance_ellipse(x_m: float, y_m: float, cov_xy: np.ndarray, n_sigma: float = 2.0,
                       n: int = 48) -> np.ndarray:
    """Shape (n + 1, 2): the n_sigma ellipse of a (2, 2) position covariance."""
    cov = np.asarray(cov_xy, dtype=float)[:2, :2]
    if not np.all(np.isfinite(cov)):
        return np.zeros((0, 2))
    cov = 0.5 * (cov + cov.T)
    eigval, eigvec = np.linalg.eigh(cov)
    eigval = np.clip(eigval, 0.0, None)
    t = np.linspace(0.0, 2.0 * math.pi, n + 1)
    unit = np.vstack([np.cos(t), np.sin(t)])  # (2, n+1)
    pts = eigvec @ (n_sigma * np.sqrt(eigval)[:, None] * unit)
    return np.column_stack([x_m + pts[0], y_m + pts[1]])


def covariance_transform(x_m: float, y_m: float, cov_xy: Any,
                         n_sigma: float = 2.0) -> tuple[float, ...] | None:
    """(m11, m12, m21, m22, dx, dy) of the QTransform that maps the unit circle onto the
    n_sigma ellipse of a (2, 2) position covariance centred on (x_m, y_m) (the ellipse
    covariance_ellipse draws as points); None for a non-finite covariance. Worked out in
    closed form (a 2 x 2 symmetric matrix): it runs on every frame."""
    a, b, c = float(cov_xy[0][0]), 0.5 * (float(cov_xy[0][1]) + float(cov_xy[1][0])), \
        float(cov_xy[1][1])
    if not all(math.isfinite(v) for v in (a, b, c)):
        return None
    mean, half_gap = 0.5 * (a + c), math.hypot(0.5 * (a - c), b)
    # the axes' lengths; a degenerate axis is kept 0.1 mm long (far below a pixel), so the
    # transform stays invertible for Qt (it drew a dot, as the points did)
    major = max(n_sigma * math.sqrt(max(mean + half_gap, 0.0)), MIN_ELLIPSE_AXIS_M)
    minor = max(n_sigma * math.sqrt(max(mean - half_gap, 0.0)), MIN_ELLIPSE_AXIS_M)
    angle = 0.5 * math.atan2(2.0 * b, a - c)  # of the major axis
    cos_a, sin_a = math.cos(angle), math.sin(angle)
    # QTransform maps (u, v) to (m11 u + m21 v + dx, m12 u + m22 v + dy)
    return (cos_a * major, sin_a * major, -sin_a * minor, cos_a * minor, x_m, y_m)


def sonar_cone_shapes(x_m: float, y_m: float, heading_rad: float, angles_rad: Sequence[float],
                      ranges_m: Sequence[float], cone_rad: float, max_range_m: float,
                      offset_m: float, n_arc: int = 8) -> np.ndarray:
    """One closed wedge (n_arc + 2, 2) per sonar, out to its reading (max range when no echo
    or invalid), as one (k, n_arc + 2, 2) array. All sonars at once (numpy), as this runs on
    every frame."""
    k = min(len(angles_rad), len(ranges_m))
    if k == 0:
        return np.zeros((0, n_arc + 2, 2))
    a = heading_rad + np.asarray(angles_rad, dtype=float)[:k]
    rng = np.asarray(ranges_m, dtype=float)[:k]
    r = np.where(np.isfinite(rng), np.minimum(rng, max_range_m), max_range_m)
    ox, oy = x_m + offset_m * np.cos(a), y_m + offset_m * np.sin(a)
    arc = a[:, None] + np.linspace(-0.5 * cone_rad, 0.5 * cone_rad, n_arc)[None, :]
    pts = np.empty((k, n_arc + 2, 2))
    pts[:, 0, 0], pts[:, 0, 1] = ox, oy
    pts[:, 1:-1, 0] = ox[:, None] + r[:, None] * np.cos(arc)
    pts[:, 1:-1, 1] = oy[:, None] + r[:, None] * np.sin(arc)
    pts[:, -1] = pts[:, 0]
    return pts


def beam_segments(x_m: float, y_m: float, heading_rad: float, angles_rad: Sequence[float],
                  ranges_m: Sequence[float], max_range_m: float,
                  offset_m: float) -> tuple[np.ndarray, np.ndarray]:
    """IR beams: (k, 2, 2) segments, one per sensor from its mount out to its reading (the
    maximum range when there is no echo or it is invalid), and the (K, 2) hit points of the
    finite readings. All sensors at once (numpy), as this runs on every frame."""
    k = min(len(angles_rad), len(ranges_m))
    a = heading_rad + np.asarray(angles_rad, dtype=float)[:k]
    rng = np.asarray(ranges_m, dtype=float)[:k]
    finite = np.isfinite(rng)
    r = np.where(finite, np.minimum(rng, max_range_m), max_range_m)
    segments = np.empty((k, 2, 2))
    segments[:, 0, 0] = x_m + offset_m * np.cos(a)
    segments[:, 0, 1] = y_m + offset_m * np.sin(a)
    segments[:, 1, 0] = segments[:, 0, 0] + r * np.cos(a)
    segments[:, 1, 1] = segments[:, 0, 1] + r * np.sin(a)
    return segments, segments[finite, 1, :]


def scan_beam_pairs(x_m: float, y_m: float, heading_rad: float, angles_rad: np.ndarray,
                    ranges_m: np.ndarray, no_echo_m: float) -> tuple[np.ndarray, np.ndarray]:
    """A laser scan as one path of segment pairs (for connect="pairs"): x, y (2N,), beam k
    from the scanner at (x_m, y_m) to its echo, or out to no_echo_m without one; invalid
    (NaN) beams are left out."""
    ranges = np.asarray(ranges_m, dtype=float)
    keep = ~np.isnan(ranges)
    r = np.where(np.isfinite(ranges), ranges, no_echo_m)[keep]
    a = heading_rad + np.asarray(angles_rad, dtype=float)[keep]
    xs = np.empty(2 * r.size)
    ys = np.empty(2 * r.size)
    xs[0::2], ys[0::2] = x_m, y_m
    xs[1::2] = x_m + r * np.cos(a)
    ys[1::2] = y_m + r * np.sin(a)
    return xs, ys
