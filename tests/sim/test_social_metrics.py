"""Social metrics (sim/metrics.py SocialAccumulator), the Human's social fields in scenario
files, and social humans in the closed loop (sim/robot.py, sim/world.py's crowd hook)."""

from __future__ import annotations

import copy
import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from nav.types import Pose2D
from sim.crowd import run_with_social_metrics
from sim.engine import Simulation
from sim.library import BUILDERS
from sim.metrics import SocialAccumulator
from sim.scenario import Human, ScenarioError
from sim.scenario_file import scenario_from_dict, scenario_to_dict


def _record(t, robot_xy, humans_xy, dt=0.1):
    return SimpleNamespace(time_s=t, end_time_s=t + dt, true_pose=Pose2D(*robot_xy, 0.0),
                           human_positions=np.array(humans_xy, float).reshape(-1, 2))


def _standing(x, y):
    return Human([(x, y)], 0.0, "stand")


def test_zone_times_and_minimum_gap_by_hand():
    # robot (radius 0.2) at the origin; a human (0.25) 1.0 m away for 3 steps (gap 0.55: in
    # the personal 1.2 m zone, not the intimate 0.45 m), then 0.8 m (gap 0.35: both) for 2
    acc = SocialAccumulator([_standing(0.0, 0.0)], 0.2)
    for k, x in enumerate([1.0, 1.0, 1.0, 0.8, 0.8]):
        acc.add(_record(0.1 * k, (0.0, 0.0), [(x, 0.0)]))
    m = acc.result()
    assert m.personal_time_s == pytest.approx(0.5)
    assert m.intimate_time_s == pytest.approx(0.2)
    assert m.min_human_gap_m == pytest.approx(0.35)
    assert m.contacts == 0
    assert math.isnan(m.humans_extra_path_m)


def test_a_walker_closing_on_a_standing_robot_is_the_walkers_contact():
    # the human walks in at 1 m/s from +x; the robot stands: gap 0.25, 0.15, 0.05, 0.0 (touch)
    acc = SocialAccumulator([_standing(0.0, 0.0)], 0.2)
    for k, x in enumerate([0.7, 0.6, 0.5, 0.45, 0.45, 0.45]):
        acc.add(_record(0.1 * k, (0.0, 0.0), [(x, 0.0)]))
    m = acc.result()
    assert (m.contacts, m.robot_contacts, m.human_contacts) == (1, 0, 1)


def test_a_robot_driving_into_a_standing_human_is_the_robots_contact():
    acc = SocialAccumulator([_standing(1.0, 0.0)], 0.2)
    for k, x in enumerate([0.25, 0.35, 0.45, 0.55, 0.55]):  # the robot drives +x at 1 m/s
        acc.add(_record(0.1 * k, (x, 0.0), [(1.0, 0.0)]))
    m = acc.result()
    assert (m.contacts, m.robot_contacts, m.human_contacts) == (1, 1, 0)


def test_who_closed_faster_is_at_fault_and_a_release_ends_the_episode():
    # robot 0.2 m/s toward the human, human 0.5 m/s toward the robot: the human's contact;
    # then they part (gap > 0.04) and the robot drives in alone: a second, robot's, contact
    acc = SocialAccumulator([_standing(0.0, 0.0)], 0.2)
    steps = [(0.0, 1.2), (0.02, 1.15), (0.04, 1.10), (0.06, 1.05), (0.08, 1.00), (0.10, 0.95),
             (0.12, 0.90), (0.14, 0.85), (0.16, 0.80), (0.18, 0.75), (0.20, 0.70),
             (0.22, 0.65), (0.24, 0.60)]  # gap reaches 0.01 at the last
    steps += [(0.24, 0.80), (0.30, 0.80), (0.35, 0.80)]  # apart; the robot closes alone
    for k, (rx, hx) in enumerate(steps):
        acc.add(_record(0.1 * k, (rx, 0.0), [(hx, 0.0)]))
    m = acc.result()
    assert (m.contacts, m.human_contacts, m.robot_contacts) == (2, 1, 1)


def test_a_robot_sliding_sideways_into_a_standing_human_is_the_robots_contact():
    # the human stands at (0, 0.46); the robot slides along x from (-0.1, 0) to (0, 0): the
    # gap goes 0.470744 - 0.45 = 0.0207 -> 0.46 - 0.45 = 0.01 (a contact), closed by the
    # robot alone. Along the normal at the step's end, (0, 1), the robot's step (0.1, 0)
    # shows no approach (0 against the human's 0: a tie, which went to the human); along the
    # chord normal m = (d0 + d1) / (|d0| + |d1|) = (0.1, 0.92) / 0.930744 the robot closed
    # 0.1 x 0.1 / 0.930744 = 0.010744 m, exactly what the gap lost, the human nothing
    d0 = math.hypot(0.1, 0.46)
    assert d0 - 0.46 == pytest.approx(0.1 * 0.1 / (d0 + 0.46), rel=1e-12)  # the identity
    acc = SocialAccumulator([_standing(0.0, 0.46)], 0.2)
    acc.add(_record(0.0, (-0.1, 0.0), [(0.0, 0.46)]))
    acc.add(_record(0.1, (0.0, 0.0), [(0.0, 0.46)]))
    m = acc.result()
    assert (m.contacts, m.robot_contacts, m.human_contacts) == (1, 1, 0)
    # the mirror case, the human sliding past the standing robot: the human's
    acc = SocialAccumulator([_standing(0.0, 0.46)], 0.2)
    acc.add(_record(0.0, (0.0, 0.0), [(-0.1, 0.46)]))
    acc.add(_record(0.1, (0.0, 0.0), [(0.0, 0.46)]))
    m = acc.result()
    assert (m.contacts, m.robot_contacts, m.human_contacts) == (1, 0, 1)


def test_a_robot_turning_in_place_beside_a_passing_human_closes_nothing():
    # a disc turning in place does not move its boundary: only centres count (the records
    # carry the heading; it changes by 90 deg here, the centre stays) - the walker's contact
    acc = SocialAccumulator([_standing(0.0, 0.46)], 0.2)
    acc.add(SimpleNamespace(time_s=0.0, end_time_s=0.1, true_pose=Pose2D(0.0, 0.0, 0.0),
                            human_positions=np.array([[-0.1, 0.48]])))
    acc.add(SimpleNamespace(time_s=0.1, end_time_s=0.2, true_pose=Pose2D(0.0, 0.0, math.pi / 2),
                            human_positions=np.array([[0.0, 0.46]])))
    m = acc.result()
    assert (m.contacts, m.robot_contacts, m.human_contacts) == (1, 0, 1)


def _plain_social_metrics(humans, robot_radius_m, records):
    """SocialAccumulator's arithmetic as a plain per-human loop: (min gap, intimate (H,),
    personal (H,), contacts, robot's, humans')."""
    from sim.metrics import CONTACT_GAP_M, CONTACT_RELEASE_GAP_M

    n = len(humans)
    intimate, personal, touching = [0.0] * n, [0.0] * n, [False] * n
    min_gap, counts, prev = math.inf, [0, 0, 0], None
    for rec in records:
        t, x, y = rec.time_s, rec.true_pose.x_m, rec.true_pose.y_m
        held = max(rec.end_time_s - t, 0.0)
        hum = rec.human_positions.tolist()
        for i, (h, (hx, hy)) in enumerate(zip(humans, hum, strict=True)):
            dx, dy = hx - x, hy - y
            centre = math.hypot(dx, dy)
            gap = centre - h.radius_m - robot_radius_m
            min_gap = min(min_gap, gap)
            intimate[i] += held if gap < h.intimate_zone_m else 0.0
            personal[i] += held if gap < h.personal_zone_m else 0.0
            if touching[i]:
                touching[i] = gap <= CONTACT_RELEASE_GAP_M
            elif gap <= CONTACT_GAP_M:
                touching[i] = True
                counts[0] += 1
                robot_in = human_in = 0.0
                if prev is not None and t > prev[0]:
                    d0x, d0y = prev[3][i][0] - prev[1], prev[3][i][1] - prev[2]
                    both = math.hypot(d0x, d0y) + centre
                    if both > 0.0:  # the chord normal (d0 + d1) / (|d0| + |d1|)
                        nx, ny = (d0x + dx) / both, (d0y + dy) / both
                        robot_in = ((x - prev[1]) * nx + (y - prev[2]) * ny) / (t - prev[0])
                        human_in = -((hx - prev[3][i][0]) * nx + (hy - prev[3][i][1]) * ny) \
                            / (t - prev[0])
                counts[1 if robot_in > human_in else 2] += 1
        prev = (t, x, y, hum)
    return min_gap, intimate, personal, *counts


def _random_walk_run(seed: int, n_humans: int, spread_m: float, steps: int, robot_step_m: float,
                     human_step_m: float, pull: float, repeat_times: bool):
    """SocialAccumulator's result and the plain loop's numbers over random walks of a robot and
    n_humans standing-type humans (random body radii and personal zones) that drift toward
    the robot with `pull`; repeat_times: now and then a record at the same time as the last."""
    rng = np.random.default_rng(seed)
    humans = [Human([(0.0, 0.0)], 0.0, "stand", radius_m=float(rng.uniform(0.2, 0.3)),
                    intimate_zone_m=0.45, personal_zone_m=float(rng.uniform(0.8, 1.5)))
              for _ in range(n_humans)]
    robot = np.zeros(2)
    hum = rng.uniform(-spread_m, spread_m, (n_humans, 2))
    records = []
    for k in range(steps):
        robot += rng.normal(0.0, robot_step_m, 2) - 0.01 * robot
        hum += rng.normal(0.0, human_step_m, (n_humans, 2)) - pull * (hum - robot)
        t = 0.1 * (k - 1) if repeat_times and k % 50 == 0 else 0.1 * k
        records.append(_record(t, tuple(robot.tolist()), hum.copy()))
    acc = SocialAccumulator(humans, 0.2)
    for rec in records:
        acc.add(rec)
    return acc.result(), _plain_social_metrics(humans, 0.2, records)


def test_social_metrics_kernel_gives_the_plain_loop():
    """SocialAccumulator.add (one compiled call per record, sim/metrics_kernels.py) against
    the plain loop, over random walks of a robot and 6 humans that touch, part and touch
    again, both sides closing."""
    m, (gap, intimate, personal, contacts, robots, humans_c) = _random_walk_run(
        5, 6, 1.0, 3000, 0.03, 0.05, 0.02, repeat_times=True)
    assert m.min_human_gap_m == pytest.approx(gap, rel=1e-15, abs=1e-15)
    assert m.per_human_intimate_s == pytest.approx(intimate, rel=1e-12)
    assert m.per_human_personal_s == pytest.approx(personal, rel=1e-12)
    assert (m.contacts, m.robot_contacts, m.human_contacts) == (contacts, robots, humans_c)
    assert robots > 5 and humans_c > 5  # both attributions were exercised


def test_social_metrics_of_a_spread_crowd_give_the_plain_loop_exactly():
    """30 humans over 12 m around the robot, most of them far beyond their zones, some walking
    through the robot: the same numbers as the plain loop, bit for bit."""
    m, (gap, intimate, personal, contacts, robots, humans_c) = _random_walk_run(
        6, 30, 6.0, 2000, 0.05, 0.08, 0.0015, repeat_times=False)
    assert m.min_human_gap_m == gap
    assert list(m.per_human_intimate_s) == intimate
    assert list(m.per_human_personal_s) == personal
    assert (m.contacts, m.robot_contacts, m.human_contacts) == (contacts, robots, humans_c)
    assert contacts > 3 and 0.0 < sum(personal) < 0.5 * 30 * 200.0  # most of them far


def test_per_human_zone_sizes_come_from_each_human():
    near = Human([(0.0, 0.0)], 0.0, "stand", intimate_zone_m=0.1, personal_zone_m=0.6)
    acc = SocialAccumulator([near, _standing(0.0, 0.0)], 0.2)
    acc.add(_record(0.0, (0.0, 0.0), [(1.0, 0.0), (0.0, 1.0)], dt=1.0))  # both gaps 0.55
    m = acc.result()
    assert m.per_human_personal_s == (1.0, 1.0)
    assert m.per_human_intimate_s == (0.0, 0.0)
    acc.reset()
    acc.add(_record(0.0, (0.0, 0.0), [(0.7, 0.0), (0.0, 0.7)], dt=1.0))  # gaps 0.25
    assert acc.result().per_human_intimate_s == (0.0, 1.0)


# -- scenario fields --------------------------------------------------------------------------
def _human_dict(**extra):
    d = scenario_to_dict(BUILDERS["walking_humans"]())
    d["humans"][0].update(extra)
    return d


def test_social_fields_round_trip_and_defaults_stay_out_of_the_file():
    d = _human_dict(behaviour="social", personal_zone_m=1.5, group=2)
    sc = scenario_from_dict(d)
    h = sc.humans[0]
    assert (h.behaviour, h.personal_zone_m, h.intimate_zone_m, h.group) == ("social", 1.5,
                                                                           0.45, 2)
    out = scenario_to_dict(sc)["humans"]
    assert out[0]["behaviour"] == "social" and out[0]["group"] == 2
    assert "intimate_zone_m" not in out[0]
    assert set(out[1]) == {"path", "speed_m_s", "mode", "radius_m"}  # a blind walker as before
    assert sc.humans[1].behaviour == "path"


@pytest.mark.parametrize("extra, field", [
    ({"behaviour": "smart"}, "humans[0].behaviour"),
    ({"personal_zone_m": 0.3}, "humans[0].personal_zone_m"),  # below the intimate 0.45
    ({"intimate_zone_m": -1.0}, "humans[0].intimate_zone_m"),
    ({"group": -1}, "humans[0].group"),
    ({"group": True}, "humans[0].group"),
    ({"group": 1.5}, "humans[0].group"),
])
def test_bad_social_fields_name_the_field(extra, field):
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(_human_dict(**extra))
    assert err.value.field == field


# -- in the closed loop -----------------------------------------------------------------------
def test_blind_humans_get_no_crowd_and_walk_their_paths():
    sim = Simulation(BUILDERS["walking_humans"](), seed=3)
    assert sim.robot.crowd is None
    for _ in range(20):
        rec = sim.step()
    expected = [h.position_at(rec.time_s) for h in sim.scenario.humans]
    np.testing.assert_allclose(rec.human_positions, expected)


def test_social_humans_step_with_the_robot_and_runs_repeat_for_a_seed():
    sc = BUILDERS["crowd_standing_group"]()
    a, b = Simulation(sc, seed=5), Simulation(sc, seed=5)
    ra = [a.step() for _ in range(150)]
    rb = [b.step() for _ in range(150)]
    assert a.robot.crowd is not None
    for x, y in zip(ra, rb, strict=True):
        assert x.true_pose == y.true_pose
        assert np.array_equal(x.human_positions, y.human_positions)
    # the walker (index 4) is social: not where its blind walk would put it once it met the
    # group's neighbourhood or the robot, but it keeps walking its route
    assert a.robot._max_human_speed_m_s == pytest.approx(1.3 * 0.8)
    # the world reports the crowd's positions at the step's time (as the sensors see them)
    t = ra[-1].time_s
    np.testing.assert_allclose(a.world.human_positions(t), ra[-1].human_positions)
    # reset: everyone back at the start, the same run again
    a.reset(5)
    again = [a.step() for _ in range(150)]
    assert np.array_equal(again[-1].human_positions, ra[-1].human_positions)


def test_the_standing_group_makes_way_and_the_paper_robot_touches_nobody():
    sim = Simulation(BUILDERS["crowd_standing_group"](), method="paper", seed=0)
    metrics, social = run_with_social_metrics(sim)
    assert metrics.success
    assert social.contacts == 0 and social.min_human_gap_m > 0.1
    assert social.humans == 5 and social.personal_time_s > 0.0
    assert math.isfinite(social.humans_extra_path_m) and math.isfinite(social.humans_delay_s)


def test_a_social_walker_steps_around_the_robot_where_a_blind_one_walks_into_it():
    # a walker comes head-on down the robot's line; the robot holds still (0 max speed)
    sc = copy.deepcopy(BUILDERS["walking_humans"]())
    sc.humans = [Human([(6.0, 4.0), (0.5, 4.0)], 1.0, "pingpong")]
    sc.nav = replace(sc.nav, robot=replace(sc.nav.robot, max_speed_m_s=1e-6))
    gaps = {}
    for behaviour in ("path", "social"):
        sc.humans[0].behaviour = behaviour
        sim = Simulation(sc, seed=0)
        _, social = run_with_social_metrics(sim, time_limit_s=8.0)
        gaps[behaviour] = (social.min_human_gap_m, social.human_contacts, social.robot_contacts)
    # blind: through the robot on the way out and again on the way back, both its doing
    assert gaps["path"][0] < 0.0 and gaps["path"][1] == 2 and gaps["path"][2] == 0
    assert gaps["social"][0] > 0.1 and gaps["social"][1] == 0


def test_pir_crowd_kernel_gives_the_plain_loops_flags(monkeypatch):
    """PirSensors.read with more than CROWD_HUMANS humans takes one compiled call
    (World.pir_flags: candidate pairs, then lines of sight); over many poses it fires exactly
    as the plain per-pair loop with World.cast_rays does, standing humans unseen."""
    import sim.sensors as sensors
    from sim.world import World
    from sim.world_kernels import _line_of_sight_m, _pir_flags_kernel, _sight_blocked

    sc = BUILDERS["crowd_doorway"]()  # walls hide some of them
    rng = np.random.default_rng(4)
    sc.humans = []
    for k in range(12):  # two of three walk (pingpong from their point), every third stands
        x, y = rng.uniform(0.5, 11.5, 2).tolist()
        radius = float(rng.uniform(0.2, 0.3))
        sc.humans.append(Human([(x, y)], 0.0, "stand", radius_m=radius) if k % 3 == 0 else
                         Human([(x, y), (x + 0.5, y)], 1.0, "pingpong", radius_m=radius))
    world = World.from_scenario(sc)
    pir = sensors.PirSensors(sc.nav.robot)
    poses = [(*rng.uniform(0.5, 11.5, 2), rng.uniform(-math.pi, math.pi)) for _ in range(300)]
    fast = [pir.read(world, x, y, h, 0.0) for x, y, h in poses]
    monkeypatch.setattr(sensors, "CROWD_HUMANS", 100)
    plain = [pir.read(world, x, y, h, 0.0) for x, y, h in poses]
    assert fast == plain
    assert sum(any(f) for f in fast) > 30 and sum(not any(f) for f in fast) > 30
    # the standing ones alone: never seen; as walkers (threshold 0): seen from some poses
    standing = [h for h in sc.humans if h.mode == "stand"]
    sc.humans = standing
    still_world = World.from_scenario(sc)
    assert not any(any(pir.read(still_world, x, y, h, 0.0)) for x, y, h in poses)
    presence = sensors.PirSensors(replace(sc.nav.robot, pir_motion_threshold_m_s=0.0))
    assert any(any(presence.read(still_world, x, y, h, 0.0)) for x, y, h in poses)
    # the compiled line of sight against cast_rays, rays that hit walls and rays that do not
    origins = rng.uniform(0.5, 11.5, (200, 2))
    bearings = rng.uniform(-math.pi, math.pi, 200)
    win = world._window(0.5 - 3.0, 0.5 - 3.0, 11.5 + 3.0, 11.5 + 3.0)
    ray = np.empty((6, 1))
    got = np.array([_line_of_sight_m(win.ray_mat, win.seg_len, win.circles, win.ref_x,
                                     win.ref_y, ox, oy, b, 3.0, ray)
                    for (ox, oy), b in zip(origins.tolist(), bearings.tolist(), strict=True)])
    want = np.array([world.cast_rays(np.array([o]), np.array([b]), 3.0, 0.0,
                                     include_humans=False)[0]
                     for o, b in zip(origins.tolist(), bearings.tolist(), strict=True)])
    assert np.array_equal(np.isinf(got), np.isinf(want)) and 20 < np.isinf(got).sum() < 180
    assert got[np.isfinite(got)] == pytest.approx(want[np.isfinite(want)], abs=1e-12)
    # the PIR's early-stopping test: blocked exactly when the distance is not beyond the
    # body, for bodies before, at, just around and beyond each ray's hit, and at 0 and below
    blocked_seen = clear_seen = 0
    for (ox, oy), b, hit in zip(origins.tolist(), bearings.tolist(), got.tolist(), strict=True):
        near = 1.5 if math.isinf(hit) else hit
        for body_m in (near, np.nextafter(near, 0.0), np.nextafter(near, 9.0), 0.5 * near,
                       near + 0.2, 0.0, -0.1, 3.0):
            body_m = float(min(body_m, 3.0))
            blocked = _sight_blocked(win.ray_mat, win.seg_len, win.circles, win.ref_x,
                                     win.ref_y, ox, oy, b, body_m, ray)
            plain = not _line_of_sight_m(win.ray_mat, win.seg_len, win.circles, win.ref_x,
                                         win.ref_y, ox, oy, b, 3.0, ray) > body_m
            assert blocked == plain
            blocked_seen += blocked
            clear_seen += not blocked
    assert blocked_seen > 200 and clear_seen > 200
    # the candidates by hand, nothing static in the way: a detector at the origin's +40 deg
    # axis (+-40 deg), a walker 1 m along it (seen), one 1 m behind (not seen) and one
    # standing 2 m along the axis (0.1 m/s, below the 0.2 m/s threshold: not seen)
    axis = (math.cos(math.radians(40.0)), math.sin(math.radians(40.0)))
    no_walls = (np.zeros((0, 6)), np.zeros(0), np.zeros((0, 3)), 0.0, 0.0)

    def flags(discs, speeds):
        return _pir_flags_kernel(*no_walls, np.array([math.radians(40.0)]), 0.0, 0.0, 0.0,
                                 0.0, 3.0, math.radians(40.0), np.array(discs, float),
                                 np.array(speeds, float), 0.2).tolist()

    ahead, behind, slow = [*axis, 0.25], [-1.0, 0.0, 0.25], [2 * axis[0], 2 * axis[1], 0.25]
    assert flags([ahead, behind, slow], [1.0, 1.0, 0.1]) == [True]
    assert flags([behind, slow], [1.0, 0.1]) == [False]
    assert flags([behind, slow], [1.0, 0.2]) == [True]  # at the threshold: it moves
    # 3 m is the range: a walker 3.01 m along the axis is out of it, 2.99 m in it
    assert flags([[3.01 * axis[0], 3.01 * axis[1], 0.25]], [1.0]) == [False]
    assert flags([[2.99 * axis[0], 2.99 * axis[1], 0.25]], [1.0]) == [True]
