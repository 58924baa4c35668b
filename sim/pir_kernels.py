"""The PIR detectors' candidate search for a crowd (sim/sensors.py PirSensors.read).

For many humans the per-pair geometry in Python cost more than the rest of the sensing; this
kernel does the same arithmetic per (detector, human) pair. Checked against PirSensors' plain
loop in tests/sim/test_social_metrics.py.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def pir_candidates(axes_rad, x_m, y_m, heading_rad, offset_m, max_range_m, half_fov_rad,
                   humans_xy, radii_m, speeds_m_s, motion_threshold_m_s):
    """The (detector, human) pairs a detector could see: a human moving at least
    motion_threshold_m_s (a passive-infrared detector sees motion, not presence), its centre
    within max_range_m of the detector and within +-half_fov_rad of its axis. Returns
    (origins (K, 2), bearings (K,), detector (K,), body_m (K,): the distance the line of sight
    must reach), K <= D * H, in detector-then-human order."""
    n_det, n_h = axes_rad.shape[0], humans_xy.shape[0]
    origins = np.empty((n_det * n_h, 2))
    bearings = np.empty(n_det * n_h)
    det = np.empty(n_det * n_h, dtype=np.int64)
    body = np.empty(n_det * n_h)
    k = 0
    two_pi = 2.0 * math.pi
    for d in range(n_det):
        axis_world = heading_rad + axes_rad[d]
        ox = x_m + offset_m * math.cos(axis_world)
        oy = y_m + offset_m * math.sin(axis_world)
        for i in range(n_h):
            if speeds_m_s[i] < motion_threshold_m_s:  # standing: no change for the detector
                continue
            vx, vy = humans_xy[i, 0] - ox, humans_xy[i, 1] - oy
            dist = math.hypot(vx, vy)
            if not dist <= max_range_m:  # most of a crowd: no atan2 for them
                continue
            bearing = math.atan2(vy, vx)
            rel = (bearing - axis_world + math.pi) % two_pi - math.pi
            if abs(rel) <= half_fov_rad:
                origins[k, 0], origins[k, 1] = ox, oy
                bearings[k] = bearing
                det[k] = d
                body[k] = dist - radii_m[i]
                k += 1
    return origins[:k], bearings[:k], det[:k], body[:k]
