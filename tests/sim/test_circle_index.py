"""Circles behind the one spatial index: `_fan_circles` (the per-sensor candidate circles of a
fan cast), `_circle_hit` (the ray-circle test with its early rejects) and
`_bucket_circle_clearance` (the bucket search for the nearest circle surface), each against a
plain Python loop over EVERY circle, bit for bit where the change only selects candidates."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.params import RobotParams
from sim.params import SimParams
from sim.scenario import Human
from sim.sensors import RangeSensors
from sim.world import World
from sim.world_kernels import (
    _bucket_circle_clearance,
    _cast_kernel,
    _cast_select_kernel,
    _circle_clearance_kernel,
    _fan_circles,
    _place_fan,
)


def _python_circle_cast(circles, ox, oy, dx, dy):
    """The ray-circle test written plainly: nearest root t = -b - sqrt(b^2 - cc) >= 0 of every
    circle (0 from inside, cos 1), the first strict minimum; (t, cos(incidence))."""
    best, cos_best = math.inf, math.nan
    for cx, cy, r in circles:
        fx, fy = ox - cx, oy - cy
        b = fx * dx + fy * dy
        cc = fx * fx + fy * fy - r * r
        root = math.sqrt(b * b - cc) if b * b - cc >= 0.0 else math.nan
        t = -b - root
        if not t >= 0.0:
            t = math.inf
        if cc <= 0.0:
            t = 0.0
        if t < best:
            best, cos_best = t, (1.0 if cc <= 0.0 else root / r)
    return best, cos_best


def _circle_world(rng, n_circles=400, side_m=12.0, bucket_m=0.7, index_min=0):
    circ = np.column_stack([rng.uniform(0.0, side_m, (n_circles, 2)),
                            rng.uniform(0.05, 0.4, n_circles)])
    circ[0] = [6.0, 6.0, 0.3]  # one the tests' poses sit inside / beside
    bounds = (0.0, 0.0, side_m, side_m)
    return World(np.zeros((0, 4)), circ, [], bounds, bucket_m=bucket_m,
                 index_min_segments=index_min)


def test_circle_hit_equals_the_plain_loop_on_every_case():
    # rays from inside, outside pointing away (b >= 0), tangent-ish, missing and hitting
    rng = np.random.default_rng(5)
    circles = np.column_stack([rng.uniform(-2.0, 2.0, (60, 2)), rng.uniform(0.05, 1.0, 60)])
    circles[0] = [0.0, 0.0, 0.5]  # the origin (0, 0) lies inside it
    circles[1] = [1.0, 0.3, 0.3]  # tangent to the ray along +x from (0, 0)
    for ox, oy, a in rng.uniform((-3.0, -3.0, -math.pi), (3.0, 3.0, math.pi), (300, 3)).tolist():
        dx, dy = math.cos(a), math.sin(a)
        ray = np.array([[1.0], [ox], [oy], [dx], [dy], [oy * dx - ox * dy]])
        empty = np.zeros((1, 0), dtype=np.int64)
        dist, cos_inc = _cast_kernel(np.zeros((0, 6)), np.zeros(0), empty,
                                     np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64),
                                     ray, circles, np.zeros((0, 3)), 0.0, 0.0, 1e9, True)
        t, c = _python_circle_cast(circles.tolist(), ox, oy, dx, dy)
        assert dist[0] == t
        assert (math.isnan(cos_inc[0]) and math.isnan(c)) or cos_inc[0] == c
    # by hand: from (0, 0) along +x, the disc (1, 0.3, 0.3) is touched at x = 1 (b = -1,
    # cc = 1, sqrt(b^2 - cc) = 0), the disc at the origin contains the start: 0 wins
    assert _python_circle_cast([[1.0, 0.3, 0.3]], 0.0, 0.0, 1.0, 0.0) == (1.0, 0.0)


@pytest.mark.parametrize("seed", range(4))
def test_fan_circles_drop_only_circles_no_ray_reaches_and_cast_is_bit_identical(seed):
    rng = np.random.default_rng(60 + seed)
    world = _circle_world(rng)
    sensors = RangeSensors(RobotParams(), SimParams(), np.random.default_rng(0))
    fan, max_m = sensors._fan, sensors.max_range_m
    box = fan.sensor_box(max_m)
    dropped = 0
    poses = rng.uniform((1.0, 1.0, -math.pi), (11.0, 11.0, math.pi), (40, 3))
    poses[0] = [6.0, 6.0, 0.4]  # inside circle 0: every ray of every sensor hits it at 0
    for x, y, h in poses.tolist():
        win = world.fan_window(fan, x, y, max_m)
        xr, yr, c, s = x - win.ref_x, y - win.ref_y, math.cos(h), math.sin(h)
        cand, count = _fan_circles(win.circles, fan.sensor_axis, box, xr, yr, c, s)
        ray = _place_fan(fan.body, xr, yr, c, s)
        n_circ = len(win.circles)
        for g in range(fan.n_sensors):
            row = cand[g, :count[g]].tolist()
            assert row == sorted(row) and len(set(row)) == len(row)
            for k in sorted(set(range(n_circ)) - set(row)):
                dropped += 1
                for n in np.flatnonzero(fan.sensor_of_ray == g).tolist():
                    t, _cos = _python_circle_cast([win.circles[k].tolist()], ray[1, n],
                                                  ray[2, n], ray[3, n], ray[4, n])
                    assert not t <= max_m  # no ray of the sensor reaches it within range
        no_seg = np.zeros((fan.n_sensors, 0), dtype=np.int64)
        zeros = np.zeros(fan.n_sensors, dtype=np.int64)
        args = (win.ray_mat, win.seg_len, no_seg, zeros, fan.sensor_of_ray, ray, win.circles)
        tail = (np.zeros((0, 3)), win.ref_x, win.ref_y, max_m, True)
        no_disc = (np.zeros((fan.n_sensors, 0), dtype=np.int64), zeros)
        some = _cast_select_kernel(*args, cand, count, tail[0], *no_disc, *tail[1:])
        every = _cast_kernel(*args, *tail)
        assert some[0].tobytes() == every[0].tobytes()
        # the incidence of a hit beyond range is dropped with it (World's answer is nan there)
        hit = np.isfinite(every[0])
        assert some[1][hit].tobytes() == every[1][hit].tobytes()
        if (x, y) == (6.0, 6.0):
            assert every[0].tolist() == [0.0] * len(fan)
    assert dropped > 0  # the reject ran


def test_a_far_circle_is_dropped_a_near_one_kept():
    # one sensor looking along +x, range 1 m from the origin
    body = np.array([[1.0], [0.0], [0.0], [1.0], [0.0], [0.0]])
    from sim.world_kernels import _sensor_boxes
    axis = np.array([[1.0, 0.0]])
    box = _sensor_boxes(body, np.zeros(1, dtype=np.int64), axis, 1.0)
    circles = np.array([[0.5, 0.1, 0.2],  # on the ray: kept
                        [3.0, 0.0, 0.5],  # 2.5 m away: dropped by the reach test
                        [0.5, 0.6, 0.1],  # within reach, 0.5 m beside the ray: box test
                        [1.25, 0.0, 0.3]])  # its near edge (0.95 m) inside range: kept
    cand, count = _fan_circles(circles, axis, box, 0.0, 0.0, 1.0, 0.0)
    assert cand[0, :count[0]].tolist() == [0, 3]


@pytest.mark.parametrize(("bucket_m", "n_circles"), [(0.7, 400), (0.3, 400), (2.0, 50),
                                                    (1.0, 3)])
def test_bucket_circle_clearance_equals_every_circle(bucket_m, n_circles):
    rng = np.random.default_rng(int(bucket_m * 10) + n_circles)
    world = _circle_world(rng, n_circles=n_circles, bucket_m=bucket_m)
    idx = world._circ_index
    points = np.vstack([rng.uniform(-1.0, 13.0, (200, 2)), [[6.0, 6.0], [6.1, 6.2]]])
    for px, py in points.tolist():
        fast = _bucket_circle_clearance(px, py, world._circ, idx.starts, idx.items, idx.x0,
                                        idx.y0, idx.bucket_m, idx.nx, idx.ny)
        slow = min(math.hypot(cx - px, cy - py) - r for cx, cy, r in world._circ.tolist())
        assert fast == _circle_clearance_kernel(px, py, world._circ)
        assert fast == pytest.approx(slow, abs=1e-15)
    # by hand: at the centre of circle 0 (radius 0.3) the depth is -0.3
    assert world.clearance((6.0, 6.0))[0] == pytest.approx(-0.3, abs=1e-15)


def test_a_world_of_circles_is_indexed_and_answers_like_the_unindexed_one():
    rng = np.random.default_rng(9)
    indexed = _circle_world(rng, n_circles=300, index_min=64)  # 300 circles >= 64 items
    brute = World(np.zeros((0, 4)), indexed._circ, [], indexed.bounds_m,
                  index_min_segments=10**9)
    assert indexed._use_index and not brute._use_index
    sensors = RangeSensors(RobotParams(), SimParams(), np.random.default_rng(0))
    fan, max_m = sensors._fan, sensors.max_range_m
    for x, y, h in rng.uniform((0.5, 0.5, -math.pi), (11.5, 11.5, math.pi), (30, 3)).tolist():
        win = indexed.fan_window(fan, x, y, max_m)
        assert len(win.circles) < len(indexed.circles)  # the window holds a part
        np.testing.assert_allclose(indexed.cast_fan(fan, x, y, h, max_m),
                                   brute.cast_fan(fan, x, y, h, max_m), rtol=1e-12,
                                   atol=1e-12)
        assert indexed.clearance((x, y)) == brute.clearance((x, y))


@pytest.mark.parametrize("seed", range(3))
def test_fan_cast_rules_out_only_humans_no_ray_reaches_and_reads_the_same(seed):
    """`World.cast_fan` / `fan_readings_m` rule out per sensor the humans' discs none of its
    rays reaches within range: every dropped disc is missed by every ray of its sensor (plain
    loop), and the cast equals the same rays tested against every disc, bit for bit."""
    rng = np.random.default_rng(80 + seed)
    circles = _circle_world(rng, n_circles=30)
    spots = [(*rng.uniform(0.0, 12.0, 2).tolist(), float(rng.uniform(0.2, 0.35)))
             for _ in range(60)]
    spots[1] = (6.9, 6.0, 0.3)  # right ahead of the pose (6.5, 6.0, 0) below
    humans = [Human([(hx, hy)], 1.0, "stand", radius_m=r) for hx, hy, r in spots]
    world = World(np.zeros((0, 4)), circles._circ, humans, circles.bounds_m, bucket_m=0.7,
                  index_min_segments=0)
    discs = world._dynamic_circles(0.0)
    assert discs.tolist() == [list(spot) for spot in spots]
    sensors = RangeSensors(RobotParams(), SimParams(), np.random.default_rng(0))
    fan, max_m = sensors._fan, sensors.max_range_m
    box = fan.sensor_box(max_m)
    dropped = human_echoes = 0
    poses = rng.uniform((1.0, 1.0, -math.pi), (11.0, 11.0, math.pi), (30, 3))
    poses[0] = [6.5, 6.0, 0.0]
    for x, y, h in poses.tolist():
        win = world.fan_window(fan, x, y, max_m)
        xr, yr, c, s = x - win.ref_x, y - win.ref_y, math.cos(h), math.sin(h)
        ray = _place_fan(fan.body, xr, yr, c, s)
        cand, count = _fan_circles(discs, fan.sensor_axis, box, x, y, c, s)
        for g in range(fan.n_sensors):
            kept = cand[g, :count[g]].tolist()
            assert kept == sorted(kept) and len(set(kept)) == len(kept)
            for k in sorted(set(range(len(discs))) - set(kept)):
                dropped += 1
                disc = [discs[k, 0] - win.ref_x, discs[k, 1] - win.ref_y, discs[k, 2]]
                for n in np.flatnonzero(fan.sensor_of_ray == g).tolist():
                    t, _cos = _python_circle_cast([disc], ray[1, n], ray[2, n], ray[3, n],
                                                  ray[4, n])
                    assert not t <= max_m
        # the same rays against every segment, circle and disc
        k_seg = len(win.seg_len)
        every_seg = np.tile(np.arange(k_seg), (fan.n_sensors, 1))
        every = _cast_kernel(win.ray_mat, win.seg_len, every_seg,
                             np.full(fan.n_sensors, k_seg, dtype=np.int64), fan.sensor_of_ray,
                             ray, win.circles, discs, win.ref_x, win.ref_y, max_m, True)
        dist, inc = world.cast_fan(fan, x, y, h, max_m, 0.0, return_incidence=True)
        assert dist.tobytes() == every[0].tobytes()
        want_inc = np.arccos(np.clip(every[1], 0.0, 1.0))
        want_inc[~np.isfinite(every[0])] = np.nan
        assert inc.tobytes() == want_inc.tobytes()
        noise = rng.standard_normal(sensors._n_readings)
        nearest = np.full(fan.n_sensors, np.inf)
        for n, g in enumerate(fan.sensor_of_ray.tolist()):
            nearest[g] = min(nearest[g], every[0][n])
        sigma, rel, lo, hi = sensors._model.T
        with np.errstate(invalid="ignore"):  # inf * 0 noise: nan, read as no echo
            v = nearest + noise * (sigma + rel * nearest)
        want = np.where(v <= hi, np.maximum(v, lo), np.inf)
        got = world.fan_readings_m(fan, x, y, h, max_m, 0.0, noise, sensors._model)
        assert got.tobytes() == want.tobytes()
        static = _cast_kernel(win.ray_mat, win.seg_len, every_seg,
                              np.full(fan.n_sensors, k_seg, dtype=np.int64),
                              fan.sensor_of_ray, ray, win.circles, np.zeros((0, 3)),
                              win.ref_x, win.ref_y, max_m, False)[0]
        human_echoes += int(np.sum(every[0] < static))
        if (x, y, h) == (6.5, 6.0, 0.0):
            assert dist.min() <= 0.6  # the disc ahead: 0.1 m from the front (0.2 m) ...
    assert dropped > 0 and human_echoes > 0  # the reject ran, and humans echoed
