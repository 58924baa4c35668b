"""`_fan_segments` (the per-sensor candidate segments of a fan cast, with the one-test reject of
segments beyond every sensor's box) against the plain per-sensor box test written out here:
its candidates are a subset, every segment it drops is missed by all that sensor's rays within
range, and the cast with either candidate set gives bit-identical distances."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.params import RobotParams
from sim.params import SimParams
from sim.sensors import RangeSensors
from sim.world import World
from sim.world_kernels import _cast_kernel, _fan_segments, _place_fan


def _reference_candidates(seg_rel, sensor_axis, box, x_rel, y_rel, cos_h, sin_h):
    """Per sensor, the segments not trivially outside its box (Cohen-Sutherland), in order."""
    out = []
    for g in range(len(sensor_axis)):
        ca = cos_h * sensor_axis[g, 0] - sin_h * sensor_axis[g, 1]
        sa = sin_h * sensor_axis[g, 0] + cos_h * sensor_axis[g, 1]
        f_lo, f_hi, l_lo, l_hi = box[g]
        row = []
        for k, (x0, y0, ex, ey) in enumerate(seg_rel.tolist()):
            wx, wy = x0 - x_rel, y0 - y_rel
            vx, vy = wx + ex, wy + ey
            f0, f1 = wx * ca + wy * sa, vx * ca + vy * sa
            l0, l1 = wy * ca - wx * sa, vy * ca - vx * sa
            if ((f0 < f_lo and f1 < f_lo) or (f0 > f_hi and f1 > f_hi)
                    or (l0 < l_lo and l1 < l_lo) or (l0 > l_hi and l1 > l_hi)):
                continue
            row.append(k)
        out.append(row)
    return out


def _ray_hits_within(ray, n, seg_rel_row, max_range_m):
    """Does ray n (columns [1, ox, oy, dx, dy, q]) hit the segment p0 + s e within range?"""
    ox, oy, dx, dy = ray[1, n], ray[2, n], ray[3, n], ray[4, n]
    x0, y0, ex, ey = seg_rel_row
    den = dx * ey - dy * ex
    if den == 0.0:
        return False
    wx, wy = x0 - ox, y0 - oy
    t = (wx * ey - wy * ex) / den
    s = (wx * dy - wy * dx) / den
    return -1e-9 <= s <= 1 + 1e-9 and -1e-9 <= t <= max_range_m + 1e-6


def _scene(rng, n_segments=160, side_m=14.0):
    p0 = rng.uniform(0.0, side_m, (n_segments, 2))
    length = np.where(rng.random(n_segments) < 0.2, rng.uniform(2.0, 8.0, n_segments),
                      rng.uniform(0.05, 0.8, n_segments))
    ang = rng.uniform(0.0, 2 * math.pi, n_segments)
    seg = np.hstack([p0, p0 + length[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])])
    seg[0] = [3.0, 3.0, 3.0, 3.0]  # zero length
    return World(seg, np.zeros((0, 3)), [], (0.0, 0.0, side_m, side_m), bucket_m=0.8,
                 index_min_segments=0)


@pytest.mark.parametrize("seed", range(4))
def test_candidates_subset_drops_only_misses_and_cast_is_bit_identical(seed):
    rng = np.random.default_rng(40 + seed)
    world = _scene(rng)
    sensors = RangeSensors(RobotParams(), SimParams(), np.random.default_rng(0))
    fan, max_m = sensors._fan, sensors.max_range_m
    box = fan.sensor_box(max_m)
    dropped_total = 0
    for x, y, h in rng.uniform((1.0, 1.0, -math.pi), (13.0, 13.0, math.pi), (60, 3)).tolist():
        win = world.fan_window(fan, x, y, max_m)
        xr, yr, c, s = x - win.ref_x, y - win.ref_y, math.cos(h), math.sin(h)
        cand, count = _fan_segments(win.seg_rel, fan.sensor_axis, box, xr, yr, c, s)
        ref = _reference_candidates(win.seg_rel, fan.sensor_axis, box, xr, yr, c, s)
        ray = _place_fan(fan.body, xr, yr, c, s)
        for g, ref_row in enumerate(ref):
            row = cand[g, :count[g]].tolist()
            assert set(row) <= set(ref_row)
            assert row == sorted(row)
            for k in set(ref_row) - set(row):
                dropped_total += 1
                for n in np.flatnonzero(fan.sensor_of_ray == g).tolist():
                    assert not _ray_hits_within(ray, n, win.seg_rel[k].tolist(), max_m)
        # the cast over the reference candidates: the very same distances
        ref_cand = np.zeros_like(cand)
        ref_count = np.array([len(r) for r in ref], dtype=np.int64)
        for g, r in enumerate(ref):
            ref_cand[g, :len(r)] = r
        args = (win.ray_mat, win.seg_len)
        tail = (fan.sensor_of_ray, ray, win.circles, np.zeros((0, 3)), win.ref_x, win.ref_y,
                max_m, False)
        fast = _cast_kernel(*args, cand, count, *tail)[0]
        slow = _cast_kernel(*args, ref_cand, ref_count, *tail)[0]
        assert fast.tobytes() == slow.tobytes()
    assert dropped_total > 0  # the reject ran


def test_a_far_segment_is_dropped_a_near_one_kept():
    # one sensor looking along +x, range 1 m: its box reaches ~1 m from the centre
    seg_rel = np.array([[0.5, -0.2, 0.0, 0.4],  # crosses the ray at x = 0.5: kept
                        [3.0, -1.0, 0.0, 2.0],  # 3 m away: dropped by the reach test
                        [-0.5, 0.9, 0.0, 0.2]])  # within reach, behind and above: box test
    body = np.array([[1.0], [0.0], [0.0], [1.0], [0.0], [0.0]])
    from sim.world_kernels import _sensor_boxes
    axis = np.array([[1.0, 0.0]])
    box = _sensor_boxes(body, np.zeros(1, dtype=np.int64), axis, 1.0)
    cand, count = _fan_segments(seg_rel, axis, box, 0.0, 0.0, 1.0, 0.0)
    assert cand[0, :count[0]].tolist() == [0]
