"""`fusionnav train`: train the 10-5-8 steering network on the teacher's training set.

    fusionnav train [--epochs N] [--learning-rate X] [--momentum X] [--seed N]
                    [--training-set CSV] [--out weights.npz] [--json]

A progress bar goes to stderr; `--json` prints one JSON object on stdout. Bad arguments or a
bad training-set file: a one-line error on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TextIO

import numpy as np

from nav.neural import (
    DEFAULT_WEIGHTS,
    SteeringNetwork,
    TrainingResult,
    WeightsError,
    evaluate,
    train,
)
from nav.params import NetworkParams
from nav.teacher import DEFAULT_TRAINING_SET, TrainingSet, TrainingSetError, load_training_set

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


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return value


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    defaults = NetworkParams()
    parser = _Parser(prog="fusionnav train", description=__doc__.splitlines()[0])
    parser.add_argument("--epochs", type=_positive_int, default=defaults.epochs)
    parser.add_argument("--learning-rate", type=_finite_float, default=defaults.learning_rate)
    parser.add_argument("--momentum", type=_finite_float, default=defaults.momentum)
    parser.add_argument("--seed", type=int, default=DEFAULT_INIT_SEED,
                        help="seed of the initial weights")
    parser.add_argument("--training-set", type=Path, default=DEFAULT_TRAINING_SET)
    parser.add_argument("--out", type=Path, default=DEFAULT_WEIGHTS)
    parser.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    return parser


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
        print(f"fusionnav train: {exc}", file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    if args.learning_rate <= 0:
        print(f"fusionnav train: --learning-rate: must be > 0, got {args.learning_rate}",
              file=sys.stderr)
        return 2
    if not 0 <= args.momentum < 1:
        print(f"fusionnav train: --momentum: must be in [0, 1), got {args.momentum}",
              file=sys.stderr)
        return 2
    try:
        training_set = load_training_set(args.training_set)
    except TrainingSetError as exc:
        print(f"fusionnav train: {exc}", file=sys.stderr)
        return 2

    bar = ProgressBar(args.epochs, sys.stderr)
    result = train_network(training_set, args.epochs, args.learning_rate, args.momentum,
                           args.seed, callback=lambda e, m: bar.update(e, m))
    bar.close()
    report = evaluate(result.network, training_set)
    metadata = {"epochs": result.epochs_run, "final_mse": result.final_mse,
                "learning_rate": args.learning_rate, "momentum": args.momentum,
                "seed": args.seed, "training_set": str(args.training_set),
                "heldout_accuracy": report.heldout_accuracy,
                "heldout_near_accuracy": report.heldout_near_accuracy}
    try:
        path = result.network.save(args.out, metadata)
    except (OSError, WeightsError) as exc:
        print(f"fusionnav train: --out: cannot write {args.out} ({exc})", file=sys.stderr)
        return 2
    summary = {"epochs": result.epochs_run, "final_mse": result.final_mse,
               "seconds": result.seconds, "heldout_accuracy": report.heldout_accuracy,
               "heldout_near_accuracy": report.heldout_near_accuracy, "weights": str(path)}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"trained {result.epochs_run} epochs in {result.seconds:.2f} s: MSE "
              f"{result.final_mse:.5f}, held-back accuracy {report.heldout_accuracy:.3f} "
              f"(near {report.heldout_near_accuracy:.3f}); wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
