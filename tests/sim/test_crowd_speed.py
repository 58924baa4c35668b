"""The crowd's shortcuts (issue 14's speed target) give the very numbers of the plain loops:
the compiled blind walks, the wall force's early reject, the overlap pass's tight grid, the
range fan's cull of far humans."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from nav.params import RobotParams
from sim import crowd_kernels as ck
from sim.crowd import Crowd, SocialForceParams, WalkTable, obstacle_primitives
from sim.params import SimParams
from sim.scenario import Human, HumanWalk
from sim.sensors import RangeSensors
from sim.world import World
from sim.world_kernels import _fan_readings_kernel


def _walkers():
    return [Human([(1.0, 1.0), (4.0, 1.0), (4.0, 5.0)], 0.8, "loop"),
            Human([(2.0, 2.0), (2.0, 6.0), (5.0, 6.0), (5.0, 6.0)], 1.1, "pingpong"),
            Human([(7.0, 7.0), (8.0, 8.0)], 0.5, "stand"),
            Human([(3.0, 3.0)], 1.0, "loop"),
            Human([(3.0, 3.0), (3.0, 3.0)], 0.5, "loop"),
            Human([(6.0, 1.0), (9.0, 4.0)], 0.0, "pingpong")]


def test_walk_table_gives_exactly_human_walk_position_at():
    humans = _walkers()
    walks = [HumanWalk(h) for h in humans]
    table = WalkTable(walks)
    times = np.concatenate([[0.0, -1.0, 3.75, 12.0, 1e4],
                            np.random.default_rng(2).uniform(0, 80, 200)])
    for t in times.tolist():
        assert table.positions_at(t).tolist() == [list(w.position_at(t)) for w in walks]
    # a subset: only those rows are written
    out = np.full((len(humans), 2), -7.0)
    table.positions_into(5.0, np.array([0, 2], np.int64), out)
    # by hand: the loop walker after 5 s has walked 4 m: 3 m along x, then 1 m up
    assert out[0].tolist() == [4.0, 2.0] and out[2].tolist() == [7.0, 7.0]
    assert np.all(out[[1, 3, 4, 5]] == -7.0)


@pytest.mark.parametrize("seed", range(3))
def test_wall_force_reject_gives_the_plain_formula(seed):
    """wall_repulsion = U0 / R exp(-gap / R) along the normal, 0 beyond the cutoff, with hypot:
    the squared-distance reject in front of it drops no force, at and around the cutoff too."""
    rng = np.random.default_rng(seed)
    p = SocialForceParams()
    u0, r_m, cut = p.wall_strength_m2_s2, p.wall_range_m, p.wall_cutoff_m
    x0, y0, x1, y1 = 0.0, 0.0, 2.0, 1.0
    for prim_r in (0.0, 0.3):
        for radius in (0.2, 0.25):
            # points at every gap from 0 to 2 cutoffs, and some just around the cutoff
            gaps = np.concatenate([rng.uniform(0.0, 2 * cut, 200),
                                   cut + rng.uniform(-1e-12, 1e-12, 50)])
            for gap in gaps.tolist():
                u, side = rng.uniform(0.0, 1.0), rng.choice([-1.0, 1.0])
                n = np.array([-1.0, 2.0]) / math.sqrt(5.0) * side
                px, py = np.array([x0, y0]) + u * np.array([x1 - x0, y1 - y0]) + \
                    (gap + prim_r + radius) * n
                got = ck.wall_repulsion(px, py, radius, x0, y0, x1, y1, prim_r, u0, r_m, cut)
                ex, ey = x1 - x0, y1 - y0
                uu = (px - x0) * ex + (py - y0) * ey
                uu = min(max(uu / (ex * ex + ey * ey), 0.0), 1.0)
                nx, ny = px - (x0 + uu * ex), py - (y0 + uu * ey)
                d = math.hypot(nx, ny)
                g = d - prim_r - radius
                want = (0.0, 0.0) if g > cut else (u0 / r_m * math.exp(-g / r_m) * nx / d,
                                                   u0 / r_m * math.exp(-g / r_m) * ny / d)
                # zero exactly where the plain formula is (the reject drops nothing it keeps);
                # the value itself to rounding (numba's exp against Python's)
                assert (got == (0.0, 0.0)) == (want == (0.0, 0.0))
                assert got == pytest.approx(want, rel=1e-13, abs=0.0)


@pytest.mark.parametrize("seed", range(3))
def test_overlap_pass_with_the_touch_grid_equals_the_full_grid(seed):
    """separate_bodies over the tight grid (primitives within a radius + margin of the cell)
    moves everyone exactly as over the grid that lists every primitive everywhere."""
    rng = np.random.default_rng(10 + seed)
    n = 40
    pos = rng.uniform(0.2, 9.8, (n, 2))
    vel = rng.uniform(-1.0, 1.0, (n, 2))
    radius = rng.uniform(0.2, 0.3, n)
    social = rng.random(n) < 0.8
    robot = np.array([5.0, 5.0, 0.3, -0.2, 0.2, 1.0])
    segments = np.array([[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 0, 10], [0, 10, 0, 0],
                         [4, 3, 6, 3.5], [2, 7, 2.2, 8]], float)
    prims = obstacle_primitives(segments, np.array([[7.0, 7.0, 0.4], [3.0, 5.0, 0.1]]))
    grid = np.array([-2.0, -2.0, 1.0, 14, 14])
    counts = np.full(14 * 14, len(prims))
    full = (np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
            np.tile(np.arange(len(prims), dtype=np.int64), 14 * 14))
    touch = ck.build_obstacle_grid(prims, -2.0, -2.0, 1.0, 14, 14, radius.max() + 0.5)
    assert len(touch[1]) < len(full[1]) / 10  # the tight grid is much shorter
    p1, v1, p2, v2 = pos.copy(), vel.copy(), pos.copy(), vel.copy()
    ck.separate_bodies(p1, v1, radius, social, robot, prims, *full, grid)
    ck.separate_bodies(p2, v2, radius, social, robot, prims, *touch, grid)
    assert not np.array_equal(p1, pos)  # something overlapped and was pushed out
    assert p1.tobytes() == p2.tobytes() and v1.tobytes() == v2.tobytes()


def test_crowd_builds_the_touch_grid_with_a_body_radius_reach():
    humans = [Human([(2.0, 2.0), (8.0, 2.0)], 1.0, "pingpong", behaviour="social")]
    segments = np.array([[0, 0, 10, 0], [5, 5, 5, 6]], float)
    crowd = Crowd(humans, segments, np.zeros((0, 3)), (0.0, 0.0, 10.0, 10.0))
    # the floor's edge segment reaches 0.25 + 0.5 m into the floor: only cell row 0 of the
    # floor (y in [0, 1)) lists it, while the force grid (reach 1.75 m) lists it in rows 0, 1
    gx0, gy0, cell, gnx = crowd._grid[:4]

    def rows_listing(start, items, prim):
        rows = set()
        for c in range(len(start) - 1):
            if prim in items[start[c]:start[c + 1]].tolist():
                rows.add(math.floor(gy0 + cell * (c // int(gnx))))
        return {r for r in rows if r >= 0}

    assert rows_listing(crowd._touch_start, crowd._touch_items, 0) == {0}
    assert rows_listing(crowd._cell_start, crowd._cell_items, 0) == {0, 1}


@pytest.mark.parametrize("seed", range(3))
def test_range_fan_with_far_humans_culled_reads_the_same(seed):
    """World.fan_readings_m casts a crowd's near humans only: the same readings as the fan
    kernel given every human."""
    rng = np.random.default_rng(20 + seed)
    humans = [Human([tuple(rng.uniform(0.5, 11.5, 2)), tuple(rng.uniform(0.5, 11.5, 2))],
                    1.0, "pingpong") for _ in range(40)]
    seg = np.array([[0, 0, 12, 0], [12, 0, 12, 12], [12, 12, 0, 12], [0, 12, 0, 0],
                    [5, 5, 7, 6]], float)
    world = World(seg, np.zeros((0, 3)), humans, (0.0, 0.0, 12.0, 12.0))
    sensors = RangeSensors(RobotParams(), SimParams(), np.random.default_rng(0))
    fan, max_m, model = sensors._fan, sensors.max_range_m, sensors._model
    echoes = 0
    for x, y, h, t in rng.uniform((1.0, 1.0, -math.pi, 0.0), (11.0, 11.0, math.pi, 30.0),
                                  (40, 4)).tolist():
        noise = rng.standard_normal(sensors._n_readings)
        got = world.fan_readings_m(fan, x, y, h, max_m, t, noise, model)
        win = world.fan_window(fan, x, y, max_m)
        want = _fan_readings_kernel(win.ray_mat, win.seg_len, win.seg_rel, win.circles,
                                    world._dynamic_circles(t), win.ref_x, win.ref_y, fan.body,
                                    fan.sensor_of_ray, fan.sensor_axis,
                                    fan.sensor_box(max_m), x, y, math.cos(h), math.sin(h),
                                    max_m, noise, model)
        assert got.tobytes() == want.tobytes()
        echoes += int(np.isfinite(got).sum())
    assert echoes > 0


def test_wall_force_all_around_gives_the_plain_formula():
    """Points all around a segment and a disc, beside their ends and corners too (where the
    nearest point is an end): the same forces as the formula."""
    rng = np.random.default_rng(7)
    p = SocialForceParams()
    u0, r_m, cut = p.wall_strength_m2_s2, p.wall_range_m, p.wall_cutoff_m
    for x0, y0, x1, y1, prim_r in ((0.0, 0.0, 2.0, 1.0, 0.0), (1.0, 1.0, 1.0, 1.0, 0.3),
                                   (0.0, 2.0, 0.0, -1.0, 0.0)):
        pts = rng.uniform(-4.0, 6.0, (3000, 2)).tolist()
        # and points just around the cutoff's box beside the segment
        far = cut + prim_r + 0.25
        pts += [[min(x0, x1) - far + e, y] for e, y in zip(rng.uniform(-1e-6, 1e-6, 200).tolist(),
                                                           rng.uniform(-4.0, 6.0, 200).tolist(), strict=True)]
        kept = 0
        for px, py in pts:
            got = ck.wall_repulsion(px, py, 0.25, x0, y0, x1, y1, prim_r, u0, r_m, cut)
            ex, ey = x1 - x0, y1 - y0
            l2 = ex * ex + ey * ey
            u = 0.0 if l2 == 0.0 else min(max(((px - x0) * ex + (py - y0) * ey) / l2, 0.0), 1.0)
            nx, ny = px - (x0 + u * ex), py - (y0 + u * ey)
            d = math.hypot(nx, ny)
            g = d - prim_r - 0.25
            want = (0.0, 0.0) if g > cut or d <= 0.0 else (
                u0 / r_m * math.exp(-g / r_m) * nx / d, u0 / r_m * math.exp(-g / r_m) * ny / d)
            assert (got == (0.0, 0.0)) == (want == (0.0, 0.0))
            assert got == pytest.approx(want, rel=1e-13, abs=0.0)
            kept += got != (0.0, 0.0)
        assert 100 < kept < len(pts) - 100  # both sides of the cutoff were tried


@pytest.mark.parametrize("half_angle_deg", [30.0, 90.0, 100.0, 180.0])
def test_fov_weight_shortcut_gives_the_plain_formula(half_angle_deg):
    """HM95 eq. 8 as written (1 where e . (-f) >= |f| cos phi, else c) against the kernel,
    whose shortcut for phi >= 90 deg skips |f| when e . (-f) >= 0."""
    rng = np.random.default_rng(int(half_angle_deg))
    cos_phi = math.cos(math.radians(half_angle_deg))
    for ex, ey, fx, fy in rng.normal(size=(2000, 4)).tolist() + [[1.0, 0.0, 0.0, 1.0],
                                                                 [1.0, 0.0, -0.0, 0.0]]:
        n = math.hypot(ex, ey)
        ex, ey = ex / n, ey / n
        plain = 1.0 if -(ex * fx + ey * fy) >= math.sqrt(fx * fx + fy * fy) * cos_phi else 0.5
        assert ck.fov_weight(ex, ey, fx, fy, cos_phi, 0.5) == plain


def test_neighbour_lists_are_the_plain_pairs_in_index_order():
    rng = np.random.default_rng(3)
    pos = rng.uniform(0.0, 10.0, (40, 2))
    pos[5] = pos[6]  # two at one point
    for reach in (0.0, 1.5, 4.0, np.inf):
        count = np.empty(40, np.int64)
        nb = np.empty((40, 39), np.int64)
        ck.neighbour_lists(pos, reach, count, nb)
        for a in range(40):
            plain = [b for b in range(40) if b != a and
                     (pos[a, 0] - pos[b, 0]) ** 2 + (pos[a, 1] - pos[b, 1]) ** 2 <= reach ** 2]
            assert nb[a, :count[a]].tolist() == plain


def test_the_crowd_step_on_neighbour_lists_gives_the_all_pairs_passes():
    """crowd_substeps looks only at the neighbour lists (one per sub-step, reach >= the
    pedestrian cutoff) in both the force and the overlap pass: a packed crowd (bodies pushed
    apart every step), a robot among them and walls, stepped 40 times, gives exactly what a
    plain loop of the same sub-step over every pair (social_accelerations and separate_bodies,
    whose wrappers list everyone) gives from the same state, to rounding (a pair the lists
    missed would be off by its push, millimetres)."""
    rng = np.random.default_rng(9)
    humans = []
    for _ in range(30):  # 30 walkers crossing a 4 m x 4 m room: they press together
        a, b = rng.uniform(0.5, 3.5, 2), rng.uniform(0.5, 3.5, 2)
        humans.append(Human([tuple(a.tolist()), tuple(b.tolist())], float(rng.uniform(0.8, 1.3)),
                            "pingpong", behaviour="social"))
    segments = np.array([[0, 0, 4, 0], [4, 0, 4, 4], [4, 4, 0, 4], [0, 4, 0, 0]], float)
    crowd = Crowd(humans, segments, np.zeros((0, 3)), (0.0, 0.0, 4.0, 4.0))
    plain = Crowd(humans, segments, np.zeros((0, 3)), (0.0, 0.0, 4.0, 4.0))
    p = plain
    tol = p.params.waypoint_tolerance_m
    robot = np.array([2.0, 2.0, 0.1, 0.0, 0.2, 1.0])
    pushed = 0
    for k in range(1, 41):
        p.pos1, p.vel = crowd.pos1.copy(), crowd.vel.copy()  # the same state before the step
        p.wp, p.step_dir = crowd.wp.copy(), crowd.step_dir.copy()
        crowd.advance(0.1 * k, (2.0 + 0.01 * (k - 1), 2.0), (0.1, 0.0), 0.2)
        # the plain sub-step (the kernel's own order): forces, integration, waypoints, the
        # robot's move, the overlap pass, the displacement limit
        pos, vel = p.pos1.copy(), p.vel
        start = pos.copy()
        rob = robot.copy()
        rob[0] = 2.0 + 0.01 * (k - 1)
        target = np.array([p._route_pts[p._route_start[h] + p.wp[h]] for h in range(30)])
        acc = np.zeros((30, 2))
        ck.social_accelerations(pos, vel, p.radius, p.social, target, p.v0, p.still, p.group,
                                rob, p._prims, p._cell_start, p._cell_items, p._grid, p._p,
                                acc)
        for h in range(30):
            v = vel[h] + acc[h] * 0.1
            sp = math.hypot(v[0], v[1])
            if sp > p.vmax[h]:
                v = v * p.vmax[h] / sp
            vel[h] = v
            pos[h] += v * 0.1
            p.path_m[h] += math.hypot(v[0], v[1]) * 0.1
            i = p._route_start[h] + p.wp[h]
            if math.hypot(p._route_pts[i, 0] - pos[h, 0], p._route_pts[i, 1] - pos[h, 1]) < tol:
                ck.advance_waypoint(h, p._route_start, p._route_n, p.mode, p.wp, p.step_dir)
        rob[0] += rob[2] * 0.1
        before = pos.copy()
        ck.separate_bodies(pos, vel, p.radius, p.social, rob, p._prims, p._touch_start,
                           p._touch_items, p._grid)
        pushed += int(np.any(pos != before))
        for h in range(30):
            d = pos[h] - start[h]
            moved = math.sqrt(d[0] * d[0] + d[1] * d[1])
            if moved > p.vmax[h] * 0.1:
                pos[h] = start[h] + d * (p.vmax[h] * 0.1) / moved
        p.pos0, p.pos1 = p.pos1, pos
        np.testing.assert_allclose(crowd.pos1, p.pos1, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(crowd.vel, p.vel, rtol=0.0, atol=1e-11)
    assert pushed > 20  # the overlap pass moved bodies in most steps


def test_crowd_discs_at_place_the_bodies_as_the_plain_interpolation():
    """Crowd.discs_at (one compiled call): pos1 from t1 on, pos0 up to t0, pos0 + f (pos1 -
    pos0) in between, the blind walkers at their walks' positions, radii in column 2; the
    step leaves the bodies of its end time, the same numbers."""
    rng = np.random.default_rng(5)
    humans = [Human([tuple(rng.uniform(1.0, 9.0, 2)), tuple(rng.uniform(1.0, 9.0, 2))],
                    float(rng.uniform(0.8, 1.2)), "pingpong",
                    behaviour="social" if k % 3 else "path", radius_m=0.2 + 0.01 * k)
             for k in range(12)]
    segments = np.array([[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 0, 10], [0, 10, 0, 0]], float)
    crowd = Crowd(humans, segments, np.zeros((0, 3)), (0.0, 0.0, 10.0, 10.0))
    walks = [HumanWalk(h) for h in humans]
    blind = [k for k in range(12) if k % 3 == 0]
    for step in range(1, 6):
        t1 = 0.1 * step
        crowd.advance(t1, (5.0, 5.0), (0.3, 0.0), 0.2)
        end = crowd.discs_at(t1)  # what the step left
        for t in (t1 - 0.1, t1 - 0.1 - 1e-3, t1 - 0.04, np.nextafter(t1, 0.0), t1, t1 + 0.05):
            t = float(t)
            if t >= crowd.t1 or crowd.t1 <= crowd.t0:
                want = crowd.pos1.copy()
            elif t <= crowd.t0:
                want = crowd.pos0.copy()
            else:
                f = (t - crowd.t0) / (crowd.t1 - crowd.t0)
                want = crowd.pos0 + f * (crowd.pos1 - crowd.pos0)
            for k in blind:
                want[k] = walks[k].position_at(t)
            got = crowd.discs_at(t)
            assert got[:, :2].tobytes() == want.tobytes()
            assert got[:, 2].tolist() == [h.radius_m for h in humans]
            assert crowd.positions_at(t).tobytes() == want.tobytes()
        crowd._discs_time = math.nan  # forget them: recomputed from the state, the same
        assert crowd.discs_at(t1).tobytes() == end.tobytes()


def test_positions_at_the_period_end_are_new_copies_of_the_step_centres():
    """At the step's end time positions_at copies the contiguous centres the step wrote (the
    discs' first two columns, a blind walker at its walk's position): each call a new array
    the caller may change; the world's human_positions of a crowd are these."""
    humans = [Human([(1.0 + k, 1.0), (1.0 + k, 8.0)], 1.0, "pingpong",
                    behaviour="path" if k == 2 else "social") for k in range(5)]
    segments = np.array([[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 0, 10], [0, 10, 0, 0]], float)
    crowd = Crowd(humans, segments, np.zeros((0, 3)), (0.0, 0.0, 10.0, 10.0))
    blind = HumanWalk(humans[2])
    for step in range(1, 4):
        t1 = 0.1 * step
        crowd.advance(t1, (5.0, 5.0), (0.0, 0.0), 0.2)
        first = crowd.positions_at(t1)
        assert first.flags.c_contiguous and first.shape == (5, 2)
        assert first.tobytes() == np.ascontiguousarray(crowd.discs_at(t1)[:, :2]).tobytes()
        assert first[2].tolist() == list(blind.position_at(t1))
        assert first[0].tolist() == crowd.pos1[0].tolist()
        first[:] = -1.0  # the caller's own array
        second = crowd.positions_at(t1)
        assert second is not first and np.all(second >= 0.0)
    world = World(segments, np.zeros((0, 3)), humans, (0.0, 0.0, 10.0, 10.0))
    world.attach_crowd(crowd)
    assert world.human_positions(crowd.t1).tobytes() == crowd.positions_at(crowd.t1).tobytes()


def test_an_all_social_crowd_after_the_period_end_is_the_step_end():
    """Every human social: at and after t1 (up to the next step) the bodies are the step's,
    the numbers ck.crowd_discs_at computes from the state (pos1 from t1 on); before t1 they
    are interpolated again. With a blind walker only t1 itself is the step's."""
    segments = np.array([[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 0, 10], [0, 10, 0, 0]], float)
    for blind in (False, True):
        humans = [Human([(1.0 + k, 1.0), (1.0 + k, 8.0)], 1.0, "pingpong",
                        behaviour="path" if blind and k == 1 else "social") for k in range(4)]
        crowd = Crowd(humans, segments, np.zeros((0, 3)), (0.0, 0.0, 10.0, 10.0))
        table = crowd._walk_table
        assert crowd.discs_at(0.0) is not crowd._step_discs  # no step since the reset
        for step in range(1, 4):
            t1 = 0.1 * step
            crowd.advance(t1, (5.0, 5.0), (0.0, 0.0), 0.2)
            for t in (np.nextafter(t1, 0.0), t1, np.nextafter(t1, 1.0), t1 + 0.05):
                t = float(t)
                want = np.empty((4, 3))
                ck.crowd_discs_at(crowd.pos0, crowd.pos1, crowd.radius, crowd.t0, crowd.t1, t,
                                  table.pts, table.cum, table.start, table.count, table.speed,
                                  table.loop, table.still, crowd._path_ids, want)
                got = crowd.discs_at(t)
                assert got.tobytes() == want.tobytes()
                assert crowd.positions_at(t).tobytes() == np.ascontiguousarray(
                    want[:, :2]).tobytes()
                step_end = t == t1 or (t > t1 and not blind)
                assert (got is crowd._step_discs) == step_end


def test_human_clearance_skips_only_discs_that_cannot_be_nearer():
    """_disc_clearance_kernel = min over the discs of hypot(centre - point) - radius, bit for
    bit (the plain loop), inside a disc and far from all of them too."""
    from sim.world_kernels import _disc_clearance_kernel

    rng = np.random.default_rng(8)
    for _ in range(300):
        n = int(rng.integers(0, 60))
        discs = np.column_stack([rng.uniform(-10, 10, (n, 2)), rng.uniform(0.05, 2.0, n)])
        px, py = rng.uniform(-12, 12, 2).tolist()
        want = math.inf
        for x, y, r in discs.tolist():
            want = min(want, float(np.hypot(x - px, y - py)) - r)
        assert _disc_clearance_kernel(px, py, discs) == want
    # inside two overlapping discs: the deeper one
    discs = np.array([[0.0, 0.0, 1.0], [0.5, 0.0, 2.0], [9.0, 9.0, 0.3]])
    assert _disc_clearance_kernel(0.4, 0.0, discs) == pytest.approx(0.1 - 2.0)


def test_wall_forces_of_shared_corners_are_the_plain_sum():
    """social_accelerations computes a force once for primitives that share their nearest
    point (the two edges of a box corner): the same sum, bit for bit, as adding
    wall_repulsion for every primitive the cell lists, at points all around boxes (beside
    corners, edges and a disc)."""
    boxes = [np.array([[x, y], [x + 0.6, y], [x + 0.6, y + 0.6], [x, y + 0.6]])
             for x, y in ((2.0, 2.0), (4.1, 2.3), (2.5, 4.4))]
    segments = np.vstack([np.hstack([b, np.roll(b, -1, axis=0)]) for b in boxes])
    circles = np.array([[5.0, 5.0, 0.3]])
    human = Human([(1.0, 1.0), (6.0, 6.0)], 1.0, "pingpong", behaviour="social")
    crowd = Crowd([human], segments, circles, (0.0, 0.0, 8.0, 8.0))
    p = crowd.params
    gx0, gy0, cell, gnx, gny = crowd._grid
    rng = np.random.default_rng(11)
    shared = 0
    for px, py in rng.uniform(0.5, 7.5, (3000, 2)).tolist():
        pos, vel = np.array([[px, py]]), np.array([[0.3, -0.2]])
        target = np.array([[6.0, 6.0]])
        acc = np.empty((1, 2))
        ck.social_accelerations(pos, vel, crowd.radius, crowd.social, target, crowd.v0,
                                crowd.still, crowd.group, np.zeros(6), crowd._prims,
                                crowd._cell_start, crowd._cell_items, crowd._grid, crowd._p,
                                acc)
        ax, ay, _, _ = ck.desired_acceleration(px, py, 0.3, -0.2, 6.0, 6.0, 1.0, False,
                                               crowd._p)
        ci = min(max(math.floor((px - gx0) / cell), 0), int(gnx) - 1)
        cj = min(max(math.floor((py - gy0) / cell), 0), int(gny) - 1)
        c = cj * int(gnx) + ci
        forces = []
        for k in range(crowd._cell_start[c], crowd._cell_start[c + 1]):
            x0, y0, x1, y1, r = crowd._prims[crowd._cell_items[k]].tolist()
            fx, fy = ck.wall_repulsion(px, py, human.radius_m, x0, y0, x1, y1, r,
                                       p.wall_strength_m2_s2, p.wall_range_m, p.wall_cutoff_m)
            ax += fx
            ay += fy
            if (fx, fy) != (0.0, 0.0):
                shared += (fx, fy) in forces
                forces.append((fx, fy))
        assert acc[0].tolist() == [ax, ay]
    assert shared > 100  # corners were met


def test_geometry_table_gives_the_plain_nearest_points():
    """prim_geometry stores each primitive's box, direction and |e|^2 (by hand for one
    segment); wall_nearest_point_of on it gives bit for bit wall_nearest_point's (near, q)
    for segments of every direction, zero-length ones and discs, near and far."""
    rng = np.random.default_rng(12)
    segments = np.vstack([rng.uniform(0.0, 6.0, (30, 4)), [[2.0, 2.0, 2.0, 2.0]],
                          [[1.0, 4.0, 1.0, 0.5]], [[5.0, 1.0, 0.5, 1.0]]])
    prims = obstacle_primitives(segments, np.array([[3.0, 3.0, 0.4], [0.5, 5.0, 0.1]]))
    geom = ck.prim_geometry(prims)
    row = geom[31]  # the segment (1, 4)-(1, 0.5)
    assert row[:ck.G_R + 1].tolist() == [1.0, 4.0, 1.0, 0.5, 0.0]
    assert row[[ck.G_XMIN, ck.G_XMAX, ck.G_YMIN, ck.G_YMAX]].tolist() == [1.0, 1.0, 0.5, 4.0]
    assert row[[ck.G_EX, ck.G_EY, ck.G_L2]].tolist() == [0.0, -3.5, 12.25]
    near = far = 0
    for px, py in rng.uniform(-2.0, 8.0, (400, 2)).tolist():
        for p in range(len(prims)):
            x0, y0, x1, y1, r = prims[p].tolist()
            for radius in (0.2, 0.25):
                want = ck.wall_nearest_point(px, py, radius, x0, y0, x1, y1, r, 1.5)
                got = ck.wall_nearest_point_of(px, py, radius, geom, p, 1.5)
                assert got == want
                near += want[0]
                far += not want[0]
    assert near > 1000 and far > 1000


def test_clearance_is_the_static_and_the_disc_kernel_in_one_call():
    """World.clearance (one compiled call for both parts) = the static distance of
    World.clearance without humans and the plain min over the discs of |c - p| - r."""
    rng = np.random.default_rng(13)
    humans = [Human([tuple(rng.uniform(0.5, 9.5, 2)), tuple(rng.uniform(0.5, 9.5, 2))], 1.0,
                    "pingpong", radius_m=float(rng.uniform(0.2, 0.3))) for _ in range(20)]
    seg = np.array([[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 0, 10], [0, 10, 0, 0],
                    [4, 4, 6, 5]], float)
    world = World(seg, np.array([[7.0, 2.0, 0.5]]), humans, (0.0, 0.0, 10.0, 10.0))
    empty = World(seg, np.array([[7.0, 2.0, 0.5]]), [], (0.0, 0.0, 10.0, 10.0))
    for x, y, t in rng.uniform((0.2, 0.2, 0.0), (9.8, 9.8, 20.0), (200, 3)).tolist():
        static, human = world.clearance((x, y), t)
        assert static == empty.clearance((x, y), t)[0]
        assert empty.clearance((x, y), t)[1] == math.inf
        want = min(float(np.hypot(hx - x, hy - y)) - r
                   for (hx, hy), r in zip(world.human_positions(t).tolist(),
                                          world.human_radii.tolist(), strict=True))
        assert human == want


@pytest.mark.parametrize(("behaviour", "pir_range_m"), [("path", None), ("social", None),
                                                         ("social", 2.5)])
def test_range_fan_and_pir_in_one_call_read_as_the_two_calls(behaviour, pir_range_m):
    """World.fan_readings_pir (the range fan and the PIR detectors in one compiled call, what
    SimRobot.sense uses on a crowd) gives fan_readings_m's readings and pir_flags' flags, at
    poses with the humans near (detections) and far, with walls hiding some of them; and a
    robot's frames are the same with the fused call as with the two calls."""
    from sim.engine import Simulation
    from sim.library import BUILDERS
    from sim.sensors import PirSensors

    rng = np.random.default_rng(5)
    sc = BUILDERS["crowd_doorway"]()  # walls between some of them
    sc.humans = [Human([tuple(rng.uniform(0.5, 11.5, 2)), tuple(rng.uniform(0.5, 11.5, 2))],
                       float(rng.uniform(0.6, 1.3)), "pingpong", behaviour=behaviour)
                 for _ in range(30)]
    world = World.from_scenario(sc)
    robot = sc.nav.robot
    sensors = RangeSensors(robot, SimParams(), np.random.default_rng(0))
    # the detectors' reach as the fan's (one window for both) or shorter (a window each)
    pir = PirSensors(robot if pir_range_m is None
                     else replace(robot, pir_max_range_m=pir_range_m))
    fan, max_m, model = sensors._fan, sensors.max_range_m, sensors._model
    fired = 0
    for x, y, h, t in rng.uniform((0.5, 0.5, -math.pi, 0.0), (11.5, 11.5, math.pi, 30.0),
                                  (300, 4)).tolist():
        noise = rng.standard_normal(sensors._n_readings)
        out = np.full(sensors._n_readings, -1.0)
        flags = world.fan_readings_pir(fan, x, y, h, max_m, t, noise, model, out,
                                       *pir.detector_args)
        want = world.fan_readings_m(fan, x, y, h, max_m, t, noise, model)
        assert out.tobytes() == want.tobytes()
        assert flags == world.pir_flags(pir.detector_args[0], x, y, h,
                                        *pir.detector_args[1:4], pir.detector_args[4], t)
        assert flags == pir.read(world, x, y, h, t)
        fired += any(flags)
    assert 30 < fired < 270
    if pir_range_m is not None:
        return
    # whole runs: every frame of the fused sensing equals the two calls'
    sc.goal = (11.0, 6.0)
    fused, plain = Simulation(sc, seed=2), Simulation(sc, seed=2)
    assert fused.robot._fused_pir
    plain.robot._fused_pir = False
    detections = 0
    for _ in range(120):
        a, b = fused.step(), plain.step()
        assert a.frame == b.frame and a.true_pose == b.true_pose
        detections += any(a.frame.pir_detected)
        if a.done:
            break
    assert detections > 0
