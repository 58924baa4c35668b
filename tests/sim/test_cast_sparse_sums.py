"""`_cast_kernel`'s segment test (`_segment_hit`, which skips the always-zero entries of the
`_Window` matrix) against the full six-term sums written out in plain Python (the same IEEE
double operations in the same order: bit for bit), on random rays and on the degenerate
cases where a sum is exactly zero (a ray starting on a segment's line, a parallel ray)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.world import World
from sim.world_kernels import _cast_kernel


def _reference_cast(ray_mat, seg_len, cand, count, group_of_ray, ray, max_range_m):
    """Segments only (no circles): nearest hit per ray with the full sums of every block."""
    k_seg = len(seg_len)
    m = ray_mat.tolist()
    r = ray.tolist()
    dist, cos_inc = [], []
    for n in range(ray.shape[1]):
        col = [r[f][n] for f in range(6)]
        best, best_j = math.inf, 0
        g = group_of_ray[n]
        for kk in range(count[g]):
            k = int(cand[g][kk])
            p = []
            for block in range(4):
                acc = 0.0
                for f in range(6):
                    acc += m[block * k_seg + k][f] * col[f]
                p.append(acc)
            with np.errstate(divide="ignore", invalid="ignore"):
                t = float(np.float64(p[0]) / np.float64(p[3]))
                s1 = float(np.float64(p[1]) / np.float64(p[3]))
                s2 = float(np.float64(p[2]) / np.float64(p[3]))
            if t >= 0.0 and t < best and s1 >= 0.0 and s2 >= 0.0:
                best, best_j = t, k
        acc = 0.0
        for f in range(6):
            acc += m[3 * k_seg + best_j][f] * col[f]
        cos_inc.append(abs(acc) / seg_len[best_j])
        dist.append(math.inf if best > max_range_m else best)
    return np.array(dist), np.array(cos_inc)


def _rays(origins, directions):
    """Ray columns [1, ox, oy, dx, dy, cross(d, o)] (6, N), window reference (0, 0)."""
    o = np.asarray(origins, float)
    d = np.asarray(directions, float)
    return np.array([np.ones(len(o)), o[:, 0], o[:, 1], d[:, 0], d[:, 1],
                     o[:, 1] * d[:, 0] - o[:, 0] * d[:, 1]])


def _world(seg):
    # no index: one window of everything, reference point the centre of the bounds, (0, 0)
    return World(np.asarray(seg, float), np.zeros((0, 3)), [], (-10.0, -10.0, 10.0, 10.0),
                 index_min_segments=10**6)


def _check(world, ray, max_range_m=8.0):
    win = world._window(0.0, 0.0, 0.0, 0.0)
    assert (win.ref_x, win.ref_y) == (0.0, 0.0)
    k = len(win.seg_ids)
    cand = np.arange(k, dtype=np.int64).reshape(1, k)
    count = np.array([k - 1], dtype=np.int64)  # not "every segment": the candidate loop
    groups = np.zeros(ray.shape[1], dtype=np.int64)
    dist, cos_inc = _cast_kernel(win.ray_mat, win.seg_len, cand, count, groups, ray,
                                 np.zeros((0, 3)), np.zeros((0, 3)), 0.0, 0.0, max_range_m,
                                 True)
    ref_d, ref_c = _reference_cast(win.ray_mat, win.seg_len, cand, count, groups, ray,
                                   max_range_m)
    assert dist.tobytes() == ref_d.tobytes()
    assert cos_inc.tobytes() == ref_c.tobytes()
    return dist


@pytest.mark.parametrize("seed", range(5))
def test_random_rays_bit_identical_to_full_sums(seed):
    rng = np.random.default_rng(70 + seed)
    p0 = rng.uniform(-8.0, 8.0, (60, 2))
    ang = rng.uniform(0, 2 * math.pi, 60)
    seg = np.hstack([p0, p0 + rng.uniform(0.1, 4.0, (60, 1))
                     * np.column_stack([np.cos(ang), np.sin(ang)])])
    seg = np.vstack([seg, [[0.0, 0.0, 0.0, 0.0]]])  # the candidate loop skips the last one
    a = rng.uniform(-math.pi, math.pi, 200)
    ray = _rays(rng.uniform(-6.0, 6.0, (200, 2)), np.column_stack([np.cos(a), np.sin(a)]))
    dist = _check(_world(seg), ray)
    assert np.isfinite(dist).sum() > 20  # real hits were compared


def test_zero_sums_bit_identical_to_full_sums():
    # axis-aligned segments and rays: exact zeros in p0 (origin on the segment's line) and in
    # p3 (parallel), with origins of either sign so the zero terms carry either sign
    seg = [[1.0, 0.0, 3.0, 0.0], [-3.0, -2.0, -3.0, 2.0], [0.0, 1.0, 0.0, 4.0],
           [-1.0, -1.0, -4.0, -1.0], [5.0, 5.0, 5.0, 5.0]]
    origins = [(2.0, 0.0), (2.0, 0.0), (-3.0, 0.5), (0.0, -2.0), (0.0, 2.0), (-2.0, -1.0),
               (-0.0, 0.0), (0.0, -0.0), (4.0, 0.0), (-5.0, -1.0)]
    dirs = [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (0.0, 1.0), (-0.0, 1.0), (-1.0, 0.0),
            (1.0, 0.0), (0.0, 1.0), (-1.0, -0.0), (1.0, 0.0)]
    dist = _check(_world(seg), _rays(origins, dirs))
    assert dist[0] == 0.0  # starts on the first segment: a hit at t = 0
    assert dist[2] == 1.5  # along segment 1's line (parallel: no hit) down to y = -1
    assert dist[8] == 7.0  # along segment 0's line (parallel: no hit) to x = -3
