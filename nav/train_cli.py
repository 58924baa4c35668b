"""`fusionnav train`: train the 10-5-8 steering network on the teacher's training set.

    fusionnav train [--epochs N] [--learning-rate X] [--momentum X] [--seed N]
                    [--training-set CSV] [--out weights.npz] [--json]

A progress bar goes to stderr; `--json` prints one JSON object on stdout (strict JSON: a
number that is not finite is null). The weights go to `--out`, by default to the per-user data
folder (nav/user_paths.py: ~/.local/share/fusionnav/network_weights.npz on Linux), never into
the package unless --out names that file; a scenario uses them with weights_file "user". Bad
arguments, a bad training-set file or a training that diverges: a one-line error on stderr and
exit code 2 (nothing written).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TextIO

import numpy as np

from nav.neural import SteeringNetwork, TrainingResult, WeightsError, evaluate, train
from nav.params import PARAM_RANGES, NetworkParams
from nav.teacher import DEFAULT_TRAINING_SET, TrainingSet, TrainingSetError, load_training_set
from nav.user_paths import user_weights_path

DEFAULT_INIT_SEED = 9  # initial weights: of seeds 0-11 (lr 2.0), 9 learns the wall-ahead patterns best
# (99.6 % of all 1024 patterns, 94 % of those with wedges 2-5 blocked); seed 1 sticks near MSE 0.027
BAR_WIDTH = 30
PROGRESS_SAMPLES = 100  # MSE samples (progress bar, the app's live curve) per training run


def train_network(training_set: TrainingSet, epochs: int, learning_rate: float, momentum: float,
                  seed: int = DEFAULT_INIT_SEED,
                  callback: Callable[[int, float], bool | None] | None = None,
                  target_mse: float | None = None) -> TrainingResult:
    """What `fusionnav train` runs, and the app's Training panel with it: initial weights from
    `seed`, batch backprop with momentum on the set's training split, the MSE sampled
    PROGRESS_SAMPLES times (`callback(epoch, mse)`; returning False stops)."""
    net = SteeringNetwork.initial(np.random.default_rng(seed))
    return train(net, training_set.train_inputs, training_set.train_targets, epochs,
                 learning_rate, momentum, callback=callback,
                 callback_every=max(1, epochs // PROGRESS_SAMPLES), target_mse=target_mse)


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # noqa: D401  (argparse would exit with usage text)
        raise _UsageError(message)


def _ranged(name: str, integer: bool = False):
    """An argparse type: a number inside NetworkParams' documented range for `name`."""
    return PARAM_RANGES[NetworkParams][name].argparse_type()


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text[:40]!r}") from None
    if not 0 <= value < 2**63:
        raise argparse.ArgumentTypeError(f"must be an integer in 0..2**63-1, got {text[:40]!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    defaults = NetworkParams()
    parser = _Parser(prog="fusionnav train", description=__doc__.splitlines()[0])
    parser.add_argument("--epochs", type=_ranged("epochs", integer=True),
                        default=defaults.epochs)
    parser.add_argument("--learning-rate", type=_ranged("learning_rate"),
                        default=defaults.learning_rate)
    parser.add_argument("--momentum", type=_ranged("momentum"), default=defaults.momentum)
    parser.add_argument("--seed", type=_seed, default=DEFAULT_INIT_SEED,
                        help="seed of the initial weights (integer >= 0)")
    parser.add_argument("--training-set", type=Path, default=DEFAULT_TRAINING_SET)
    parser.add_argument("--out", type=Path, default=None,
                        help="weights file to write (default: the per-user data folder, "
                             "e.g. ~/.local/share/fusionnav/network_weights.npz)")
    parser.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    return parser


def _check_out(path: Path) -> str | None:
    """Why `path` cannot receive the weights (checked before training), or None."""
    if path.is_dir():
        return f"{path} is a folder, not a file"
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent  # the nearest existing ancestor: the rest is created
    if not folder.is_dir():
        return f"{folder} is not a folder"
    if not os.access(folder, os.W_OK | os.X_OK):
        return f"folder {folder} is not writable"
    return None


def _strict_json(value):
    """NaN and infinities become null: JSON has no such numbers."""
    return None if isinstance(value, float) and not math.isfinite(value) else value


class ProgressBar:
    """A one-line text bar on `stream`, redrawn in place with a carriage return."""

    def __init__(self, total: int, stream: TextIO) -> None:
        self.total = total
        self.stream = stream

    def update(self, epoch: int, mse: float) -> None:
        done = min(epoch + 1, self.total)
        filled = BAR_WIDTH * done // self.total
        self.stream.write(f"\r[{'#' * filled}{'.' * (BAR_WIDTH - filled)}] "
                          f"{done}/{self.total} epochs  MSE {mse:.5f}")
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()


def main(argv: list[str]) -> int:
    try:
        args = build_parser().parse_args(argv)
    except _UsageError as exc:
        print(f"fusionnav train: error: {exc}", file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    out = args.out if args.out is not None else user_weights_path()
    problem = _check_out(out)
    if problem is not None:
        print(f"fusionnav train: error: --out: {problem}", file=sys.stderr)
        return 2
    try:
        training_set = load_training_set(args.training_set)
    except TrainingSetError as exc:
        print(f"fusionnav train: error: {exc}", file=sys.stderr)
        return 2

    bar = ProgressBar(args.epochs, sys.stderr)
    try:
        result = train_network(training_set, args.epochs, args.learning_rate, args.momentum,
                               args.seed, callback=lambda e, m: bar.update(e, m))
    finally:
        bar.close()  # also on Ctrl-C: the "interrupted" line starts on a line of its own
    if not (math.isfinite(result.final_mse)
            and all(np.isfinite(w).all() for w in result.network.weights().values())):
        print(f"fusionnav train: error: training diverged (MSE {result.final_mse}) with "
              f"--learning-rate {args.learning_rate:g}; nothing written (try a smaller rate)",
              file=sys.stderr)
        return 2
    report = evaluate(result.network, training_set)
    metadata = {"epochs": result.epochs_run, "final_mse": result.final_mse,
                "learning_rate": args.learning_rate, "momentum": args.momentum,
                "seed": args.seed, "training_set": str(args.training_set),
                "heldout_accuracy": report.heldout_accuracy,
                "heldout_near_accuracy": report.heldout_near_accuracy}
    try:
        path = result.network.save(out, {k: _strict_json(v) for k, v in metadata.items()})
    except (OSError, WeightsError) as exc:
        print(f"fusionnav train: error: --out: cannot write {out} ({exc})", file=sys.stderr)
        return 2
    summary = {"epochs": result.epochs_run, "final_mse": result.final_mse,
               "seconds": result.seconds, "heldout_accuracy": report.heldout_accuracy,
               "heldout_near_accuracy": report.heldout_near_accuracy, "weights": str(path)}
    if args.json:
        print(json.dumps({k: _strict_json(v) for k, v in summary.items()}, allow_nan=False))
    else:
        print(f"trained {result.epochs_run} epochs in {result.seconds:.2f} s: MSE "
              f"{result.final_mse:.5f}, held-back accuracy {report.heldout_accuracy:.3f} "
              f"(near {report.heldout_near_accuracy:.3f}); wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
