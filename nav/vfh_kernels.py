"""The compiled loops of the VFH stage (nav/vfh.py holds the objects and the checked API).

numba kernels (`@njit(cache=True)`, no fastmath): the HIMM grid update, the active window and its
polar density, smoothing (2.24) and threshold, the 8 robot-relative wedges with the free path
ahead, and valley selection. They live in one file because a kernel that calls another must:
numba's cache does not see an edit to a callee in another module. The one exception is
`_wedge_inputs`, which calls nav.steering.wedge_steering_inputs (the steering rule stays with its
equations in nav/steering.py): after editing that kernel, delete nav/__pycache__/*.nb[ci] so
`_wedge_inputs` recompiles. Each kernel is checked against a plain loop in
tests/nav/test_kernels.py, test_equivalence.py and test_fast_round2.py.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from nav.geometry import TWO_PI
from nav.steering import wedge_steering_inputs

N_WEDGES = 8  # robot-relative sectors across the front (paper 3.1)
WEDGE_RAD = math.pi / 8.0  # 22.5 deg; exact power-of-two scaling of pi (see sector_occupancy)

@numba.njit(cache=True, nogil=True)
def _himm_update(biased: np.ndarray, ranges_m: np.ndarray, dirs: np.ndarray, start_x: float,
                 start_y: float, offset_cells: np.ndarray, inv_cell: float, cell_m: float,
                 max_range_m: np.ndarray, increment: np.ndarray, neg_decrement: np.ndarray,
                 ray_lengths: np.ndarray, n: int, bias: int, rays_inside: bool,
                 certainty_max: int, idx_buf: np.ndarray, start_cells: np.ndarray,
                 scan: np.ndarray, mark: np.ndarray, scan_buf: np.ndarray,
                 step_cells: np.ndarray) -> None:
    """One HIMM update of the biased grid buffer, in place (see `HistogramGrid`).

    biased: (B,) int16 grid buffer indexed by biased flat cell numbers (row * n + col with row
    and col shifted by `bias`); ranges_m: (R,) one per ray (an array, or a tuple of floats:
    the navigator's healthy frame, which needs no array made per step), in the order of the suite's
    readings [m], inf = no echo, NaN/negative = skip; dirs: (2, R) axis (x, y) unit vectors;
    start_x/start_y: the robot position in biased fractional cells; offset_cells, max_range_m,
    increment, neg_decrement, ray_lengths: (R,) per ray (max_range_m: the range up to which the
    ray enters the grid); idx_buf: (T,) int64 scratch for the touched cells, T =
    ray_lengths.sum().

    Rays with scan[i] = 0 ("cone" and "narrow" beams) are summed reading by reading. Rays with
    scan[i] = 1 (a laser scan) change each cell once per update: mark (B,) int32 scratch, all
    zero on entry and on return, records per cell the deciding ray (i + 1 crossed, -(i + 1)
    ended in it: an echo wins over a crossing), scan_buf (T,) int64 the cells marked. Such a
    ray samples its cells only down to start_cells[i] from the sensor (its echo always): near
    the sensor its neighbours in a dense fan cross the same cells (`HistogramGrid`).
    step_cells (R,): the sampling step along each ray [cells] (0.5; a scan beam 1: its cells
    are changed once per scan whichever beam samples them).
    """
    behind = -cell_m * inv_cell  # invalid reading: its far end one cell behind the sensor
    count = 0
    n_scan = 0
    prev = -1
    for i in range(len(ranges_m)):
        r = ranges_m[i]
        # Far end [cells] and its HIMM weight: the echo (+increment), or without echo (inf, or
        # beyond the maximum range) the maximum range, decremented like the cells before it.
        # NaN compares False, so it lands behind the sensor with no sample at all.
        echo = False
        if r >= 0.0:
            limit = max_range_m[i]
            if r <= limit:
                reach = r * inv_cell
                weight = increment[i]
                echo = True
            else:
                reach = limit * inv_cell
                weight = neg_decrement[i]
        else:
            reach = behind
            weight = neg_decrement[i]
        dx = dirs[0, i]
        dy = dirs[1, i]
        sx = dx * offset_cells[i] + start_x
        sy = dy * offset_cells[i] + start_y
        in_scan = scan[i] != 0
        lowest = start_cells[i] - 1e-9  # 0 for cone and narrow beams: down to the sensor
        step = step_cells[i]
        # Walking back from the far end every step (half a cell), a sample counts when its cell differs
        # from the previous sample's (a ray's cells are monotone along it: each cell once, the
        # echo's own cell never decremented); samples behind the sensor are dropped.
        for j in range(ray_lengths[i]):
            distance = reach - j * step
            # behind the sensor (and so is every later sample), or nearer in than a scan
            # beam's start (its neighbours cover those cells; its echo always counts)
            if distance < lowest and (j > 0 or distance < -1e-9):
                break
            cx = int(dx * distance + sx)  # truncation is floor: the coordinates are biased > 0
            cy = int(dy * distance + sy)
            flat = cy * n + cx
            fresh = j == 0 or flat != prev
            prev = flat
            if not fresh:
                continue
            if not rays_inside and not (bias <= cx < bias + n and bias <= cy < bias + n):
                continue
            if in_scan:
                m = mark[flat]
                if m == 0:
                    scan_buf[n_scan] = flat
                    n_scan += 1
                if j == 0 and echo:
                    if m >= 0:
                        mark[flat] = -(i + 1)
                elif m == 0:
                    mark[flat] = i + 1
                continue
            biased[flat] += weight if j == 0 else neg_decrement[i]
            idx_buf[count] = flat
            count += 1
    # The scan's cells, once each: +increment of the ray that ended in it, else -decrement.
    for k in range(n_scan):
        flat = scan_buf[k]
        m = mark[flat]
        mark[flat] = 0
        biased[flat] += increment[-m - 1] if m < 0 else neg_decrement[m - 1]
        idx_buf[count] = flat
        count += 1
    # Clamp once after all readings, so sonar and IR evidence on one cell add up first.
    for k in range(count):
        flat = idx_buf[k]
        v = biased[flat]
        if v < 0:
            biased[flat] = 0
        elif v > certainty_max:
            biased[flat] = certainty_max


@numba.njit(cache=True, nogil=True)
def _polar_density(window_flat: np.ndarray, sector_flat: np.ndarray, weight_flat: np.ndarray,
                   d_flat: np.ndarray, max_distance_m: float, n_sectors: int) -> np.ndarray:
    """h_k = sum over cells of sector k of c_ij^2 (a - b d_ij) (2.20-2.23), in flat cell order.

    window_flat: (ws * ws,) uint8 certainties; sector_flat / weight_flat / d_flat: the
    PolarHistogram tables raveled; only cells with d <= max_distance_m count (inf: all).
    Accumulates in the same order as np.bincount, skipping the zero terms: bit-identical.
    """
    pod = np.zeros(n_sectors)
    for i in range(window_flat.shape[0]):
        c = window_flat[i]
        if c != 0 and d_flat[i] <= max_distance_m:
            pod[sector_flat[i]] += float(c) * float(c) * weight_flat[i]
    return pod


@numba.njit(cache=True, nogil=True)
def _window_density_into(grid: np.ndarray, row0: int, col0: int, sector_flat: np.ndarray,
                         weight_flat: np.ndarray, d_flat: np.ndarray, max_distance_m: float,
                         window: np.ndarray, pod: np.ndarray) -> None:
    """The active window grid[row0:row0 + ws, col0:col0 + ws] into window (ws, ws) uint8 and
    its polar density (`_polar_density`, same order: bit-identical) into pod (n_sectors,),
    in one pass; both overwritten."""
    ws = window.shape[0]
    pod[:] = 0.0
    for r in range(ws):
        src = grid[row0 + r]
        dst = window[r]
        seen = 0
        for c in range(ws):  # branch-free: copy the row, note whether any cell is set
            v = src[col0 + c]
            dst[c] = v
            seen |= v
        if seen == 0:
            continue  # most rows of the window are empty
        for c in range(ws):  # the row's nonzero cells, in flat order as before
            v = dst[c]
            i = r * ws + c
            if v != 0 and d_flat[i] <= max_distance_m:
                pod[sector_flat[i]] += float(v) * float(v) * weight_flat[i]


@numba.njit(cache=True, nogil=True)
def _smooth_into(pod: np.ndarray, band_cols: np.ndarray, band_weights: np.ndarray,
                 spod: np.ndarray) -> None:
    """h'_k of (2.24) into spod (n,): row k of the circulant smoothing matrix times pod, over
    the row's nonzero entries (band_cols (n, m) ascending, band_weights (n, m)) summed in
    column order: exactly the dense row-by-row dot product, as the matrix's zeros add nothing."""
    n, m = band_cols.shape
    for k in range(n):
        total = 0.0
        for j in range(m):
            total += band_weights[k, j] * pod[band_cols[k, j]]
        spod[k] = total


@numba.njit(cache=True, nogil=True)
def _smooth(pod: np.ndarray, band_cols: np.ndarray, band_weights: np.ndarray) -> np.ndarray:
    """`_smooth_into` as a fresh (n,) array."""
    spod = np.empty(band_cols.shape[0])
    _smooth_into(pod, band_cols, band_weights, spod)
    return spod


@numba.njit(cache=True, nogil=True)
def _ray_directions(heading_rad: float, axes2_rad: np.ndarray, body_dirs: np.ndarray,
                    scan: np.ndarray) -> np.ndarray:
    """(2, R) x and y components of the sensor axes at heading_rad.

    Cone and narrow beams: cos(heading_rad + axes2_rad) (HistogramGrid._axes2_rad holds the
    axis angles and the same minus pi/2, so one cos gives the sine too). libm's cos, element by
    element: the same bits as numpy's float64 cos on this machine (0 of 2e6 random angles
    differ), where it does not use a SIMD cos. Scan beams (scan[i] != 0, a thousand of them):
    their body-frame (cos, sin) body_dirs (2, R) rotated by the heading, two cosines in all."""
    dirs = np.empty(axes2_rad.shape)
    c = s = 0.0
    rotated = False
    for i in range(axes2_rad.shape[1]):
        if scan[i] != 0:
            if not rotated:  # the heading's cos and sin, once, for a suite with a scan
                c = math.cos(heading_rad)
                s = math.sin(heading_rad)
                rotated = True
            ca = body_dirs[0, i]
            sa = body_dirs[1, i]
            dirs[0, i] = ca * c - sa * s
            dirs[1, i] = sa * c + ca * s
        else:
            dirs[0, i] = math.cos(heading_rad + axes2_rad[0, i])
            dirs[1, i] = math.cos(heading_rad + axes2_rad[1, i])
    return dirs


@numba.njit(cache=True, nogil=True)
def _himm_window_density(biased: np.ndarray, ranges_m: np.ndarray, heading_rad: float,
                         axes2_rad: np.ndarray, start_x: float, start_y: float, row0: int,
                         col0: int, max_distance_m: float, idx_buf: np.ndarray,
                         ray_floats: np.ndarray,
                         ray_ints: np.ndarray, grid_floats: np.ndarray, grid_ints: np.ndarray,
                         mark: np.ndarray, scan_buf: np.ndarray,
                         sector_flat: np.ndarray, weight_d_flat: np.ndarray,
                         band_cols: np.ndarray, band_weights: np.ndarray, threshold: float,
                         window: np.ndarray, pod: np.ndarray, spod: np.ndarray,
                         binary: np.ndarray) -> None:
    """`_himm_update`, `_window_density_into` and `_smooth_into` in one dispatch (the
    navigator's step), into window (ws, ws) uint8, pod (n,), spod (n,) and binary (n,) bool =
    spod > threshold. The caller passes fresh arrays: they are kept as the step's telemetry,
    and a kernel's returned array costs its dispatch ~0.5 us to box, twice an np.empty.

    The constant tables come packed (each argument costs the dispatch ~40 ns): ray_floats (6,
    R) rows max range [m], sensor offset [cells], scan start [cells], body-frame cos and sin of
    the axis, sampling step [cells]; ray_ints (4, R) int64 rows increment, -decrement, samples per ray, scan flag;
    grid_floats (inv_cell, cell_m); grid_ints (n, bias, rays_inside, certainty_max, ws, bias_flat), the
    grid being the (n, n) view of `biased` from bias_flat; weight_d_flat (2, ws * ws) rows
    weight and d of the PolarHistogram tables; heading_rad and axes2_rad: see
    `_ray_directions`. The other arguments as `_himm_update`.
    """
    dirs = _ray_directions(heading_rad, axes2_rad, ray_floats[3:5], ray_ints[3])
    n, bias, rays_inside, certainty_max, bias_flat = (
        grid_ints[0], grid_ints[1], grid_ints[2] != 0, grid_ints[3], grid_ints[5])
    _himm_update(biased, ranges_m, dirs, start_x, start_y, ray_floats[1], grid_floats[0],
                 grid_floats[1], ray_floats[0], ray_ints[0], ray_ints[1], ray_ints[2], n, bias,
                 rays_inside, certainty_max, idx_buf, ray_floats[2], ray_ints[3], mark,
                 scan_buf, ray_floats[5])
    grid = biased[bias_flat:].reshape((n, n))
    _window_density_into(grid, row0, col0, sector_flat, weight_d_flat[0], weight_d_flat[1],
                         max_distance_m, window, pod)
    _smooth_into(pod, band_cols, band_weights, spod)
    for k in range(spod.shape[0]):
        binary[k] = spod[k] > threshold


@numba.njit(cache=True, nogil=True)
def _wedge_sums(window_flat: np.ndarray, by_d_index: np.ndarray, count: int,
                by_d_table: np.ndarray, shift_rad: float, density: np.ndarray,
                nearest_m: np.ndarray) -> None:
    """Density and nearest distance of the 8 robot-relative wedges of paper 3.1, in place.

    Over the first `count` cells by distance (those inside the radius), each of nonzero
    certainty c adds m = c^2 (a - b d) to its wedge and lowers the wedge's nearest distance.
    by_d_table: (3, M) beta, weight, d of the cells in distance order; shift_rad: heading - pi,
    so u = beta - shift lies in [0, 4 pi): bins of 22.5 deg folded modulo 16, bins 4..11 being
    wedges 0..7 (see PolarHistogram.wedges). density (8,) and nearest_m (8,) are overwritten.
    """
    for w in range(N_WEDGES):
        density[w] = 0.0
        nearest_m[w] = math.inf
    for k in range(count):
        c = window_flat[by_d_index[k]]
        if c == 0:
            continue
        u = by_d_table[0, k] - shift_rad
        wedge = (int(u / WEDGE_RAD) & 15) - 4  # truncation is floor: u >= 0
        if 0 <= wedge < N_WEDGES:
            density[wedge] += float(c) * float(c) * by_d_table[1, k]
            d = by_d_table[2, k]
            if d < nearest_m[wedge]:
                nearest_m[wedge] = d


@numba.njit(cache=True, nogil=True)
def _free_path(window_flat: np.ndarray, dx_flat: np.ndarray, dy_flat: np.ndarray,
               cos_h: float, sin_h: float, half_width_m: float, min_certainty: float) -> float:
    """Free straight path [m] along the heading (see PolarHistogram.free_path_m).

    Every cell of certainty >= min_certainty at (forward, lateral) = R(-heading) (dx, dy) with
    |lateral| < half_width and forward > 0 stops the body at forward - sqrt(hw^2 - lateral^2);
    the nearest such stop, floored at 0, or inf when there is none.
    """
    hw2 = half_width_m * half_width_m
    best = math.inf
    for i in range(window_flat.shape[0]):
        if not window_flat[i] >= min_certainty:  # (written so that a NaN cell is free)
            continue
        dx = dx_flat[i]
        dy = dy_flat[i]
        forward = cos_h * dx + sin_h * dy
        lateral = -sin_h * dx + cos_h * dy
        if abs(lateral) < half_width_m and forward > 0.0:
            touch = forward - math.sqrt(hw2 - lateral * lateral)
            if touch < best:
                best = touch
    return max(best, 0.0)


@numba.njit(cache=True, nogil=True)
def _wedges_and_free_path(window_flat: np.ndarray, by_d_index: np.ndarray, count: int,
                          by_d_table: np.ndarray, shift_rad: float, density: np.ndarray,
                          nearest_m: np.ndarray, dx_flat: np.ndarray, dy_flat: np.ndarray,
                          cos_h: float, sin_h: float, half_width_m: float,
                          min_certainty: float) -> float:
    """`_wedge_sums` (in place) and `_free_path` (returned) in one dispatch: a method needs
    both every step."""
    _wedge_sums(window_flat, by_d_index, count, by_d_table, shift_rad, density, nearest_m)
    return _free_path(window_flat, dx_flat, dy_flat, cos_h, sin_h, half_width_m, min_certainty)


@numba.njit(cache=True, nogil=True)
def _wedge_inputs(window_flat: np.ndarray, by_d_index: np.ndarray, count: int,
                  by_d_table: np.ndarray, heading_rad: float, dx_flat: np.ndarray,
                  dy_flat: np.ndarray, half_width_m: float, min_certainty: float,
                  threshold: float, depth_m: float, human_right: float, human_left: float,
                  radius_m: float, r0_m: float, ahead_floor: float, side_floor: float,
                  inputs: np.ndarray, sector_bits: np.ndarray) -> tuple[int, int, float, float]:
    """`_wedges_and_free_path`, then nav.steering.wedge_steering_inputs on its wedges, in one
    dispatch: (raw bits mask, kept bits mask, proximity factor, free path [m]). The wedge
    shift (`_wedge_shift_rad`) and cos / sin of the heading are computed here, the same
    operations (Python's float %, libm's cos and sin as math's)."""
    shift_rad = ((heading_rad + math.pi) % TWO_PI - math.pi) - math.pi
    cos_h = math.cos(heading_rad)
    sin_h = math.sin(heading_rad)
    density = np.empty(N_WEDGES)
    nearest_m = np.empty(N_WEDGES)
    free_m = _wedges_and_free_path(window_flat, by_d_index, count, by_d_table, shift_rad,
                                   density, nearest_m, dx_flat, dy_flat, cos_h, sin_h,
                                   half_width_m, min_certainty)
    raw_mask, kept_mask, proximity = wedge_steering_inputs(
        density, nearest_m, threshold, depth_m, human_right, human_left, radius_m, r0_m,
        ahead_floor, side_floor, inputs, sector_bits)
    return raw_mask, kept_mask, proximity, free_m


@numba.njit(cache=True, nogil=True)
def _wedge_inputs_valley(window_flat: np.ndarray, by_d_index: np.ndarray, count: int,
                         by_d_table: np.ndarray, heading_rad: float, dx_flat: np.ndarray,
                         dy_flat: np.ndarray, half_width_m: float, min_certainty: float,
                         threshold: float, depth_m: float, human_right: float,
                         human_left: float, radius_m: float, r0_m: float, ahead_floor: float,
                         side_floor: float, inputs: np.ndarray, sector_bits: np.ndarray,
                         occupied: np.ndarray, angle_rad: float, alpha_rad: float,
                         wide_sectors: int) -> tuple[int, int, float, float, float]:
    """`_wedge_inputs` and `_valley_centre` (of occupied, angle_rad, alpha_rad, wide_sectors) in
    one dispatch: the paper method's wedges and AGPM's free direction every step. Returns
    `_wedge_inputs`' four values and the valley centre (NaN: every sector occupied)."""
    raw_mask, kept_mask, proximity, free_m = _wedge_inputs(
        window_flat, by_d_index, count, by_d_table, heading_rad, dx_flat, dy_flat,
        half_width_m, min_certainty, threshold, depth_m, human_right, human_left, radius_m,
        r0_m, ahead_floor, side_floor, inputs, sector_bits)
    centre = _valley_centre(occupied, angle_rad, alpha_rad, wide_sectors)
    return raw_mask, kept_mask, proximity, free_m, centre


@numba.njit(cache=True, nogil=True)
def _select_valley(occupied: np.ndarray, target: int, wide_sectors: int) -> int:
    """`select_valley`'s rule on a (n,) bool array (True = occupied); -1 when every sector is
    occupied. The free sector nearest the target is found by walking outward one step at a
    time, the counter-clockwise side first, so a tie goes counter-clockwise (as the direct
    search over all free sectors by circular distance does)."""
    n = occupied.shape[0]
    if not occupied[target]:
        return target
    near = -1
    direction = 0
    for step in range(1, n // 2 + 1):  # counter-clockwise side first: ties go CCW
        if not occupied[(target + step) % n]:
            near, direction = (target + step) % n, 1
            break
        if not occupied[(target - step) % n]:
            near, direction = (target - step) % n, -1
            break
    if near < 0:
        return -1
    width = 0
    while width < n and not occupied[(near + direction * width) % n]:
        width += 1
    if width > wide_sectors:
        return (near + direction * (wide_sectors // 2)) % n
    return (near + direction * ((width - 1) // 2)) % n


@numba.njit(cache=True, nogil=True)
def _valley_centre(occupied: np.ndarray, angle_rad: float, alpha_rad: float,
                   wide_sectors: int) -> float:
    """Centre [rad, in [0, 2 pi)] of the sector `_select_valley` picks for the target sector
    holding angle_rad (PolarHistogram.sector_of / sector_centre_rad, same operations); NaN
    when every sector is occupied."""
    n = occupied.shape[0]
    chosen = _select_valley(occupied, int((angle_rad % TWO_PI) / alpha_rad) % n, wide_sectors)
    return math.nan if chosen < 0 else (chosen + 0.5) * alpha_rad
