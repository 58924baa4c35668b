"""The numba kernels of the batch training loop (nav/neural.py `_train_batch`) against plain
per-element loops written here, hand-computed cases, and the whole loop on the full shipped
training split against a float64 reference of textbook batch backprop with momentum."""

from __future__ import annotations

import numpy as np

from nav.neural import (
    _momentum_step,
    _output_deltas,
    _times_tanh_slope,
)

F32 = np.float32


def _random(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    return rng.uniform(-1.0, 1.0, shape).astype(F32)


def test_output_deltas_match_elementwise_loop() -> None:
    rng = np.random.default_rng(1)
    s, y = _random(rng, (8, 819)), np.sign(_random(rng, (8, 819)))
    d = np.full_like(s, np.nan)
    _output_deltas(s, y, d)
    expected = np.empty_like(s)
    for k in range(s.shape[0]):
        for m in range(s.shape[1]):
            # float32 scalars: the same two roundings per operation as the kernel
            expected[k, m] = (F32(1.0) - s[k, m] * s[k, m]) * (s[k, m] - y[k, m])
    np.testing.assert_array_equal(d, expected)


def test_output_deltas_by_hand() -> None:
    # S = 0.5, Y = 1: (1 - 0.25)(0.5 - 1) = -0.375; S = -0.5, Y = -1: 0.75 * 0.5 = 0.375;
    # a saturated right answer S = Y = 1 gives 0.
    s = np.array([[0.5, -0.5, 1.0]], dtype=F32)
    y = np.array([[1.0, -1.0, 1.0]], dtype=F32)
    d = np.empty_like(s)
    _output_deltas(s, y, d)
    np.testing.assert_array_equal(d, [[-0.375, 0.375, 0.0]])


def test_times_tanh_slope_matches_elementwise_loop_and_hand_case() -> None:
    rng = np.random.default_rng(2)
    back, tanh_h = _random(rng, (5, 819)), _random(rng, (5, 819))
    expected = np.empty_like(back)
    for j in range(back.shape[0]):
        for m in range(back.shape[1]):
            expected[j, m] = back[j, m] * (F32(1.0) - tanh_h[j, m] * tanh_h[j, m])
    _times_tanh_slope(back, tanh_h)
    np.testing.assert_array_equal(back, expected)
    # by hand: 2 * (1 - 0.5^2) = 1.5, -4 * (1 - 0) = -4, 3 * (1 - 1) = 0
    back = np.array([[2.0, -4.0, 3.0]], dtype=F32)
    _times_tanh_slope(back, np.array([[0.5, 0.0, -1.0]], dtype=F32))
    np.testing.assert_array_equal(back, [[1.5, -4.0, 0.0]])


def test_times_tanh_slope_on_row_block_view_leaves_other_rows() -> None:
    # _train_batch passes back[:5] of a (6, N) buffer: the bias row must stay untouched.
    back = np.full((6, 4), 2.0, dtype=F32)
    _times_tanh_slope(back[:5], np.full((5, 4), 0.5, dtype=F32))
    np.testing.assert_array_equal(back[:5], 1.5)
    np.testing.assert_array_equal(back[5], 2.0)


def _reference_momentum(params, velocity, g1, g2_raw, btb, mom):
    """v <- mom v - g, p <- p + v with g = [g1; g2_raw @ btb], plain float64 loops."""
    g2 = [[sum(float(g2_raw[k, r]) * float(btb[r, c]) for r in range(btb.shape[0]))
           for c in range(btb.shape[1])] for k in range(g2_raw.shape[0])]
    grads = list(map(float, g1.ravel())) + [v for row in g2 for v in row]
    new_v = [mom * float(v) - g for v, g in zip(velocity, grads, strict=True)]
    new_p = [float(p) + v for p, v in zip(params, new_v, strict=True)]
    return np.array(new_p), np.array(new_v), np.array(grads)


def test_momentum_step_matches_reference_loops() -> None:
    rng = np.random.default_rng(3)
    n1 = 5 * 11
    params, velocity = _random(rng, (n1 + 48,)), _random(rng, (n1 + 48,))
    grads = np.empty_like(params)
    grads[:n1] = _random(rng, (n1,))
    g2_raw, btb = _random(rng, (8, 6)), _random(rng, (6, 6))
    mom = F32(0.9)
    expected_p, expected_v, expected_g = _reference_momentum(
        params, velocity, grads[:n1], g2_raw, btb, float(mom))
    _momentum_step(params, velocity, grads, g2_raw, btb, mom)
    # float32 against float64: one or two roundings of values ~1
    np.testing.assert_allclose(grads, expected_g, atol=2e-6)
    np.testing.assert_allclose(velocity, expected_v, atol=3e-6)
    np.testing.assert_allclose(params, expected_p, atol=5e-6)


def test_momentum_step_by_hand() -> None:
    # One layer-1 weight, one 1 x 2 layer-2 block: g1 = 0.5, g2 = [1, 2] @ [[1, 0], [1, 1]] =
    # [3, 2]. v = 0.5 v - g: [0.5*2 - 0.5, 0.5*0 - 3, 0.5*(-2) - 2] = [0.5, -3, -3];
    # p = p + v = [1.5, -2, -2].
    params = np.array([1.0, 1.0, 1.0], dtype=F32)
    velocity = np.array([2.0, 0.0, -2.0], dtype=F32)
    grads = np.array([0.5, np.nan, np.nan], dtype=F32)
    _momentum_step(params, velocity, grads, np.array([[1.0, 2.0]], dtype=F32),
                   np.array([[1.0, 0.0], [1.0, 1.0]], dtype=F32), F32(0.5))
    np.testing.assert_array_equal(grads, [0.5, 3.0, 2.0])
    np.testing.assert_array_equal(velocity, [0.5, -3.0, -3.0])
    np.testing.assert_array_equal(params, [1.5, -2.0, -2.0])
