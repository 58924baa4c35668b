"""A static occupancy raster (a ROS map in world coordinates), shared by the scenario model
and the ROS map reader."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(eq=False)
class RasterLayer:
    """A static occupancy raster (from a ROS map).

    occupied: (rows, cols) bool, row 0 = the LOWEST y (flipped from the image's top row).
    unknown: (rows, cols) bool or None: trinary/scale "unknown" cells (drawn, but free for sensing).
    resolution_m: cell side [m]; origin_xy: world (x, y) of the lower-left corner of cell [0, 0].
    source: the map YAML path as given (in the scenario file: relative to the scenario file).
    path: the resolved absolute YAML path ("" when unknown); not part of equality.
    """

    occupied: np.ndarray
    resolution_m: float
    origin_xy: tuple[float, float] = (0.0, 0.0)
    source: str = ""
    unknown: np.ndarray | None = None
    path: str = ""

    @property
    def shape(self) -> tuple[int, int]:
        return self.occupied.shape  # (rows, cols)

    @property
    def extent_m(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) covered by the raster."""
        rows, cols = self.occupied.shape
        x0, y0 = self.origin_xy
        return (x0, y0, x0 + cols * self.resolution_m, y0 + rows * self.resolution_m)

    def world_to_cell(self, x_m: Any, y_m: Any) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) integer arrays of the cells containing the points (may be out of range)."""
        col = np.floor((np.asarray(x_m, float) - self.origin_xy[0]) / self.resolution_m)
        row = np.floor((np.asarray(y_m, float) - self.origin_xy[1]) / self.resolution_m)
        return row.astype(np.int64), col.astype(np.int64)

    def cell_to_world(self, row: Any, col: Any) -> tuple[np.ndarray, np.ndarray]:
        """World (x, y) of the centres of cells [row, col]."""
        x = self.origin_xy[0] + (np.asarray(col, float) + 0.5) * self.resolution_m
        y = self.origin_xy[1] + (np.asarray(row, float) + 0.5) * self.resolution_m
        return x, y

    def occupied_at(self, x_m: Any, y_m: Any) -> np.ndarray:
        """bool array: is the cell under each point occupied (False outside the raster)."""
        row, col = self.world_to_cell(x_m, y_m)
        rows, cols = self.occupied.shape
        inside = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
        out = np.zeros(np.shape(row), dtype=bool)
        out[inside] = self.occupied[row[inside], col[inside]]
        return out

    def __eq__(self, other: object) -> bool:
        # Same map content at the same place; where the file lives is not part of the identity.
        if not isinstance(other, RasterLayer):
            return NotImplemented
        unknown_equal = (
            (self.unknown is None and other.unknown is None)
            or (self.unknown is not None and other.unknown is not None
                and np.array_equal(self.unknown, other.unknown)))
        return (self.resolution_m == other.resolution_m
                and tuple(self.origin_xy) == tuple(other.origin_xy)
                and np.array_equal(self.occupied, other.occupied) and unknown_equal)

    __hash__ = None  # mutable
