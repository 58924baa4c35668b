"""The layers drawn over the map from the robot's telemetry: the robot's own certainty grid as
its steps show it (KnownGrid, the robot-mode layer), the steering method's internals
(MethodOverlay: DWA's trajectories, VFH*'s tree, the grid path), and the certainty colour
table they share with the active window (_heat_lut).

Separate from app/map_view.py because each is a self-contained layer with its own state that
MapView only creates, feeds a step and shows; none depends on the map widget or on the
geometry in app/map_shapes.py.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pyqtgraph as pg


def _heat_lut() -> np.ndarray:
    """Shape (16, 4) uint8: certainty 0..15; 0 is transparent so the map shows through."""
    lut = pg.colormap.get("inferno").getLookupTable(0.15, 1.0, nPts=16, alpha=True)
    lut = np.asarray(lut, dtype=np.ubyte).copy()
    lut[:, 3] = np.linspace(0, 200, 16).astype(np.ubyte)
    lut[0, 3] = 0
    return lut


class KnownGrid:
    """The robot's own certainty grid as far as its steps show it: each step's active window
    (NavTelemetry.grid_window, certainty 0..15) pasted where it lies; newer values win.

    `cells` (rows = y, cols = x) starts at `origin_xy` [m] with square cells of `cell_m`; it
    grows to hold every window pasted (a new cell size starts it again)."""

    GROW_MARGIN_CELLS = 32  # room added on a side that needs it, so growth is rare

    def __init__(self) -> None:
        self.clear()

    def clear(self) -> None:
        self.cells: np.ndarray | None = None
        self.origin_xy = (0.0, 0.0)
        self.cell_m = 0.0

    def paste(self, window: np.ndarray, origin_xy: tuple[float, float], cell_m: float) -> None:
        window = np.asarray(window, dtype=float)
        if window.ndim != 2 or window.size == 0 or not cell_m > 0:
            return
        rows, cols = window.shape
        if self.cells is None or not math.isclose(cell_m, self.cell_m):
            self.cells = np.zeros((rows, cols))
            self.origin_xy, self.cell_m = (float(origin_xy[0]), float(origin_xy[1])), float(cell_m)
        col0 = int(round((origin_xy[0] - self.origin_xy[0]) / self.cell_m))
        row0 = int(round((origin_xy[1] - self.origin_xy[1]) / self.cell_m))
        self._grow(row0, col0, rows, cols)
        col0 = int(round((origin_xy[0] - self.origin_xy[0]) / self.cell_m))
        row0 = int(round((origin_xy[1] - self.origin_xy[1]) / self.cell_m))
        self.cells[row0:row0 + rows, col0:col0 + cols] = window

    def _grow(self, row0: int, col0: int, rows: int, cols: int) -> None:
        have_rows, have_cols = self.cells.shape
        m = self.GROW_MARGIN_CELLS
        add_bottom = m if row0 < 0 else 0
        add_left = m if col0 < 0 else 0
        add_bottom += max(0, -row0)
        add_left += max(0, -col0)
        add_top = max(0, row0 + rows - have_rows)
        add_right = max(0, col0 + cols - have_cols)
        add_top += m if add_top else 0
        add_right += m if add_right else 0
        if not (add_bottom or add_left or add_top or add_right):
            return
        grown = np.zeros((have_rows + add_bottom + add_top, have_cols + add_left + add_right))
        grown[add_bottom:add_bottom + have_rows, add_left:add_left + have_cols] = self.cells
        self.cells = grown
        self.origin_xy = (self.origin_xy[0] - add_left * self.cell_m,
                          self.origin_xy[1] - add_bottom * self.cell_m)


SCORE_BINS = 5  # DWA trajectories are drawn in this many colours, low score red .. high green


class MethodOverlay(pg.ItemGroup):
    """The steering method's internals on the map (telemetry.method_view): DWA's sampled
    trajectories coloured by score (inadmissible ones grey) and the chosen one; VFH*'s
    look-ahead tree and its chosen branch; the grid path of dwa / paper* and its waypoint.
    One entry point, set_view(view); clear() empties it."""

    def __init__(self) -> None:
        super().__init__()
        self.setZValue(5)
        self.inadmissible_item = pg.PlotDataItem(pen=pg.mkPen(150, 150, 150, 110),
                                                 connect="finite")
        self.score_items = [pg.PlotDataItem(pen=pg.mkPen(int(230 * (1 - t)), int(200 * t + 30),
                                                         60, 170), connect="finite")
                            for t in np.linspace(0.0, 1.0, SCORE_BINS)]
        self.chosen_item = pg.PlotDataItem(pen=pg.mkPen("#17becf", width=3))
        self.tree_item = pg.PlotDataItem(pen=pg.mkPen(120, 120, 200, 160), connect="finite",
                                         symbol="o", symbolSize=3, symbolPen=None,
                                         symbolBrush=pg.mkBrush(120, 120, 200, 200))
        self.branch_item = pg.PlotDataItem(pen=pg.mkPen("#ff00aa", width=3), symbol="o",
                                           symbolSize=6, symbolBrush="#ff00aa")
        self.path_item = pg.PlotDataItem(pen=pg.mkPen("#9467bd", width=2))
        self.waypoint_item = pg.ScatterPlotItem(symbol="+", size=14,
                                                pen=pg.mkPen("#9467bd", width=2))
        for item in self.items():
            self.addItem(item)
        self._empty = True  # nothing drawn: clearing again would cost 12 setData calls a step
        # Hidden while empty (a method without internals, such as paper, all run long): the
        # twelve empty pyqtgraph items still ran their Python bounds on every repaint of the
        # map (~0.3 ms a full repaint).
        self.setVisible(False)

    def items(self) -> list[Any]:
        return [self.inadmissible_item, *self.score_items, self.tree_item, self.path_item,
                self.chosen_item, self.branch_item, self.waypoint_item]

    def clear(self) -> None:
        if self._empty:
            return
        for item in self.items():
            item.setData([], [])
        self._empty = True
        self.setVisible(False)

    def set_view(self, view: Any) -> None:
        from nav.methods.views import DwaView, PlanView, VfhStarView

        self.clear()
        if not isinstance(view, (DwaView, VfhStarView, PlanView)):
            # none (paper, vfh), or nothing drawn on the map (paper's HumanSpeedView while a
            # PIR side holds a human, a third of default.json's steps): stays empty and
            # hidden (shown, its twelve empty items ran their Python bounds on each repaint,
            # and the next step emptied them again)
            return
        self._empty = False
        self.setVisible(True)
        if isinstance(view, DwaView):
            self._set_dwa(view)
            self._set_path(view.path_xy, view.local_goal_xy if len(view.path_xy) else None)
        elif isinstance(view, VfhStarView):
            self._set_tree(view)
        elif isinstance(view, PlanView):
            self._set_path(view.path_xy, view.waypoint_xy)

    def _set_path(self, path_xy: np.ndarray, waypoint: Any) -> None:
        path = np.asarray(path_xy, dtype=float).reshape(-1, 2)
        self.path_item.setData(path[:, 0], path[:, 1])
        self.waypoint_item.setData(pos=[waypoint] if waypoint is not None else [])

    def _set_dwa(self, view: Any) -> None:
        traj = np.asarray(view.trajectories_xy, dtype=float)
        scores = np.asarray(view.scores, dtype=float)
        finite = np.isfinite(scores)
        self.inadmissible_item.setData(*_polylines(traj[~finite]), connect="finite")
        if finite.any():
            lo, hi = scores[finite].min(), scores[finite].max()
            t = np.zeros(len(scores)) if hi <= lo else (scores - lo) / (hi - lo)
            bins = np.minimum((np.nan_to_num(t) * SCORE_BINS).astype(int), SCORE_BINS - 1)
            for b, item in enumerate(self.score_items):
                item.setData(*_polylines(traj[finite & (bins == b)]), connect="finite")
        if view.chosen >= 0:
            self.chosen_item.setData(traj[view.chosen, :, 0], traj[view.chosen, :, 1])

    def _set_tree(self, view: Any) -> None:
        nodes = np.asarray(view.nodes_xy, dtype=float).reshape(-1, 2)
        parents = np.asarray(view.parents)
        edges = [np.vstack([nodes[p], nodes[i]]) for i, p in enumerate(parents) if p >= 0]
        self.tree_item.setData(*_polylines(np.array(edges).reshape(-1, 2, 2)), connect="finite")
        branch = nodes[np.asarray(view.branch, dtype=int)] if len(view.branch) else nodes[:0]
        self.branch_item.setData(branch[:, 0], branch[:, 1])


def _polylines(lines: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(k, p, 2) polylines as one x, y pair with NaN breaks between them."""
    if len(lines) == 0:
        return np.zeros(0), np.zeros(0)
    k, p, _ = lines.shape
    padded = np.full((k, p + 1, 2), np.nan)
    padded[:, :p] = lines
    flat = padded.reshape(-1, 2)
    return flat[:, 0], flat[:, 1]
