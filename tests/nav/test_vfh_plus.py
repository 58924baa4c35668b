"""VFH+ (nav/methods/vfh_plus.py): enlargement, hysteresis, mask and selection on small hand-made
grids, and each kernel against a plain loop written from the definitions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.methods.vfh_plus import VfhPlusParams, VfhPlusTables
from nav.methods.vfh_plus_kernels import (
    candidate_directions,
    direction_cost,
    hysteresis_binary,
    masked_histogram,
    primary_histogram,
)
from nav.params import NavParams

PARAMS = NavParams()  # 33 x 33 window of 0.1 m, 72 sectors of 5 deg, robot radius 0.2 m
ALPHA = math.radians(5.0)
N = 72


def tables(safety_m: float = 0.05, weight_near: float = 5.0) -> VfhPlusTables:
    return VfhPlusTables(PARAMS, PARAMS.robot.radius_m + safety_m, weight_near)


def grid_with(cells: dict[tuple[int, int], int], size: int = 41) -> np.ndarray:
    """A size x size int16 grid, centre cell (size // 2, size // 2), given (row, col) offsets
    from the centre -> certainty."""
    grid = np.zeros((size, size), dtype=np.int16)
    c = size // 2
    for (dr, dc), value in cells.items():
        grid[c + dr, c + dc] = value
    return grid


def primary(grid: np.ndarray, t: VfhPlusTables) -> np.ndarray:
    out = np.empty(N)
    c = grid.shape[0] // 2
    primary_histogram(grid, c, c, t.off_r, t.off_c, t.table[3], t.k_lo, t.k_count, N, out)
    return out


def test_one_cell_is_enlarged_by_asin_of_the_enlarged_radius_over_its_distance():
    # a cell of certainty 10 at 1.0 m due east; r_rs = 0.2 + 0.05 = 0.25 m
    # gamma = asin(0.25 / 1.0) = 14.48 deg: the sector centres 2.5, 7.5, 12.5 deg and their
    # mirror images -2.5, -7.5, -12.5 deg (sectors 0, 1, 2, 69, 70, 71) lie within +/-gamma
    # m = c^2 (a - b d^2), a = 5, b = (5 - 1) / 1.6^2 = 1.5625: 100 * (5 - 1.5625) = 343.75
    h = primary(grid_with({(0, 10): 10}), tables())
    assert set(np.nonzero(h)[0]) == {0, 1, 2, 69, 70, 71}
    assert h[[0, 1, 2, 69, 70, 71]] == pytest.approx([343.75] * 6)
    # closer, the enlargement widens: at 0.5 m gamma = asin(0.25 / 0.5) = 30 deg -> centres
    # within +/-30 deg: 2.5 .. 27.5 deg (6 each side)
    h = primary(grid_with({(0, 5): 10}), tables())
    assert set(np.nonzero(h)[0]) == set(range(0, 6)) | set(range(66, 72))
    # nearer than r_rs: gamma = 90 deg, the whole half-plane toward it (sectors -87.5..87.5)
    h = primary(grid_with({(0, 2): 10}), tables())
    assert set(np.nonzero(h)[0]) == set(range(0, 18)) | set(range(54, 72))


def test_hysteresis_keeps_the_previous_value_between_the_thresholds():
    h = np.array([50.0, 200.0, 500.0, 200.0])
    out = np.empty(4, dtype=np.int8)
    hysteresis_binary(h, np.array([1, 1, 0, 0], dtype=np.int8), 150.0, 400.0, out)
    assert out.tolist() == [0, 1, 1, 0]
    hysteresis_binary(h, np.array([0, 0, 0, 1], dtype=np.int8), 150.0, 400.0, out)
    assert out.tolist() == [0, 0, 1, 1]


def test_mask_blocks_what_lies_beyond_an_obstacle_on_the_left_turning_circle():
    t = tables()  # r_rs = 0.25 m
    binary = np.zeros(N, dtype=np.int8)
    out = np.empty(N, dtype=np.int8)
    c = 20
    # heading east, turning radius 0.5 m: the left centre is at (0, 0.5). A cell 0.6 m to the
    # left (beta = 90 deg) is 0.1 m from it < 0.5 + 0.25: a left turn cannot get past it.
    grid = grid_with({(6, 0): 10})
    right, left = masked_histogram(grid, c, c, t.off_r, t.off_c, t.table[0], t.table[1],
                                   t.table[2], 0.0, 0.5, 0.25, 3, binary, ALPHA, out)
    assert right == pytest.approx(-math.pi)
    assert left == pytest.approx(math.pi / 2)
    assert out[17] == 0 and out[18] == 1  # 87.5 deg free, 92.5 deg masked
    assert out[35] == 1  # 177.5 deg: only reachable turning left, past the cell
    assert out[36] == 0  # 182.5 deg = -177.5 deg: a right turn gets there (nothing on the right)
    # 1.5 m to the left the cell is 1.0 m from the centre > 0.75: nothing is masked
    grid = grid_with({(15, 0): 10})
    right, left = masked_histogram(grid, c, c, t.off_r, t.off_c, t.table[0], t.table[1],
                                   t.table[2], 0.0, 0.5, 0.25, 3, binary, ALPHA, out)
    assert (right, left) == (-math.pi, math.pi) and not out.any()
    # a binary-blocked sector stays blocked in the masked histogram
    binary[5] = 1
    masked_histogram(grid, c, c, t.off_r, t.off_c, t.table[0], t.table[1], t.table[2], 0.0,
                     0.5, 0.25, 3, binary, ALPHA, out)
    assert np.nonzero(out)[0].tolist() == [5]


def test_candidates_of_wide_and_narrow_openings():
    masked = np.zeros(N, dtype=np.int8)
    masked[0:10] = 1
    masked[30:36] = 1
    out = np.empty(16)
    # opening 10..29 (20 > s_max = 16): c_r = 18 -> 92.5 deg, c_l = 21 -> 107.5 deg, and the
    # target 100 deg between them; opening 36..71 (36): c_r = 44 -> 222.5, c_l = 63 -> 317.5
    n = candidate_directions(masked, ALPHA, math.radians(100.0), 16, out)
    got = sorted(round(math.degrees(a) % 360.0, 6) for a in out[:n])
    assert got == [92.5, 100.0, 107.5, 222.5, 317.5]
    narrow = np.ones(N, dtype=np.int8)
    narrow[40:46] = 0  # 6 sectors: the centre (40 + 45) / 2 = 42.5 -> 215 deg
    n = candidate_directions(narrow, ALPHA, 0.0, 16, out)
    assert n == 1 and math.degrees(out[0]) % 360.0 == pytest.approx(215.0)
    assert candidate_directions(np.zeros(N, dtype=np.int8), ALPHA, 0.3, 16, out) == 1
    assert out[0] == 0.3
    assert candidate_directions(np.ones(N, dtype=np.int8), ALPHA, 0.3, 16, out) == 0


def test_cost_weights_the_target_heading_and_previous_direction():
    # c = 30 deg, target 0, heading 10 deg, previous 40 deg: 5*6 + 2*4 + 2*2 = 42
    cost = direction_cost(math.radians(30), 0.0, math.radians(10), math.radians(40), 5.0, 2.0,
                          2.0, ALPHA)
    assert cost == pytest.approx(42.0)


def test_params_are_validated():
    with pytest.raises(ValueError, match="tau_high"):
        VfhPlusParams(tau_low=300.0, tau_high=200.0).validate()
    with pytest.raises(ValueError, match="weight_near"):
        VfhPlusParams(weight_near=0.5).validate()
    with pytest.raises(ValueError, match="s_max_sectors"):
        VfhPlusParams(s_max_sectors=0).validate()


# -- the kernels against plain loops from the definitions ----------------------------------------
def primary_reference(grid, row0, col0, r_rs, weight_near, half, cell):
    b = (weight_near - 1.0) / (half * cell) ** 2
    h = [0.0] * N
    for dr in range(-half, half + 1):
        for dc in range(-half, half + 1):
            if (dr == 0 and dc == 0) or dr * dr + dc * dc > half * half:
                continue
            value = int(grid[row0 + dr, col0 + dc])
            if value <= 0:
                continue
            dx, dy = dc * cell, dr * cell
            d = math.hypot(dx, dy)
            beta = math.atan2(dy, dx)
            gamma = math.asin(min(1.0, r_rs / d))
            m = value * value * (weight_near - b * d * d)
            for k in range(N):
                centre = (k + 0.5) * ALPHA
                if abs(math.remainder(centre - beta, 2 * math.pi)) <= gamma + 1e-9:
                    h[k] += m
    return h


def mask_reference(grid, row0, col0, heading, r, r_rs, min_cert, binary, half, cell):
    rx, ry = r * math.sin(heading), -r * math.cos(heading)
    lx, ly = -r * math.sin(heading), r * math.cos(heading)
    right, left = -math.pi, math.pi
    for dr in range(-half, half + 1):
        for dc in range(-half, half + 1):
            if (dr == 0 and dc == 0) or dr * dr + dc * dc > half * half:
                continue
            if grid[row0 + dr, col0 + dc] < min_cert:
                continue
            dx, dy = dc * cell, dr * cell
            rel = math.remainder(math.atan2(dy, dx) - heading, 2 * math.pi)
            if rel < 0 and rel > right and math.hypot(dx - rx, dy - ry) < r + r_rs:
                right = rel
            if rel > 0 and rel < left and math.hypot(dx - lx, dy - ly) < r + r_rs:
                left = rel
    out = []
    for k in range(N):
        rel_k = math.remainder((k + 0.5) * ALPHA - heading, 2 * math.pi)
        out.append(0 if binary[k] == 0 and right < rel_k < left else 1)
    return right, left, out


def test_primary_and_mask_kernels_match_plain_loops_on_a_random_grid():
    rng = np.random.default_rng(5)
    grid = np.where(rng.random((41, 41)) < 0.08, rng.integers(1, 16, (41, 41)), 0).astype(
        np.int16)
    t = tables()
    h = primary(grid, t)
    want = primary_reference(grid, 20, 20, 0.25, 5.0, 16, 0.1)
    assert h == pytest.approx(want, rel=1e-12)
    binary = (h > 400.0).astype(np.int8)
    out = np.empty(N, dtype=np.int8)
    for heading, r in ((0.3, 0.4), (-2.0, 0.1), (2.9, 0.0)):
        right, left = masked_histogram(grid, 20, 20, t.off_r, t.off_c, t.table[0], t.table[1],
                                       t.table[2], heading, r, 0.25, 3, binary, ALPHA, out)
        w_right, w_left, w_out = mask_reference(grid, 20, 20, heading, r, 0.25, 3, binary,
                                                16, 0.1)
        assert (right, left) == pytest.approx((w_right, w_left), abs=1e-12)
        assert out.tolist() == w_out


def test_vfh_plus_at_equals_the_stage_kernels_one_after_the_other():
    from nav.methods.vfh_plus_kernels import vfh_plus_at

    rng = np.random.default_rng(9)
    grid = np.where(rng.random((41, 41)) < 0.1, rng.integers(1, 16, (41, 41)), 0).astype(
        np.int16)
    t = tables()
    previous = (rng.random(N) < 0.5).astype(np.int8)
    c = 20
    # the robot at the centre of cell (20, 20) of a grid whose origin is world cell (0, 0)
    x, y = (c + 0.5) * 0.1, (c + 0.5) * 0.1
    for heading, r in ((0.4, 0.3), (-2.5, 0.0)):
        want_primary = primary(grid, t)
        want_binary = np.empty(N, dtype=np.int8)
        hysteresis_binary(want_primary, previous, 150.0, 400.0, want_binary)
        want_masked = np.empty(N, dtype=np.int8)
        limits = masked_histogram(grid, c, c, t.off_r, t.off_c, t.table[0], t.table[1],
                                  t.table[2], heading, r, 0.25, 3, want_binary, ALPHA,
                                  want_masked)
        want_candidates = np.empty(64)
        n = candidate_directions(want_masked, ALPHA, 1.0, 16, want_candidates)
        got = [np.empty(N), np.empty(N, dtype=np.int8), np.empty(N, dtype=np.int8),
               np.empty(64)]
        count, right, left = vfh_plus_at(grid, 0, 0, 10.0, x, y, heading, 1.0, t.table,
                                         t.k_lo, t.k_count, t.spans, ALPHA, 150.0,
                                         400.0, previous, r, 0.25, 3, 16, *got)
        assert np.array_equal(got[0], want_primary)
        assert np.array_equal(got[1], want_binary) and np.array_equal(got[2], want_masked)
        assert (right, left) == limits and count == n
        assert np.array_equal(got[3][:n], want_candidates[:n])


def test_vfh_plus_at_clips_the_disc_at_the_grid_border_as_the_stage_kernels_do():
    from nav.methods.vfh_plus_kernels import vfh_plus_at

    rng = np.random.default_rng(11)
    grid = np.where(rng.random((30, 45)) < 0.12, rng.integers(1, 16, (30, 45)), 0).astype(
        np.int16)
    t = tables()
    previous = np.zeros(N, dtype=np.int8)
    # near each corner and edge, the disc (radius 16 cells) hangs over the grid's border
    for row, col, heading in ((2, 3, 0.7), (27, 40, -2.0), (15, 1, 3.0), (0, 44, -0.4)):
        x, y = (col + 0.5) * 0.1, (row + 0.5) * 0.1
        want_primary = np.empty(N)
        primary_histogram(grid, row, col, t.off_r, t.off_c, t.table[3], t.k_lo, t.k_count, N,
                          want_primary)
        want_binary = np.empty(N, dtype=np.int8)
        hysteresis_binary(want_primary, previous, 150.0, 400.0, want_binary)
        want_masked = np.empty(N, dtype=np.int8)
        limits = masked_histogram(grid, row, col, t.off_r, t.off_c, t.table[0], t.table[1],
                                  t.table[2], heading, 0.3, 0.25, 3, want_binary, ALPHA,
                                  want_masked)
        got = [np.empty(N), np.empty(N, dtype=np.int8), np.empty(N, dtype=np.int8),
               np.empty(64)]
        count, right, left = vfh_plus_at(grid, 0, 0, 10.0, x, y, heading, 1.0, t.table,
                                         t.k_lo, t.k_count, t.spans, ALPHA, 150.0, 400.0,
                                         previous, 0.3, 0.25, 3, 16, *got)
        assert np.array_equal(got[0], want_primary)  # bit for bit: the same cells, same order
        assert np.array_equal(got[2], want_masked) and (right, left) == limits


def test_spans_are_the_disc_offsets_row_by_row():
    t = tables()
    cells = [(dr, dc) for dr, c0, c1, _ in t.spans.tolist() for dc in range(c0, c1)]
    assert cells == list(zip(t.off_r.tolist(), t.off_c.tolist(), strict=True))
    assert [i for *_, i in t.spans.tolist()] == np.cumsum(
        [0] + [c1 - c0 for _, c0, c1, _ in t.spans.tolist()])[:-1].tolist()
    # the centre's row is two runs (the centre cell is not in the disc)
    assert [(c0, c1) for dr, c0, c1, _ in t.spans.tolist() if dr == 0] == [(-16, 0), (1, 17)]


def test_wrap_angle_is_pythons_float_modulo_bit_for_bit():
    from nav.methods.vfh_plus_kernels import wrap_angle

    rng = np.random.default_rng(3)
    two_pi = 2.0 * math.pi
    values = [0.0, -0.0, math.pi, -math.pi, two_pi, -two_pi, 3 * math.pi, -3 * math.pi,
              math.pi - 1e-16, -math.pi + 1e-16, -math.pi - 1e-16, 1e-300, -1e-300,
              math.nextafter(math.pi, 0.0), math.nextafter(-math.pi, 0.0), 50.0, -50.0]
    values += rng.uniform(-20.0, 20.0, 2000).tolist()
    for a in values:
        want = (a + math.pi) % two_pi - math.pi
        got = wrap_angle(a)
        assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), a


def test_cheapest_candidate_is_the_first_least_cost():
    from nav.methods.vfh_plus_kernels import cheapest_candidate

    rng = np.random.default_rng(4)
    for _ in range(200):
        count = int(rng.integers(0, 7))
        cands = rng.uniform(-math.pi, math.pi, 8)
        if count >= 2 and rng.random() < 0.3:
            cands[1] = cands[0]  # a tie: the first wins
        target, heading, previous = rng.uniform(-math.pi, math.pi, 3)
        costs = [direction_cost(c, target, heading, previous, 5.0, 2.0, 2.0, ALPHA)
                 for c in cands[:count]]
        want = -1 if not costs else min(range(count), key=lambda i: (costs[i], i))
        assert cheapest_candidate(cands, count, target, heading, previous, 5.0, 2.0, 2.0,
                                  ALPHA) == want
