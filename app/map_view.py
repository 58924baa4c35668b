"""The map: pyqtgraph items for the scenario (static layer) and the live run (dynamic layer).

Static obstacles are drawn as ONE filled QGraphicsPathItem built from all outlines at once
(NaN breaks between shapes), so a world with thousands of obstacles is one item. While the
editor drags an object, that object is left out of the batch (rebuilt once at drag start) and
drawn by a small overlay item that alone is updated on every mouse move.

The geometry it draws is computed in app/map_shapes.py; the layers fed from telemetry (the
robot's known grid, the method's internals) are in app/map_layers.py.

Coordinates are world metres, x right, y up (the ViewBox keeps aspect 1:1).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtGui import QBrush, QColor, QPainterPath, QPen, QPixmap, QTransform
from PySide6.QtWidgets import QGraphicsPathItem, QGraphicsPixmapItem

from app.map_layers import KnownGrid, MethodOverlay, _heat_lut
from app.map_shapes import (
    StaticBatch,
    beam_segments,
    circle_points,
    concat_with_breaks,
    covariance_transform,
    outlines_of,
    scan_beam_pairs,
    shapes_path,
    sonar_cone_shapes,
    static_batch,
)
from app.plot_items import (
    CellImage,
    DiscPath,
    PathCurve,
    PixelMarkers,
    PlacedShape,
    bounds_caching_axes,
    cache_axes,
    cache_texts,
    cheap_bounds_pen,
    paint_only_contents,
    polyline_path,
)
from nav.params import range_sensor_specs
from nav.types import RANGE_FRAME_FIELDS

COVARIANCE_VERTICES = 48  # the ellipse's outline (as covariance_ellipse's points)
LEGEND_ROOM_FRACTION = 0.2  # fit_bounds leaves this much of the floor's height for the legend
TRAIL_TRUE = "#1f77b4"
TRAIL_DR = "#ff7f0e"
TRAIL_FUSED = "#2ca02c"
OBSTACLE_FILL = QColor(90, 90, 100, 200)
OBSTACLE_EDGE = QColor(40, 40, 50)
DRAG_FILL = QColor(230, 140, 30, 170)
SELECT_PEN = "#d62728"
DOUBLE_CLICK_SLOP_PX = 6  # the click that ends a double-click lands this close to it


class MapViewBox(pg.ViewBox):
    """A ViewBox that offers mouse clicks/drags to an editing handler before panning."""

    def __init__(self) -> None:
        super().__init__(lockAspect=True)
        self.handler: Any = None  # object with mouse_click(ev, xy) / mouse_drag(ev, xy) -> bool
        self.pending_double_at: Any = None  # scene point of a double-click not yet delivered

    def mouseClickEvent(self, ev: Any) -> None:  # noqa: N802 - Qt override
        if self.handler is not None:
            xy = self.mapSceneToView(ev.scenePos())
            double_at, self.pending_double_at = self.pending_double_at, None
            on_double = getattr(self.handler, "mouse_double_click", None)
            if (double_at is not None and callable(on_double)
                    and (ev.scenePos() - double_at).manhattanLength() <= DOUBLE_CLICK_SLOP_PX):
                used = on_double(ev, (xy.x(), xy.y()))
            else:
                used = self.handler.mouse_click(ev, (xy.x(), xy.y()))
            if used:
                ev.accept()
                return
        super().mouseClickEvent(ev)

    def mouseDragEvent(self, ev: Any, axis: Any = None) -> None:  # noqa: N802 - Qt override
        if self.handler is not None and ev.button() == Qt.MouseButton.LeftButton:
            xy = self.mapSceneToView(ev.scenePos())
            if self.handler.mouse_drag(ev, (xy.x(), xy.y())):
                ev.accept()
                return
        super().mouseDragEvent(ev, axis)


class MapView(pg.PlotWidget):
    """Map of the scenario and the live run. `set_scenario(s)`, `set_step(record)`, `clear_live()`."""

    def mouseDoubleClickEvent(self, ev: Any) -> None:  # noqa: N802 - Qt override
        """Qt 6 sends press, release, press, double-click, release. pyqtgraph turns the second
        press into a plain click and queues the double-click for a release that never comes,
        so it arrived one click late (a repeated polygon vertex, or a vertex at an old place).
        Instead the click of the second press is delivered as the double-click."""
        if ev.button() == Qt.MouseButton.LeftButton:
            self.view_box.pending_double_at = self.mapToScene(ev.position().toPoint())
            ev.accept()
            return
        super().mouseDoubleClickEvent(ev)

    def __init__(self, parent: Any = None) -> None:
        self.view_box = MapViewBox()
        super().__init__(parent=parent, viewBox=self.view_box, axisItems=bounds_caching_axes())
        self.setBackground("w")
        plot = self.getPlotItem()
        plot.setLabel("bottom", "x", units="m")
        plot.setLabel("left", "y", units="m")
        plot.showGrid(x=True, y=True, alpha=0.15)
        cache_axes(self)  # the grid and ticks are blitted while the view stands still
        # The map never auto-ranges: live data changing every frame would re-layout the axes.
        self.view_box.disableAutoRange()
        self.scenario: Any = None
        self.timeline: Any = None
        self.robot_params: Any = None
        self.last_record: Any = None
        self._excluded: tuple[str, int] | None = None  # object left out of the batch while dragged
        self._markers_drawn: tuple[Any, Any] = (None, None)  # (virtual goal, trap point) shown
        self._laser_drawn = False  # the laser item holds a scan
        self._static_shapes_count = 0
        self._offered_batch: tuple[Any, Any, StaticBatch] | None = None  # offer_static_batch

        # Static layer.
        self.raster_item = pg.ImageItem()
        self.raster_item.setZValue(-20)
        self.raster_item.setLookupTable(np.array([[255, 255, 255, 0], [60, 60, 70, 255]],
                                                 dtype=np.ubyte))
        # Lines are PathCurves, markers PixelMarkers (app/plot_items.py): Qt paints them
        # without Python; the robot's changes repaint most of the floor on every frame.
        self.bounds_item = PathCurve(pen=pg.mkPen("#444", width=2))
        self.obstacles_item = QGraphicsPathItem()
        self.obstacles_item.setBrush(QBrush(OBSTACLE_FILL))
        self.obstacles_item.setPen(cheap_bounds_pen(QPen(OBSTACLE_EDGE)))
        self.obstacles_item.setZValue(-5)
        # A batch of more than IMAGE_BATCH_OUTLINES is drawn once into an image instead: with
        # 100,000 obstacles one paint of the path takes far longer than a frame. (Qt's own item
        # cache, DeviceCoordinateCache, stopped the whole window repainting under X11.)
        self.batch_image_item = QGraphicsPixmapItem()
        self.batch_image_item.setZValue(-5)
        self.batch_image_item.setVisible(False)
        self.drag_item = QGraphicsPathItem()
        self.drag_item.setBrush(QBrush(DRAG_FILL))
        self.drag_item.setPen(cheap_bounds_pen(QPen(QColor(160, 80, 0))))
        self.drag_item.setZValue(-4)
        self.selection_item = PathCurve(pen=pg.mkPen(SELECT_PEN, width=2, style=Qt.PenStyle.DashLine),
                                        connect="finite")
        self.human_paths_item = PathCurve(pen=pg.mkPen("#9467bd", width=1,
                                                       style=Qt.PenStyle.DotLine), connect="finite")
        self.human_waypoints_item = PixelMarkers(self, 5, "o", brush=pg.mkBrush("#9467bd"))
        self.gps_item = PixelMarkers(self, 11, "s", brush=pg.mkBrush("#17becf"),
                                     pen=pg.mkPen("#0b5f66"), z=1, name="GPS receivers")
        self.start_item = PathCurve(pen=pg.mkPen("#2ca02c", width=2), connect="finite")
        self.start_marker = PixelMarkers(self, 12, "o", brush=pg.mkBrush("#2ca02c"),
                                         pen=pg.mkPen("k"), z=1, name="start")
        self.goal_item = PixelMarkers(self, 18, "star", brush=pg.mkBrush("#ffd700"),
                                      pen=pg.mkPen("k"), z=1, name="goal")
        self.goal_tolerance_item = PathCurve(pen=pg.mkPen("#b8a000", width=1,
                                                          style=Qt.PenStyle.DashLine))
        # Live layer.
        # the active window, redrawn every step: a CellImage (app/plot_items.py) paints it
        # without Python, where an ImageItem re-rendered it through its levels in paint
        self.heat_item = CellImage(_heat_lut(), levels=(0.0, 15.0))
        self.heat_item.setZValue(-10)
        # Robot mode: what the robot knows (its certainty grid) instead of the edited scenario,
        # which can be laid over it as a labelled reference map.
        self.robot_mode = False
        self.reference_visible = False
        self.known_grid = KnownGrid()
        self.known_item = pg.ImageItem()
        self.known_item.setLookupTable(_heat_lut())
        self.known_item.setZValue(-15)
        self.known_item.setVisible(False)
        self.reference_label = pg.TextItem("reference map: the edited scenario, not the robot's "
                                           "world", color="#666", anchor=(0, 1))
        self.reference_label.setVisible(False)
        # The live lines are PathCurves (app/plot_items.py): Qt paints them without Python,
        # where a PlotDataItem ran Python for itself and its empty scatter on every frame.
        self.window_outline_item = PathCurve(pen=pg.mkPen("#e377c2", width=1))
        self.sonar_item = PathCurve(pen=pg.mkPen(31, 119, 180, 110), connect="finite")
        # Live items use 1-px solid pens: wide and dashed pens cost ~10 % of the frame rate at 10x
        # (benchmarks/bench_gui.py: 32 -> 36 frames/s); colours tell the trails apart.
        self.ir_item = PathCurve(pen=pg.mkPen(214, 39, 40, 200), connect="finite")
        self.hits_item = PixelMarkers(self, 7, "x", pen=pg.mkPen("#d62728"), z=0.5)
        # a laser scan's ~1000 beams: one path of segment pairs (scan_beam_pairs)
        self.laser_item = PathCurve(pen=pg.mkPen(255, 127, 14, 70), connect="pairs")
        self.trail_true = PathCurve(pen=pg.mkPen(TRAIL_TRUE), connect="finite", name="true trail")
        self.trail_dr = PathCurve(pen=pg.mkPen(TRAIL_DR), connect="finite", name="dead reckoning")
        self.trail_fused = PathCurve(pen=pg.mkPen(TRAIL_FUSED), connect="finite",
                                     name="fused estimate")
        # the robots and the covariance ellipse: one outline each, moved by a transform
        self.robot_true_item = PlacedShape(pen=pg.mkPen("#1f77b4"))
        self.robot_est_item = PlacedShape(pen=pg.mkPen("#2ca02c"))
        self.cov_item = PlacedShape(pen=pg.mkPen("#2ca02c", width=1))
        self.humans_item = DiscPath(brush=pg.mkBrush(148, 103, 189, 180), pen=pg.mkPen("#5b3c88"))
        self.virtual_goal_item = PixelMarkers(self, 14, "d", brush=pg.mkBrush("#ff7f0e"),
                                              pen=pg.mkPen("k"), z=2, name="virtual goal")
        self.trap_point_item = PixelMarkers(self, 16, "x", pen=pg.mkPen("#d62728", width=3),
                                            brush=pg.mkBrush("#d62728"), z=2, name="trap point")
        self.steer_item = PathCurve(pen=pg.mkPen("#8c564b", width=2))
        self.method_overlay = MethodOverlay()  # the method's trajectories / tree / path

        for item in (self.raster_item, self.bounds_item, self.obstacles_item, self.drag_item,
                     self.human_paths_item, self.heat_item, self.window_outline_item,
                     self.sonar_item, self.ir_item, self.laser_item,
                     self.trail_true,
                     self.trail_dr, self.trail_fused, self.goal_tolerance_item,
                     self.start_item, self.humans_item,
                     self.cov_item, self.robot_true_item, self.robot_est_item, self.steer_item,
                     self.selection_item,
                     self.known_item, self.reference_label, self.batch_image_item,
                     self.method_overlay):
            self.addItem(item)
        self._build_legend()

    def _build_legend(self) -> None:
        # Four columns keep it short; it can be dragged aside, or hidden (View > Map legend).
        legend = self.getPlotItem().addLegend(offset=(-5, -5), labelTextSize="7pt",
                                              colCount=4, verSpacing=-6, labelTextColor="#222")
        legend.setBrush(pg.mkBrush(255, 255, 255, 210))
        legend.setPen(pg.mkPen("#999"))
        sample_obstacle = pg.PlotDataItem(pen=pg.mkPen(OBSTACLE_EDGE), fillLevel=0,
                                          fillBrush=pg.mkBrush(OBSTACLE_FILL))
        legend.addItem(sample_obstacle, "obstacles")
        for item, name in ((self.robot_true_item, "true pose"),
                           (self.robot_est_item, "estimate (2σ ellipse)"),
                           (self.trail_true, "true trail"), (self.trail_dr, "dead reckoning"),
                           (self.trail_fused, "fused estimate"),
                           (self.sonar_item, "sonar cones"), (self.ir_item, "IR beams"),
                           (self.goal_item, "goal"), (self.virtual_goal_item, "virtual goal"),
                           (self.trap_point_item, "trap point"), (self.humans_item, "humans"),
                           (self.gps_item, "GPS receivers"),
                           (self.window_outline_item, "active window")):
            legend.addItem(item.legend_sample() if isinstance(item, (PixelMarkers, DiscPath))
                           else item, name)
        self.legend = legend
        cache_texts(self)  # the axis labels, the legend's labels and samples
        paint_only_contents(self)

    # -- static layer ----------------------------------------------------------------------
    def set_scenario(self, scenario: Any, fit: bool = False) -> None:
        """Draw the scenario's static content; `fit` zooms to its bounds."""
        self.scenario = scenario
        self.robot_params = scenario.nav.robot if scenario is not None else None
        self.redraw_static()
        if fit and scenario is not None:
            self.fit_bounds()

    # -- robot mode ------------------------------------------------------------------------
    def _scenario_items(self) -> tuple[Any, ...]:
        """The items that draw the edited scenario (the reference map in robot mode)."""
        return (self.raster_item, self.bounds_item, self.obstacles_item, self.human_paths_item,
                self.human_waypoints_item, self.goal_tolerance_item, self.gps_item, self.start_item, self.start_marker,
                self.humans_item)

    def set_robot_mode(self, on: bool) -> None:
        """Robot mode: draw the robot's own grid, estimate and trails; the scenario only as
        the reference overlay (set_reference_visible)."""
        self.robot_mode = bool(on)
        self.known_grid.clear()
        self.known_item.clear()
        self._apply_layer_visibility()

    def set_reference_visible(self, visible: bool) -> None:
        self.reference_visible = bool(visible)
        self._apply_layer_visibility()

    def _apply_layer_visibility(self) -> None:
        show_scenario = not self.robot_mode or self.reference_visible
        for item in self._scenario_items():
            item.setVisible(show_scenario)
        if self.raster_item.image is None:
            self.raster_item.setVisible(False)
        self.batch_image_item.setVisible(show_scenario
                                         and not self.batch_image_item.pixmap().isNull())
        self.obstacles_item.setOpacity(0.35 if self.robot_mode else 1.0)
        self.raster_item.setOpacity(0.35 if self.robot_mode else 1.0)
        self.known_item.setVisible(self.robot_mode)
        self.reference_label.setVisible(self.robot_mode and self.reference_visible)
        if self.scenario is not None:
            xmin, _ymin, _xmax, ymax = self.scenario.bounds_m
            self.reference_label.setPos(xmin, ymax)

    def layers_shown(self) -> dict[str, bool]:
        """Which layers are visible: "scenario", "known_grid", "reference_label"."""
        return {"scenario": self.obstacles_item.isVisible(),
                "known_grid": self.known_item.isVisible(),
                "reference_label": self.reference_label.isVisible()}

    def _draw_known_grid(self, tel: Any) -> None:
        self.known_grid.paste(tel.grid_window, tel.grid_window_origin_m, tel.grid_cell_m)
        cells = self.known_grid.cells
        if cells is None:
            return
        rows, cols = cells.shape
        cell = self.known_grid.cell_m
        self.known_item.setImage(np.clip(cells, 0, 15).T, levels=(0, 15), autoLevels=False)
        self.known_item.setRect(self.known_grid.origin_xy[0], self.known_grid.origin_xy[1],
                                cols * cell, rows * cell)

    def fit_bounds(self) -> None:
        """Show the whole floor; with the legend shown, room is left below the floor for it
        (it lies over the bottom of the view, where it would hide the map's lower edge)."""
        xmin, ymin, xmax, ymax = self.scenario.bounds_m
        below = LEGEND_ROOM_FRACTION * (ymax - ymin) if self.legend.isVisible() else 0.0
        self.view_box.setRange(xRange=(xmin, xmax), yRange=(ymin - below, ymax), padding=0.03)

    def static_shapes(self, exclude: tuple[str, int] | None = None) -> list[np.ndarray]:
        """All obstacle and trap outlines of the scenario, leaving out `exclude` = (list, index)."""
        shapes: list[np.ndarray] = []
        s = self.scenario
        for i, obstacle in enumerate(s.obstacles):
            if exclude != ("obstacles", i):
                shapes.extend(outlines_of(obstacle))
        for i, trap in enumerate(s.traps):
            if exclude != ("traps", i):
                shapes.extend(outlines_of(trap))
        return shapes

    def redraw_static(self) -> None:
        s = self.scenario
        if s is None:
            for item in (self.bounds_item, self.human_paths_item, self.human_waypoints_item,
                         self.goal_tolerance_item, self.start_item):
                item.setData([], [])
            self.obstacles_item.setPath(QPainterPath())
            self.gps_item.setData([], [])
            self.goal_item.setData([], [])
            self.start_marker.setData([], [])
            self.raster_item.clear()
            return
        xmin, ymin, xmax, ymax = s.bounds_m
        self.bounds_item.setData([xmin, xmax, xmax, xmin, xmin], [ymin, ymin, ymax, ymax, ymin])
        self._set_static_batch(self._excluded)
        self._draw_raster()
        self._draw_humans_static()
        self._draw_markers()
        self._apply_layer_visibility()

    def _draw_raster(self) -> None:
        raster = self.scenario.raster
        if raster is None:
            self.raster_item.clear()
            self.raster_item.setVisible(False)
            return
        occupied = np.asarray(raster.occupied, dtype=np.ubyte)
        rows, cols = occupied.shape
        ox, oy = raster.origin_xy[0], raster.origin_xy[1]
        # ImageItem's default axis order is image[x, y]; row 0 is the lowest y, as in the view.
        self.raster_item.setImage(occupied.T, levels=(0, 1), autoLevels=False)
        self.raster_item.setRect(ox, oy, cols * raster.resolution_m, rows * raster.resolution_m)
        self.raster_item.setVisible(True)

    def _draw_humans_static(self) -> None:
        shapes = [np.asarray(h.path, dtype=float).reshape(-1, 2) for h in self.scenario.humans]
        x, y = concat_with_breaks(shapes)
        self.human_paths_item.setData(x, y, connect="finite")
        waypoints = np.vstack(shapes) if shapes else np.zeros((0, 2))
        self.human_waypoints_item.setData(pos=waypoints[np.isfinite(waypoints).all(axis=1)])
        self.set_humans(self._initial_human_positions(), [h.radius_m for h in self.scenario.humans])

    def _initial_human_positions(self) -> np.ndarray:
        pts = []
        for human in self.scenario.humans:
            try:
                pts.append(tuple(human.position_at(0.0)))
            except Exception:  # a half-edited human: show its first waypoint
                pts.append(tuple(np.asarray(human.path, dtype=float).reshape(-1, 2)[0]))
        return np.asarray(pts, dtype=float).reshape(-1, 2)

    def set_humans(self, positions: np.ndarray, radii_m: Sequence[float]) -> None:
        """positions (H, 2) [m]; drawn as discs of their true radius."""
        pos = np.asarray(positions, dtype=float).reshape(-1, 2)
        radii = list(radii_m)[: pos.shape[0]]
        radii += [0.25] * (pos.shape[0] - len(radii))
        self.humans_item.set_discs(pos, radii)

    def _draw_markers(self) -> None:
        s = self.scenario
        gps = np.array([[g.x_m, g.y_m] for g in s.gps_receivers], dtype=float).reshape(-1, 2)
        self.gps_item.setData(pos=gps)
        start = s.start
        arrow = 0.5
        self.start_marker.setData(pos=[(start.x_m, start.y_m)])
        self.start_item.setData([start.x_m, start.x_m + arrow * math.cos(start.heading_rad)],
                                [start.y_m, start.y_m + arrow * math.sin(start.heading_rad)])
        gx, gy = s.goal
        self.goal_item.setData(pos=[(gx, gy)])
        tol = circle_points(gx, gy, s.goal_tolerance_m)
        self.goal_tolerance_item.setData(tol[:, 0], tol[:, 1])

    # -- editor support --------------------------------------------------------------------
    def begin_drag(self, ref: tuple[str, int]) -> None:
        """Leave `ref` out of the static batch (rebuilt once) while it is dragged."""
        self._excluded = ref
        self._set_static_batch(ref)

    def update_drag(self, shapes: Sequence[np.ndarray]) -> None:
        """Draw only the dragged object's outline(s) (cheap: called on every mouse move)."""
        self.drag_item.setPath(shapes_path(list(shapes)))

    def end_drag(self) -> None:
        self._excluded = None
        self.drag_item.setPath(QPainterPath())
        if self.scenario is not None:
            self._set_static_batch(None)

    @staticmethod
    def batch_builder() -> Any:
        """A function for another thread (File > Open's): scenario -> the StaticBatch that
        drawing it builds (for offer_static_batch; ~0.6 s for 100,000 obstacles)."""
        return lambda scenario: static_batch(scenario.obstacles, scenario.traps, OBSTACLE_FILL)

    def offer_static_batch(self, obstacles: Any, traps: Any, batch: StaticBatch) -> None:
        """A batch built elsewhere (the file thread) of exactly these lists: the next drawing
        of the whole batch of a scenario holding them takes it instead of building its own."""
        self._offered_batch = (obstacles, traps, batch)

    def _set_static_batch(self, exclude: tuple[str, int] | None) -> None:
        offered, self._offered_batch = self._offered_batch, None
        s = self.scenario
        if (exclude is None and offered is not None and offered[0] is s.obstacles
                and offered[1] is s.traps):
            batch = offered[2]
        else:
            batch = static_batch(s.obstacles, s.traps, OBSTACLE_FILL, exclude)
        self.obstacles_item.setPath(batch.path)
        if batch.image is not None:
            self._show_batch_image(batch)
        else:
            self.batch_image_item.setPixmap(QPixmap())
            self.batch_image_item.setVisible(False)
        if exclude is None:
            self._static_shapes_count = batch.count

    @property
    def static_batch_is_image(self) -> bool:
        """True when the obstacle batch is drawn as one image (a very large world)."""
        return self.batch_image_item.isVisible()

    def _show_batch_image(self, batch: StaticBatch) -> None:
        """The batch's image, placed at its world position."""
        scale = batch.scale_px_per_m
        self.batch_image_item.setPixmap(QPixmap.fromImage(batch.image))
        # Image row r is world y = top + r / scale: the view's y axis points up, like rows here.
        self.batch_image_item.setTransform(QTransform.fromScale(1.0 / scale, 1.0 / scale))
        self.batch_image_item.setPos(*batch.origin_m)
        self.batch_image_item.setVisible(not self.robot_mode or self.reference_visible)

    def set_selection(self, shapes: Sequence[np.ndarray]) -> None:
        x, y = concat_with_breaks(list(shapes))
        self.selection_item.setData(x, y, connect="finite")

    @property
    def static_shape_count(self) -> int:
        """Number of outlines in the obstacle batch (for tests and the benchmark)."""
        return self._static_shapes_count if self._excluded is None else len(self.static_shapes(self._excluded))

    def obstacle_path_bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of the drawn obstacle batch."""
        r = self.obstacles_item.path().boundingRect()
        return (r.left(), r.top(), r.right(), r.bottom())

    # -- live layer ------------------------------------------------------------------------
    def set_timeline(self, timeline: Any) -> None:
        self.timeline = timeline

    def clear_live(self) -> None:
        self.last_record = None
        for item in (self.sonar_item, self.ir_item, self.laser_item, self.trail_true,
                     self.trail_dr, self.trail_fused, self.window_outline_item, self.steer_item):
            item.setData([], [])
        for shape in (self.robot_true_item, self.robot_est_item, self.cov_item):
            shape.clear_shape()
        self.hits_item.setData([], [])
        self.virtual_goal_item.setData([], [])
        self.trap_point_item.setData([], [])
        self._markers_drawn = (None, None)
        self._laser_drawn = False
        self.heat_item.clear()
        self.known_grid.clear()
        self.known_item.clear()
        self.method_overlay.clear()
        if self.scenario is not None:
            self._draw_humans_static()

    def set_step(self, record: Any) -> None:
        """Show one StepRecord: robot, estimate, sensors, grid window, AGPM points, trails."""
        self.last_record = record
        tel = record.telemetry
        robot = self.robot_params
        pose = record.true_pose if record.true_pose is not None else (
            tel.pose if tel is not None else None)
        radius = robot.radius_m if robot is not None else 0.2
        self._draw_robot(self.robot_true_item, record.true_pose, radius)
        humans = np.asarray(record.human_positions, dtype=float).reshape(-1, 2)
        radii = [h.radius_m for h in self.scenario.humans] if self.scenario is not None else []
        self.set_humans(humans, radii)
        self._draw_trails(record.index)
        if tel is None or pose is None:
            return
        self._draw_robot(self.robot_est_item, tel.pose, radius)
        ellipse = covariance_transform(tel.pose.x_m, tel.pose.y_m, tel.pose_covariance)
        if ellipse is None:
            self.cov_item.clear_shape()
        else:
            self.cov_item.place(COVARIANCE_VERTICES,
                                lambda: polyline_path(circle_points(0.0, 0.0, 1.0,
                                                                    COVARIANCE_VERTICES)),
                                QTransform(*ellipse))
        if robot is not None:
            self._draw_range_sensors(robot, pose, record.frame)
        self._draw_window(tel)
        if self.robot_mode:
            self._draw_known_grid(tel)
        self.method_overlay.set_view(getattr(tel, "method_view", None))
        length = 0.6
        self.steer_item.setData([tel.pose.x_m, tel.pose.x_m + length * math.cos(tel.theta_steer_rad)],
                                [tel.pose.y_m, tel.pose.y_m + length * math.sin(tel.theta_steer_rad)])
        # AGPM's points change a few times a run: set them only then (a scatter's setData
        # rebuilds its points).
        markers = (tel.virtual_goal, tel.trap_point)
        if markers != self._markers_drawn:
            self._markers_drawn = markers
            self.virtual_goal_item.setData(pos=[markers[0]] if markers[0] is not None else [])
            self.trap_point_item.setData(pos=[markers[1]] if markers[1] is not None else [])

    def _draw_range_sensors(self, robot: Any, pose: Any, frame: Any) -> None:
        """The suite's range sensors (nav.params.range_sensor_specs) at the true pose: sonar
        cones, IR beams and their hits, a laser scan as one path."""
        vfh = self.scenario.nav.vfh if self.scenario is not None else None
        cones, beams, hits = [], [], []  # (k, n, 2) cones and (k, 2, 2) beams per suite
        laser_x, laser_y = [], []
        x, y, h = pose.x_m, pose.y_m, pose.heading_rad
        for spec in range_sensor_specs(robot, vfh):
            readings = getattr(frame, RANGE_FRAME_FIELDS[spec.kind][0], ())
            if len(readings) != len(spec.angles_rad):
                continue  # a frame of another suite (a recording, a robot link)
            if spec.beam == "scan":
                xs, ys = scan_beam_pairs(x, y, h, np.asarray(spec.angles_rad), readings,
                                         spec.grid_range_m)
                laser_x.append(xs)
                laser_y.append(ys)
                continue
            segments, spec_hits = beam_segments(x, y, h, spec.angles_rad, readings,
                                                spec.max_range_m, spec.mount_radius_m)
            hits.append(spec_hits)
            if spec.beam == "cone":
                cones.append(sonar_cone_shapes(x, y, h, spec.angles_rad, readings,
                                               spec.width_rad, spec.max_range_m,
                                               spec.mount_radius_m))
            else:
                beams.append(segments)
        sx, sy = concat_with_breaks(np.concatenate(cones) if cones else [])
        self.sonar_item.setData(sx, sy, connect="finite")
        bx, by = concat_with_breaks(np.concatenate(beams) if beams else [])
        self.ir_item.setData(bx, by, connect="finite")
        if laser_x:
            self.laser_item.setData(np.concatenate(laser_x), np.concatenate(laser_y),
                                    connect="pairs")
            self._laser_drawn = True
        elif self._laser_drawn:  # no laser in this suite: empty it once, not every step
            self.laser_item.setData([], [])
            self._laser_drawn = False
        self.hits_item.setData(pos=np.vstack(hits) if hits else np.zeros((0, 2)))

    def _draw_robot(self, item: PlacedShape, pose: Any, radius_m: float) -> None:
        """The robot's body (a 24-gon) and a line from its centre to its nose, heading +x in
        its own frame, turned and moved to `pose`."""
        if pose is None:
            item.clear_shape()
            return
        placement = QTransform()
        placement.translate(pose.x_m, pose.y_m)
        placement.rotateRadians(pose.heading_rad)
        item.place(radius_m, lambda: polyline_path(circle_points(0.0, 0.0, radius_m, 24),
                                                   ((0.0, 0.0), (radius_m, 0.0))),
                   placement)

    def _draw_window(self, tel: Any) -> None:
        window = np.asarray(tel.grid_window)
        if window.ndim != 2 or window.size == 0:
            self.heat_item.clear()
            self.window_outline_item.setData([], [])
            return
        rows, cols = window.shape
        ox, oy = tel.grid_window_origin_m
        cell = tel.grid_cell_m
        w, h = cols * cell, rows * cell
        self.heat_item.set_cells(window, (ox, oy, w, h))
        self.window_outline_item.setData([ox, ox + w, ox + w, ox, ox], [oy, oy, oy + h, oy + h, oy])

    def _draw_trails(self, index: int) -> None:
        if self.timeline is None:
            return
        trace = self.timeline.trace_upto(index)
        col = self.timeline.column
        for item, prefix in ((self.trail_true, "true"), (self.trail_dr, "dr"),
                             (self.trail_fused, "est")):
            item.setData(trace[:, col(f"{prefix}_x_m")], trace[:, col(f"{prefix}_y_m")],
                         connect="finite")

    def export_png(self, path: str, width_px: int = 1600) -> None:
        """Write the map (with trails) as a paper-style PNG figure (pyqtgraph ImageExporter)."""
        from pyqtgraph.exporters import ImageExporter

        exporter = ImageExporter(self.getPlotItem())
        exporter.parameters()["width"] = int(width_px)
        exporter.export(str(path))
