"""The social force model (sim/crowd.py, sim/crowd_kernels.py): forces against hand-computed
cases, the compiled kernels against plain Python loops, and the crowd's behaviour."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim import crowd_kernels as ck
from sim.crowd import Crowd, SocialForceParams, humans_alone, obstacle_primitives, robot_cost
from sim.scenario import Human

P = SocialForceParams().as_array()
V0, SIGMA, TAU = 2.1, 0.3, 0.5  # HM95's published values, as the defaults must be
NO_GRID = (np.zeros(1, np.int64), np.zeros(0, np.int64), np.array([0.0, 0.0, 1.0, 1, 1]))


# -- the terms, by hand -----------------------------------------------------------------------
def test_desired_force_is_v0_e_minus_v_over_tau():
    # at rest at the origin, target (3, 4): e = (0.6, 0.8), v0 = 1 -> (v0 e - 0) / 0.5
    ax, ay, ex, ey = ck.desired_acceleration(0.0, 0.0, 0.0, 0.0, 3.0, 4.0, 1.0, False, P)
    assert (ax, ay) == pytest.approx((1.2, 1.6))
    assert (ex, ey) == pytest.approx((0.6, 0.8))
    # walking at (0.5, 0): (0.6 - 0.5, 0.8) / 0.5
    ax, ay, _, _ = ck.desired_acceleration(0.0, 0.0, 0.5, 0.0, 3.0, 4.0, 1.0, False, P)
    assert (ax, ay) == pytest.approx((0.2, 1.6))


def test_a_standing_human_walks_back_at_most_stand_speed():
    # 2 m from its place: (place - x) / 1 s = 2 m/s, capped at 0.5 m/s -> 0.5 e / tau = e
    ax, ay, ex, ey = ck.desired_acceleration(1.0, 1.0, 0.0, 0.0, 1.0, 3.0, 0.0, True, P)
    assert (ax, ay) == pytest.approx((0.0, 1.0))
    assert (ex, ey) == (0.0, 0.0)
    # 0.2 m off: desired 0.2 m/s (uncapped) -> 0.2 / 0.5 = 0.4 m/s^2
    ax, ay, _, _ = ck.desired_acceleration(0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, True, P)
    assert (ax, ay) == pytest.approx((-0.4, 0.0))


def test_repulsion_of_a_standing_pedestrian_is_radial_exponential():
    # b at rest 1 m away on -x: b = |r| = 1; force = V0/sigma exp(-(1 - 0.5)/sigma) along +x
    fx, fy = ck.pedestrian_repulsion(1.0, 0.0, 0.0, 0.0, 0.5, V0, SIGMA, 2.0)
    assert fx == pytest.approx(7.0 * math.exp(-0.5 / 0.3))
    assert fy == pytest.approx(0.0, abs=1e-15)
    assert fx == pytest.approx(1.3222, abs=1e-4)


def test_repulsion_of_an_approaching_pedestrian_uses_the_ellipse():
    # b 2 m behind a on the x axis walks toward a at 0.5 m/s: s = 0.5 * 2 s = 1 m,
    # r - s e = (1, 0), 2b = sqrt((2 + 1)^2 - 1^2) = sqrt(8), b = 1.41421;
    # db/dr = (2 + 1) / (4 b) * (1 + 1) = 1.06066 along x
    b = 0.5 * math.sqrt(8.0)
    expected = 7.0 * math.exp(-(b - 0.5) / 0.3) * (3.0 / (4.0 * b) * 2.0)
    fx, fy = ck.pedestrian_repulsion(2.0, 0.0, 0.5, 0.0, 0.5, V0, SIGMA, 2.0)
    assert fx == pytest.approx(expected)
    assert fx == pytest.approx(0.3525, abs=1e-4)
    assert fy == pytest.approx(0.0, abs=1e-15)
    # walking away, b's ellipse points the other way: weaker than when it approaches
    away, _ = ck.pedestrian_repulsion(2.0, 0.0, -0.5, 0.0, 0.5, V0, SIGMA, 2.0)
    assert 0.0 < away < fx


def test_repulsion_head_on_at_distance_s_stays_finite():
    # r = s e_b: the ellipse degenerates (b -> 0): pushed straight away, strength bounded
    fx, fy = ck.pedestrian_repulsion(2.0, 0.0, 1.0, 0.0, 0.5, V0, SIGMA, 2.0)
    assert math.isfinite(fx) and fx > 0.0 and fy == 0.0
    assert fx == pytest.approx(7.0 * math.exp(-(ck.B_MIN_M - 0.5) / 0.3))


def test_field_of_view_weight():
    cos_phi = math.cos(math.radians(100.0))
    # walking +x, the source ahead (force points back, -x): full weight
    assert ck.fov_weight(1.0, 0.0, -1.0, 0.0, cos_phi, 0.5) == 1.0
    # source straight behind (force points +x): c = 0.5
    assert ck.fov_weight(1.0, 0.0, 1.0, 0.0, cos_phi, 0.5) == 0.5
    # source 95 deg off the walking direction: inside the 100 deg half angle
    a = math.radians(95.0)
    assert ck.fov_weight(1.0, 0.0, -math.cos(a), -math.sin(a), cos_phi, 0.5) == 1.0
    a = math.radians(105.0)
    assert ck.fov_weight(1.0, 0.0, -math.cos(a), -math.sin(a), cos_phi, 0.5) == 0.5
    # a standing human (no walking direction) sees all around
    assert ck.fov_weight(0.0, 0.0, 1.0, 0.0, cos_phi, 0.5) == 1.0


def test_keep_right_turns_a_share_of_the_head_on_push_to_the_right():
    # walking +x, pushed back by (-2, 0.5): head-on part 2; 0.2 x 2 to the right (0, -1)
    assert ck.keep_right(1.0, 0.0, -2.0, 0.5, 0.2) == pytest.approx((-2.0, 0.1))
    # a push from behind (along e) is left alone; so is everything for a standing human
    assert ck.keep_right(1.0, 0.0, 2.0, 0.5, 0.2) == (2.0, 0.5)
    assert ck.keep_right(0.0, 0.0, -2.0, 0.5, 0.2) == (-2.0, 0.5)


def test_wall_repulsion_is_u0_over_r_exp_of_the_gap():
    # centre 1 m above the wall y = 0, body radius 0.25: gap 0.75 m -> 10/0.2 exp(-0.75/0.2)
    fx, fy = ck.wall_repulsion(0.0, 1.0, 0.25, -5.0, 0.0, 5.0, 0.0, 0.0, 10.0, 0.2, 1.5)
    assert fx == pytest.approx(0.0, abs=1e-15)
    assert fy == pytest.approx(50.0 * math.exp(-3.75))
    # past the segment's end the nearest point is the end: (6, 1) - (5, 0), gap sqrt(2) - 0.25
    fx, fy = ck.wall_repulsion(6.0, 1.0, 0.25, -5.0, 0.0, 5.0, 0.0, 0.0, 10.0, 0.2, 1.5)
    mag = 50.0 * math.exp(-(math.sqrt(2.0) - 0.25) / 0.2)
    assert (fx, fy) == pytest.approx((mag / math.sqrt(2.0), mag / math.sqrt(2.0)))
    # a disc primitive of radius 0.5 at (0, 0), centre at (1, 0): gap 1 - 0.5 - 0.25
    fx, fy = ck.wall_repulsion(1.0, 0.0, 0.25, 0.0, 0.0, 0.0, 0.0, 0.5, 10.0, 0.2, 1.5)
    assert fx == pytest.approx(50.0 * math.exp(-0.25 / 0.2))
    # beyond the cutoff: nothing
    assert ck.wall_repulsion(0.0, 2.0, 0.25, -5.0, 0.0, 5.0, 0.0, 0.0, 10.0, 0.2, 1.5) == (0, 0)


def _accelerations(pos, vel, group, robot=None, prims=None, grid=NO_GRID, target=None,
                   v0=None, still=None, social=None):
    n = len(pos)
    robot = np.zeros(6) if robot is None else robot
    prims = np.zeros((0, 5)) if prims is None else prims
    out = np.zeros((n, 2))
    ck.social_accelerations(np.asarray(pos, float), np.asarray(vel, float), np.full(n, 0.25),
                            np.ones(n, bool) if social is None else social,
                            np.asarray(pos, float) if target is None else target,
                            np.zeros(n) if v0 is None else v0,
                            np.ones(n, bool) if still is None else still,
                            np.asarray(group, np.int64), robot, prims, grid[0], grid[1],
                            grid[2], P, out)
    return out


def test_group_coherence_pulls_a_straggler_toward_the_centre_of_mass():
    # three standing members on the x axis at 0, 2.2, 2.6 (centroid 1.6): member 0 is 1.6 m
    # from it, more than (3 - 1) / 2 = 1 m: + beta2 = 1 m/s^2 toward it; members 1 and 2 are
    # 0.4 m apart (< 0.55): each pushed off the other by beta3 = 1 m/s^2, and 0.6 / 1.0 m from
    # the centroid (< 1 m): no coherence. Members feel no elliptical repulsion from each other.
    pos = [(0.0, 0.0), (2.2, 0.0), (2.6, 0.0)]
    acc = _accelerations(pos, np.zeros((3, 2)), [0, 0, 0])
    assert acc[0] == pytest.approx((1.0, 0.0))
    assert acc[1] == pytest.approx((-1.0, 0.0))
    assert acc[2] == pytest.approx((1.0, 0.0))
    # the same people alone: pure elliptical repulsion, 1 and 2 push each other hard
    alone = _accelerations(pos, np.zeros((3, 2)), [-1, -1, -1])
    push = 7.0 * math.exp(-(0.4 - 0.5) / 0.3)
    assert alone[2, 0] == pytest.approx(push + 7.0 * math.exp(-(2.6 - 0.5) / 0.3))


def test_the_robot_repels_like_a_pedestrian_with_its_radius():
    # a standing human at (1, 0), the robot (radius 0.2) at rest at the origin
    robot = np.array([0.0, 0.0, 0.0, 0.0, 0.2, 1.0])
    acc = _accelerations([(1.0, 0.0)], np.zeros((1, 2)), [-1], robot=robot)
    assert acc[0] == pytest.approx((7.0 * math.exp(-(1.0 - 0.45) / 0.3), 0.0))
    absent = robot.copy()
    absent[5] = 0.0
    assert _accelerations([(1.0, 0.0)], np.zeros((1, 2)), [-1], robot=absent)[0] == \
        pytest.approx((0.0, 0.0))


# -- the kernels against plain loops ----------------------------------------------------------
def _reference_accelerations(pos, vel, radius, social, target, v0, still, group, robot, prims,
                             p: SocialForceParams):
    """Plain Python: the model's equations, written out per pair (no grid: every primitive)."""
    n = len(pos)
    out = np.zeros((n, 2))
    cos_phi = math.cos(math.radians(p.fov_half_angle_deg))

    def repulsion(r, vb, rsum, strength):
        rn = math.hypot(*r)
        s_vec = vb * p.ellipse_step_s
        s = math.hypot(*s_vec)
        q = r - s_vec
        qn = math.hypot(*q)
        b = 0.5 * math.sqrt(max((rn + qn) ** 2 - s * s, 0.0))
        grad = (rn + qn) / (4.0 * b) * (r / rn + q / qn)
        return strength / p.pedestrian_range_m * math.exp(
            -(b - rsum) / p.pedestrian_range_m) * grad

    def weight(e, f):
        if not e.any():
            return 1.0
        return 1.0 if -(e @ f) >= math.hypot(*f) * cos_phi else p.fov_behind_weight

    def right(e, f):
        head_on = -(e @ f)
        return f + p.keep_right_share * head_on * np.array([e[1], -e[0]]) if head_on > 0 else f

    for a in range(n):
        if not social[a]:
            continue
        d = target[a] - pos[a]
        dist = math.hypot(*d)
        if still[a]:
            want = d / p.stand_arrive_s
            if math.hypot(*want) > p.stand_speed_m_s:
                want = want / math.hypot(*want) * p.stand_speed_m_s
            e = np.zeros(2)
        else:
            e = d / dist
            want = v0[a] * e
        acc = (want - vel[a]) / p.relaxation_time_s
        for b in range(n):
            if b == a or (group[a] >= 0 and group[b] == group[a]):
                continue
            r = pos[a] - pos[b]
            if math.hypot(*r) > p.pedestrian_cutoff_m:
                continue
            f = repulsion(r, vel[b], radius[a] + radius[b], p.pedestrian_strength_m2_s2)
            acc = acc + weight(e, f) * right(e, f)
        if robot[5] > 0:
            r = pos[a] - robot[:2]
            if math.hypot(*r) <= p.pedestrian_cutoff_m:
                f = repulsion(r, robot[2:4], radius[a] + robot[4],
                              p.pedestrian_strength_m2_s2 * p.robot_strength_factor)
                acc = acc + weight(e, f) * right(e, f)
        for x0, y0, x1, y1, pr in prims:
            seg = np.array([x1 - x0, y1 - y0])
            u = 0.0 if not seg.any() else min(max((pos[a] - (x0, y0)) @ seg / (seg @ seg), 0), 1)
            nvec = pos[a] - (np.array([x0, y0]) + u * seg)
            gap = math.hypot(*nvec) - pr - radius[a]
            if gap <= p.wall_cutoff_m:
                acc = acc + p.wall_strength_m2_s2 / p.wall_range_m * math.exp(
                    -gap / p.wall_range_m) * nvec / math.hypot(*nvec)
        if group[a] >= 0:
            members = [b for b in range(n) if group[b] == group[a]]
            for b in members:
                r = pos[a] - pos[b]
                if b != a and 0 < math.hypot(*r) < p.group_repulsion_distance_m:
                    acc = acc + p.group_repulsion_m_s2 * r / math.hypot(*r)
            c = pos[members].mean(axis=0) - pos[a]
            if len(members) > 1 and math.hypot(*c) > 0.5 * (len(members) - 1):
                acc = acc + p.group_coherence_m_s2 * c / math.hypot(*c)
        out[a] = acc
    return out


def _random_crowd(seed: int, n: int = 24):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(1.0, 9.0, (n, 2))
    vel = rng.uniform(-1.0, 1.0, (n, 2))
    radius = rng.uniform(0.2, 0.3, n)
    social = rng.random(n) < 0.8
    still = rng.random(n) < 0.2
    target = rng.uniform(0.0, 10.0, (n, 2))
    v0 = rng.uniform(0.6, 1.4, n)
    group = np.where(rng.random(n) < 0.3, rng.integers(0, 3, n), -1).astype(np.int64)
    robot = np.array([5.0, 5.0, 0.3, -0.2, 0.2, 1.0])
    segments = np.array([[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 0, 10], [0, 10, 0, 0],
                         [4, 3, 6, 3.5]], float)
    prims = obstacle_primitives(segments, np.array([[7.0, 7.0, 0.4]]))
    return pos, vel, radius, social, target, v0, still, group, robot, prims


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_social_accelerations_kernel_matches_the_plain_loop(seed):
    pos, vel, radius, social, target, v0, still, group, robot, prims = _random_crowd(seed)
    params = SocialForceParams()
    # the grid lists every primitive in every cell that could reach: the same sum as "all"
    reach = params.wall_cutoff_m + radius.max()
    start, items = ck.build_obstacle_grid(prims, -2.0, -2.0, 1.0, 14, 14, reach)
    out = np.zeros_like(pos)
    ck.social_accelerations(pos, vel, radius, social, target, v0, still, group, robot, prims,
                            start, items, np.array([-2.0, -2.0, 1.0, 14, 14]),
                            params.as_array(), out)
    expected = _reference_accelerations(pos, vel, radius, social, target, v0, still, group,
                                        robot, prims, params)
    # the kernel's sqrt of squares vs hypot here: a few ulp, amplified where two bodies overlap
    np.testing.assert_allclose(out, expected, rtol=1e-9, atol=1e-12)
    assert np.all(out[~social] == 0.0)


def test_obstacle_grid_lists_each_primitive_where_it_can_reach():
    prims = obstacle_primitives(np.array([[0.5, 0.5, 2.5, 0.5]]), np.array([[5.5, 5.5, 0.2]]))
    start, items = ck.build_obstacle_grid(prims, 0.0, 0.0, 1.0, 8, 8, 1.0)
    cells = {c: set(items[start[c]:start[c + 1]].tolist()) for c in range(64)}
    # the segment's box [0.5, 2.5] x [0.5, 0.5] grown by 1 m: columns 0..3, rows 0..1
    assert {c for c, s in cells.items() if 0 in s} == {j * 8 + i for i in range(4)
                                                        for j in range(2)}
    # the disc (5.5, 5.5), r 0.2, grown by 1.2: [4.3, 6.7] -> cells 4..6 both ways
    assert {c for c, s in cells.items() if 1 in s} == {j * 8 + i for i in range(4, 7)
                                                        for j in range(4, 7)}


def test_waypoints_loop_and_pingpong():
    route_start = np.array([0, 3], np.int64)
    route_n = np.array([3, 3], np.int64)
    mode = np.array([ck.MODE_LOOP, ck.MODE_PINGPONG], np.int64)
    wp = np.array([1, 1], np.int64)
    step = np.ones(2, np.int64)
    seen = [[], []]
    for _ in range(5):
        for h in (0, 1):
            ck.advance_waypoint(h, route_start, route_n, mode, wp, step)
            seen[h].append(int(wp[h]))
    assert seen[0] == [2, 0, 1, 2, 0]
    assert seen[1] == [2, 1, 0, 1, 2]


def test_one_crowd_step_matches_the_plain_loop():
    """crowd_substeps = accelerations, v += a dt capped at v_max, x += v dt (and no overlap
    to separate here: the humans are spread out), in a plain loop."""
    humans = [Human([(2.0, 2.0), (8.0, 2.0)], 1.0, "pingpong", behaviour="social"),
              Human([(8.0, 2.6), (2.0, 2.6)], 1.2, "pingpong", behaviour="social"),
              Human([(5.0, 8.0), (5.0, 1.0)], 0.8, "pingpong", behaviour="path"),
              Human([(2.0, 8.0)], 0.0, "stand", behaviour="social")]
    segments = np.array([[0, 0, 10, 0], [10, 0, 10, 10], [10, 10, 0, 10], [0, 10, 0, 0]], float)
    crowd = Crowd(humans, segments, np.zeros((0, 3)), (0.0, 0.0, 10.0, 10.0))
    params = crowd.params
    for k in range(1, 4):
        pos0, vel0 = crowd.pos1.copy(), crowd.vel.copy()
        t1 = 0.1 * k
        walker1 = np.array(humans[2].position_at(t1))
        vel0[2] = (walker1 - pos0[2]) / 0.1
        robot = np.array([5.0, 5.0, 0.2, 0.0, 0.2, 1.0])
        target = np.array([humans[i].path[int(crowd.wp[i])] for i in range(4)], float)
        acc = _reference_accelerations(pos0, vel0, crowd.radius, crowd.social, target, crowd.v0,
                                       crowd.still, crowd.group, robot, np.zeros((0, 5)),
                                       params)
        crowd.advance(t1, (5.0, 5.0), (0.2, 0.0), 0.2)
        for i in (0, 1, 3):
            v = vel0[i] + acc[i] * 0.1
            vmax = 1.3 * (0.5 if i == 3 else humans[i].speed_m_s)
            if math.hypot(*v) > vmax:
                v = v / math.hypot(*v) * vmax
            np.testing.assert_allclose(crowd.vel[i], v, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(crowd.pos1[i], pos0[i] + v * 0.1, rtol=1e-12,
                                       atol=1e-12)
        np.testing.assert_allclose(crowd.pos1[2], walker1, atol=1e-12)  # blind: its walk
        # the speeds the PIR reads: |v| of the social ones, the blind walker's walking speed
        speeds = crowd.speeds_m_s()
        assert speeds[2] == 0.8
        for i in (0, 1, 3):
            assert speeds[i] == pytest.approx(math.hypot(*crowd.vel[i]), rel=1e-15)


def test_overlapping_bodies_are_separated_along_the_normal():
    # two social humans 0.3 m apart (radii 0.25): each moved 0.1 m out; a third overlapping the
    # robot (radius 0.2) by 0.05 m is moved 0.05 m out and loses its velocity into the robot
    pos = np.array([[1.0, 1.0], [1.3, 1.0], [5.0, 5.4]])
    vel = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, -1.0]])
    robot = np.array([5.0, 5.0, 0.0, 0.0, 0.2, 1.0])
    ck.separate_bodies(pos, vel, np.full(3, 0.25), np.ones(3, bool), robot, np.zeros((0, 5)),
                       *NO_GRID)
    np.testing.assert_allclose(pos, [[0.9, 1.0], [1.4, 1.0], [5.0, 5.45]], atol=1e-12)
    np.testing.assert_allclose(vel[2], [0.0, 0.0], atol=1e-12)


# -- the crowd's behaviour --------------------------------------------------------------------
def _hall():
    return np.array([[0, 0, 20, 0], [20, 0, 20, 6], [20, 6, 0, 6], [0, 6, 0, 0]], float)


def test_two_walkers_head_on_step_aside_and_pass():
    humans = [Human([(2.0, 3.0), (18.0, 3.0)], 1.0, "pingpong", behaviour="social"),
              Human([(18.0, 3.02), (2.0, 3.02)], 1.0, "pingpong", behaviour="social")]
    crowd = Crowd(humans, _hall(), np.zeros((0, 3)), (0.0, 0.0, 20.0, 6.0))
    closest = math.inf
    for k in range(1, 141):
        crowd.advance(0.1 * k)
        closest = min(closest, math.dist(crowd.pos1[0], crowd.pos1[1]))
    assert closest > 0.5 + 0.1  # they never touched (0.5 = the sum of the radii)
    assert crowd.pos1[0, 0] > 14.0 and crowd.pos1[1, 0] < 6.0  # and both got past


def test_a_walker_steps_around_a_standing_robot():
    humans = [Human([(2.0, 3.0), (18.0, 3.0)], 1.0, "pingpong", behaviour="social")]
    crowd = Crowd(humans, _hall(), np.zeros((0, 3)), (0.0, 0.0, 20.0, 6.0))
    gaps = []
    for k in range(1, 161):
        crowd.advance(0.1 * k, (10.0, 3.0), (0.0, 0.0), 0.2)
        gaps.append(math.dist(crowd.pos1[0], (10.0, 3.0)) - 0.45)
    assert min(gaps) > 0.2
    assert crowd.pos1[0, 0] > 15.0
    # without the robot it walks straight through (x = 10 on y = 3)
    alone = humans_alone(humans, _world(humans), 16.0, 0.1)
    assert alone.pos1[0, 1] == pytest.approx(3.0, abs=1e-9)
    extra, delay = robot_cost(crowd, alone)
    assert extra > 0.0  # the detour around the robot
    assert delay > 0.0  # and the time it lost


class _Geometry:
    def __init__(self, humans):
        self.humans = humans
        self.segments = _hall()
        self.circles = np.zeros((0, 3))
        self.bounds_m = (0.0, 0.0, 20.0, 6.0)


def _world(humans):
    return _Geometry(humans)


def test_a_far_robot_costs_nothing_and_runs_are_deterministic():
    humans = [Human([(2.0, 2.0), (18.0, 2.0)], 1.0, "loop", behaviour="social"),
              Human([(18.0, 4.0), (2.0, 4.0)], 1.1, "pingpong", behaviour="social"),
              Human([(10.0, 1.0), (10.0, 5.0)], 0.7, "pingpong")]
    a = Crowd(humans, _hall(), np.zeros((0, 3)), (0.0, 0.0, 20.0, 6.0))
    b = Crowd(humans, _hall(), np.zeros((0, 3)), (0.0, 0.0, 20.0, 6.0))
    for k in range(1, 301):  # the robot 100 m away: beyond every cutoff
        a.advance(0.1 * k, (100.0, 100.0), (0.5, 0.0), 0.2)
        b.advance(0.1 * k, (100.0, 100.0), (0.5, 0.0), 0.2)
    assert np.array_equal(a.pos1, b.pos1)
    alone = humans_alone(humans, _world(humans), 30.0, 0.1)
    assert np.array_equal(a.pos1, alone.pos1)
    assert robot_cost(a, alone) == (0.0, 0.0)
    # route progress: the loop walker's 30 s at about 1 m/s
    assert 20.0 < a.progress_m()[0] <= 30.0 * 1.3


def test_positions_between_steps_are_linear_and_path_humans_exact():
    humans = [Human([(2.0, 2.0), (18.0, 2.0)], 1.0, "pingpong", behaviour="social"),
              Human([(10.0, 1.0), (10.0, 5.0)], 0.5, "pingpong")]
    crowd = Crowd(humans, _hall(), np.zeros((0, 3)), (0.0, 0.0, 20.0, 6.0))
    crowd.advance(0.1)
    crowd.advance(0.2)
    mid = crowd.positions_at(0.15)
    np.testing.assert_allclose(mid[0], 0.5 * (crowd.pos0[0] + crowd.pos1[0]))
    assert tuple(mid[1]) == pytest.approx(humans[1].position_at(0.15))
    assert crowd.max_speed_m_s == pytest.approx(1.3)


def test_params_validate():
    with pytest.raises(ValueError, match="relaxation_time_s"):
        SocialForceParams(relaxation_time_s=0.0).validate()
    with pytest.raises(ValueError, match="fov_half_angle_deg"):
        SocialForceParams(fov_half_angle_deg=270.0).validate()
    with pytest.raises(ValueError, match="wall_range_m"):
        SocialForceParams(wall_range_m=math.nan).validate()


def test_no_human_moves_faster_than_vmax_even_when_pushed():
    # three walkers squeezed into a 0.8 m gap between two discs: pushes and forces are large,
    # yet each step moves each of them at most vmax * dt (the robot's clearance bound)
    humans = [Human([(1.0, 3.0 + 0.1 * i), (19.0, 3.0)], 1.2, "pingpong", behaviour="social")
              for i in range(3)]
    circles = np.array([[10.0, 2.35, 0.5], [10.0, 3.65, 0.5]])
    crowd = Crowd(humans, _hall(), circles, (0.0, 0.0, 20.0, 6.0))
    for k in range(1, 301):
        before = crowd.pos1.copy()
        crowd.advance(0.1 * k, (10.0, 3.0), (0.0, 0.0), 0.1)
        step = np.hypot(*(crowd.pos1 - before).T)
        assert np.all(step <= 1.3 * 1.2 * 0.1 + 1e-12)
