"""Vector Field Histogram (paper 2.19-2.24; Borenstein & Koren 1991).

Three stages, each a small object or function with precomputed tables:

1. `HistogramGrid`: a scrolling grid of uint8 certainty values updated by HIMM from the 8 sonar
   and 8 IR sensors. Both sensor types write into the ONE grid: that is the low-level fusion.
2. `PolarHistogram`: the active window (ws x ws cells around the vehicle centre point, VCP)
   reduced to the polar obstacle density h_k (POD), smoothed (SPOD, 2.24) and thresholded.
3. `sector_occupancy` / `sector_bits`: the 8 robot-relative 22.5-deg wedges of paper 3.1 (the
   network inputs), and `select_valley`: classic VFH steering over the binary polar histogram.

The loops that run every control step are compiled, in nav/vfh_kernels.py.

Conventions: world frame x right, y up; grid and window arrays are indexed [row = y, col = x];
world sector k covers world angles [k alpha, (k+1) alpha) from +x, CCW.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from nav.geometry import TWO_PI
from nav.params import RobotParams, VfhParams, range_sensor_specs
from nav.types import Pose2D
from nav.vfh_kernels import (
    N_WEDGES,
    _free_path,
    _himm_update,
    _himm_window_density,
    _polar_density,
    _ray_directions,
    _select_valley,
    _smooth,
    _valley_centre,
    _wedge_inputs,
    _wedge_inputs_valley,
    _wedge_sums,
    _wedges_and_free_path,
)

# Added before flooring world/cell ratios so that a coordinate on a cell border (0.3 m with
# 0.1 m cells, which is 2.9999999999999996 in floating point) lands in the cell it starts.
CELL_EPS = 1e-9

# a in m_ij = c_ij^2 (a - b d_ij) (2.20); b = a / d_max so that a - b d_max = 0 (2.23).
# With a = 10 one fully certain cell (c = 15) at distance d gives h_k = 2250 (1 - d/d_max); after
# the centre weight l/(2l+1) = 5/11 of (2.24) that is 1023 (1 - d/d_max), so with the default
# threshold 500 a single certain cell nearer than about half of d_max (1.16 m for the default
# 33 x 33 window of 0.1 m) marks its sector occupied, while farther cells need a cluster.
POD_WEIGHT_A = 10.0

# Positions farther out than this are rejected as absurd (cell indices stay far from overflow).
MAX_WORLD_M = 1e7



# A scan beam samples its cells from its echo back to where its neighbours (the beams left
# active at that distance) lie at most this many cells apart (see scan_start_m).
SCAN_COVER_CELLS = 0.5
SCAN_STEP_CELLS = 1.0  # ... and samples along the beam every this many cells


def scan_start_m(angles_rad: Sequence[float], cell_m: float) -> np.ndarray:
    """Per beam of a dense, evenly spaced fan (a laser scan), the distance [m] from the sensor
    down to which the grid update samples its cells: its echo cell always, the cells nearer
    in only where the beams kept there are needed to cover every cell.

    Beam i of level L = the number of trailing zero bits of i (the first and the last beam:
    every level) starts at SCAN_COVER_CELLS * cell_m / (2^L * step), step = the angular
    spacing: at any distance r the beams sampling there are at most 2 * SCAN_COVER_CELLS
    cells apart, and the cost of a scan grows with the area it covers, not with beams x range
    (a 1081-beam scan of an open field to 4 m, sampled every cell: ~6,800 samples instead of
    ~44,000, or ~88,000 every half cell). Returns (N,) [m].
    """
    angles = np.asarray(angles_rad, dtype=float)
    n = angles.size
    if n < 3:
        return np.zeros(n)
    step = float(np.min(np.abs(np.diff(angles))))
    start = np.zeros(n)
    for i in range(1, n - 1):
        level = (i & -i).bit_length() - 1  # trailing zero bits
        start[i] = SCAN_COVER_CELLS * cell_m / (2.0 ** level * step)
    return start


class VfhInputError(ValueError):
    """Bad input to the VFH stage; the message starts with the offending field."""


def _check_finite(name: str, *values: float) -> None:
    for value in values:
        if not isinstance(value, (int, float, np.floating, np.integer)) or not math.isfinite(value):
            raise VfhInputError(f"{name}: must be finite numbers, got {value!r}")


class HistogramGrid:
    """Scrolling histogram grid of HIMM certainty values (paper 2.19; Borenstein & Koren).

    The grid holds `vfh.grid_cells` x `vfh.grid_cells` cells of `vfh.cell_m`, certainty values in
    0..certainty_max (handed out as uint8), indexed [row, col] = [iy - origin_iy, ix - origin_ix] where
    (ix, iy) = floor((x, y) / cell_m) are exact integer world cell indices. When the robot (or a
    requested window) comes within `margin_cells` of an edge, the content is shifted so the robot
    is central again and the uncovered part is cleared: obstacles keep their world coordinates and
    the grid works in a world of any size.

    The range sensors are the robot's suite, as data (`nav.params.range_sensor_specs`): one
    ray per reading, in the suite's reading order (the paper suite: 8 sonar then 8 IR), each
    with its spec's mount, grid range, increment and decrement; no code path knows a suite.

    HIMM per reading of a "cone" or "narrow" beam, for sensor i at its spec's mount_radius_m on
    its axis (heading + angle_i): a range r adds the spec's increment to the cell at r and
    subtracts its decrement from the cells before it on the axis (sampled every cell_m/2
    walking back from r to the sensor, each cell once per reading, the echo's own cell
    excluded); no echo (math.inf, or a finite range beyond the spec's grid_range_m) only
    decrements, every cell up to that range; NaN, negative or robot-flagged-invalid readings
    are skipped. All readings of one update are summed per cell and clamped to
    0..certainty_max once, so sonar and IR evidence on the same cell add up (a sonar miss and
    an IR hit on one cell net +2).

    A "scan" (a laser scanner's ~1000 narrow beams) is one update: each cell its beams reach
    changes once, +increment if any beam's echo lies in it, else -decrement if any beam crossed
    it (summed like a sonar's, a wall cell would get +3 from each of the dozen beams that end
    in it and -1 from each grazing beam that crosses it). A beam is sampled every cell from its
    echo back to `scan_start_m`: nearer in, its neighbours cover the same cells.
    """

    def __init__(self, vfh: VfhParams, robot: RobotParams) -> None:
        vfh.validate()
        robot.validate()
        if vfh.certainty_max > 255:
            raise VfhInputError("certainty_max: must be <= 255 for a uint8 grid")
        self.vfh = vfh
        self.robot = robot
        self.n_cells = n = vfh.grid_cells
        self.cell_m = vfh.cell_m
        self._half_window = vfh.window_cells // 2
        specs = range_sensor_specs(robot, vfh)
        self.specs = specs
        # per ray (one per reading, in the suite's reading order) tables
        axes_rad = np.array([a for spec in specs for a in spec.angles_rad])
        self.n_rays = n_rays = axes_rad.size
        self._counts = tuple(len(spec.angles_rad) for spec in specs)
        per_ray = [(spec.grid_range_m, spec.mount_radius_m, spec.increment, spec.decrement,
                    spec.beam == "scan") for spec in specs for _ in spec.angles_rad]
        grid_range_m, mount_m, inc, dec, scan = (np.array(col) for col in zip(*per_ray, strict=True))
        # Stored as int16 so one update's increments and decrements can be summed in place
        # before clamping; every value is in 0..certainty_max, handed out as uint8.
        reach_cells = math.ceil(float((mount_m + grid_range_m).max()) / self.cell_m)
        # Positions are shifted by this many cells before truncating to int, so truncation is
        # floor (rays never reach this far outside the grid). The grid sits at offset
        # _bias_flat of a longer buffer, so update_ranges indexes the buffer with the biased
        # flat cell numbers directly (no subtraction per update).
        self._bias_cells = float(reach_cells + n)
        self._bias_flat = int(self._bias_cells) * (n + 1)
        self._biased = np.zeros(self._bias_flat + n * n, dtype=np.int16)
        self._grid = self._biased[self._bias_flat:].reshape(n, n)  # a view into the buffer
        # scan beams' per-update cell marks (all zero between updates), like the buffer
        self._mark = np.zeros(self._biased.size if scan.any() else 1, dtype=np.int32)
        # world cell index (ix, iy) of grid[0, 0], as Python ints (read every update)
        self._ox = self._oy = 0
        # Scroll a window's width before the edge (or the sensor reach if longer), but never so
        # much that the robot cannot sit inside: rays beyond the grid are clipped, not wrapped.
        self.margin_cells = min(max(vfh.window_cells, reach_cells + 1), n // 2 - 1)
        self._rays_inside = self.margin_cells >= reach_cells + 1

        # cos(heading + axes2) gives (cos, sin) of every sensor axis in one call, (2, R)
        self._axes2_rad = np.stack([axes_rad, axes_rad - math.pi / 2.0])
        self._max_range_m = grid_range_m.astype(float)
        self._max_range_cells = self._max_range_m / self.cell_m
        self._increment = inc.astype(np.int16)
        self._neg_decrement = -dec.astype(np.int16)
        self._scan = scan.astype(np.int64)
        # Rays are sampled BACKWARD from their far end (the echo, or the maximum range without
        # echo) every cell_m/2 to the sensor: sample j lies (reach - j/2) cells from the sensor.
        # Each ray gets as many samples as its own maximum range needs plus one spare: 61 per
        # sonar but 17 per IR beam by default (624 in all).
        # A scan beam samples every cell (its cells change once per scan, whichever beam
        # samples them, and the beams near it cover what one skips): half the samples.
        self._step_cells = np.where(scan, SCAN_STEP_CELLS, 0.5)
        self._ray_lengths = np.array([np.arange(0.0, cells + 1e-9, step).size + 1
                                      for cells, step in zip(self._max_range_cells,
                                                             self._step_cells, strict=True)],
                                     dtype=np.int64)
        self._idx_buf = np.empty(int(self._ray_lengths.sum()), dtype=np.int64)  # cells touched
        self._scan_buf = np.empty(self._idx_buf.size if scan.any() else 1, dtype=np.int64)
        self._start_cells = np.concatenate([
            scan_start_m(spec.angles_rad, self.cell_m) if spec.beam == "scan"
            else np.zeros(len(spec.angles_rad)) for spec in specs]) / self.cell_m
        # constants of every update, in the kernel's units (fractional cells)
        self._inv_cell = 1.0 / self.cell_m
        self._offset_cells = mount_m * self._inv_cell
        self._bias_start = self._bias_cells + CELL_EPS
        self._bias_int = int(self._bias_cells)
        self._ray_floats = np.stack([self._max_range_m, self._offset_cells, self._start_cells,
                                     np.cos(axes_rad), np.sin(axes_rad), self._step_cells])
        # _himm_window_density's constant arguments, packed (fewer arguments, cheaper dispatch)
        self._density_tables = (
            self._ray_floats,
            np.stack([self._increment, self._neg_decrement, self._ray_lengths,
                      self._scan]).astype(np.int64),
            np.array([self._inv_cell, self.cell_m]),
            np.array([n, self._bias_int, self._rays_inside, vfh.certainty_max,
                      2 * self._half_window + 1, self._bias_flat], dtype=np.int64),
            self._mark, self._scan_buf)
        self._window_shape = (2 * self._half_window + 1,) * 2
        assert n_rays == sum(self._counts)
        self.reset((0.0, 0.0))

    def __getstate__(self) -> dict:
        # `_grid` is a view into `_biased`: a pickle (a process pool, a copy of a Simulation)
        # would store it as an array of its own, and updates to the buffer would no longer
        # reach the grid the histograms read. Rebuilt from the buffer on load instead.
        state = self.__dict__.copy()
        del state["_grid"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        n = self.n_cells
        self._grid = self._biased[self._bias_flat:].reshape(n, n)

    # ----------------------------------------------------------------- geometry helpers
    @property
    def grid(self) -> np.ndarray:
        """(grid_cells, grid_cells) uint8 copy of the certainty values [row = y, col = x]."""
        return self._grid.astype(np.uint8)

    @property
    def cells(self) -> np.ndarray:
        """The live (grid_cells, grid_cells) int16 certainty array (no copy: read, never write)."""
        return self._grid

    @property
    def origin_cell(self) -> tuple[int, int]:
        """World cell index (ix, iy) of grid[0, 0]."""
        return self._ox, self._oy

    @property
    def origin_m(self) -> tuple[float, float]:
        """World (x, y) [m] of the lower-left corner of the whole grid."""
        return self._ox * self.cell_m, self._oy * self.cell_m

    def world_cell(self, x_m: float, y_m: float) -> tuple[int, int]:
        """Exact integer world cell index (ix, iy) of a point."""
        return (math.floor(x_m / self.cell_m + CELL_EPS), math.floor(y_m / self.cell_m + CELL_EPS))

    def certainty_at(self, x_m: float, y_m: float) -> int:
        """Certainty value of the cell holding (x_m, y_m); 0 outside the grid."""
        ix, iy = self.world_cell(x_m, y_m)
        col, row = ix - self._ox, iy - self._oy
        if 0 <= col < self.n_cells and 0 <= row < self.n_cells:
            return int(self._grid[row, col])
        return 0

    # ----------------------------------------------------------------- state changes
    def reset(self, center_xy: tuple[float, float]) -> None:
        """Clear the grid and centre it on center_xy [m]."""
        _check_finite("center_xy", *center_xy)
        self._grid.fill(0)
        ix, iy = self.world_cell(*center_xy)
        self._ox, self._oy = ix - self.n_cells // 2, iy - self.n_cells // 2

    def _ensure_inner(self, x_m: float, y_m: float) -> tuple[int, int]:
        """Scroll so that (x_m, y_m) is at least margin_cells from every edge; returns the
        point's world cell (ix, iy)."""
        ix, iy = self.world_cell(x_m, y_m)
        col, row = ix - self._ox, iy - self._oy
        lo, hi = self.margin_cells, self.n_cells - self.margin_cells
        if lo <= col < hi and lo <= row < hi:
            return ix, iy
        new_ox, new_oy = ix - self.n_cells // 2, iy - self.n_cells // 2
        shift_x, shift_y = new_ox - self._ox, new_oy - self._oy
        n = self.n_cells
        moved = np.zeros_like(self._grid)
        if abs(shift_x) < n and abs(shift_y) < n:
            # new[r, c] = old[r + shift_y, c + shift_x] where both exist
            dst_r = slice(max(0, -shift_y), min(n, n - shift_y))
            dst_c = slice(max(0, -shift_x), min(n, n - shift_x))
            src_r = slice(max(0, shift_y), min(n, n + shift_y))
            src_c = slice(max(0, shift_x), min(n, n + shift_x))
            moved[dst_r, dst_c] = self._grid[src_r, src_c]
        self._grid[...] = moved
        self._ox, self._oy = new_ox, new_oy
        return ix, iy

    def update(self, pose: Pose2D, sonar_range_m: Sequence[float], sonar_valid: Sequence[bool],
               ir_range_m: Sequence[float], ir_valid: Sequence[bool]) -> None:
        """HIMM update from one cycle of sonar + IR ranges [m] taken at `pose` (the paper
        suite's 8 + 8; any suite of sonar and IR sensors: as many as it has of each).

        sonar_range_m / ir_range_m: floats, ordered as RobotParams.*_angles_rad (right to
        left); math.inf = no echo. sonar_valid / ir_valid: one flag each; False entries are
        skipped. Other suites (a laser scan): `update_readings`.
        """
        counts = dict(zip((spec.kind for spec in self.specs), self._counts, strict=True))
        if set(counts) - {"sonar", "ir"}:
            raise VfhInputError(f"update: the {self.robot.sensor_suite!r} suite has "
                                f"{', '.join(counts)} sensors; use update_readings")
        values = {"sonar_range_m": sonar_range_m, "ir_range_m": ir_range_m,
                  "sonar_valid": sonar_valid, "ir_valid": ir_valid}
        for name, seq in values.items():
            expected = counts.get(name.split("_")[0], 0)
            if not hasattr(seq, "__len__") or len(seq) != expected:
                raise VfhInputError(f"{name}: must list {expected} values, got {seq!r}")
        try:
            readings = {"sonar": [float(r) if ok else math.nan
                                  for r, ok in zip(sonar_range_m, sonar_valid, strict=True)],
                        "ir": [float(r) if ok else math.nan
                               for r, ok in zip(ir_range_m, ir_valid, strict=True)]}
        except (TypeError, ValueError):
            raise VfhInputError("sonar_range_m / ir_range_m: must be numbers, "
                                "*_valid: must be flags") from None
        self.update_readings(pose, [readings[spec.kind] for spec in self.specs])

    def update_readings(self, pose: Pose2D, readings: Sequence[Sequence[float]]) -> None:
        """HIMM update from one cycle of every range sensor of the suite, taken at `pose`.

        readings: one sequence per RangeSensorSpec of `self.specs`, in that order, one range
        [m] per axis of the spec (math.inf = no echo, NaN = invalid: skipped).
        """
        try:
            # NaN/inf propagate through the sum; positions beyond MAX_WORLD_M are absurd
            pose_ok = (math.isfinite(pose.x_m + pose.y_m + pose.heading_rad)
                       and abs(pose.x_m) + abs(pose.y_m) < MAX_WORLD_M)
        except TypeError:
            pose_ok = False
        if not pose_ok:
            raise VfhInputError(f"pose: x_m, y_m and heading_rad must be finite (|x|, |y| < "
                                f"{MAX_WORLD_M:.0e} m), got {pose!r}")
        if not hasattr(readings, "__len__") or len(readings) != len(self.specs):
            raise VfhInputError(f"readings: must list {len(self.specs)} groups "
                                f"({', '.join(spec.kind for spec in self.specs)})")
        parts = []
        for spec, count, values in zip(self.specs, self._counts, readings, strict=True):
            try:
                array = np.asarray(values, dtype=np.float64).reshape(-1)
            except (TypeError, ValueError):
                raise VfhInputError(f"{spec.kind}: must be numbers") from None
            if array.size != count:
                raise VfhInputError(f"{spec.kind}: must list {count} values, got {array.size}")
            parts.append(array)
        self.update_ranges(float(pose.x_m), float(pose.y_m), float(pose.heading_rad),
                           np.concatenate(parts))

    def update_ranges(self, x_m: float, y_m: float, heading_rad: float,
                      ranges_m: list[float]) -> None:
        """`update` without input checks, for callers that validated already (the navigator).

        x_m, y_m, heading_rad: finite floats with |x| + |y| < MAX_WORLD_M; ranges_m: one float
        per ray (`n_rays`: the specs' readings in order; the paper suite: sonar then IR),
        math.inf = no echo, NaN (or negative) = skip that sensor.
        """
        self._ensure_inner(x_m, y_m)
        self._himm(x_m, y_m, heading_rad, ranges_m)

    def update_and_window(self, x_m: float, y_m: float, heading_rad: float,
                          ranges_m: list[float]) -> tuple[np.ndarray, tuple[float, float]]:
        """`update_ranges` then `window_unchecked` at the same position (one scroll check):
        the navigator's step. Inputs as update_ranges."""
        ix, iy = self._ensure_inner(x_m, y_m)
        self._himm(x_m, y_m, heading_rad, ranges_m)
        return self._window_at(ix, iy)

    def update_window_density(self, x_m: float, y_m: float, heading_rad: float,
                              ranges_m: list[float] | tuple[float, ...],
                              polar: PolarHistogram, max_distance_m: float | None
                              ) -> tuple[np.ndarray, tuple[float, float], np.ndarray,
                                         np.ndarray, np.ndarray]:
        """`update_and_window`, then of that window `polar.pod_flat(window, max_distance_m)`,
        its `polar.smooth_unchecked` and `polar.binary`, in one kernel call: (window, window
        origin, pod, spod, binary). polar must be built for this grid's window size (the
        navigator's own). ranges_m as `update_ranges`; a tuple goes to the kernel as it is (no
        array made: the navigator's healthy frame), so it must hold floats only."""
        # _ensure_inner's test inline (world_cell's floors): it scrolls only near an edge
        cell_m = self.cell_m
        ix, iy = math.floor(x_m / cell_m + CELL_EPS), math.floor(y_m / cell_m + CELL_EPS)
        ox, oy = self._ox, self._oy
        lo = self.margin_cells
        hi = self.n_cells - lo
        if not (lo <= ix - ox < hi and lo <= iy - oy < hi):
            self._ensure_inner(x_m, y_m)
            ox, oy = self._ox, self._oy
        inv_cell = self._inv_cell
        bias = self._bias_start
        h = self._half_window
        # polar.cutoff_m inline
        cutoff_m = (float(max_distance_m) if max_distance_m is not None
                    and max_distance_m < polar._d_flat_max else math.inf)
        # fresh arrays each step (the step's telemetry keeps them), filled by the kernel
        n_sectors = polar.n_sectors
        window = np.empty(self._window_shape, dtype=np.uint8)
        pod, spod = np.empty(n_sectors), np.empty(n_sectors)
        binary = np.empty(n_sectors, dtype=np.bool_)
        _himm_window_density(
            self._biased, ranges_m if type(ranges_m) is tuple
            else np.array(ranges_m, dtype=np.float64), heading_rad, self._axes2_rad,
            x_m * inv_cell + bias - float(ox), y_m * inv_cell + bias - float(oy),
            iy - oy - h, ix - ox - h, cutoff_m, self._idx_buf, *self._density_tables,
            *polar._density_tables, window, pod, spod, binary)
        return window, ((ix - h) * cell_m, (iy - h) * cell_m), pod, spod, binary

    def _himm(self, x_m: float, y_m: float, heading_rad: float, ranges_m: list[float]) -> None:
        """The HIMM kernel on the grid as it is (no scroll: the caller ensured the margin)."""
        inv_cell = self._inv_cell
        bias = self._bias_start
        # as update_window_density
        dirs = _ray_directions(heading_rad, self._axes2_rad, self._ray_floats[3:5], self._scan)
        _himm_update(self._biased, np.array(ranges_m, dtype=np.float64), dirs,
                     x_m * inv_cell + bias - float(self._ox),
                     y_m * inv_cell + bias - float(self._oy),
                     self._offset_cells, inv_cell, self.cell_m,
                     self._max_range_m, self._increment, self._neg_decrement,
                     self._ray_lengths, self.n_cells, self._bias_int,
                     self._rays_inside, self.vfh.certainty_max, self._idx_buf,
                     self._start_cells, self._scan, self._mark, self._scan_buf,
                     self._step_cells)

    def window(self, x_m: float, y_m: float) -> tuple[np.ndarray, tuple[float, float]]:
        """Active window around the cell holding (x_m, y_m) (the VCP).

        Returns (cells, origin_xy): cells is a (ws, ws) uint8 copy [row = y, col = x] whose centre
        cell holds the point; origin_xy is the world (x, y) [m] of its lower-left corner. Scrolls
        the grid first if the window would not fit.
        """
        _check_finite("window position", x_m, y_m)
        if abs(x_m) + abs(y_m) >= MAX_WORLD_M:
            raise VfhInputError(f"window position: must be within {MAX_WORLD_M:.0e} m")
        return self.window_unchecked(x_m, y_m)

    def window_unchecked(self, x_m: float, y_m: float) -> tuple[np.ndarray, tuple[float, float]]:
        """`window` for a position already checked finite and within MAX_WORLD_M."""
        return self._window_at(*self._ensure_inner(x_m, y_m))

    def _window_at(self, ix: int, iy: int) -> tuple[np.ndarray, tuple[float, float]]:
        """The window around world cell (ix, iy), which lies inside the margin."""
        h = self._half_window
        col = ix - self._ox
        row = iy - self._oy
        cells = self._grid[row - h:row + h + 1, col - h:col + h + 1].astype(np.uint8)
        return cells, ((ix - h) * self.cell_m, (iy - h) * self.cell_m)


@dataclass(frozen=True)
class SectorOccupancy:
    """The 8 robot-relative wedges of paper 3.1 (wedge 0 = rightmost, -90..-67.5 deg).

    bits: (8,) int8 0/1, 1 = density inside the radius exceeds `threshold`.
    density: (8,) sum of m_ij = c_ij^2 (a - b d_ij) over the wedge's cells inside the radius.
    nearest_m: (8,) distance [m] from the VCP to the nearest cell of nonzero certainty inside the
        radius in each wedge; math.inf when there is none.
    threshold: the density threshold used (see `sector_occupancy`).
    radius_m: the radius used (collision radius + VfhParams.collision_margin_m).
    """

    bits: np.ndarray
    density: np.ndarray
    nearest_m: np.ndarray
    threshold: float
    radius_m: float


class PolarHistogram:
    """Polar obstacle density of the active window (2.20-2.24), all tables precomputed.

    Tables for the ws x ws window (shape (ws, ws), [row = y, col = x]):
    d_m: distance from the centre of cell (i, j) to the centre of the window cell (the VCP);
    beta_rad: atan2(y_j - y_c, x_i - x_c) wrapped to [0, 2 pi);
    sector: k = INT(beta / alpha), 0..n_sectors-1;
    weight: a - b d with a = `a` (default POD_WEIGHT_A = 10) and b = a / d_max [1/m], so the
        weight is a at the VCP and 0 at d_max = sqrt(2) (ws - 1)/2 cells (2.23). The VCP's own
        cell has no direction and weight 0: it is where the robot stands.
    """

    def __init__(self, vfh: VfhParams, a: float = POD_WEIGHT_A) -> None:
        vfh.validate()
        if not (math.isfinite(a) and a > 0):
            raise VfhInputError(f"a: must be a finite number > 0, got {a!r}")
        self.vfh = vfh
        self.ws = vfh.window_cells
        self.n_sectors = vfh.n_sectors
        self.alpha_rad = math.radians(vfh.sector_deg)
        self.a = float(a)
        self.b_per_m = self.a / vfh.d_max_m
        self.threshold = float(vfh.threshold)
        h = self.ws // 2
        offsets_m = (np.arange(self.ws) - h) * vfh.cell_m
        dx = np.broadcast_to(offsets_m[None, :], (self.ws, self.ws))
        dy = np.broadcast_to(offsets_m[:, None], (self.ws, self.ws))
        self.d_m = np.hypot(dx, dy)
        self.beta_rad = np.mod(np.arctan2(dy, dx), TWO_PI)
        self.sector = np.minimum((self.beta_rad / self.alpha_rad).astype(np.intp),
                                 self.n_sectors - 1)
        self.weight = np.clip(self.a - self.b_per_m * self.d_m, 0.0, None)
        self.weight[h, h] = 0.0
        for table in (self.d_m, self.beta_rad, self.sector, self.weight):
            table.flags.writeable = False
        self._sector_flat = self.sector.ravel()
        self._d_flat = self.d_m.ravel()
        self._dx_flat = np.ascontiguousarray(dx).ravel().copy()
        self._dy_flat = np.ascontiguousarray(dy).ravel().copy()
        self._d_flat_max = float(self._d_flat.max())
        self._weight_flat = self.weight.ravel()
        self._smoother = self._smoothing_matrix(vfh)
        # its nonzero entries, row by row in column order, for the kernel (a circulant matrix:
        # every row has as many)
        band_rows, band_cols = np.nonzero(self._smoother)  # row by row, columns ascending
        self._band_cols = band_cols.astype(np.int64).reshape(self.n_sectors, -1)
        self._band_weights = self._smoother[band_rows, band_cols].reshape(self.n_sectors, -1)
        # HistogramGrid.update_window_density's arguments from these tables, packed
        self._density_tables = (self._sector_flat, np.stack([self._weight_flat, self._d_flat]),
                                self._band_cols, self._band_weights, self.threshold)

        # Wedge tables: cells sorted by distance, the VCP cell dropped, so "inside radius r" is
        # a prefix found by one searchsorted.
        order = np.argsort(self.d_m.ravel(), kind="stable")[1:]
        self._by_d_index = order
        self._by_d_m = self.d_m.ravel()[order]
        # radius -> (count of the cells inside, wedge threshold): a cache, radii rarely change
        self._per_radius: dict[float, tuple[int, float]] = {}
        # beta, weight and d of the cells in distance order, one (3, M) table for the kernel
        self._by_d_table = np.stack([self.beta_rad.ravel()[order], self._weight_flat[order],
                                     self._by_d_m])

    @staticmethod
    def _smoothing_matrix(vfh: VfhParams) -> np.ndarray:
        """(n, n) circulant matrix of (2.24): row k has weights 1, 2, .., l, .., 2, 1 centred on k."""
        n, l_ = vfh.n_sectors, vfh.smoothing_l
        denominator = (2 * l_ + 1) if vfh.smoothing_normalise else 1.0
        matrix = np.zeros((n, n))
        rows = np.arange(n)
        for j in range(-(l_ - 1), l_):
            np.add.at(matrix, (rows, (rows + j) % n), (l_ - abs(j)) / denominator)
        return matrix

    @staticmethod
    def _certainties(window_flat: np.ndarray) -> np.ndarray:
        """The raveled window as the kernels take it: uint8 (the grid's own dtype) as is, any
        other dtype as finite floats (so a kernel compiles for two dtypes only)."""
        if window_flat.dtype == np.uint8:
            return window_flat
        c = window_flat.astype(float)
        if not np.isfinite(c).all():
            raise VfhInputError("window: certainty values must be finite")
        return c

    def _check_window(self, window: np.ndarray) -> np.ndarray:
        array = np.asarray(window)
        if array.shape != (self.ws, self.ws):
            raise VfhInputError(f"window: must have shape ({self.ws}, {self.ws}), "
                                f"got {array.shape}")
        return array

    def pod(self, window: np.ndarray, max_distance_m: float | None = None) -> np.ndarray:
        """Polar obstacle density h_k = sum over the window of c_ij^2 (a - b d_ij) in sector k.

        window: (ws, ws) certainty values [row = y, col = x]. Returns (n_sectors,) float.
        max_distance_m: only cells whose centre is at most this far from the VCP count (the
        navigator passes the goal distance, so an obstacle behind the goal does not block it).
        """
        return self.pod_flat(self._check_window(window).ravel(), max_distance_m)

    def pod_flat(self, window_flat: np.ndarray, max_distance_m: float | None = None
                 ) -> np.ndarray:
        """`pod` on the raveled (ws * ws,) window, without the shape check."""
        return _polar_density(self._certainties(window_flat), self._sector_flat,
                              self._weight_flat, self._d_flat, self.cutoff_m(max_distance_m),
                              self.n_sectors)

    def cutoff_m(self, max_distance_m: float | None) -> float:
        """The kernels' distance cut-off for pod's max_distance_m: inf for none (or beyond
        every cell of the window)."""
        if max_distance_m is not None and max_distance_m < self._d_flat_max:
            return float(max_distance_m)
        return math.inf

    def smooth(self, pod: np.ndarray) -> np.ndarray:
        """Smoothed POD of (2.24), circular over the sectors.

        The paper's garbled (2.24) is read as Borenstein & Koren's filter:
        h'_k = (h_{k-l+1} + 2 h_{k-l+2} + ... + l h_k + ... + 2 h_{k+l-2} + h_{k+l-1}) / (2l+1),
        weights 1..l..1 (they sum to l^2, not 2l+1: the paper's denominator is kept as printed,
        and dropped when VfhParams.smoothing_normalise is False). pod: (n_sectors,).
        """
        array = np.asarray(pod, dtype=float)
        if array.shape != (self.n_sectors,):
            raise VfhInputError(f"pod: must have shape ({self.n_sectors},), got {array.shape}")
        return _smooth(array, self._band_cols, self._band_weights)

    def smooth_unchecked(self, pod: np.ndarray) -> np.ndarray:
        """`smooth` for a (n_sectors,) float array (pod's own output), without checks."""
        return _smooth(pod, self._band_cols, self._band_weights)

    def binary(self, spod: np.ndarray) -> np.ndarray:
        """(n_sectors,) bool: True = occupied (SPOD above VfhParams.threshold)."""
        return np.asarray(spod) > self.threshold

    def sector_of(self, angle_rad: float) -> int:
        """World sector index k holding a world angle."""
        return int((angle_rad % TWO_PI) / self.alpha_rad) % self.n_sectors

    def sector_centre_rad(self, k: int) -> float:
        """World angle of the centre of sector k, in [0, 2 pi)."""
        return (k + 0.5) * self.alpha_rad

    def valley_centre_rad(self, binary: np.ndarray, angle_rad: float,
                          wide_sectors: int) -> float | None:
        """sector_centre_rad(select_valley(binary, sector_of(angle_rad))) with the valley
        width wide_sectors, in one kernel call; None when every sector is occupied. binary:
        (n_sectors,) bool, angle_rad finite (unchecked)."""
        centre = _valley_centre(binary, angle_rad, self.alpha_rad, wide_sectors)
        return None if centre != centre else centre  # NaN: no free sector

    def wedge_threshold(self, radius_m: float) -> float:
        """Density above which a wedge is blocked: one cell of certainty wedge_min_certainty at
        the radius, c_min^2 (a - b r). Any cell of higher certainty nearer than r exceeds it, so
        a single certain cell (c = certainty_max) inside the radius always counts."""
        c_min = self.vfh.wedge_min_certainty
        return c_min * c_min * max(self.a - self.b_per_m * radius_m, 0.0)

    def sector_occupancy(self, window: np.ndarray, heading_rad: float,
                         radius_m: float) -> SectorOccupancy:
        """The 8 robot-relative wedges of paper 3.1 around `heading_rad`.

        Wedge i spans [-90 + 22.5 i, -90 + 22.5 (i + 1)) deg relative to the heading (right to
        left). Cells count when nearer than radius_m + VfhParams.collision_margin_m to the VCP.
        """
        array = self._check_window(window)
        if not math.isfinite(heading_rad + radius_m):
            raise VfhInputError(f"heading_rad / radius_m: must be finite, got "
                                f"{heading_rad!r} / {radius_m!r}")
        radius = radius_m + self.vfh.collision_margin_m
        density, nearest, threshold = self.wedges(array.ravel(), heading_rad, radius_m)
        bits = (density > threshold).astype(np.int8)
        return SectorOccupancy(bits, density, nearest, threshold, radius)

    def wedges(self, window_flat: np.ndarray, heading_rad: float,
               radius_m: float) -> tuple[np.ndarray, np.ndarray, float]:
        """`sector_occupancy` without checks or dataclass, for callers that validated already.

        window_flat: (ws * ws,) certainties (the raveled window; uint8, the grid's dtype, goes
        to the kernel without a conversion). Returns (density (8,), nearest_m (8,), threshold).
        """
        count, threshold = self._cells_inside(radius_m)
        density, nearest = np.empty(N_WEDGES), np.empty(N_WEDGES)
        _wedge_sums(self._certainties(window_flat), self._by_d_index, count, self._by_d_table,
                    _wedge_shift_rad(heading_rad), density, nearest)
        return density, nearest, threshold

    def wedges_and_free_path(self, window_flat: np.ndarray, heading_rad: float,
                             radius_m: float, half_width_m: float, min_certainty: int
                             ) -> tuple[np.ndarray, np.ndarray, float, float]:
        """`wedges` and `free_path_flat` in one kernel call, for a uint8 window (the grid's):
        (density (8,), nearest_m (8,), threshold, free path [m])."""
        cached = self._per_radius.get(radius_m + self.vfh.collision_margin_m)  # fast path
        count, threshold = cached if cached is not None else self._cells_inside(radius_m)
        density, nearest = np.empty(N_WEDGES), np.empty(N_WEDGES)
        free_m = _wedges_and_free_path(window_flat, self._by_d_index, count, self._by_d_table,
                                       _wedge_shift_rad(heading_rad), density, nearest,
                                       self._dx_flat, self._dy_flat, math.cos(heading_rad),
                                       math.sin(heading_rad), half_width_m,
                                       float(min_certainty))
        return density, nearest, threshold, free_m

    def wedge_inputs(self, window_flat: np.ndarray, heading_rad: float, radius_m: float,
                     half_width_m: float, min_certainty: int, depth_m: float,
                     human_right: float, human_left: float, r0_m: float, ahead_floor: float,
                     side_floor: float, inputs: np.ndarray, sector_bits: np.ndarray
                     ) -> tuple[int, int, float, float]:
        """The network inputs of paper 3.1 from a uint8 window in one kernel call: the wedges
        at radius_m (`wedges`) through nav.steering.wedge_steering_inputs (depth_m .. side_floor
        are its parameters; it fills inputs (10,) and sector_bits (8,)), and the free path
        (`free_path_flat`). Returns (raw bits mask, kept bits mask, proximity factor, free
        path [m])."""
        cached = self._per_radius.get(radius_m + self.vfh.collision_margin_m)  # fast path
        count, threshold = cached if cached is not None else self._cells_inside(radius_m)
        return _wedge_inputs(window_flat, self._by_d_index, count, self._by_d_table,
                             heading_rad, self._dx_flat, self._dy_flat, half_width_m,
                             float(min_certainty), threshold, depth_m, human_right,
                             human_left, radius_m, r0_m, ahead_floor, side_floor, inputs,
                             sector_bits)

    def wedge_inputs_valley(self, window_flat: np.ndarray, heading_rad: float, radius_m: float,
                            half_width_m: float, min_certainty: int, depth_m: float,
                            human_right: float, human_left: float, r0_m: float,
                            ahead_floor: float, side_floor: float, inputs: np.ndarray,
                            sector_bits: np.ndarray, binary: np.ndarray, angle_rad: float,
                            wide_sectors: int) -> tuple[int, int, float, float, float | None]:
        """`wedge_inputs` and `valley_centre_rad(binary, angle_rad, wide_sectors)` in one
        kernel call (the paper method's step): wedge_inputs' four values and the valley
        centre [rad, in [0, 2 pi)] (None when every sector is occupied). Unchecked."""
        cached = self._per_radius.get(radius_m + self.vfh.collision_margin_m)  # fast path
        count, threshold = cached if cached is not None else self._cells_inside(radius_m)
        raw_mask, kept_mask, proximity, free_m, centre = _wedge_inputs_valley(
            window_flat, self._by_d_index, count, self._by_d_table, heading_rad,
            self._dx_flat, self._dy_flat, half_width_m, float(min_certainty), threshold,
            depth_m, human_right, human_left, radius_m, r0_m, ahead_floor, side_floor, inputs,
            sector_bits, binary, angle_rad, self.alpha_rad, wide_sectors)
        return (raw_mask, kept_mask, proximity, free_m,
                None if centre != centre else centre)  # NaN: no free sector

    def _cells_inside(self, radius_m: float) -> tuple[int, float]:
        """(number of cells by distance within radius_m + collision_margin_m, the wedge
        threshold at that radius), cached per radius."""
        radius = radius_m + self.vfh.collision_margin_m
        cached = self._per_radius.get(radius)
        if cached is None:
            count = int(np.searchsorted(self._by_d_m, radius, side="right"))
            cached = (count, self.wedge_threshold(radius))
            if len(self._per_radius) > 64:  # radii vary continuously: keep the cache small
                self._per_radius.clear()
            self._per_radius[radius] = cached
        return cached

    def free_path_m(self, window: np.ndarray, heading_rad: float, half_width_m: float,
                    min_certainty: int) -> float:
        """Distance [m] the robot can drive straight ahead before its body would touch an
        occupied cell: the corridor of half width half_width_m along heading_rad, starting at
        the VCP. Cells of certainty >= min_certainty count as occupied, treated as points at
        their centres (pass the robot radius plus margins, including about cell_m / sqrt(2) for
        the cell's extent). Returns math.inf when the corridor is free within the window.
        """
        return self.free_path_flat(self._check_window(window).ravel(), heading_rad,
                                   half_width_m, min_certainty)

    def free_path_flat(self, window_flat: np.ndarray, heading_rad: float, half_width_m: float,
                       min_certainty: int) -> float:
        """`free_path_m` on the raveled (ws * ws,) window, without the shape check."""
        if window_flat.dtype != np.uint8:
            window_flat = window_flat.astype(float)  # (NaN cells count as free, as before)
        return _free_path(window_flat, self._dx_flat, self._dy_flat, math.cos(heading_rad),
                          math.sin(heading_rad), float(half_width_m), float(min_certainty))


def _wedge_shift_rad(heading_rad: float) -> float:
    """heading - pi with the heading wrapped to [-pi, pi): the kernel's u = beta - shift then
    lies in [0, 4 pi) and needs no float modulo per cell (see _wedge_sums)."""
    return ((heading_rad + math.pi) % TWO_PI - math.pi) - math.pi


def sector_occupancy(window: np.ndarray, heading_rad: float, radius_m: float, vfh: VfhParams,
                     polar: PolarHistogram | None = None) -> SectorOccupancy:
    """Function form of PolarHistogram.sector_occupancy; pass `polar` to reuse its tables."""
    polar = polar if polar is not None else PolarHistogram(vfh)
    return polar.sector_occupancy(window, heading_rad, radius_m)


def sector_bits(window: np.ndarray, heading_rad: float, radius_m: float, vfh: VfhParams,
                polar: PolarHistogram | None = None) -> np.ndarray:
    """(8,) int8 0/1 robot-relative wedge bits (paper 3.1), wedge 0 rightmost; see
    PolarHistogram.sector_occupancy. Pass `polar` (built once) to avoid rebuilding tables."""
    return sector_occupancy(window, heading_rad, radius_m, vfh, polar).bits


def select_valley(binary: np.ndarray, target_sector: int, vfh: VfhParams) -> int | None:
    """Classic VFH steering sector (Borenstein & Koren 1991) from the binary polar histogram.

    binary: (n_sectors,) bool, True = occupied. Candidate valleys are circular runs of free
    sectors. The target sector free -> the target. Otherwise the free sector nearest the target
    (ties: the counter-clockwise side) is the near border k_n of the chosen valley: a wide valley
    (more than s_max = valley_wide_sectors free sectors) steers to k_n + s_max/2 into the
    valley, a narrow one to its centre. Returns None when every sector is occupied.
    """
    occupied = np.asarray(binary, dtype=bool)
    n = vfh.n_sectors
    if occupied.shape != (n,):
        raise VfhInputError(f"binary: must have shape ({n},), got {occupied.shape}")
    if not isinstance(target_sector, (int, np.integer)) or not 0 <= target_sector < n:
        raise VfhInputError(f"target_sector: must be an integer in 0..{n - 1}, "
                            f"got {target_sector!r}")
    return select_valley_unchecked(occupied, int(target_sector), vfh.valley_wide_sectors)


def select_valley_unchecked(occupied: np.ndarray, target: int, wide_sectors: int) -> int | None:
    """`select_valley` on a (n,) bool array, without checks (the methods' path)."""
    chosen = _select_valley(occupied, target, wide_sectors)
    return None if chosen < 0 else chosen
