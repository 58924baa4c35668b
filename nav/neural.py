"""The 10-5-8 steering network of the paper (3.2, Table 1, 5.2): forward pass, weights files.

Inputs x (10,): 8 sector bits (s0 = rightmost wedge at -78.75 deg ... s7 = leftmost at +78.75) and
2 human bits (PIR right, PIR left); see nav/teacher.py. Hidden layer: 5 sigmoid units, output
layer: 8 sigmoid units, ``h = sigma(W_h x + b_h)``, ``o = sigma(W_o h + b_o)``. The output's
argmax k picks the correction theta of Table 1, ``NetworkParams.output_corrections_deg[k]``.

The sigmoid is evaluated as ``sigma(z) = (1 + tanh(z / 2)) / 2``: the same function, one numpy
call instead of four, and it never overflows (exp(-z) does for z < -88 in float32).

Weights files are .npz without pickles: ``format`` = "fusionnav-steering-network", ``version`` = 1,
``w_hidden`` (5, 10), ``b_hidden`` (5,), ``w_out`` (8, 5), ``b_out`` (8,) float arrays and an
optional ``metadata`` JSON string.

Training (`train`) is backpropagation with momentum, batch (default) or online. The error is
``MSE = mean over patterns n and outputs k of (t_nk - o_nk)**2``, the figure the paper reports
(0.012 after 50,000 epochs). Each update descends the loss ``0.5 * sum_k (t_k - o_k)**2`` of a
pattern: online mode after every pattern, batch mode with that gradient averaged over the
patterns, so one learning rate means the same step size in both modes.
"""

from __future__ import annotations

import json
import math
import os
import time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numba
import numpy as np

from nav.atomic_file import atomic_write
from nav.params import NetworkParams
from nav.teacher import (  # noqa: F401  (re-exported: the architecture lists them here)
    RESOURCES_DIR,
    TrainingSet,
    load_training_set,
    make_training_set,
    teacher_rule,
)

N_INPUTS = 10
N_HIDDEN = 5
N_OUTPUTS = 8
WEIGHTS_FORMAT = "fusionnav-steering-network"
WEIGHTS_VERSION = 1
WEIGHT_SHAPES: dict[str, tuple[int, ...]] = {
    "w_hidden": (N_HIDDEN, N_INPUTS),
    "b_hidden": (N_HIDDEN,),
    "w_out": (N_OUTPUTS, N_HIDDEN),
    "b_out": (N_OUTPUTS,),
}
DEFAULT_WEIGHTS = RESOURCES_DIR / "network_weights.npz"
# forward_pattern keeps at most this many patterns (all 2^10 binary inputs fit)
MAX_MEMO_PATTERNS = 4096
INIT_SCALE = 0.5  # initial weights uniform in [-0.5, 0.5]: the usual backprop starting range


class WeightsError(ValueError):
    """A weights file or array set that cannot be used; the message names file and field."""


def _checked(name: str, value: Any, source: str) -> np.ndarray:
    array = np.asarray(value)
    expected = WEIGHT_SHAPES[name]
    if array.dtype.kind not in "fiu":
        raise WeightsError(f"{source}: {name} has dtype {array.dtype}, expected float")
    if array.shape != expected:
        raise WeightsError(f"{source}: {name} has shape {array.shape}, expected {expected}")
    array = array.astype(np.float64)
    if not np.isfinite(array).all():
        raise WeightsError(f"{source}: {name} contains NaN or infinite values")
    return array


class SteeringNetwork:
    """A 10-5-8 sigmoid network.

    w_hidden (5, 10), b_hidden (5,), w_out (8, 5), b_out (8,): float64 copies are kept, read-only.
    """

    def __init__(self, w_hidden: np.ndarray, b_hidden: np.ndarray, w_out: np.ndarray,
                 b_out: np.ndarray, *, source: str = "weights") -> None:
        arrays = {name: _checked(name, value, source) for name, value in
                  zip(WEIGHT_SHAPES, (w_hidden, b_hidden, w_out, b_out), strict=True)}
        for array in arrays.values():
            array.flags.writeable = False
        self.w_hidden = arrays["w_hidden"]
        self.b_hidden = arrays["b_hidden"]
        self.w_out = arrays["w_out"]
        self.b_out = arrays["b_out"]
        # Hot path: tanh(z/2) form with the halving folded into the weights once.
        self._a_hidden = self.w_hidden * 0.5
        self._c_hidden = self.b_hidden * 0.5
        self._a_out = self.w_out * 0.5
        self._c_out = self.b_out * 0.5
        # forward_pattern's memo: input bytes -> (hidden, out); the weights never change
        self._patterns: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        # forward_choice's memo: input bytes -> (hidden, out, winning index), arrays read-only
        self._choices: dict[bytes, tuple[np.ndarray, np.ndarray, int]] = {}

    @classmethod
    def initial(cls, rng: np.random.Generator, scale: float = INIT_SCALE) -> SteeringNetwork:
        """Fresh weights, uniform in [-scale, scale], drawn from `rng` (deterministic per seed)."""
        if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
            raise ValueError(f"scale: must be a finite number > 0, got {scale!r}")
        return cls(*(rng.uniform(-scale, scale, shape) for shape in WEIGHT_SHAPES.values()))

    def weights(self) -> dict[str, np.ndarray]:
        """The four arrays by name (read-only views)."""
        return {"w_hidden": self.w_hidden, "b_hidden": self.b_hidden, "w_out": self.w_out,
                "b_out": self.b_out}

    def forward(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Activations for one pattern x (10,) -> (hidden (5,), out (8,)), or a batch
        x (N, 10) -> (hidden (N, 5), out (N, 8)).

        No validation here: the single-pattern call sits in Navigator.step's 0.1 ms budget.
        """
        if x.ndim == 1:
            t = np.dot(self._a_hidden, x)
            t += self._c_hidden
            np.tanh(t, out=t)
            hidden = t * 0.5
            hidden += 0.5
            u = np.dot(self._a_out, hidden)
            u += self._c_out
            np.tanh(u, out=u)
            out = u * 0.5
            out += 0.5
            return hidden, out
        t = x @ self._a_hidden.T
        t += self._c_hidden
        np.tanh(t, out=t)
        hidden = t * 0.5
        hidden += 0.5
        u = hidden @ self._a_out.T
        u += self._c_out
        np.tanh(u, out=u)
        out = u * 0.5
        out += 0.5
        return hidden, out

    def forward_pattern(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`forward` of one float64 pattern x (10,), memoised on its exact bytes: the navigator
        feeds 8 sector bits and 2 human bits, so a run sees a few dozen patterns, and the
        weights are read-only, so a pattern's activations never change. Fresh arrays every
        call (the caller may keep or modify them)."""
        if x.dtype != np.float64 or x.shape != (N_INPUTS,):
            return self.forward(x)  # not a navigator pattern: computed, not kept
        key = x.tobytes()
        known = self._patterns.get(key)
        if known is None:
            known = self.forward(x)
            if len(self._patterns) >= MAX_MEMO_PATTERNS:
                self._patterns.clear()
            self._patterns[key] = known
        return known[0].copy(), known[1].copy()

    def forward_choice(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
        """(hidden (5,), out (8,), index of the winning output) of one navigator pattern x
        (10,) float64, memoised like `forward_pattern`; the arrays are READ-ONLY and shared by
        every call with the same pattern (a timeline can keep them: they never change)."""
        key = x.tobytes()
        known = self._choices.get(key)
        if known is None:
            hidden, out = self.forward_pattern(x)
            hidden.flags.writeable = False
            out.flags.writeable = False
            known = (hidden, out, int(out.argmax()))
            if len(self._choices) >= MAX_MEMO_PATTERNS:
                self._choices.clear()
            self._choices[key] = known
        return known

    def predict(self, x: np.ndarray) -> np.ndarray | int:
        """Winning output class: int for x (10,), (N,) int64 for x (N, 10)."""
        out = self.forward(x)[1]
        return int(np.argmax(out)) if out.ndim == 1 else np.argmax(out, axis=1)

    def save(self, path: str | os.PathLike[str], metadata: dict[str, Any] | None = None) -> Path:
        """Write the .npz atomically (temp file in the same directory, then os.replace)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_write(path, "wb") as handle:
            np.savez(handle, format=np.array(WEIGHTS_FORMAT),
                     version=np.array(WEIGHTS_VERSION, dtype=np.int64),
                     metadata=np.array(json.dumps(metadata or {}, sort_keys=True)),
                     **self.weights())
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> SteeringNetwork:
        """Read a weights file; any problem raises WeightsError naming the file and field."""
        return cls(**_read_weights(Path(path)), source=Path(path).name)

    @classmethod
    def load_default(cls) -> SteeringNetwork:
        """The shipped weights, resources/network_weights.npz."""
        return cls.load(DEFAULT_WEIGHTS)


def load_default() -> SteeringNetwork:
    """The shipped weights, resources/network_weights.npz."""
    return SteeringNetwork.load_default()


def load_network(params: NetworkParams) -> SteeringNetwork:
    """The network named by `params.weights_file` ("default" = the shipped weights, "user" =
    the one `fusionnav train` wrote to the per-user data folder, nav/user_paths.py)."""
    if params.weights_file == "default":
        return load_default()
    if params.weights_file == "user":
        from nav.user_paths import user_weights_path

        return SteeringNetwork.load(user_weights_path())
    return SteeringNetwork.load(params.weights_file)


def read_metadata(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The metadata dict stored with a weights file ({} when absent)."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            if "metadata" not in data.files:
                return {}
            return dict(json.loads(str(data["metadata"])))
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise WeightsError(f"{path.name}: cannot read metadata ({exc})") from None


def _read_weights(path: Path) -> dict[str, np.ndarray]:
    name = path.name
    try:
        data = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise WeightsError(f"{name}: file not found ({path})") from None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise WeightsError(f"{name}: not a readable .npz weights file ({exc})") from None
    if not isinstance(data, np.lib.npyio.NpzFile):
        raise WeightsError(f"{name}: a single .npy array, expected an .npz weights archive")
    with data:
        missing = [key for key in ("format", "version", *WEIGHT_SHAPES) if key not in data.files]
        if missing:
            raise WeightsError(f"{name}: missing {', '.join(missing)}")
        arrays: dict[str, np.ndarray] = {}
        for key in ("format", "version", *WEIGHT_SHAPES):
            try:
                arrays[key] = data[key]
            except ValueError as exc:  # object arrays need pickle, which is refused
                raise WeightsError(f"{name}: {key} cannot be read without pickle ({exc})") \
                    from None
            except (OSError, EOFError, zipfile.BadZipFile) as exc:
                raise WeightsError(f"{name}: {key} is corrupt ({exc})") from None
    tag = arrays.pop("format")
    if tag.shape != () or str(tag) != WEIGHTS_FORMAT:
        raise WeightsError(f"{name}: format is {str(tag)!r}, expected {WEIGHTS_FORMAT!r}")
    version = arrays.pop("version")
    if version.shape != () or version.dtype.kind not in "iu" or int(version) != WEIGHTS_VERSION:
        raise WeightsError(f"{name}: version is {version!r}, expected {WEIGHTS_VERSION}")
    return arrays


def correction_deg(output_index: int, params: NetworkParams) -> float:
    """Table 1: output class k -> correction theta [deg], positive = CCW (turn left)."""
    return float(params.output_corrections_deg[output_index])


def correction_rad(out: np.ndarray, params: NetworkParams) -> float:
    """Correction theta [rad] for output activations out (8,): Table 1 row of the argmax."""
    return math.radians(correction_deg(int(np.argmax(out)), params))


# ---------------------------------------------------------------------------------------------
# Training


@dataclass(frozen=True)
class TrainingResult:
    """Outcome of `train`.

    mse_history (M,) float64: the MSE at epochs history_epochs (M,) int64 (every
    `history_every` epochs, before that epoch's update). final_mse: the MSE of the returned
    network on the training inputs, float64.
    """

    network: SteeringNetwork
    epochs_run: int
    final_mse: float
    mse_history: np.ndarray
    history_epochs: np.ndarray
    seconds: float
    stopped: bool  # True when the callback returned False (the app's Stop button)


def mse(net: SteeringNetwork, inputs: np.ndarray, targets: np.ndarray) -> float:
    """Mean over patterns and outputs of (target - output)**2; inputs (N, 10), targets (N, 8)."""
    out = net.forward(np.asarray(inputs, dtype=np.float64))[1]
    return float(np.mean((np.asarray(targets, dtype=np.float64) - out) ** 2))


def _check_training_args(inputs: Any, targets: Any, epochs: Any, learning_rate: Any,
                         momentum: Any, every: Any) -> tuple[np.ndarray, np.ndarray]:
    try:
        x = np.asarray(inputs, dtype=np.float64)
        t = np.asarray(targets, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"inputs/targets: must be numeric arrays ({exc})") from None
    if x.ndim != 2 or x.shape[1] != N_INPUTS or x.shape[0] == 0:
        raise ValueError(f"inputs: shape {x.shape}, expected (N, {N_INPUTS}) with N >= 1")
    if t.shape != (x.shape[0], N_OUTPUTS):
        raise ValueError(f"targets: shape {t.shape}, expected ({x.shape[0]}, {N_OUTPUTS})")
    if not (np.isfinite(x).all() and np.isfinite(t).all()):
        raise ValueError("inputs/targets: contain NaN or infinite values")
    if not (isinstance(epochs, (int, np.integer)) and not isinstance(epochs, bool) and epochs > 0):
        raise ValueError(f"epochs: must be a positive integer, got {epochs!r}")
    for name, value, low_ok in (("learning_rate", learning_rate, False),
                                ("momentum", momentum, True)):
        ok = isinstance(value, (int, float)) and math.isfinite(value)
        ok = ok and (value >= 0 if low_ok else value > 0)
        if not ok:
            raise ValueError(f"{name}: must be a finite number {'>= 0' if low_ok else '> 0'}, "
                             f"got {value!r}")
    if momentum >= 1:
        raise ValueError(f"momentum: must be below 1, got {momentum!r}")
    if not (isinstance(every, (int, np.integer)) and every > 0):
        raise ValueError(f"callback_every: must be a positive integer, got {every!r}")
    return x, t


def train(net: SteeringNetwork, inputs: np.ndarray, targets: np.ndarray, epochs: int,
          learning_rate: float, momentum: float, rng: np.random.Generator | None = None,
          callback: Callable[[int, float], bool | None] | None = None,
          callback_every: int = 500, mode: str = "batch",
          target_mse: float | None = None) -> TrainingResult:
    """Backpropagation with momentum from `net`'s weights; returns a new trained network.

    inputs (N, 10), targets (N, 8). Every `callback_every` epochs the MSE is recorded and
    `callback(epoch, mse)` is called; returning False stops training. `target_mse` stops it
    once the recorded MSE is at or below it. mode "batch" (float32 internally, for speed) or
    "online" (float64, one update per pattern, order shuffled each epoch by `rng`).
    """
    x, t = _check_training_args(inputs, targets, epochs, learning_rate, momentum, callback_every)
    if mode not in ("batch", "online"):
        raise ValueError(f"mode: must be 'batch' or 'online', got {mode!r}")
    if mode == "online" and rng is None:
        raise ValueError("rng: online mode needs a numpy.random.Generator to shuffle patterns")
    started = time.perf_counter()
    loop = _train_batch if mode == "batch" else _train_online
    weights, epochs_run, history_epochs, history, stopped = loop(
        net, x, t, int(epochs), float(learning_rate), float(momentum), rng, callback,
        int(callback_every), target_mse)
    trained = SteeringNetwork(*weights)
    seconds = time.perf_counter() - started
    return TrainingResult(trained, epochs_run, mse(trained, x, t),
                          np.asarray(history, dtype=np.float64),
                          np.asarray(history_epochs, dtype=np.int64), seconds, stopped)


def _report(epoch: int, value: float, history_epochs: list[int], history: list[float],
            callback: Callable[[int, float], bool | None] | None,
            target_mse: float | None) -> str | None:
    """Record one MSE sample; "callback" or "target" when training should stop, else None."""
    history_epochs.append(epoch)
    history.append(value)
    if callback is not None and callback(epoch, value) is False:
        return "callback"
    if target_mse is not None and value <= target_mse:
        return "target"
    return None


@numba.njit(cache=True, nogil=True)
def _output_deltas(s: np.ndarray, y: np.ndarray, d: np.ndarray) -> None:
    """D = (1 - S^2)(S - Y), elementwise, into d; s, y, d (8, N) float32.

    S = tanh(P2 [h; 1]) and Y = 2t - 1, so S - Y = 2 (o - t) and 1 - S^2 = 4 o (1 - o): D is 8x
    the output delta (o - t) o (1 - o) of backprop (the 1/8 is in the step size).
    """
    one = np.float32(1.0)
    for k in range(s.shape[0]):
        for m in range(s.shape[1]):
            d[k, m] = (one - s[k, m] * s[k, m]) * (s[k, m] - y[k, m])


@numba.njit(cache=True, nogil=True)
def _times_tanh_slope(back: np.ndarray, tanh_h: np.ndarray) -> None:
    """back *= 1 - T^2, elementwise, in place; back, tanh_h (5, N) float32.

    With back = Q2w^T D this is 8x the hidden delta of backprop, (W2^T delta2) h (1 - h).
    """
    one = np.float32(1.0)
    for j in range(back.shape[0]):
        for m in range(back.shape[1]):
            back[j, m] *= one - tanh_h[j, m] * tanh_h[j, m]


@numba.njit(cache=True, nogil=True)
def _momentum_step(params: np.ndarray, velocity: np.ndarray, grads: np.ndarray,
                   g2_raw: np.ndarray, btb_step: np.ndarray, mom: np.float32) -> None:
    """One momentum update v <- mom v - g, p <- p + v on the flat float32 buffers (K,).

    grads holds the scaled layer-1 gradient in its first 5 x 11 entries; the layer-2 entries
    (8 x 6, row-major, after them) are filled here as g2_raw (8, 6) @ btb_step (6, 6): the
    step in the coordinates Q2 (see `_train_batch`).
    """
    split = grads.shape[0] - g2_raw.shape[0] * g2_raw.shape[1]
    n_cols = btb_step.shape[1]
    for k in range(g2_raw.shape[0]):
        for c in range(n_cols):
            acc = g2_raw[k, 0] * btb_step[0, c]
            for r in range(1, btb_step.shape[0]):
                acc += g2_raw[k, r] * btb_step[r, c]
            grads[split + k * n_cols + c] = acc
    for i in range(params.shape[0]):
        velocity[i] = velocity[i] * mom - grads[i]
        params[i] += velocity[i]


def _train_batch(net: SteeringNetwork, x: np.ndarray, t: np.ndarray, epochs: int, lr: float,
                 mom: float, rng: np.random.Generator | None,
                 callback: Callable[[int, float], bool | None] | None, every: int,
                 target_mse: float | None) -> tuple[tuple[np.ndarray, ...], int, list[int],
                                                    list[float], bool]:
    # Layout: features x patterns, so every row block is contiguous; biases ride along as an
    # extra constant input row. Tanh form: P = W/2 (a uniform rescaling, so plain gradient
    # descent on P with step lr/4 is exactly gradient descent on W with step lr), T = tanh(P1 x)
    # (hidden h = (1 + T)/2), S = tanh(P2 [h; 1]), o = (1 + S)/2, and o - t = (S - Y)/2 with
    # Y = 2t - 1.
    #
    # Layer 2 is held in the coordinates Q2 = P2 B of the tanh outputs, B = [[I/2, 1/2], [0, 1]]
    # (6 x 6), so that P2 [h; 1] = Q2 [T; 1]: the forward pass then needs no h = (1 + T)/2 (two
    # calls on (5, N)). Momentum descent is linear, so it maps exactly: with V2 = velocity of P2,
    # V2 B follows V2 B <- mom V2 B - step * dL/dP2 B, and dL/dP2 = D [h; 1]^T = D [T; 1]^T B^T,
    # i.e. the Q2 step is (D [T; 1]^T)(B^T B) times the step size: one 8 x 6 @ 6 x 6 product.
    # The step sizes are folded into the constant matrices (B^T B and the input rows) once, so
    # the gradients come out scaled. Same algorithm as plain backprop on W; float32 rounding
    # differs in the last bits only.
    f32 = np.float32
    n = x.shape[0]
    # Per-sample loss 0.5*sum (o - t)^2: dL/dz2 = (S - Y)(1 - S^2)/8 = D/8, and
    # dL/dz1 = P2w^T D (1 - T^2)/16 = Q2w^T D (1 - T^2)/8 (P2w = 2 Q2w). The step on P is
    # lr/2 times its gradient, averaged over the N patterns: lr/2/8/N on both layers.
    step1 = step2 = lr / 2.0 / 8.0 / n
    x_aug = np.ascontiguousarray(np.vstack([x.T, np.ones((1, n))]), dtype=f32)  # (11, N)
    # (N, 11) as the transposed view of a C-contiguous (11, N): BLAS runs this layout ~2x faster
    x_step_t = np.ascontiguousarray(x_aug.astype(np.float64) * step1, dtype=f32).T
    y = np.ascontiguousarray((2.0 * t - 1.0).T, dtype=f32)  # (8, N)
    b = np.zeros((N_HIDDEN + 1, N_HIDDEN + 1))
    b[:N_HIDDEN, :N_HIDDEN] = 0.5 * np.eye(N_HIDDEN)
    b[:N_HIDDEN, N_HIDDEN] = 0.5
    b[N_HIDDEN, N_HIDDEN] = 1.0
    btb_step = (b.T @ b * step2).astype(f32)
    params = np.empty(N_HIDDEN * (N_INPUTS + 1) + N_OUTPUTS * (N_HIDDEN + 1), dtype=f32)
    split = N_HIDDEN * (N_INPUTS + 1)
    p1 = params[:split].reshape(N_HIDDEN, N_INPUTS + 1)  # views into one flat buffer, so the
    q2 = params[split:].reshape(N_OUTPUTS, N_HIDDEN + 1)  # momentum update is one flat loop
    p1[:, :N_INPUTS] = net.w_hidden * 0.5
    p1[:, N_INPUTS] = net.b_hidden * 0.5
    p2_start = np.hstack([net.w_out * 0.5, net.b_out[:, None] * 0.5])
    q2[...] = p2_start @ b
    grads = np.empty_like(params)
    g1 = grads[:split].reshape(p1.shape)  # (the layer-2 part is written by _momentum_step)
    g2_raw = np.empty((N_OUTPUTS, N_HIDDEN + 1), dtype=f32)
    velocity = np.zeros_like(params)
    tanh_aug = np.ones((N_HIDDEN + 1, n), dtype=f32)  # [T; 1]
    tanh_h = tanh_aug[:N_HIDDEN]  # row blocks are contiguous: valid out= arguments for np.dot
    s = np.empty((N_OUTPUTS, n), dtype=f32)
    d = np.empty_like(s)
    back = np.empty((N_HIDDEN + 1, n), dtype=f32)  # (the bias row is computed, unused: a
    back_h = back[:N_HIDDEN]  # strided (5, 8) weight view made np.dot copy and run slower)
    mom32 = f32(mom)
    dot, tanh = np.dot, np.tanh  # locals: no global lookups in the loop
    deltas, slope, momentum_step = _output_deltas, _times_tanh_slope, _momentum_step
    q2_t = q2.T
    tanh_aug_t = tanh_aug.T
    history_epochs: list[int] = []
    history: list[float] = []
    stopped = False
    epoch = 0
    while epoch < epochs:
        chunk_end = min(epochs, (epoch // every + 1) * every)
        for _ in range(chunk_end - epoch):
            # The gemms and tanh stay in BLAS / numpy's SIMD loops (faster than numba loops
            # here); the elementwise steps between them are fused kernels: 10 calls an epoch.
            # Positional out= arguments: keyword parsing costs ~0.1 us a call.
            dot(p1, x_aug, tanh_h)
            tanh(tanh_h, tanh_h)
            dot(q2, tanh_aug, s)
            tanh(s, s)
            deltas(s, y, d)
            dot(d, tanh_aug_t, g2_raw)
            dot(q2_t, d, back)
            slope(back_h, tanh_h)
            dot(back_h, x_step_t, g1)
            momentum_step(params, velocity, grads, g2_raw, btb_step, mom32)
        # s holds S of the last epoch, before its update: MSE = mean((S - Y)^2)/4.
        err = (s - y).ravel()
        last = chunk_end - 1
        value = float(np.dot(err, err)) / (4.0 * err.size)
        epoch = chunk_end
        reason = _report(last, value, history_epochs, history, callback, target_mse)
        if reason is not None:
            stopped = reason == "callback"
            break
    p1_64 = p1.astype(np.float64) * 2.0
    p2_64 = np.linalg.solve(b.T, q2.astype(np.float64).T).T * 2.0  # P2 = Q2 B^-1
    weights = (p1_64[:, :N_INPUTS], p1_64[:, N_INPUTS], p2_64[:, :N_HIDDEN], p2_64[:, N_HIDDEN])
    return weights, epoch, history_epochs, history, stopped


def _train_online(net: SteeringNetwork, x: np.ndarray, t: np.ndarray, epochs: int, lr: float,
                  mom: float, rng: np.random.Generator | None,
                  callback: Callable[[int, float], bool | None] | None, every: int,
                  target_mse: float | None) -> tuple[tuple[np.ndarray, ...], int, list[int],
                                                     list[float], bool]:
    assert rng is not None  # checked by train()
    w1, b1 = net.w_hidden.copy(), net.b_hidden.copy()
    w2, b2 = net.w_out.copy(), net.b_out.copy()
    v_w1, v_b1, v_w2, v_b2 = (np.zeros_like(a) for a in (w1, b1, w2, b2))
    history_epochs: list[int] = []
    history: list[float] = []
    stopped = False
    epoch = 0
    for epoch in range(epochs):
        sq_error = 0.0
        for i in rng.permutation(x.shape[0]):
            h = 0.5 + 0.5 * np.tanh(0.5 * (w1 @ x[i] + b1))
            o = 0.5 + 0.5 * np.tanh(0.5 * (w2 @ h + b2))
            e = o - t[i]
            sq_error += float(e @ e)
            delta2 = e * o * (1.0 - o)  # dL/dz2 for L = 0.5 * sum (o - t)^2
            delta1 = (w2.T @ delta2) * h * (1.0 - h)
            v_w2 = mom * v_w2 - lr * np.outer(delta2, h)
            v_b2 = mom * v_b2 - lr * delta2
            v_w1 = mom * v_w1 - lr * np.outer(delta1, x[i])
            v_b1 = mom * v_b1 - lr * delta1
            w2 += v_w2
            b2 += v_b2
            w1 += v_w1
            b1 += v_b1
        if (epoch + 1) % every == 0 or epoch + 1 == epochs:
            # Online MSE: errors seen during the epoch, as online backprop reports it.
            value = sq_error / (x.shape[0] * N_OUTPUTS)
            reason = _report(epoch, value, history_epochs, history, callback, target_mse)
            if reason is not None:
                stopped = reason == "callback"
                epoch += 1
                break
    else:
        epoch = epochs
    return (w1, b1, w2, b2), epoch, history_epochs, history, stopped


def evaluate_labels(predicted: np.ndarray, expected: np.ndarray) -> tuple[float, float]:
    """(exact accuracy, near accuracy) of predicted vs expected classes, both (N,) int.

    "Near" = same turn side and magnitude within one level of Table 1 (10, 20, 45, 90 deg):
    the paper's "closest output" for patterns the net has not studied.
    """
    predicted = np.asarray(predicted)
    expected = np.asarray(expected)
    if predicted.size == 0:
        return math.nan, math.nan
    same_side = (predicted < 4) == (expected < 4)
    near = same_side & (np.abs(predicted % 4 - expected % 4) <= 1)
    return float(np.mean(predicted == expected)), float(np.mean(near))


@dataclass(frozen=True)
class Evaluation:
    """How a network answers a training set (accuracies are fractions 0..1)."""

    train_mse: float
    train_accuracy: float
    heldout_accuracy: float
    heldout_near_accuracy: float
    heldout_count: int


def evaluate(net: SteeringNetwork, training_set: TrainingSet) -> Evaluation:
    """MSE and accuracy on the train split; exact and near accuracy on the held-back split."""
    train_acc = evaluate_labels(net.predict(training_set.train_inputs),
                                training_set.train_labels)[0]
    held_x = training_set.heldout_inputs
    if held_x.shape[0]:
        held_acc, held_near = evaluate_labels(net.predict(held_x), training_set.heldout_labels)
    else:
        held_acc = held_near = math.nan
    return Evaluation(mse(net, training_set.train_inputs, training_set.train_targets),
                      train_acc, held_acc, held_near, int(held_x.shape[0]))
