"""The 10-5-8 network: forward pass, backprop, weights files, shipped weights (nav/neural.py)."""

from __future__ import annotations

import math
import pickle
import zipfile

import numpy as np
import pytest

from nav.neural import (
    SteeringNetwork,
    WeightsError,
    correction_deg,
    correction_rad,
    evaluate,
    evaluate_labels,
    load_default,
    mse,
    train,
)
from nav.params import NetworkParams
from nav.teacher import make_training_set


def sig(z: float) -> float:
    return 1.0 / (1.0 + math.exp(-z))


def tiny_network() -> SteeringNetwork:
    w_hidden = np.zeros((5, 10))
    w_hidden[0, 0] = 2.0  # hidden 0 = sig(2 x0 - 1)
    w_hidden[1, 1] = -1.0  # hidden 1 = sig(-x1)
    b_hidden = np.array([-1.0, 0.0, 0.5, 0.0, 0.0])
    w_out = np.zeros((8, 5))
    w_out[0, 0] = 3.0  # out 0 = sig(3 h0 - h1 + 0.25)
    w_out[0, 1] = -1.0
    w_out[7, 2] = 1.0  # out 7 = sig(h2)
    b_out = np.zeros(8)
    b_out[0] = 0.25
    return SteeringNetwork(w_hidden, b_hidden, w_out, b_out)


def test_forward_single_pattern_by_hand() -> None:
    x = np.zeros(10)
    x[0], x[1] = 1.0, 1.0
    hidden, out = tiny_network().forward(x)
    h = [sig(2 - 1), sig(-1), sig(0.5), 0.5, 0.5]
    np.testing.assert_allclose(hidden, h, rtol=1e-12)
    assert out[0] == pytest.approx(sig(3 * h[0] - h[1] + 0.25), rel=1e-12)
    assert out[7] == pytest.approx(sig(h[2]), rel=1e-12)
    np.testing.assert_allclose(out[1:7], 0.5, rtol=1e-12)


def test_forward_batch_matches_single() -> None:
    net = SteeringNetwork.initial(np.random.default_rng(4))
    x = make_training_set().inputs[::97]
    hidden, out = net.forward(x)
    assert hidden.shape == (x.shape[0], 5) and out.shape == (x.shape[0], 8)
    for i, row in enumerate(x):
        h1, o1 = net.forward(row)
        np.testing.assert_allclose(hidden[i], h1, rtol=1e-12)
        np.testing.assert_allclose(out[i], o1, rtol=1e-12)


def test_initialisation_is_deterministic_per_seed() -> None:
    a = SteeringNetwork.initial(np.random.default_rng(1))
    b = SteeringNetwork.initial(np.random.default_rng(1))
    c = SteeringNetwork.initial(np.random.default_rng(2))
    np.testing.assert_array_equal(a.w_hidden, b.w_hidden)
    assert not np.array_equal(a.w_hidden, c.w_hidden)
    assert np.abs(a.w_out).max() <= 0.5


def _loss(net: SteeringNetwork, x: np.ndarray, t: np.ndarray) -> float:
    """The loss batch mode descends: mean over patterns of 0.5 * sum_k (o - t)^2."""
    out = net.forward(x)[1]
    return float(0.5 * np.sum((out - t) ** 2) / x.shape[0])


@pytest.mark.parametrize("mode", ["batch", "online"])
def test_one_step_matches_finite_difference_gradient(mode: str) -> None:
    rng = np.random.default_rng(11)
    net = SteeringNetwork.initial(rng, scale=1.0)
    ts = make_training_set()
    x, t = (ts.inputs[:1], ts.targets[:1]) if mode == "online" else (ts.inputs[:64],
                                                                     ts.targets[:64])
    lr = 0.1
    result = train(net, x, t, epochs=1, learning_rate=lr, momentum=0.9, mode=mode,
                   rng=np.random.default_rng(0))
    eps = 1e-6
    for name in ("w_hidden", "b_hidden", "w_out", "b_out"):
        before = getattr(net, name)
        grad = np.zeros_like(before)
        for index in np.ndindex(before.shape):
            arrays = {k: v.copy() for k, v in net.weights().items()}
            arrays[name][index] += eps
            up = _loss(SteeringNetwork(**arrays), x, t)
            arrays[name][index] -= 2 * eps
            down = _loss(SteeringNetwork(**arrays), x, t)
            grad[index] = (up - down) / (2 * eps)
        step = getattr(result.network, name) - before  # first step: velocity = -lr * grad
        # batch mode runs in float32: agreement to ~1e-6 absolute on steps of ~1e-2
        np.testing.assert_allclose(step, -lr * grad, atol=2e-6, rtol=1e-3)


def test_few_hundred_epochs_reduce_mse() -> None:
    ts = make_training_set()
    net = SteeringNetwork.initial(np.random.default_rng(3))
    before = mse(net, ts.train_inputs, ts.train_targets)
    result = train(net, ts.train_inputs, ts.train_targets, epochs=300, learning_rate=2.0,
                   momentum=0.9, callback_every=100)
    assert result.epochs_run == 300 and not result.stopped
    assert result.final_mse < 0.5 * before
    np.testing.assert_array_equal(result.history_epochs, [99, 199, 299])
    assert result.mse_history.shape == (3,)
    assert result.mse_history[-1] < result.mse_history[0]
    # final_mse is the plain definition: mean over patterns and outputs of (t - o)^2
    out = result.network.forward(ts.train_inputs)[1]
    assert result.final_mse == pytest.approx(float(np.mean((ts.train_targets - out) ** 2)))


def test_callback_false_stops_training() -> None:
    ts = make_training_set()
    seen: list[tuple[int, float]] = []

    def callback(epoch: int, value: float) -> bool:
        seen.append((epoch, value))
        return len(seen) < 2

    result = train(SteeringNetwork.initial(np.random.default_rng(0)), ts.train_inputs,
                   ts.train_targets, epochs=1000, learning_rate=2.0, momentum=0.9,
                   callback=callback, callback_every=10)
    assert result.stopped and result.epochs_run == 20
    assert [e for e, _ in seen] == [9, 19]


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"epochs": 0}, "epochs"),
    ({"learning_rate": math.nan}, "learning_rate"),
    ({"momentum": 1.0}, "momentum"),
    ({"mode": "sgd"}, "mode"),
])
def test_train_rejects_bad_arguments(kwargs: dict, message: str) -> None:
    ts = make_training_set()
    args = {"epochs": 1, "learning_rate": 1.0, "momentum": 0.5} | kwargs
    with pytest.raises(ValueError, match=message):
        train(SteeringNetwork.initial(np.random.default_rng(0)), ts.inputs, ts.targets, **args)
    with pytest.raises(ValueError, match="inputs"):
        train(SteeringNetwork.initial(np.random.default_rng(0)), ts.inputs[:, :9], ts.targets,
              1, 1.0, 0.5)


def test_save_load_round_trip(tmp_path) -> None:
    net = SteeringNetwork.initial(np.random.default_rng(5))
    path = net.save(tmp_path / "w.npz", {"note": "x"})
    loaded = SteeringNetwork.load(path)
    for name, value in net.weights().items():
        np.testing.assert_array_equal(getattr(loaded, name), value)
    assert [p.name for p in tmp_path.iterdir()] == ["w.npz"]  # no temp file left behind


def _arrays(net: SteeringNetwork) -> dict:
    return {"format": np.array("fusionnav-steering-network"), "version": np.array(1),
            **{k: v.copy() for k, v in net.weights().items()}}


def test_corrupt_weights_files(tmp_path) -> None:
    net = SteeringNetwork.initial(np.random.default_rng(5))
    good = net.save(tmp_path / "good.npz")
    data = good.read_bytes()

    truncated = tmp_path / "network_weights.npz"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(WeightsError, match="network_weights.npz"):
        SteeringNetwork.load(truncated)

    text = tmp_path / "text.npz"
    text.write_text("not an archive")
    with pytest.raises(WeightsError, match="text.npz"):
        SteeringNetwork.load(text)

    arrays = _arrays(net)
    del arrays["b_out"]
    np.savez(tmp_path / "missing.npz", **arrays)
    with pytest.raises(WeightsError, match="missing.npz: missing b_out"):
        SteeringNetwork.load(tmp_path / "missing.npz")

    arrays = _arrays(net)
    arrays["w_hidden"] = np.zeros((4, 10))
    np.savez(tmp_path / "network_weights.npz", **arrays)
    with pytest.raises(WeightsError, match=r"network_weights.npz: w_hidden has shape \(4, 10\), "
                                           r"expected \(5, 10\)"):
        SteeringNetwork.load(tmp_path / "network_weights.npz")

    arrays = _arrays(net)
    arrays["w_out"][2, 3] = np.nan
    np.savez(tmp_path / "nan.npz", **arrays)
    with pytest.raises(WeightsError, match="nan.npz: w_out contains NaN"):
        SteeringNetwork.load(tmp_path / "nan.npz")

    arrays = _arrays(net)
    arrays["b_hidden"] = np.array([{"evil": 1}] * 5, dtype=object)
    np.savez(tmp_path / "pickle.npz", **arrays)
    with pytest.raises(WeightsError, match="pickle.npz: b_hidden cannot be read without pickle"):
        SteeringNetwork.load(tmp_path / "pickle.npz")

    arrays = _arrays(net)
    arrays["format"] = np.array("something-else")
    np.savez(tmp_path / "tag.npz", **arrays)
    with pytest.raises(WeightsError, match="tag.npz: format"):
        SteeringNetwork.load(tmp_path / "tag.npz")

    pickled = tmp_path / "pickled.npz"
    pickled.write_bytes(pickle.dumps(net.weights()))
    with pytest.raises(WeightsError, match="pickled.npz"):
        SteeringNetwork.load(pickled)

    with pytest.raises(WeightsError, match="absent.npz: file not found"):
        SteeringNetwork.load(tmp_path / "absent.npz")
    assert zipfile.is_zipfile(good)


def test_table1_corrections() -> None:
    params = NetworkParams()
    assert [correction_deg(k, params) for k in range(8)] == [-10, -20, -45, -90, 10, 20, 45, 90]
    out = np.full(8, 0.1)
    out[6] = 0.9
    assert correction_rad(out, params) == pytest.approx(math.radians(45.0))
    out[2] = 0.95
    assert correction_rad(out, params) == pytest.approx(math.radians(-45.0))


def test_near_accuracy_definition() -> None:
    # expected R20 (1): R10 near, R45 near, R90 not, L20 not (wrong side)
    exact, near = evaluate_labels(np.array([1, 0, 2, 3, 5]), np.array([1, 1, 1, 1, 1]))
    assert exact == pytest.approx(1 / 5)
    assert near == pytest.approx(3 / 5)


def test_shipped_weights_reach_paper_error() -> None:
    net = load_default()
    report = evaluate(net, make_training_set())
    assert report.train_mse <= 0.012  # paper 5.2: 0.012 after 50,000 epochs
    assert report.heldout_count == 205
    assert report.heldout_accuracy >= 0.9
    assert report.heldout_near_accuracy >= report.heldout_accuracy
