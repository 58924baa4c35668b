"""paper*'s human-aware speed rule (nav/methods/human_speed.py): the stopping-distance cap,
the gap measured per PIR side on the grid, and the approach rate, against cases worked by
hand."""

from __future__ import annotations

import math
import struct
from collections import deque

import numpy as np
import pytest

from nav.geometry import wrap_to_pi
from nav.methods.base import MethodContext
from nav.methods.human_speed import (
    HISTORY_ENTRIES,
    HumanSpeedParams,
    HumanSpeedRule,
    human_stop_speed_cap_m_s,
    side_gaps,
)
from nav.methods.human_speed_kernels import stop_speed_cap_kernel
from nav.methods.paper_star import PaperStarParams
from nav.types import MotionCommand, Pose2D

CELL = 0.1
BODY = 0.2 + 0.71 * CELL  # robot radius + a cell's extent


def closed_by_stop(v, a, latency, approach, approach_accel=0.0):
    """What the robot and the approaching thing close while the robot reacts and brakes."""
    stand = latency + v / a
    return (v * latency + v * v / (2.0 * a) + approach * stand
            + 0.5 * approach_accel * stand * stand)


@pytest.mark.parametrize("gap, a, latency, approach, approach_accel, expected", [
    (0.25, 1.0, 0.0, 0.0, 1.0, 0.5),  # 0.5 s to stand: the robot 0.125 m, the walker 0.125 m
    (0.87, 1.0, 0.1, 1.0, 2.0, 0.4),  # T = 0.5: 0.04 + 0.08 + 1.0 * 0.5 + 2.0 * 0.5^2 / 2
    (0.01, 1.0, 0.1, 0.0, 2.0, 0.0),  # 2.0 * 0.1^2 / 2: no room even standing
])
def test_cap_with_the_walker_speeding_up(gap, a, latency, approach, approach_accel, expected):
    v = human_stop_speed_cap_m_s(gap, a, latency, approach, approach_accel)
    assert v == pytest.approx(expected, abs=1e-12)
    if v > 0.0:
        assert closed_by_stop(v, a, latency, approach, approach_accel) == pytest.approx(gap)


@pytest.mark.parametrize("gap, a, latency, approach, expected", [
    (0.5, 1.0, 0.0, 0.0, 1.0),    # sqrt(2 a d) = sqrt(1.0)
    (1.875, 1.0, 0.5, 0.0, 1.5),  # 1.5 * 0.5 + 1.5^2 / 2 = 0.75 + 1.125
    (1.5, 1.0, 0.0, 1.0, 1.0),    # braking 1 s: the robot 0.5 m, the walker 1.0 m
    (0.95, 2.0, 0.1, 1.0, 1.0),   # 0.1 + 0.25 + 1.0 * (0.1 + 0.5)
    (0.1, 1.0, 0.1, 1.0, 0.0),    # the walker alone closes 0.1 m in the reaction time
    (-0.2, 1.0, 0.1, 0.0, 0.0),   # already inside the margin
    (math.inf, 1.0, 0.1, 1.3, math.inf),
])
def test_cap_hand_computed(gap, a, latency, approach, expected):
    v = human_stop_speed_cap_m_s(gap, a, latency, approach)
    assert v == pytest.approx(expected, abs=1e-12)
    if 0.0 < v < math.inf:  # the defining equation holds at the cap
        assert closed_by_stop(v, a, latency, approach) == pytest.approx(gap, abs=1e-12)


def test_cap_rejects_no_braking():
    with pytest.raises(ValueError, match="accel_m_s2"):
        human_stop_speed_cap_m_s(1.0, 0.0, 0.1, 1.0)


def test_the_traced_contact_needs_the_approach():
    # crowd_corridor seed 8: the left PIR fired at a 0.46 m gap, the robot at 0.5 m/s, the
    # walker closing at ~1.2 m/s. Counting the robot alone the cap is above its top speed;
    # counting the walker it is about 0.2 m/s.
    assert human_stop_speed_cap_m_s(0.41, 1.0, 0.1, 0.0) > 0.6
    v = human_stop_speed_cap_m_s(0.41, 1.0, 0.1, 1.2)
    assert 0.15 < v < 0.3


def grid_with(cells, certainty=10, shape=(20, 20)):
    grid = np.zeros(shape, dtype=np.uint8)
    for row, col in cells:
        grid[row, col] = certainty
    return grid


def test_side_gaps_hand_computed():
    # robot at the centre of cell (col 5, row 5): (0.55, 0.55), heading +x
    grid = grid_with([(5, 8), (2, 5), (5, 1)])  # ahead 0.3 m, right 0.3 m, behind
    grid[6, 6] = 2  # nearer, but below the certainty
    right, left = side_gaps(grid, 0, 0, CELL, 0.55, 0.55, 0.0, 10, 5)
    assert right == pytest.approx((0.3, -math.pi / 2))
    assert left == pytest.approx((0.3, 0.0))  # bearing 0 counts on the left
    # facing 45 deg left: the cell ahead is now on the right, the other two behind
    right, left = side_gaps(grid, 0, 0, CELL, 0.55, 0.55, math.pi / 4, 10, 5)
    assert right == pytest.approx((0.3, -math.pi / 4))
    assert left == (math.inf, 0.0)
    # an origin offset and the exact position: cell (ox + 8, oy + 5) from (0.60, 0.55)
    right, left = side_gaps(grid, 3, -2, CELL, 0.60 + 0.3, 0.55 - 0.2, 0.0, 10, 5)
    assert left == pytest.approx((0.25, 0.0))
    # out of reach (2 cells): nothing
    assert side_gaps(grid, 0, 0, CELL, 0.55, 0.55, 0.0, 2, 5) == ((math.inf, 0.0),
                                                                   (math.inf, 0.0))


def ctx_at(t, x, grid, v=0.0, y=0.55):
    zeros = np.zeros(8)
    return MethodContext(pose=Pose2D(x, y, 0.0), goal_xy=(10.0, y), window=zeros, pod=zeros,
                         spod=zeros, binary=zeros.astype(bool), human_bits=zeros[:2],
                         polar=None, dt_s=0.1, time_s=t, grid=grid, grid_origin_cell=(0, 0),
                         previous_command=MotionCommand(v, v, v, 0.0))


def rule(**kw):
    kw.setdefault("approach_accel_m_s2", 0.0)  # the constant-rate cases; the default below
    return HumanSpeedRule(HumanSpeedParams(**kw), 0.2, CELL, 1.0, 5)


def test_walker_coming_at_a_standing_robot():
    r = rule()
    # t = 0: the walker's cell 1.0 m ahead-left (col 15, row 5): no rate yet, h = 1.3
    gap0 = 1.0 - BODY
    cap = r.cap(ctx_at(0.0, 0.55, grid_with([(5, 15)])), False, True)
    assert r.approach_m_s[1] == 1.3
    assert cap == pytest.approx(human_stop_speed_cap_m_s(gap0 - 0.05, 1.0, 0.1, 1.3))
    # t = 0.1: 0.9 m, the robot standing: the walker closes 1.0 m/s
    cap = r.cap(ctx_at(0.1, 0.55, grid_with([(5, 14)])), False, True)
    assert r.approach_m_s[1] == pytest.approx(1.0)
    assert closed_by_stop(cap, 1.0, 0.1, 1.0) == pytest.approx(0.9 - BODY - 0.05)
    # t = 0.4: 0.6 m; the rate over the last 0.3 s (from t = 0.1): 1.0 m/s
    r.cap(ctx_at(0.2, 0.55, grid_with([(5, 13)])), True, False)  # the right one, this once
    r.cap(ctx_at(0.3, 0.55, grid_with([(5, 12)])), False, False)
    cap = r.cap(ctx_at(0.4, 0.55, grid_with([(5, 11)])), False, False)
    assert r.approach_m_s[1] == pytest.approx(1.0)
    assert closed_by_stop(cap, 1.0, 0.1, 1.0) == pytest.approx(0.6 - BODY - 0.05)


def test_a_wall_the_robot_drives_toward_is_not_approaching():
    r = rule()
    grid = grid_with([(5, 15)])
    # the robot drives at 0.5 m/s toward a fixed cell: the gap shrinks only by its own motion
    r.cap(ctx_at(0.0, 0.55, grid, v=0.5), False, True)
    cap = r.cap(ctx_at(0.1, 0.60, grid, v=0.5), False, True)
    assert r.approach_m_s[1] == pytest.approx(0.0, abs=1e-9)
    gap = (1.55 - 0.60) - BODY - 0.05
    assert cap == pytest.approx(math.sqrt(0.01 + 2.0 * gap) - 0.1)  # h = 0: a L=0.1 stop


def test_default_counts_the_walker_speeding_up():
    r = HumanSpeedRule(HumanSpeedParams(), 0.2, CELL, 1.0, 5)
    grid = grid_with([(5, 15)])
    r.cap(ctx_at(0.0, 0.55, grid), False, True)
    cap = r.cap(ctx_at(0.1, 0.55, grid), False, True)  # a standing thing, 1.0 m ahead-left
    assert r.approach_m_s[1] == 0.0
    assert closed_by_stop(cap, 1.0, 0.1, 0.0, 2.0) == pytest.approx(1.0 - BODY - 0.05)
    assert cap < human_stop_speed_cap_m_s(1.0 - BODY - 0.05, 1.0, 0.1, 0.0)


def test_hold_and_no_detection():
    r = rule(hold_s=1.0)
    # never a detection: inf, and the grid is not read (None would fail)
    assert r.cap(ctx_at(0.0, 0.55, None), False, False) == math.inf
    grid = grid_with([(2, 5)])  # 0.3 m to the right
    assert r.cap(ctx_at(1.0, 0.55, grid), True, False) < math.inf  # right PIR
    # the left PIR: its side holds nothing
    r2 = rule(hold_s=1.0)
    assert r2.cap(ctx_at(1.0, 0.55, grid), False, True) == math.inf
    # held for 1 s after the last detection, then released
    assert r.cap(ctx_at(2.0, 0.55, grid), False, False) < math.inf
    assert r.cap(ctx_at(2.1, 0.55, grid), False, False) == math.inf
    r.reset()
    assert r.cap(ctx_at(2.2, 0.55, None), False, False) == math.inf


def test_params_validate():
    with pytest.raises(ValueError, match="human_speed.approach_m_s"):
        HumanSpeedParams(approach_m_s=-1.0).validate()
    with pytest.raises(ValueError, match="human_speed.enabled"):
        HumanSpeedParams(enabled=1).validate()
    with pytest.raises(ValueError, match="human_speed.rate_window_s"):
        HumanSpeedParams(rate_window_s=0.0).validate()
    with pytest.raises(ValueError, match="human_speed: must be a HumanSpeedParams"):
        PaperStarParams(human_speed=None).validate()
    assert PaperStarParams().human_speed.enabled  # on by default for paper*


def side_gaps_numpy(grid, origin_col, origin_row, cell_m, x_m, y_m, heading_rad, reach_cells,
                    min_certainty):
    """side_gaps as it was written with numpy before its kernel (side_gaps_kernel), with
    libm's atan2 cell by cell: numpy's own arctan2 loop is libm's on some CPUs but a SIMD
    one on others (AVX-512: a few ulp apart), and the kernel calls libm's, as numpy's
    hypot loop does everywhere."""
    col0 = int(math.floor(x_m / cell_m)) - origin_col
    row0 = int(math.floor(y_m / cell_m)) - origin_row
    r_lo, c_lo = max(row0 - reach_cells, 0), max(col0 - reach_cells, 0)
    patch = grid[r_lo:max(row0 + reach_cells + 1, 0), c_lo:max(col0 + reach_cells + 1, 0)]
    rows, cols = np.nonzero(patch >= min_certainty)
    result = [(math.inf, 0.0), (math.inf, 0.0)]
    if rows.size == 0:
        return result[0], result[1]
    dx = (origin_col + c_lo + cols + 0.5) * cell_m - x_m
    dy = (origin_row + r_lo + rows + 0.5) * cell_m - y_m
    distance = np.hypot(dx, dy)
    atan2 = np.array([math.atan2(y, x) for y, x in zip(dy.tolist(), dx.tolist(), strict=True)])
    bearing = np.remainder(atan2 - heading_rad + math.pi, 2.0 * math.pi) - math.pi
    for side, inside in enumerate(((bearing >= -0.5 * math.pi) & (bearing < 0.0),
                                   (bearing >= 0.0) & (bearing <= 0.5 * math.pi))):
        if inside.any():
            k = int(np.argmin(np.where(inside, distance, np.inf)))
            result[side] = (float(distance[k]), float(bearing[k]))
    return result[0], result[1]


@pytest.mark.parametrize("dtype", [np.int16, np.uint8])
def test_side_gaps_kernel_equals_numpy_bit_for_bit(dtype):
    """The kernel against the numpy form on random grids (the navigator's int16 grid and
    uint8), positions inside, at the edge of and outside the grid, any heading, and exact
    ties of distance (a grid of whole cells seen from a cell centre)."""
    rng = np.random.default_rng(3)
    sides_found = 0
    for trial in range(300):
        grid = np.where(rng.random((40, 40)) < rng.uniform(0.005, 0.2),
                        rng.integers(0, 16, (40, 40)), 0).astype(dtype)
        ox, oy = int(rng.integers(-5, 5)), int(rng.integers(-5, 5))
        if trial % 3 == 0:  # a cell centre: equal distances to symmetric cells
            x = (ox + int(rng.integers(-3, 43)) + 0.5) * CELL
            y = (oy + int(rng.integers(-3, 43)) + 0.5) * CELL
        else:
            x, y = (ox + rng.uniform(-8.0, 48.0)) * CELL, (oy + rng.uniform(-8.0, 48.0)) * CELL
        heading = (rng.uniform(-math.pi, math.pi) if trial % 4 else
                   float(rng.integers(-4, 4)) * math.pi / 4)  # bearings on the boundaries
        args = (grid, ox, oy, CELL, x, y, heading, int(rng.integers(1, 20)),
                int(rng.integers(1, 12)))
        want = side_gaps_numpy(*args)
        got = side_gaps(*args)
        assert got == want  # exactly
        sides_found += sum(d != math.inf for d, _ in got)
    assert sides_found > 200  # most cases found a cell on a side


class PythonHumanSpeedRule:
    """HumanSpeedRule.cap as it was written in Python before human_speed_cap_kernel: each
    side's history a deque of (t, gap, own) tuples, the cap by human_stop_speed_cap_m_s."""

    def __init__(self, params, robot_radius_m, cell_m, accel_m_s2, min_certainty):
        self.params = params
        self._body_m = robot_radius_m + 0.71 * cell_m
        self._cell_m = cell_m
        self._reach_cells = int(math.ceil((robot_radius_m + params.reach_m) / cell_m))
        self._accel = accel_m_s2
        self._min_certainty = min_certainty
        self._seen_s = [-math.inf, -math.inf]
        self.history = [deque(), deque()]
        self.approach_m_s = [math.nan, math.nan]

    def approach_rate(self, side, t_s, gap_m, own_m_s):
        p = self.params
        history = self.history[side]
        while history and t_s - history[0][0] > p.rate_window_s + 1e-9:
            history.popleft()
        if history and history[-1][0] >= t_s:
            history.clear()
        if history:
            t0, gap0, _ = history[0]
            # left to right from 0.0, as the kernel sums (and Python 3.11's sum() did; 3.12's
            # sum() of floats compensates, which would differ in the last bits)
            own_sum = 0.0
            for entry in history:
                own_sum += entry[2]
            own = own_sum / len(history)
            rate = (gap0 - gap_m) / (t_s - t0) - own
            h = min(max(rate, 0.0), p.approach_m_s)
        else:
            h = p.approach_m_s
        history.append((t_s, gap_m, own_m_s))
        return h

    def cap(self, ctx, human_right, human_left):
        p = self.params
        t = ctx.time_s
        if human_right:
            self._seen_s[0] = t
        if human_left:
            self._seen_s[1] = t
        held = (t - self._seen_s[0] <= p.hold_s, t - self._seen_s[1] <= p.hold_s)
        if not (held[0] or held[1]):
            self.history[0].clear()
            self.history[1].clear()
            return math.inf
        pose = ctx.pose
        ox, oy = ctx.grid_origin_cell
        sides = side_gaps_numpy(ctx.grid, ox, oy, self._cell_m, float(pose.x_m),
                                float(pose.y_m), float(pose.heading_rad), self._reach_cells,
                                self._min_certainty)
        command = ctx.previous_command
        v = 0.0 if command is None else max(float(command.v_m_s), 0.0)
        cap = math.inf
        for side in (0, 1):
            distance, bearing = sides[side]
            if not held[side]:
                self.history[side].clear()
                continue
            if distance == math.inf:
                self.history[side].clear()
                self.approach_m_s[side] = math.nan
                continue
            gap = distance - self._body_m
            h = self.approach_rate(side, t, gap, v * math.cos(bearing))
            self.approach_m_s[side] = h
            cap = min(cap, human_stop_speed_cap_m_s(gap - p.margin_m, self._accel, ctx.dt_s,
                                                    h, p.approach_accel_m_s2))
        return cap


def same_floats(a, b):
    """Equal to the bit (NaN equal to NaN, 0.0 not -0.0)."""
    return [struct.pack("d", x) for x in a] == [struct.pack("d", x) for x in b]


def test_stop_speed_cap_kernel_equals_the_checked_function_bit_for_bit():
    rng = np.random.default_rng(5)
    cases = [(math.inf, 1.0, 0.1, 1.3, 2.0), (-0.2, 1.0, 0.1, 0.0, 0.0),
             (0.0, 1.0, 0.0, 0.0, 0.0), (0.13, 1.0, 0.1, 1.3, 0.0), (0.1, 1.0, 0.1, 1.0, 0.0)]
    cases += [(float(rng.uniform(-0.3, 2.5)), float(rng.uniform(0.2, 3.0)),
               float(rng.choice([0.0, 0.05, 0.1, rng.uniform(0.0, 0.3)])),
               float(rng.choice([0.0, 1.3, rng.uniform(0.0, 2.0)])),
               float(rng.choice([0.0, 2.0, rng.uniform(0.0, 3.0)]))) for _ in range(3000)]
    for case in cases:
        assert same_floats([stop_speed_cap_kernel(*case)], [human_stop_speed_cap_m_s(*case)])


def random_walk_contexts(rng, steps, dt_s):
    """A robot driving and turning among cells that come and go, with the PIR flags, time
    stamps, commands and grids that exercise the rule: gaps in time that drop the whole
    history, repeated stamps, sides without a cell (inf), no previous command, a negative
    command speed, and the robot leaving the grid."""
    grid = np.zeros((40, 40), dtype=np.int16)
    t, x, y, heading = 0.0, 2.0, 2.0, 0.0
    for k in range(steps):
        roll = rng.random()
        if roll < 0.05:
            pass  # a repeated time stamp
        elif roll < 0.1:
            t += rng.uniform(0.2, 1.5) * 0.3  # a gap: drops some or all of the history
        else:
            t += dt_s
        if rng.random() < 0.3:  # cells come and go (walkers), sometimes the grid is cleared
            grid[rng.integers(0, 40, 6), rng.integers(0, 40, 6)] = rng.integers(0, 16, 6)
            if rng.random() < 0.05:
                grid[:] = 0
        v = float(rng.choice([0.0, -0.1, rng.uniform(0.0, 0.6)]))
        x += max(v, 0.0) * dt_s * math.cos(heading) + rng.normal(0.0, 0.01)
        y += max(v, 0.0) * dt_s * math.sin(heading) + rng.normal(0.0, 0.01)
        heading = float(wrap_to_pi(heading + rng.normal(0.0, 0.3)))
        if k % 97 == 0:
            x, y = float(rng.uniform(-0.5, 4.5)), float(rng.uniform(-0.5, 4.5))
        command = None if rng.random() < 0.03 else MotionCommand(v, v, v, 0.0)
        zeros = np.zeros(8)
        ctx = MethodContext(pose=Pose2D(x, y, heading), goal_xy=(10.0, y), window=zeros,
                            pod=zeros, spod=zeros, binary=zeros.astype(bool),
                            human_bits=zeros[:2], polar=None, dt_s=dt_s, time_s=t,
                            grid=grid.copy(), grid_origin_cell=(0, 0),
                            previous_command=command)
        flags = rng.random(2) < rng.choice([0.02, 0.3, 0.9])
        yield ctx, bool(flags[0]), bool(flags[1])


@pytest.mark.parametrize("dt_s, params", [
    (0.1, HumanSpeedParams()),
    (0.1, HumanSpeedParams(approach_accel_m_s2=0.0, hold_s=0.3)),
    (0.01, HumanSpeedParams(rate_window_s=0.3)),  # ~31 entries a side: the history grows
    (0.1, HumanSpeedParams(rate_window_s=0.05)),  # a window shorter than a step
])
def test_compiled_rule_equals_the_python_rule_bit_for_bit(dt_s, params):
    rng = np.random.default_rng(11)
    rule_now = HumanSpeedRule(params, 0.2, CELL, 1.0, 5)
    rule_then = PythonHumanSpeedRule(params, 0.2, CELL, 1.0, 5)
    finite, dropped, longest = 0, 0, 0
    for ctx, right, left in random_walk_contexts(rng, 1500, dt_s):
        before = [len(h) for h in rule_then.history]
        want = rule_then.cap(ctx, right, left)
        got = rule_now.cap(ctx, right, left)
        assert same_floats([got, *rule_now.approach_m_s], [want, *rule_then.approach_m_s])
        assert got == rule_now.cap_m_s
        for side in (0, 1):
            assert same_floats(np.ravel(rule_now.history(side)),
                               np.ravel(list(rule_then.history[side])))
            dropped += len(rule_then.history[side]) <= before[side] > 0
            longest = max(longest, len(rule_then.history[side]))
        finite += 0.0 < got < math.inf
    assert finite > 100  # the cap acted, with histories that dropped entries
    assert dropped > 100
    if dt_s == 0.01:
        assert longest > HISTORY_ENTRIES


def test_compiled_rule_equals_the_python_rule_in_a_crowd():
    """Recorded: every step of paper*'s run in crowd_corridor (seed 8, the traced walker),
    each context handed to both rules as the navigator hands it to its own."""
    from sim.engine import Simulation
    from sim.scenario_file import load_scenario

    sim = Simulation(load_scenario("resources/scenarios/crowd_corridor.json"),
                     method="paper*", seed=8)
    rule_now = sim.navigator._method.human_speed
    rule_then = PythonHumanSpeedRule(rule_now.params, sim.nav_params.robot.radius_m,
                                     sim.nav_params.vfh.cell_m,
                                     sim.nav_params.robot.max_accel_m_s2,
                                     sim.nav_params.vfh.wedge_min_certainty)
    cap_now = rule_now.cap
    capped = []

    def both(ctx, right, left):
        got = cap_now(ctx, right, left)
        want = rule_then.cap(ctx, right, left)
        assert same_floats([got, *rule_now.approach_m_s], [want, *rule_then.approach_m_s])
        capped.append(got < math.inf)
        return got

    rule_now.cap = both
    for _ in range(400):
        if sim.done:
            break
        sim.step()
    assert sum(capped) > 50  # a PIR held a human in many of the steps


def test_side_gaps_tie_goes_to_the_first_cell_in_row_major_order():
    """Two cells on the right at the same distance (exact in binary: 0.5 m cells seen from a
    cell centre): the one two rows below the robot comes first in row-major order, though the
    kernel, visiting rows from the robot's outward, meets the one a row below first."""
    grid = grid_with([(5 - 1, 5 + 2), (5 - 2, 5 + 1)])
    args = (grid, 0, 0, 0.5, 2.75, 2.75, 0.0, 10, 5)
    right, left = side_gaps(*args)
    assert right == (math.hypot(0.5, 1.0), math.atan2(-1.0, 0.5))  # (row 3, col 6)
    assert left == (math.inf, 0.0)
    assert (right, left) == side_gaps_numpy(*args)


@pytest.mark.parametrize("dx_m, dy_m, right, left", [
    (-1e-11, 0.3, None, None),   # a hair behind abeam on the left: neither side
    (1e-11, 0.3, None, (0.3, math.pi / 2)),  # a hair ahead of it: the left
    (1e-11, -0.3, (0.3, -math.pi / 2), None),
    (-1e-11, -0.3, None, None),
    (0.3, -1e-11, (0.3, 0.0), None),  # a hair right of straight ahead
    (0.3, 1e-11, None, (0.3, 0.0)),
    (0.3, 0.0, None, (0.3, 0.0)),  # straight ahead: the left (bearing 0)
])
def test_side_gaps_cells_at_the_sides_borders(dx_m, dy_m, right, left):
    """A cell whose bearing lies within 1e-10 rad of a side's border goes where atan2 puts it
    (the kernel tells most cells' side without atan2, these not)."""
    grid = grid_with([(5 + round(dy_m / CELL), 5 + round(dx_m / CELL))])
    x, y = 0.55 - (dx_m - CELL * round(dx_m / CELL)), 0.55 - (dy_m - CELL * round(dy_m / CELL))
    args = (grid, 0, 0, CELL, x, y, 0.0, 10, 5)
    got = side_gaps(*args)
    assert got == side_gaps_numpy(*args)
    for side, expected in zip(got, (right, left), strict=True):
        if expected is None:
            assert side == (math.inf, 0.0)
        else:
            assert side == pytest.approx(expected, abs=1e-9)


def test_side_gaps_kernel_equals_numpy_at_large_headings():
    """An unwrapped heading far from [-pi, pi] (the kernel then takes atan2 for every cell
    beyond SIDE_HEADING_MAX_RAD), and headings just inside that."""
    rng = np.random.default_rng(8)
    for heading in (1e3 - 0.1, -1e3 + 0.2, 1e3 + 0.4, 4e4 + 1.0, -1e9 + 0.5, 1e15):
        for _ in range(30):
            grid = np.where(rng.random((30, 30)) < 0.1, 9, 0).astype(np.int16)
            args = (grid, 0, 0, CELL, float(rng.uniform(0.5, 2.5)),
                    float(rng.uniform(0.5, 2.5)), heading, 12, 5)
            assert side_gaps(*args) == side_gaps_numpy(*args)
