"""The compiled loops of the world (sim/world.py holds the geometry objects and the query API).

numba kernels (`@njit(cache=True)`, no fastmath): the sensor fan placed at the pose, the
per-sensor segment and circle pre-selection, the ray-segment/ray-circle cast with the nearest
echo per sensor and the range noise model (`range_readings`), the PIR detectors' candidate
and lines of sight (`_pir_flags_kernel`, `_line_of_sight_m`), and the clearance queries
(segment distance, inside-solid test, circles, the bucket searches). One file, because a kernel that calls
another must: numba's cache does not see an edit to a callee in another module. Each is checked
against a plain reference in tests/sim/test_sim_kernels.py, test_world_fast.py,
test_fan_segments.py, test_cast_sparse_sums.py, test_clearance_fast.py and
test_circle_index.py.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.core import types
from numba.extending import intrinsic


@intrinsic
def _fma(typingctx, a, b, c):
    """a * b + c rounded once (LLVM's llvm.fma.f64), as an FMA instruction computes it."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)

    return sig, codegen


@numba.njit(cache=True, nogil=True)
def _place_fan(body: np.ndarray, x_rel_m: float, y_rel_m: float, cos_h: float,
               sin_h: float) -> np.ndarray:
    """World ray columns (6, N) of a `RayFan` at a pose: place (6, 6) @ body (6, N), the
    placement matrix of `World.cast_fan` (pose relative to the window's reference point).

    Each entry is what numpy's matmul (OpenBLAS's FMA kernel) computed before this kernel
    existed, so the rays, hence every sensor reading, stay bit-identical to it: the chain
    acc = fma(place[i, k], body[k, j], acc), k = 0..5, from acc = +0. Its terms with a zero
    placement entry are dropped: the accumulator of such a chain is never -0 (x + y is -0 only
    for x = y = -0), so fma(0, b, acc) = acc exactly; fma(a, b, +0) = 0.0 + a * b and
    fma(1, b, acc) = acc + b.
    """
    c, s, xr, yr = cos_h, sin_h, x_rel_m, y_rel_m
    q_cos, q_sin = c * yr - s * xr, -(s * yr + c * xr)  # cross(d, o) = cross(R u, p) + ...
    n = body.shape[1]
    ray = np.empty((6, n))
    for j in range(n):
        mx, my, ux, uy = body[1, j], body[2, j], body[3, j], body[4, j]
        ray[0, j] = 1.0
        ray[1, j] = _fma(-s, my, _fma(c, mx, xr + 0.0))  # ox = x + c mx - s my
        ray[2, j] = _fma(c, my, _fma(s, mx, yr + 0.0))  # oy = y + s mx + c my
        ray[3, j] = _fma(-s, uy, 0.0 + c * ux)  # dx
        ray[4, j] = _fma(c, uy, 0.0 + s * ux)  # dy
        ray[5, j] = _fma(q_sin, uy, 0.0 + q_cos * ux) + body[5, j]  # ... + cross(u, m)
    return ray


@numba.njit(cache=True, nogil=True)
def _sensor_boxes(body: np.ndarray, sensor_of_ray: np.ndarray, sensor_axis: np.ndarray,
                  max_range_m: float) -> np.ndarray:
    """(S, 4) [f_lo, f_hi, l_lo, l_hi] [m] per sensor of a fan: the box, in the sensor's frame
    (forward along its axis sensor_axis[g] = (cos, sin) in the body frame, and left of it), of
    its rays' segments m + t u, 0 <= t <= max_range_m, grown by a rounding margin."""
    n_sensor = sensor_axis.shape[0]
    margin = 1e-6 * (1.0 + max_range_m)  # far above the rounding of any term here
    box = np.empty((n_sensor, 4))
    box[:, 0] = box[:, 2] = np.inf
    box[:, 1] = box[:, 3] = -np.inf
    for j in range(body.shape[1]):
        g = sensor_of_ray[j]
        ca, sa = sensor_axis[g, 0], sensor_axis[g, 1]
        mx, my, ux, uy = body[1, j], body[2, j], body[3, j], body[4, j]
        for px, py in ((mx, my), (mx + max_range_m * ux, my + max_range_m * uy)):
            f, lat = px * ca + py * sa, py * ca - px * sa
            box[g, 0], box[g, 1] = min(box[g, 0], f), max(box[g, 1], f)
            box[g, 2], box[g, 3] = min(box[g, 2], lat), max(box[g, 3], lat)
    box[:, 0] -= margin
    box[:, 2] -= margin
    box[:, 1] += margin
    box[:, 3] += margin
    return box


@numba.njit(cache=True, nogil=True)
def _box_reach2(box: np.ndarray) -> tuple[float, np.ndarray]:
    """Squared distances [m^2] from the centre beyond which nothing meets the sensor boxes
    (S, 4) [f_lo, f_hi, l_lo, l_hi]: (all boxes, (S,) each box), from each box's farthest
    corner plus 1e-6 m (far above the rounding of the distances compared with them)."""
    n_sensor = box.shape[0]
    each = np.empty(n_sensor)
    reach = 0.0
    for g in range(n_sensor):
        f = max(abs(box[g, 0]), abs(box[g, 1]))
        lat = max(abs(box[g, 2]), abs(box[g, 3]))
        r = np.sqrt(f * f + lat * lat) + 1e-6
        each[g] = r * r
        reach = max(reach, r)
    return reach * reach, each


@numba.njit(cache=True, nogil=True)
def _fan_segments(seg_rel: np.ndarray, sensor_axis: np.ndarray, sensor_box: np.ndarray,
                  x_rel_m: float, y_rel_m: float, cos_h: float,
                  sin_h: float) -> tuple[np.ndarray, np.ndarray]:
    """Per sensor of a fan placed at the pose, the window's segments its rays could hit within
    the range of sensor_box (`_sensor_boxes`): (cand (S, K) indices, increasing, the first
    count[g] of row g valid; count (S,)). The others are ruled out exactly, without casting.

    Every point o + t d, 0 <= t <= max_range_m, of a ray of sensor g lies in its box. A segment
    with both endpoints beyond the same side of that box misses every such ray within range
    (Cohen-Sutherland trivial reject); so does a segment farther from the centre than every
    box's farthest corner (one test for all sensors, first), or than the sensor's own; a hit farther than max_range_m
    reads as no hit anyway, so dropping it changes no distance. seg_rel: (K, 4) [x0, y0, ex, ey] relative to the
    window's reference point, like (x_rel_m, y_rel_m).
    """
    reach2, sensor_reach2 = _box_reach2(sensor_box)
    return _fan_segments_from(seg_rel, sensor_box, reach2, sensor_reach2,
                              _world_axes(sensor_axis, cos_h, sin_h), x_rel_m, y_rel_m)


@numba.njit(cache=True, nogil=True)
def _world_axes(sensor_axis: np.ndarray, cos_h: float, sin_h: float) -> np.ndarray:
    """(S, 2) each sensor's axis in the world frame: the heading's rotation of its body-frame
    axis sensor_axis (S, 2)."""
    n_sensor = sensor_axis.shape[0]
    axis = np.empty((n_sensor, 2))
    for g in range(n_sensor):
        axis[g, 0] = cos_h * sensor_axis[g, 0] - sin_h * sensor_axis[g, 1]
        axis[g, 1] = sin_h * sensor_axis[g, 0] + cos_h * sensor_axis[g, 1]
    return axis


@numba.njit(cache=True, nogil=True)
def _fan_segments_from(seg_rel: np.ndarray, sensor_box: np.ndarray, reach2: float,
                       sensor_reach2: np.ndarray, axis: np.ndarray, x_rel_m: float,
                       y_rel_m: float) -> tuple[np.ndarray, np.ndarray]:
    """`_fan_segments` given the boxes' `_box_reach2` and the sensors' `_world_axes` (computed
    once per fan cast for its segments, circles and discs)."""
    n_sensor = axis.shape[0]
    box = sensor_box
    k_seg = seg_rel.shape[0]
    cand = np.empty((n_sensor, k_seg), dtype=np.int64)
    count = np.zeros(n_sensor, dtype=np.int64)
    # every box lies within `reach` of the centre (its farthest corner), so a segment farther
    # than that from the centre misses every sensor's box: one test instead of one per sensor;
    # the same per sensor (its own corner) before its box test: short-range sensors skip most
    for k in range(k_seg):  # segment-major: row g of cand still fills in increasing k
        wx, wy = seg_rel[k, 0] - x_rel_m, seg_rel[k, 1] - y_rel_m  # endpoints from centre
        ex, ey = seg_rel[k, 2], seg_rel[k, 3]
        len2 = ex * ex + ey * ey
        u = 0.0 if len2 == 0.0 else min(max(-(wx * ex + wy * ey) / len2, 0.0), 1.0)
        px, py = wx + u * ex, wy + u * ey  # the segment's point nearest the centre
        d2 = px * px + py * py
        if d2 > reach2:
            continue
        vx, vy = wx + ex, wy + ey
        for g in range(n_sensor):
            if d2 > sensor_reach2[g]:
                continue
            ca, sa = axis[g, 0], axis[g, 1]
            f0, f1 = wx * ca + wy * sa, vx * ca + vy * sa  # rotated into the sensor's frame
            if (f0 < box[g, 0] and f1 < box[g, 0]) or (f0 > box[g, 1] and f1 > box[g, 1]):
                continue
            l0, l1 = wy * ca - wx * sa, vy * ca - vx * sa
            if (l0 < box[g, 2] and l1 < box[g, 2]) or (l0 > box[g, 3] and l1 > box[g, 3]):
                continue
            cand[g, count[g]] = k
            count[g] += 1
    return cand, count


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _segment_hit(ray_mat: np.ndarray, k_seg: int, k: int, ray: np.ndarray, n: int,
                 best: float, best_j: int) -> tuple[float, int]:
    """(best, best_j) after testing ray n against segment k of `_cast_kernel`: the four
    blocks cross(w, e), cross(w, d), cross(d, e) - cross(w, d), cross(d, e), each the sum over
    the 6 ray features in order (t = block 0 / block 3, s = block 1 / block 3, 1 - s = block 2 /
    block 3); a hit is min(t, s, 1 - s) >= 0 (NaN, a parallel ray, compares False: no hit),
    kept when strictly nearer.

    The sums skip the features whose `_Window` matrix entry is always +0 (block 0: f >= 3;
    blocks 1 and 2: f < 3; block 3: f = 0, 1, 2, 5) and keep the others' order, bit for bit
    the full six-term sums: a sum from +0 is never -0 (round to nearest gives -0 only for
    -0 + -0), and adding a +-0 term (+0 * x) to a partial sum that is nonzero or +0 leaves
    it unchanged."""
    rs = 3 * k_seg + k
    p0 = ((0.0 + ray_mat[k, 0] * ray[0, n]) + ray_mat[k, 1] * ray[1, n]) \
        + ray_mat[k, 2] * ray[2, n]
    p3 = (0.0 + ray_mat[rs, 3] * ray[3, n]) + ray_mat[rs, 4] * ray[4, n]
    t = p0 / p3
    if not (t >= 0.0 and t < best):  # s and 1 - s only for a t that could win
        return best, best_j
    r1, r2 = k_seg + k, 2 * k_seg + k
    p1 = ((0.0 + ray_mat[r1, 3] * ray[3, n]) + ray_mat[r1, 4] * ray[4, n]) \
        + ray_mat[r1, 5] * ray[5, n]
    p2 = ((0.0 + ray_mat[r2, 3] * ray[3, n]) + ray_mat[r2, 4] * ray[4, n]) \
        + ray_mat[r2, 5] * ray[5, n]
    if p1 / p3 >= 0.0 and p2 / p3 >= 0.0:
        return t, k
    return best, best_j


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _circle_hit(cx: float, cy: float, cr: float, ox: float, oy: float, dx: float, dy: float,
                best_c: float, cos_c: float) -> tuple[float, float]:
    """(best_c, cos_c) after testing the ray o + t d (|d| = 1) against the circle (cx, cy, cr):
    the nearest root t = -b - sqrt(b^2 - cc) >= 0 with f = o - c, b = f . d,
    cc = |f|^2 - cr^2; a ray starting inside (cc <= 0) hits at 0, head-on (cos 1); kept when
    strictly nearer, with cos(incidence) = sqrt(b^2 - cc) / cr.

    Outside the circle (cc > 0) a ray with b >= 0 points away from it: then sqrt(b^2 - cc)
    is NaN (b = 0) or below b, so t < 0 (or NaN) and the test would reject it; it is rejected
    before the square root. Every other case is the plain formula's arithmetic, bit for bit."""
    fx = ox - cx  # circle centre -> ray origin
    fy = oy - cy
    b = fx * dx + fy * dy
    cc = fx * fx + fy * fy - cr * cr
    if cc <= 0.0:
        if 0.0 < best_c:
            return 0.0, 1.0
        return best_c, cos_c
    if b >= 0.0:
        return best_c, cos_c
    root = np.sqrt(b * b - cc)  # NaN: the ray's line misses the circle
    tc = -b - root
    if tc >= 0.0 and tc < best_c:
        return tc, root / cr
    return best_c, cos_c


@numba.njit(cache=True, nogil=True, error_model="numpy")  # IEEE division: x / 0 = inf or nan
def _cast_select_kernel(ray_mat: np.ndarray, seg_len: np.ndarray, cand: np.ndarray,
                        count: np.ndarray, group_of_ray: np.ndarray, ray: np.ndarray,
                        circ: np.ndarray, circ_cand: np.ndarray, circ_count: np.ndarray,
                        discs: np.ndarray, disc_cand: np.ndarray, disc_count: np.ndarray,
                        ref_x: float, ref_y: float, max_range_m: float,
                        want_incidence: bool) -> tuple[np.ndarray, np.ndarray]:
    """Nearest hit of every ray among a window's segments and circles (see `_Window`).

    ray_mat: (4K, 6) segment blocks; seg_len: (K,) [m]; the segments ray n tests: the first
    count[g] of row g = group_of_ray[n] of cand (G, K) (increasing indices; every segment, or
    those `_fan_segments` could not rule out); ray: (6, N) ray columns
    [1, ox, oy, dx, dy, cross(d, o)]; circ: (C, 3) [x, y, r], of which ray n tests the first
    circ_count[g] of row g of circ_cand (G, C) (increasing; every circle, or those
    `_fan_circles` could not rule out); rays, segments and circles relative to the window's
    reference point (ref_x, ref_y) [m]. discs: (H, 3) [x, y, r] the dynamic circles (the
    humans) in WORLD coordinates, tested after circ as if appended to it: ray n tests the
    first disc_count[g] of row g of disc_cand (G, H) (increasing; every disc, or those
    `_fan_circles` could not rule out).
    Returns distances (N,) [m] (inf: nothing within max_range_m) and cos(incidence) (N,) (nan
    where no segment or circle was hit; only when want_incidence).
    """
    k_seg = seg_len.shape[0]
    n_ray = ray.shape[1]
    n_circ = circ.shape[0]
    n_disc = discs.shape[0]
    best_out = np.empty(n_ray)
    cos_out = np.full(n_ray, np.nan)
    for n in range(n_ray):
        best = np.inf
        best_j = 0  # the first minimum, as argmin picks it (segment 0 when none is hit)
        g = group_of_ray[n]
        if count[g] == k_seg:  # every segment: a plain range lets the compiler drop the
            for k in range(k_seg):  # negative-index handling of each row access
                best, best_j = _segment_hit(ray_mat, k_seg, k, ray, n, best, best_j)
        else:
            for kk in range(count[g]):
                best, best_j = _segment_hit(ray_mat, k_seg, cand[g, kk], ray, n, best, best_j)
        if want_incidence and k_seg > 0:
            p3 = 0.0
            for f in range(6):
                p3 += ray_mat[3 * k_seg + best_j, f] * ray[f, n]
            cos_out[n] = abs(p3) / seg_len[best_j]
        ox, oy, dx, dy = ray[1, n], ray[2, n], ray[3, n], ray[4, n]
        best_c = np.inf
        cos_c = np.nan
        if circ_count[g] == n_circ:
            for c in range(n_circ):
                best_c, cos_c = _circle_hit(circ[c, 0], circ[c, 1], circ[c, 2], ox, oy, dx, dy,
                                            best_c, cos_c)
        else:
            for cc in range(circ_count[g]):
                c = circ_cand[g, cc]
                best_c, cos_c = _circle_hit(circ[c, 0], circ[c, 1], circ[c, 2], ox, oy, dx, dy,
                                            best_c, cos_c)
        if disc_count[g] == n_disc:
            for h in range(n_disc):  # the humans: a disc moved into the window's frame
                best_c, cos_c = _circle_hit(discs[h, 0] - ref_x, discs[h, 1] - ref_y,
                                            discs[h, 2], ox, oy, dx, dy, best_c, cos_c)
        else:
            for hh in range(disc_count[g]):
                h = disc_cand[g, hh]
                best_c, cos_c = _circle_hit(discs[h, 0] - ref_x, discs[h, 1] - ref_y,
                                            discs[h, 2], ox, oy, dx, dy, best_c, cos_c)
        if best_c < best:
            best = best_c
            cos_out[n] = cos_c
        best_out[n] = np.inf if best > max_range_m else best
    return best_out, cos_out


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _cast_kernel(ray_mat: np.ndarray, seg_len: np.ndarray, cand: np.ndarray, count: np.ndarray,
                 group_of_ray: np.ndarray, ray: np.ndarray, circ: np.ndarray, discs: np.ndarray,
                 ref_x: float, ref_y: float, max_range_m: float,
                 want_incidence: bool) -> tuple[np.ndarray, np.ndarray]:
    """`_cast_select_kernel` with every ray testing every circle of circ (C, 3) and every
    disc of discs (H, 3)."""
    n_group, n_circ, n_disc = cand.shape[0], circ.shape[0], discs.shape[0]
    circ_cand = np.empty((n_group, n_circ), dtype=np.int64)
    disc_cand = np.empty((n_group, n_disc), dtype=np.int64)
    for g in range(n_group):
        for c in range(n_circ):
            circ_cand[g, c] = c
        for h in range(n_disc):
            disc_cand[g, h] = h
    circ_count = np.full(n_group, n_circ, dtype=np.int64)
    disc_count = np.full(n_group, n_disc, dtype=np.int64)
    return _cast_select_kernel(ray_mat, seg_len, cand, count, group_of_ray, ray, circ,
                               circ_cand, circ_count, discs, disc_cand, disc_count, ref_x,
                               ref_y, max_range_m, want_incidence)


@numba.njit(cache=True, nogil=True)
def _fan_circles(circ: np.ndarray, sensor_axis: np.ndarray, sensor_box: np.ndarray,
                 x_rel_m: float, y_rel_m: float, cos_h: float,
                 sin_h: float) -> tuple[np.ndarray, np.ndarray]:
    """`_fan_segments` for the window's circles (C, 3) [x, y, r] (relative to its reference
    point): per sensor (cand (S, C) indices, increasing, the first count[g] of row g valid;
    count (S,)), ruling out exactly the circles none of the sensor's rays can reach within
    range: a circle farther than every box's farthest corner from the centre (one test for
    all sensors, then one per sensor with its own box's corner), or whose box in the sensor's frame, centre +- r, lies beyond one side of
    the sensor's box. A ray starting inside a circle starts inside the box too, so that
    circle (hit at 0) is kept."""
    reach2, sensor_reach2 = _box_reach2(sensor_box)
    return _fan_circles_from(circ, sensor_box, np.sqrt(reach2), np.sqrt(sensor_reach2),
                             _world_axes(sensor_axis, cos_h, sin_h), x_rel_m, y_rel_m)


@numba.njit(cache=True, nogil=True)
def _fan_circles_from(circ: np.ndarray, sensor_box: np.ndarray, reach: float,
                      sensor_reach: np.ndarray, axis: np.ndarray, x_rel_m: float,
                      y_rel_m: float) -> tuple[np.ndarray, np.ndarray]:
    """`_fan_circles` given the square roots of the boxes' `_box_reach2` and the sensors'
    `_world_axes` (computed once per fan cast)."""
    n_sensor = axis.shape[0]
    box = sensor_box
    n_circ = circ.shape[0]
    cand = np.empty((n_sensor, n_circ), dtype=np.int64)
    count = np.zeros(n_sensor, dtype=np.int64)
    for c in range(n_circ):  # circle-major: row g of cand still fills in increasing c
        wx, wy, r = circ[c, 0] - x_rel_m, circ[c, 1] - y_rel_m, circ[c, 2]
        far = reach + r
        d2 = wx * wx + wy * wy
        if d2 > far * far:
            continue
        for g in range(n_sensor):
            far = sensor_reach[g] + r
            if d2 > far * far:
                continue
            ca, sa = axis[g, 0], axis[g, 1]
            f = wx * ca + wy * sa  # the centre in the sensor's frame
            if f + r < box[g, 0] or f - r > box[g, 1]:
                continue
            lat = wy * ca - wx * sa
            if lat + r < box[g, 2] or lat - r > box[g, 3]:
                continue
            cand[g, count[g]] = c
            count[g] += 1
    return cand, count


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _cast_fan_kernel(ray_mat: np.ndarray, seg_len: np.ndarray, seg_rel: np.ndarray,
                     circ: np.ndarray, discs: np.ndarray, ref_x: float, ref_y: float,
                     body: np.ndarray, sensor_of_ray: np.ndarray, sensor_axis: np.ndarray,
                     sensor_box: np.ndarray, x_m: float, y_m: float, cos_h: float,
                     sin_h: float, max_range_m: float, want_incidence: bool) -> tuple[np.ndarray, np.ndarray]:
    """`World.cast_fan` in one call: place the fan (`RayFan` arrays; sensor_box: its
    `_sensor_boxes` for max_range_m) at the pose (x_m, y_m) [m] world, heading (cos_h, sin_h)
    (`_place_fan`), rule out segments, circles and the humans' discs per sensor
    (`_fan_segments`, `_fan_circles`), cast (`_cast_select_kernel`).

    The discs (world coordinates) are ruled out in the world frame, around (x_m, y_m): the
    same test as the window's circles, whose 1e-6 m margins lie far above the rounding
    difference of the two frames; most of a crowd lies beyond every sensor's reach."""
    x_rel, y_rel = x_m - ref_x, y_m - ref_y
    ray = _place_fan(body, x_rel, y_rel, cos_h, sin_h)
    # what the three pre-selections share (`_fan_segments`, `_fan_circles` each compute it):
    # the boxes' reach and the sensors' world axes, once
    reach2, sensor_reach2 = _box_reach2(sensor_box)
    reach, sensor_reach = np.sqrt(reach2), np.sqrt(sensor_reach2)
    axis = _world_axes(sensor_axis, cos_h, sin_h)
    cand, count = _fan_segments_from(seg_rel, sensor_box, reach2, sensor_reach2, axis, x_rel,
                                     y_rel)
    circ_cand, circ_count = _fan_circles_from(circ, sensor_box, reach, sensor_reach, axis,
                                              x_rel, y_rel)
    disc_cand, disc_count = _fan_circles_from(discs, sensor_box, reach, sensor_reach, axis,
                                              x_m, y_m)
    return _cast_select_kernel(ray_mat, seg_len, cand, count, sensor_of_ray, ray, circ,
                               circ_cand, circ_count, discs, disc_cand, disc_count, ref_x,
                               ref_y, max_range_m, want_incidence)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _fan_nearest_kernel(ray_mat: np.ndarray, seg_len: np.ndarray, seg_rel: np.ndarray,
                        circ: np.ndarray, discs: np.ndarray, ref_x: float, ref_y: float,
                        body: np.ndarray, sensor_of_ray: np.ndarray, sensor_axis: np.ndarray,
                        sensor_box: np.ndarray, x_m: float, y_m: float, cos_h: float,
                        sin_h: float, max_range_m: float) -> np.ndarray:
    """Nearest echo [m] of each sensor (inf: none within range): the minimum of the
    `_cast_fan_kernel` distances over the rays of that sensor (sensor_of_ray (N,))."""
    dist, _cos = _cast_fan_kernel(ray_mat, seg_len, seg_rel, circ, discs, ref_x, ref_y, body,
                                  sensor_of_ray, sensor_axis, sensor_box, x_m, y_m, cos_h,
                                  sin_h, max_range_m, False)
    out = np.full(sensor_axis.shape[0], np.inf)
    for j in range(dist.shape[0]):
        g = sensor_of_ray[j]
        out[g] = min(out[g], dist[j])
    return out


@numba.njit(cache=True, nogil=True)
def range_readings(true_m: np.ndarray, noise: np.ndarray, model: np.ndarray) -> np.ndarray:
    """The range sensors' reading model (sim.sensors.RangeSensors; compiled here, next to the
    fan cast it follows in `_fan_readings_kernel`, because numba's cache cannot see changes
    in another file): readings (R,) [m] from true ranges (R,) [m], standard normal draws (R,)
    and per reading [sigma_m, rel, min_m, max_m] (R, 4): v = true + z * (sigma + rel * true),
    the minimum if below it, inf (no echo) if above the maximum. An infinite true range gives
    inf or NaN there, both fail `<= max` and read as no echo."""
    out = np.empty(true_m.shape[0])
    range_readings_into(true_m, noise, model, out)
    return out


@numba.njit(cache=True, nogil=True)
def range_readings_into(true_m: np.ndarray, noise: np.ndarray, model: np.ndarray,
                        out: np.ndarray) -> None:
    """`range_readings` into out (R,)."""
    for r in range(true_m.shape[0]):
        true = true_m[r]
        v = true + noise[r] * (model[r, 0] + model[r, 1] * true)
        lo = model[r, 2]
        out[r] = (v if v > lo else lo) if v <= model[r, 3] else np.inf


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _fan_readings_kernel(ray_mat: np.ndarray, seg_len: np.ndarray, seg_rel: np.ndarray,
                         circ: np.ndarray, discs: np.ndarray, ref_x: float, ref_y: float,
                         body: np.ndarray, sensor_of_ray: np.ndarray, sensor_axis: np.ndarray,
                         sensor_box: np.ndarray, x_m: float, y_m: float, cos_h: float,
                         sin_h: float, max_range_m: float, noise: np.ndarray,
                         model: np.ndarray) -> np.ndarray:
    """`range_readings` of the `_fan_nearest_kernel` echoes, in one call."""
    out = np.empty(sensor_axis.shape[0])
    _fan_readings_into(ray_mat, seg_len, seg_rel, circ, discs, ref_x, ref_y, body,
                       sensor_of_ray, sensor_axis, sensor_box, x_m, y_m, cos_h, sin_h,
                       max_range_m, noise, model, out)
    return out


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _fan_readings_into(ray_mat: np.ndarray, seg_len: np.ndarray, seg_rel: np.ndarray,
                       circ: np.ndarray, discs: np.ndarray, ref_x: float, ref_y: float,
                       body: np.ndarray, sensor_of_ray: np.ndarray, sensor_axis: np.ndarray,
                       sensor_box: np.ndarray, x_m: float, y_m: float, cos_h: float,
                       sin_h: float, max_range_m: float, noise: np.ndarray,
                       model: np.ndarray, out: np.ndarray) -> None:
    """`_fan_readings_kernel` into out (S,): the caller's buffer, no array to return (a
    returned array costs the caller about a microsecond to box)."""
    true_m = _fan_nearest_kernel(ray_mat, seg_len, seg_rel, circ, discs, ref_x, ref_y, body,
                                 sensor_of_ray, sensor_axis, sensor_box, x_m, y_m, cos_h,
                                 sin_h, max_range_m)
    range_readings_into(true_m, noise, model, out)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _fan_readings_pir_kernel(ray_mat: np.ndarray, seg_len: np.ndarray, seg_rel: np.ndarray,
                             circ: np.ndarray, discs: np.ndarray, ref_x: float, ref_y: float,
                             body: np.ndarray, sensor_of_ray: np.ndarray,
                             sensor_axis: np.ndarray, sensor_box: np.ndarray, x_m: float,
                             y_m: float, cos_h: float, sin_h: float, max_range_m: float,
                             noise: np.ndarray, model: np.ndarray, out: np.ndarray,
                             pir_ray_mat: np.ndarray, pir_seg_len: np.ndarray,
                             pir_circ: np.ndarray, pir_ref_x: float, pir_ref_y: float,
                             axes_rad: np.ndarray, heading_rad: float, offset_m: float,
                             pir_max_range_m: float, half_fov_rad: float,
                             speeds_m_s: np.ndarray, motion_threshold_m_s: float) -> int:
    """`_fan_readings_into` and `_pir_mask_kernel` at the same pose and time, the humans'
    discs shared, in one call (one dispatch a control cycle instead of two): the range
    readings into out, the PIR detectors' bits returned. The PIR reads its own window
    (pir_ray_mat, pir_seg_len, pir_circ relative to pir_ref_x, pir_ref_y)."""
    _fan_readings_into(ray_mat, seg_len, seg_rel, circ, discs, ref_x, ref_y, body,
                       sensor_of_ray, sensor_axis, sensor_box, x_m, y_m, cos_h, sin_h,
                       max_range_m, noise, model, out)
    return _pir_mask_kernel(pir_ray_mat, pir_seg_len, pir_circ, pir_ref_x, pir_ref_y,
                            axes_rad, x_m, y_m, heading_rad, offset_m, pir_max_range_m,
                            half_fov_rad, discs, speeds_m_s, motion_threshold_m_s)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _fan_readings_pir_shared_kernel(ray_mat: np.ndarray, seg_len: np.ndarray,
                                    seg_rel: np.ndarray, circ: np.ndarray, discs: np.ndarray,
                                    ref_x: float, ref_y: float, body: np.ndarray,
                                    sensor_of_ray: np.ndarray, sensor_axis: np.ndarray,
                                    sensor_box: np.ndarray, x_m: float, y_m: float,
                                    cos_h: float, sin_h: float, max_range_m: float,
                                    noise: np.ndarray, model: np.ndarray, out: np.ndarray,
                                    axes_rad: np.ndarray, heading_rad: float, offset_m: float,
                                    pir_max_range_m: float, half_fov_rad: float,
                                    speeds_m_s: np.ndarray,
                                    motion_threshold_m_s: float) -> int:
    """`_fan_readings_pir_kernel` where the detectors read the fan's own window (they reach as
    far: the paper suite), passed once (five arguments fewer to convert per call)."""
    return _fan_readings_pir_kernel(ray_mat, seg_len, seg_rel, circ, discs, ref_x, ref_y,
                                    body, sensor_of_ray, sensor_axis, sensor_box, x_m, y_m,
                                    cos_h, sin_h, max_range_m, noise, model, out, ray_mat,
                                    seg_len, circ, ref_x, ref_y, axes_rad, heading_rad,
                                    offset_m, pir_max_range_m, half_fov_rad, speeds_m_s,
                                    motion_threshold_m_s)


@numba.njit(cache=True, nogil=True, inline="always")
def _point_segment_distance(px: float, py: float, x0: np.ndarray, y0: np.ndarray, ex: np.ndarray,
                            ey: np.ndarray, len2: np.ndarray, k: int) -> float:
    """Distance [m] from the point to segment k, p0 + u e with u in [0, 1]:
    u = clip((w . e) / |e|^2, 0, 1), |w - u e| with w = p - p0 (numpy's hypot)."""
    wx, wy = px - x0[k], py - y0[k]
    u = min(max((wx * ex[k] + wy * ey[k]) / len2[k], 0.0), 1.0)
    return np.hypot(wx - u * ex[k], wy - u * ey[k])


@numba.njit(cache=True, nogil=True)
def _segment_distance_kernel(px: float, py: float, x0: np.ndarray, y0: np.ndarray,
                             ex: np.ndarray, ey: np.ndarray, len2: np.ndarray) -> float:
    """Distance [m] from the point to the nearest segment p0 + u e, u in [0, 1] (inf if none):
    u = clip((w . e) / |e|^2, 0, 1), |w - u e| with w = p - p0, numpy's hypot (the same libm
    call numpy's elementwise version makes)."""
    best = np.inf
    for k in range(x0.shape[0]):
        best = min(best, _point_segment_distance(px, py, x0, y0, ex, ey, len2, k))
    return best


@numba.njit(cache=True, nogil=True)
def _inside_solids_kernel(px: float, py: float, seg: np.ndarray, solid_box: np.ndarray,
                          solid_start: np.ndarray, solid_stop: np.ndarray,
                          candidates: np.ndarray) -> bool:
    """Is the point inside one of the candidate solids (closed polygons: their slices
    solid_start..solid_stop of seg (M, 4))? Even-odd rule with a ray toward +x: an edge counts
    when it straddles y = py and crosses it at x > px, x = x0 + (py - y0) (x1 - x0) / (y1 - y0).
    """
    for i in candidates:
        if not (solid_box[i, 0] <= px <= solid_box[i, 2]
                and solid_box[i, 1] <= py <= solid_box[i, 3]):
            continue
        crossings = 0
        for k in range(solid_start[i], solid_stop[i]):
            y0, y1 = seg[k, 1], seg[k, 3]
            if (y0 > py) != (y1 > py):  # never horizontal: no division by zero
                if seg[k, 0] + (py - y0) * (seg[k, 2] - seg[k, 0]) / (y1 - y0) > px:
                    crossings += 1
        if crossings % 2 == 1:
            return True
    return False


@numba.njit(cache=True, nogil=True)
def _circle_clearance_kernel(px: float, py: float, circ: np.ndarray) -> float:
    """Distance [m] from the point to the nearest circle surface (C, 3) [x, y, r] (negative
    inside; inf if none): min |p - c| - r, numpy's hypot."""
    best = np.inf
    for c in range(circ.shape[0]):
        best = min(best, np.hypot(circ[c, 0] - px, circ[c, 1] - py) - circ[c, 2])
    return best


@numba.njit(cache=True, nogil=True)
def _disc_clearance_kernel(px: float, py: float, discs: np.ndarray) -> float:
    """`_circle_clearance_kernel` of the humans' discs (H, 3) [x, y, r], the same value: a
    disc whose centre lies farther than the nearest surface found so far plus its radius
    (the squared distance, with a margin) cannot be nearer, so its hypot is skipped."""
    best = np.inf
    for c in range(discs.shape[0]):
        dx, dy, r = discs[c, 0] - px, discs[c, 1] - py, discs[c, 2]
        far = (best + r) * (1.0 + 1e-9)
        if far > 0.0 and dx * dx + dy * dy > far * far:  # inf while none found: no skip
            continue
        best = min(best, np.hypot(dx, dy) - r)
    return best


@numba.njit(cache=True, nogil=True)
def _bucket_segment_distance(px: float, py: float, x0: np.ndarray, y0: np.ndarray,
                             ex: np.ndarray, ey: np.ndarray, len2: np.ndarray,
                             starts: np.ndarray, items: np.ndarray, grid_x0: float,
                             grid_y0: float, bucket_m: float, nx: int, ny: int, xlo: float,
                             ylo: float, xhi: float, yhi: float) -> float:
    """`_segment_distance_kernel` over the segments registered in the buckets the box
    touches (`_BucketIndex.window` clamping, repeats harmless: the minimum is exact)."""
    i0, i1 = int((xlo - grid_x0) // bucket_m), int((xhi - grid_x0) // bucket_m)
    j0, j1 = int((ylo - grid_y0) // bucket_m), int((yhi - grid_y0) // bucket_m)
    i0, i1 = max(i0, 0), min(i1, nx - 1)
    j0, j1 = max(j0, 0), min(j1, ny - 1)
    best = np.inf
    for j in range(j0, j1 + 1):
        if i0 > i1:
            break
        for m in range(starts[j * nx + i0], starts[j * nx + i1 + 1]):
            best = min(best, _point_segment_distance(px, py, x0, y0, ex, ey, len2, items[m]))
    return best


@numba.njit(cache=True, nogil=True)
def _bucket_circle_clearance(px: float, py: float, circ: np.ndarray, starts: np.ndarray,
                             items: np.ndarray, grid_x0: float, grid_y0: float,
                             bucket_m: float, nx: int, ny: int) -> float:
    """`_circle_clearance_kernel` over the circles (C, 3) registered in the buckets of a square
    of half side bucket_m around the point, doubled until the nearest surface found is
    nearer than the half side (a nearer circle's box, which holds its nearest surface point,
    touches that square; 1e-9 m of margin for the rounding) or the square covers the grid.
    The minimum over a superset of the nearest circle: exactly `_circle_clearance_kernel`."""
    half = bucket_m
    while True:
        i0, i1 = int((px - half - grid_x0) // bucket_m), int((px + half - grid_x0) // bucket_m)
        j0, j1 = int((py - half - grid_y0) // bucket_m), int((py + half - grid_y0) // bucket_m)
        covers = i0 <= 0 and j0 <= 0 and i1 >= nx - 1 and j1 >= ny - 1
        i0, i1 = max(i0, 0), min(i1, nx - 1)
        j0, j1 = max(j0, 0), min(j1, ny - 1)
        best = np.inf
        if i0 <= i1:
            for j in range(j0, j1 + 1):
                for m in range(starts[j * nx + i0], starts[j * nx + i1 + 1]):
                    c = items[m]
                    best = min(best, np.hypot(circ[c, 0] - px, circ[c, 1] - py) - circ[c, 2])
        if best < half - 1e-9 or covers:
            return best
        half *= 2.0


@numba.njit(cache=True, nogil=True)
def _static_clearance_kernel(px: float, py: float, x0: np.ndarray, y0: np.ndarray,
                             ex: np.ndarray, ey: np.ndarray, len2: np.ndarray, use_index: bool,
                             seg_starts: np.ndarray, seg_items: np.ndarray, grid_x0: float,
                             grid_y0: float, bucket_m: float, nx: int, ny: int,
                             outside_or_raster: bool, seg: np.ndarray, solid_box: np.ndarray,
                             solid_start: np.ndarray, solid_stop: np.ndarray,
                             solid_starts: np.ndarray, solid_items: np.ndarray,
                             circ: np.ndarray, circ_starts: np.ndarray,
                             circ_items: np.ndarray) -> float:
    """The static part of `World.clearance` in one call: the exact distance to the nearest
    segment (the buckets of a square of half side bucket_m around the point, doubled until
    the distance is <= the half side - anything nearer touches a bucket of that square - or
    the square covers the grid; every segment without an index), negated inside a solid (`World.inside_static`; outside_or_raster: the
    point is off the floor or in an occupied raster cell, checked by the caller), then the
    minimum with the circles' `_circle_clearance_kernel` (`_bucket_circle_clearance`, the
    same value, with the index)."""
    if not use_index or x0.shape[0] == 0:
        d = _segment_distance_kernel(px, py, x0, y0, ex, ey, len2)
    else:
        half = bucket_m
        while True:
            xlo, ylo, xhi, yhi = px - half, py - half, px + half, py + half
            d = _bucket_segment_distance(px, py, x0, y0, ex, ey, len2, seg_starts, seg_items,
                                         grid_x0, grid_y0, bucket_m, nx, ny, xlo, ylo, xhi,
                                         yhi)
            if d <= half or (xlo <= grid_x0 and ylo <= grid_y0
                             and xhi >= grid_x0 + nx * bucket_m
                             and yhi >= grid_y0 + ny * bucket_m):  # _BucketIndex.covers_all
                break
            half *= 2.0
    inside = outside_or_raster
    if not inside and solid_start.shape[0] > 0:
        # the solids registered in the point's bucket (`_BucketIndex.point_items`)
        i, j = int((px - grid_x0) // bucket_m), int((py - grid_y0) // bucket_m)
        if 0 <= i < nx and 0 <= j < ny:
            k = j * nx + i
            inside = _inside_solids_kernel(px, py, seg, solid_box, solid_start, solid_stop,
                                           solid_items[solid_starts[k]:solid_starts[k + 1]])
    static = -d if inside else d
    if circ.shape[0] > 0:
        if use_index:
            static = min(static, _bucket_circle_clearance(px, py, circ, circ_starts, circ_items,
                                                          grid_x0, grid_y0, bucket_m, nx, ny))
        else:
            static = min(static, _circle_clearance_kernel(px, py, circ))
    return static


@numba.njit(cache=True, nogil=True)
def _clearance_kernel(px: float, py: float, x0: np.ndarray, y0: np.ndarray, ex: np.ndarray,
                      ey: np.ndarray, len2: np.ndarray, use_index: bool,
                      seg_starts: np.ndarray, seg_items: np.ndarray, grid_x0: float,
                      grid_y0: float, bucket_m: float, nx: int, ny: int,
                      outside_or_raster: bool, seg: np.ndarray, solid_box: np.ndarray,
                      solid_start: np.ndarray, solid_stop: np.ndarray,
                      solid_starts: np.ndarray, solid_items: np.ndarray, circ: np.ndarray,
                      circ_starts: np.ndarray, circ_items: np.ndarray,
                      discs: np.ndarray) -> tuple[float, float]:
    """`World.clearance` in one call: (`_static_clearance_kernel`, `_disc_clearance_kernel`
    of the humans' discs (H, 3); inf without any)."""
    static = _static_clearance_kernel(px, py, x0, y0, ex, ey, len2, use_index, seg_starts,
                                      seg_items, grid_x0, grid_y0, bucket_m, nx, ny,
                                      outside_or_raster, seg, solid_box, solid_start,
                                      solid_stop, solid_starts, solid_items, circ,
                                      circ_starts, circ_items)
    return static, _disc_clearance_kernel(px, py, discs)


@numba.njit(cache=True, nogil=True)
def _clearance_packed_kernel(px: float, py: float, seg_rows: np.ndarray, index_ints: np.ndarray,
                             index_at: np.ndarray, grid: np.ndarray, use_index: bool,
                             outside_or_raster: bool, seg: np.ndarray, solid_box: np.ndarray,
                             circ: np.ndarray, discs: np.ndarray) -> tuple[float, float]:
    """`_clearance_kernel` with its arrays packed, so that `World.clearance` converts 12
    arguments per call instead of 26: seg_rows (6, M) the rows [x0, y0, ex, ey, |e|, |e|^2]
    (`World._seg_rows`); index_ints the int64 concatenation of seg_starts, seg_items,
    solid_start, solid_stop, solid_starts, solid_items, circ_starts, circ_items, index_at (9,)
    their offsets; grid [x0, y0, bucket_m, nx, ny]. The parts are views: the same values."""
    a = index_at
    return _clearance_kernel(px, py, seg_rows[0], seg_rows[1], seg_rows[2], seg_rows[3],
                             seg_rows[5], use_index, index_ints[a[0]:a[1]],
                             index_ints[a[1]:a[2]], grid[0], grid[1], grid[2], int(grid[3]),
                             int(grid[4]), outside_or_raster, seg, solid_box,
                             index_ints[a[2]:a[3]], index_ints[a[3]:a[4]],
                             index_ints[a[4]:a[5]], index_ints[a[5]:a[6]], circ,
                             index_ints[a[6]:a[7]], index_ints[a[7]:a[8]], discs)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _line_of_sight_m(ray_mat: np.ndarray, seg_len: np.ndarray, circ: np.ndarray, ref_x: float,
                     ref_y: float, ox_m: float, oy_m: float, bearing_rad: float,
                     max_range_m: float, ray: np.ndarray) -> float:
    """One line of sight (the PIR's) from (ox_m, oy_m) world [m] at bearing_rad: the distance
    [m] to the nearest of the window's segments and circles (inf: nothing within
    max_range_m), no humans. The arithmetic of `World.cast_rays` (`_cast_select_kernel` with
    every segment and circle of the window: the ray column [1, ox, oy, dx, dy, cross(d, o)]
    relative to the window's reference point, nearest segment hit, then circles, the nearer
    kept), bit for bit; ray: a (6, 1) work array it fills."""
    ox, oy = ox_m - ref_x, oy_m - ref_y
    dx, dy = np.cos(bearing_rad), np.sin(bearing_rad)
    ray[0, 0], ray[1, 0], ray[2, 0], ray[3, 0], ray[4, 0] = 1.0, ox, oy, dx, dy
    ray[5, 0] = oy * dx - ox * dy
    k_seg = seg_len.shape[0]
    best = np.inf
    best_j = 0
    for k in range(k_seg):
        best, best_j = _segment_hit(ray_mat, k_seg, k, ray, 0, best, best_j)
    best_c = np.inf
    cos_c = np.nan
    for c in range(circ.shape[0]):
        best_c, cos_c = _circle_hit(circ[c, 0], circ[c, 1], circ[c, 2], ox, oy, dx, dy,
                                    best_c, cos_c)
    if best_c < best:
        best = best_c
    return np.inf if best > max_range_m else best


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _sight_blocked(ray_mat: np.ndarray, seg_len: np.ndarray, circ: np.ndarray, ref_x: float,
                   ref_y: float, ox_m: float, oy_m: float, bearing_rad: float, body_m: float,
                   ray: np.ndarray) -> bool:
    """`not _line_of_sight_m(...) > body_m` (body_m <= max_range_m, as for the PIR's humans),
    the same answer with less work: a hit at t <= body_m blocks, so the search starts from
    the bound nextafter(body_m, inf) (`_segment_hit` and `_circle_hit` keep only hits
    strictly nearer than it, i.e. at t <= body_m) and stops at the first one (any later hit
    could only be nearer: the answer stays "blocked"); a nearest hit beyond body_m, or none,
    leaves it clear, as the plain distance compares."""
    ox, oy = ox_m - ref_x, oy_m - ref_y
    dx, dy = np.cos(bearing_rad), np.sin(bearing_rad)
    ray[0, 0], ray[1, 0], ray[2, 0], ray[3, 0], ray[4, 0] = 1.0, ox, oy, dx, dy
    ray[5, 0] = oy * dx - ox * dy
    bound = np.nextafter(body_m, np.inf)
    k_seg = seg_len.shape[0]
    for k in range(k_seg):
        best, _j = _segment_hit(ray_mat, k_seg, k, ray, 0, bound, 0)
        if best < bound:
            return True
    for c in range(circ.shape[0]):
        best, _cos = _circle_hit(circ[c, 0], circ[c, 1], circ[c, 2], ox, oy, dx, dy, bound,
                                 np.nan)
        if best < bound:
            return True
    return False


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _pir_flags_kernel(ray_mat: np.ndarray, seg_len: np.ndarray, circ: np.ndarray,
                      ref_x: float, ref_y: float, axes_rad: np.ndarray, x_m: float,
                      y_m: float, heading_rad: float, offset_m: float, max_range_m: float,
                      half_fov_rad: float, discs: np.ndarray, speeds_m_s: np.ndarray,
                      motion_threshold_m_s: float) -> np.ndarray:
    """The flags (D,) of `_pir_mask_kernel`'s bits: flags[d] = bit d."""
    mask = _pir_mask_kernel(ray_mat, seg_len, circ, ref_x, ref_y, axes_rad, x_m, y_m,
                            heading_rad, offset_m, max_range_m, half_fov_rad, discs,
                            speeds_m_s, motion_threshold_m_s)
    flags = np.zeros(axes_rad.shape[0], dtype=np.bool_)
    for d in range(axes_rad.shape[0]):
        flags[d] = (mask >> d) & 1 == 1
    return flags


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _pir_mask_kernel(ray_mat: np.ndarray, seg_len: np.ndarray, circ: np.ndarray,
                     ref_x: float, ref_y: float, axes_rad: np.ndarray, x_m: float,
                     y_m: float, heading_rad: float, offset_m: float, max_range_m: float,
                     half_fov_rad: float, discs: np.ndarray, speeds_m_s: np.ndarray,
                     motion_threshold_m_s: float) -> int:
    """`World.pir_flags` as bits (bit d: detector d fired; an int, not an array: a returned
    array costs the caller about a microsecond to box): per detector (D <= 62,) at offset_m
    from (x_m, y_m) along its axis
    (heading_rad + axes_rad), does it see a moving human (discs (H, 3) [x, y, r], speeds
    (H,) [m/s])? A human is a candidate when it moves at least motion_threshold_m_s (a
    passive-infrared detector sees motion, not presence), its centre lies within max_range_m
    of the detector and within +-half_fov_rad of its axis; the detector fires when the line
    of sight to a candidate's centre (`_line_of_sight_m` against the window's static
    geometry, relative to ref_x, ref_y) meets nothing nearer than the body (`_sight_blocked`:
    the same answer, stopping at the first blocking surface). A detector that fired looks at
    no more humans."""
    n_det, n_h = axes_rad.shape[0], discs.shape[0]
    mask = 0
    ray = np.empty((6, 1))
    two_pi = 2.0 * math.pi
    # most of a crowd lies out of range: rejected on the squared distance, with a margin so
    # that only those the hypot test rejects too are skipped
    far2 = (max_range_m * (1.0 + 1e-9)) * (max_range_m * (1.0 + 1e-9))
    for d in range(n_det):
        axis_world = heading_rad + axes_rad[d]
        ox = x_m + offset_m * math.cos(axis_world)
        oy = y_m + offset_m * math.sin(axis_world)
        for i in range(n_h):
            if speeds_m_s[i] < motion_threshold_m_s:  # standing: no change for the detector
                continue
            vx, vy = discs[i, 0] - ox, discs[i, 1] - oy
            if vx * vx + vy * vy > far2:
                continue
            dist = math.hypot(vx, vy)
            if not dist <= max_range_m:  # no atan2 for them
                continue
            bearing = math.atan2(vy, vx)
            rel = (bearing - axis_world + math.pi) % two_pi - math.pi
            if not abs(rel) <= half_fov_rad:
                continue
            body_m = dist - discs[i, 2]  # the line of sight must reach the body
            if not _sight_blocked(ray_mat, seg_len, circ, ref_x, ref_y, ox, oy, bearing,
                                  body_m, ray):
                mask |= 1 << d
                break
    return mask
