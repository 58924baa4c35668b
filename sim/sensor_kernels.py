"""The compiled reading model of the simulated laser scanner (sim.sensors.LaserScanner).

Separate from sim/world_kernels.py: it calls no world kernel (it takes the cast's distances),
so numba's cache needs it in no particular file. Checked against a plain loop in
tests/sim/test_suites.py.
"""

from __future__ import annotations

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
