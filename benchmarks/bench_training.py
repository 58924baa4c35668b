"""Network training and forward-pass speed (DESIGN.md 6: 50,000 epochs <= 1 s to MSE <= 0.012).

    .venv/bin/python -m benchmarks.bench_training [--repeats 3] [--epochs 50000]

Prints the median seconds of 50,000 batch epochs on the shipped training split (default seed of
`fusionnav train`), the final MSE, and the median single-pattern forward time in microseconds.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from nav.neural import SteeringNetwork, load_default, train
from nav.params import NetworkParams
from nav.teacher import DEFAULT_TRAINING_SET, load_training_set
from nav.train_cli import DEFAULT_INIT_SEED


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--epochs", type=int, default=50_000)
    parser.add_argument("--quick", action="store_true", help="one repeat")
    args = parser.parse_args(argv)
    if args.quick:
        args.repeats = 1
    params = NetworkParams()
    ts = load_training_set(DEFAULT_TRAINING_SET)
    seconds, final = [], []
    for _ in range(args.repeats):
        net = SteeringNetwork.initial(np.random.default_rng(DEFAULT_INIT_SEED))
        result = train(net, ts.train_inputs, ts.train_targets, args.epochs, params.learning_rate,
                       params.momentum, callback_every=args.epochs)
        seconds.append(result.seconds)
        final.append(result.final_mse)
    print(f"training: {args.epochs} epochs, {ts.train_inputs.shape[0]} patterns: median "
          f"{statistics.median(seconds):.3f} s (target <= 1 s; paper 15 s), final MSE "
          f"{final[-1]:.5f} (target <= {params.target_mse})")

    net = load_default()
    x = ts.inputs[37].copy()
    samples = []
    for _ in range(7):
        n = 20_000
        start = time.perf_counter()
        for _ in range(n):
            net.forward(x)
        samples.append((time.perf_counter() - start) / n * 1e6)
    print(f"forward, one pattern: median {statistics.median(samples):.2f} us (target <= 5 us)")


if __name__ == "__main__":
    main()
