"""The compiled reading model of the simulated laser scanner (sim.sensors.LaserScanner).

Separate from sim/world_kernels.py: it calls no world kernel (it takes the cast's distances),
so numba's cache needs it in no particular file. Checked against a plain loop in
tests/sim/test_suites.py.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def scan_readings(true_m: np.ndarray, noise: np.ndarray, model: np.ndarray) -> np.ndarray:
    """Readings (N,) [m] of a laser scan from true ranges (N,) [m] and standard normal draws
    (N,). model (7,): [sigma_m, rel, far_sigma_m, far_from_m, clip, min_m, max_m]: z = the draw
    clipped to +-clip (clip 0: unclipped), sigma = far_sigma beyond far_from else sigma,
    v = true + z * (sigma + rel * true); the minimum if below it; inf (no echo) if above the
    maximum or for an infinite true range."""
    sigma, rel, far_sigma, far_from, clip, lo, hi = (model[0], model[1], model[2], model[3],
                                                      model[4], model[5], model[6])
    out = np.empty(true_m.shape[0])
    for i in range(true_m.shape[0]):
        true = true_m[i]
        if not true <= hi:  # inf (no hit) or beyond the maximum
            out[i] = np.inf
            continue
        z = noise[i]
        if clip > 0.0:
            z = min(max(z, -clip), clip)
        s = far_sigma if true > far_from else sigma
        v = true + z * (s + rel * true)
        out[i] = (v if v > lo else lo) if v <= hi else np.inf
    return out


@numba.njit(cache=True, nogil=True, inline="always")
def _beam_index(k: int, n: int, n_full: int) -> int:
    """Beam k of a scan counted from beam 0 at angle steps in [-1, 2 n_full): the beam
    index in 0..n-1, or -1 when no beam of the scan lies there (n_full: steps in a full turn
    when that is an integer, else 0: no wrap)."""
    if k < 0:
        k += n_full
        if n_full == 0:
            return -1
    elif n_full > 0 and k >= n_full:
        k -= n_full
    return k if 0 <= k < n else -1


@numba.njit(cache=True, nogil=True, error_model="numpy")  # IEEE division: x / 0 = inf or nan
def scan_sweep(seg_rel: np.ndarray, circ: np.ndarray, discs: np.ndarray, ref_x: float,
               ref_y: float, x_m: float, y_m: float, cos_h: float, sin_h: float,
               body_cos: np.ndarray, body_sin: np.ndarray, step_rad: float,
               max_range_m: float) -> np.ndarray:
    """Distances (N,) [m] from (x_m, y_m) along the N beams of a planar scan to the nearest
    segment or circle (inf: none within max_range_m): the result of casting each beam as a ray
    (`World.cast_rays`), computed per obstacle instead of per beam.

    The beams leave one point at body angles a_0 + k step_rad (k = 0..N-1; body_cos /
    body_sin (N,): their cos and sin), turned by the heading (cos_h, sin_h). Each segment
    (seg_rel (K, 4) [x0, y0, ex, ey]) and circle (circ (C, 3), relative to (ref_x, ref_y) like
    seg_rel; discs (H, 3) in world coordinates) is intersected only with the beams inside the
    angle it subtends (one beam of margin each side; the intersection test decides), so a
    scan of a thousand beams costs about the obstacles plus the beam-obstacle pairs that
    meet, not beams x obstacles. Ray-segment hit: t = cross(p0, e) / cross(d, e) >= 0 with
    s = cross(p0, d) / cross(d, e) in [0, 1] (p0 relative to the origin); ray-circle: the near
    root, 0 when the origin is inside.
    """
    n = body_cos.shape[0]
    best = np.full(n, np.inf)
    dx = np.empty(n)
    dy = np.empty(n)
    for k in range(n):
        dx[k] = body_cos[k] * cos_h - body_sin[k] * sin_h
        dy[k] = body_sin[k] * cos_h + body_cos[k] * sin_h
    theta0 = math.atan2(dy[0], dx[0]) if n > 0 else 0.0  # world angle of beam 0
    two_pi = 2.0 * math.pi
    full = two_pi / step_rad  # beam steps in a full turn
    # an integer count of steps in a turn: beam indices wrap (k and k + n_full are one beam)
    n_full = int(round(full)) if abs(full - round(full)) < 1e-6 else 0
    ox = x_m - ref_x
    oy = y_m - ref_y
    for j in range(seg_rel.shape[0]):
        px = seg_rel[j, 0] - ox
        py = seg_rel[j, 1] - oy
        ex = seg_rel[j, 2]
        ey = seg_rel[j, 3]
        len2 = ex * ex + ey * ey
        u = 0.0 if len2 == 0.0 else min(max(-(px * ex + py * ey) / len2, 0.0), 1.0)
        nx = px + u * ex
        ny = py + u * ey
        if nx * nx + ny * ny > max_range_m * max_range_m:
            continue  # every point of the segment is out of range
        a0 = math.atan2(py, px)
        a1 = math.atan2(py + ey, px + ex)
        span = a1 - a0
        if span > math.pi:
            span -= two_pi
        elif span < -math.pi:
            span += two_pi
        start = a0 if span >= 0.0 else a1
        width = abs(span)
        if width > math.pi - 1e-9:  # the origin on the segment's line: try every beam
            k_lo, k_hi = 0, n - 1
            wrap = False
        else:
            rel = (start - theta0) % two_pi
            k_lo = int(math.floor(rel / step_rad)) - 1
            k_hi = int(math.floor((rel + width) / step_rad)) + 1
            wrap = True
        cross_pe = px * ey - py * ex
        for kk in range(k_lo, k_hi + 1):
            k = _beam_index(kk, n, n_full) if wrap else kk
            if k < 0:
                continue
            denom = dx[k] * ey - dy[k] * ex
            t = cross_pe / denom
            if not (t >= 0.0 and t < best[k]):
                continue
            s = (px * dy[k] - py * dx[k]) / denom
            if s >= 0.0 and s <= 1.0:
                best[k] = t
    n_circ = circ.shape[0]
    for c in range(n_circ + discs.shape[0]):
        if c < n_circ:
            cx, cy, cr = circ[c, 0] - ox, circ[c, 1] - oy, circ[c, 2]
        else:
            cx = discs[c - n_circ, 0] - x_m
            cy = discs[c - n_circ, 1] - y_m
            cr = discs[c - n_circ, 2]
        dist2 = cx * cx + cy * cy
        if dist2 <= cr * cr:  # the origin inside: every beam hits at 0
            for k in range(n):
                best[k] = 0.0
            continue
        dist = math.sqrt(dist2)
        if dist - cr > max_range_m:
            continue
        half = math.asin(cr / dist)
        rel = (math.atan2(cy, cx) - half - theta0) % two_pi
        k_lo = int(math.floor(rel / step_rad)) - 1
        k_hi = int(math.floor((rel + 2.0 * half) / step_rad)) + 1
        for kk in range(k_lo, k_hi + 1):
            k = _beam_index(kk, n, n_full)
            if k < 0:
                continue
            b = cx * dx[k] + cy * dy[k]  # along the beam to the centre's foot
            disc = b * b - (dist2 - cr * cr)
            if disc < 0.0:
                continue
            t = b - math.sqrt(disc)
            if t >= 0.0 and t < best[k]:
                best[k] = t
    for k in range(n):
        if best[k] > max_range_m:
            best[k] = np.inf
    return best
