"""The teacher rule and the training set of the 10-5-8 steering network (paper 3.2, Table 1, 5.2).

The paper trains its network on sector/human patterns but does not print the training set, so
FusionNav defines it by a deterministic rule over all 2**10 input patterns.

Inputs (10 bits): ``s0..s7`` are the robot-relative 22.5-deg sector bits across the front,
``s0`` = rightmost wedge (centre -78.75 deg) ... ``s7`` = leftmost wedge (+78.75 deg), 1 = an
obstacle inside the collision radius; ``h_right`` / ``h_left`` are the PIR detectors at -40 / +40
deg (1 = a human is seen on that side). Outputs (8 classes) follow Table 1: class k gives the
correction ``NetworkParams.output_corrections_deg[k]``: 0..3 turn right by 10, 20, 45, 90 deg,
4..7 turn left by 10, 20, 45, 90 deg (positive = CCW = left).

Rule. The front wedges pair up by distance from straight ahead: pair 0 = (s3, s4) at +/-11.25
deg, pair 1 = (s2, s5), pair 2 = (s1, s6), pair 3 = (s0, s7) at +/-78.75 deg; the level i of a
pair matches the magnitude level of Table 1 (wedge centre 11.25, 33.75, 56.25, 78.75 deg ->
correction 10, 20, 45, 90 deg).

1. Side: turn away from the side whose obstacles sit nearer straight ahead. Each side's
   blockage is ``sum_i w_i * bit`` with pair weights w = 8, 4, 2, 1, so the first pair (from
   the front) where the two sides differ decides: this is "turn toward the free wedge nearest
   straight ahead", and with the front free it is "veer away from the blocked side". A human
   seen on a side adds 0.5 to that side's blockage: it breaks ties against that side but never
   overrides a real difference. Ties go left.
2. Magnitude: the level is the number k of leading pairs blocked on both sides (0..4), so the
   turn just reaches the nearest free wedge: wedge 4 alone blocked -> 10 deg right; wedges 3
   and 4 blocked, 2 free -> 20 deg right. Everything blocked -> 90 deg (left unless a human
   is seen on the left).
3. Each human seen (PIR right, PIR left) steps the magnitude up one level (10 -> 20 -> 45 ->
   90, capped at 90): the paper's "more weight ... avoids more broadly" (Fig. 12).

Why this form: the side is a linear threshold of the inputs and each magnitude level an AND of
wedge bits, which 5 sigmoid hidden units can represent; an earlier version (ties broken by
counting blocked wedges, one step up for any number of humans) plateaued at MSE 0.02-0.03.

The all-free pattern (no sector bit set) is defined too (+10 deg, or +20 with a human) although
the navigator never consults the network for it (theta = 0 there).

The rule is learnable by a 10-5-8 sigmoid network to MSE <= 0.012 within 50,000 epochs (checked
by tests/nav/test_neural.py on the shipped weights).

`python -m nav.teacher [path]` writes resources/training_set.csv (columns s0..s7, h_right,
h_left, target, split with split in {train, heldout}).
"""

from __future__ import annotations

import csv
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nav.atomic_file import atomic_write

N_INPUTS = 10
N_OUTPUTS = 8
N_PATTERNS = 2**N_INPUTS
PAIRS = ((3, 4), (2, 5), (1, 6), (0, 7))  # (right, left) wedge pairs, nearest the front first
PAIR_WEIGHTS = (8, 4, 2, 1)  # each pair outweighs all pairs behind it: the nearest decides
HUMAN_WEIGHT = 0.5  # below the smallest pair weight: a human breaks ties, overrides nothing
HELDOUT_FRACTION = 0.2
DEFAULT_SEED = 20_240_512
CSV_COLUMNS = ("s0", "s1", "s2", "s3", "s4", "s5", "s6", "s7", "h_right", "h_left",
               "target", "split")
RESOURCES_DIR = Path(__file__).resolve().parent.parent / "resources"
DEFAULT_TRAINING_SET = RESOURCES_DIR / "training_set.csv"


class TrainingSetError(ValueError):
    """A training-set file or array that cannot be used; the message names row and column."""


@dataclass(frozen=True)
class TrainingSet:
    """All 2**10 patterns with their teacher classes.

    inputs (N, 10) float64 of 0/1, targets (N, 8) float64 one-hot, labels (N,) int64 in 0..7,
    heldout (N,) bool: True for the held-back patterns (never trained on).
    """

    inputs: np.ndarray
    targets: np.ndarray
    labels: np.ndarray
    heldout: np.ndarray

    @property
    def train_inputs(self) -> np.ndarray:
        return self.inputs[~self.heldout]

    @property
    def train_targets(self) -> np.ndarray:
        return self.targets[~self.heldout]

    @property
    def train_labels(self) -> np.ndarray:
        return self.labels[~self.heldout]

    @property
    def heldout_inputs(self) -> np.ndarray:
        return self.inputs[self.heldout]

    @property
    def heldout_labels(self) -> np.ndarray:
        return self.labels[self.heldout]


def class_of(right: bool, level: int) -> int:
    """Output class of Table 1 for a turn side and magnitude level 0..3 (10, 20, 45, 90 deg)."""
    return (0 if right else 4) + min(max(level, 0), 3)


def class_side_level(label: int) -> tuple[bool, int]:
    """Inverse of `class_of`: (turns right, level 0..3)."""
    return label < 4, label % 4


def teacher_rule(bits10: np.ndarray | tuple[int, ...] | list[int]) -> int:
    """The teacher's output class 0..7 for one input pattern (10,) of 0/1 (see module doc)."""
    values = list(bits10)
    if len(values) != N_INPUTS or any(not (v == 0 or v == 1) for v in values):
        raise TrainingSetError(f"bits10: must be 10 values of 0/1, got {values!r}")
    bits = [int(v) for v in values]
    sectors, human_right, human_left = bits[:8], bits[8], bits[9]
    blockage_left = sum(w * sectors[left] for w, (_, left) in zip(PAIR_WEIGHTS, PAIRS, strict=True))
    blockage_right = sum(w * sectors[right] for w, (right, _) in zip(PAIR_WEIGHTS, PAIRS,
                                                                      strict=True))
    blockage_left += HUMAN_WEIGHT * human_left
    blockage_right += HUMAN_WEIGHT * human_right
    turn_right = blockage_left > blockage_right  # ties go left
    blocked_pairs = 0
    for right, left in PAIRS:
        if not (sectors[right] and sectors[left]):
            break
        blocked_pairs += 1
    return class_of(turn_right, blocked_pairs + human_right + human_left)


def all_patterns() -> np.ndarray:
    """Every input pattern, (1024, 10) float64; row i has bit j = (i >> j) & 1."""
    index = np.arange(N_PATTERNS)[:, None]
    return ((index >> np.arange(N_INPUTS)[None, :]) & 1).astype(np.float64)


def one_hot(labels: np.ndarray) -> np.ndarray:
    """(N,) int labels -> (N, 8) float64 one-hot targets."""
    targets = np.zeros((labels.shape[0], N_OUTPUTS))
    targets[np.arange(labels.shape[0]), labels] = 1.0
    return targets


def heldout_mask(labels: np.ndarray, rng: np.random.Generator,
                 fraction: float = HELDOUT_FRACTION) -> np.ndarray:
    """(N,) bool: about `fraction` of each class held back (stratified), chosen by `rng`."""
    mask = np.zeros(labels.shape[0], dtype=bool)
    for label in range(N_OUTPUTS):
        members = np.flatnonzero(labels == label)
        n_held = int(round(fraction * members.size))
        if members.size - n_held < 1:  # keep every class represented in the training split
            n_held = max(members.size - 1, 0)
        mask[rng.choice(members, size=n_held, replace=False)] = True
    return mask


def make_training_set(seed: int = DEFAULT_SEED) -> TrainingSet:
    """All 1024 patterns labelled by `teacher_rule`, ~20 % held back (stratified, seeded)."""
    inputs = all_patterns()
    labels = np.array([teacher_rule(row) for row in inputs.astype(int)], dtype=np.int64)
    heldout = heldout_mask(labels, np.random.default_rng(seed))
    return TrainingSet(inputs, one_hot(labels), labels, heldout)


def write_training_set(training_set: TrainingSet, path: str | os.PathLike[str]) -> Path:
    """Write the CSV atomically (temp file in the same directory, then os.replace)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(CSV_COLUMNS)
        for bits, label, held in zip(training_set.inputs.astype(int), training_set.labels,
                                     training_set.heldout, strict=True):
            writer.writerow([*bits.tolist(), int(label), "heldout" if held else "train"])
    return path


def load_training_set(path: str | os.PathLike[str]) -> TrainingSet:
    """Read and validate a training-set CSV; raises TrainingSetError naming the row/column.

    Any subset of patterns is accepted (a researcher may edit the set), but each row must have
    10 bits of 0/1, a target in 0..7 and split "train" or "heldout".
    """
    path = Path(path)
    name = path.name
    try:
        with path.open(newline="") as handle:
            rows = list(csv.reader(handle))
    except (OSError, UnicodeDecodeError) as exc:
        raise TrainingSetError(f"{name}: cannot read ({exc})") from None
    if not rows:
        raise TrainingSetError(f"{name}: empty file, expected a header {','.join(CSV_COLUMNS)}")
    header = [cell.strip() for cell in rows[0]]
    if tuple(header) != CSV_COLUMNS:
        raise TrainingSetError(f"{name}: header must be {','.join(CSV_COLUMNS)}, got "
                               f"{','.join(header)}")
    body = [row for row in rows[1:] if row]
    if not body:
        raise TrainingSetError(f"{name}: no data rows")
    inputs = np.zeros((len(body), N_INPUTS))
    labels = np.zeros(len(body), dtype=np.int64)
    heldout = np.zeros(len(body), dtype=bool)
    for i, row in enumerate(body):
        line = i + 2  # 1-based file line, after the header
        if len(row) != len(CSV_COLUMNS):
            raise TrainingSetError(f"{name}: row {line}: has {len(row)} columns, expected "
                                   f"{len(CSV_COLUMNS)} (truncated file?)")
        for j, column in enumerate(CSV_COLUMNS[:N_INPUTS]):
            cell = row[j].strip()
            if cell not in ("0", "1"):
                raise TrainingSetError(f"{name}: row {line}, column {column}: must be 0 or 1, "
                                       f"got {cell!r}")
            inputs[i, j] = float(cell)
        target = row[N_INPUTS].strip()
        if target not in {str(k) for k in range(N_OUTPUTS)}:  # not isdigit(): "²" is a digit
            raise TrainingSetError(f"{name}: row {line}, column target: must be an integer "
                                   f"0..{N_OUTPUTS - 1}, got {target!r}")
        labels[i] = int(target)
        split = row[N_INPUTS + 1].strip()
        if split not in ("train", "heldout"):
            raise TrainingSetError(f"{name}: row {line}, column split: must be 'train' or "
                                   f"'heldout', got {split!r}")
        heldout[i] = split == "heldout"
    if heldout.all():
        raise TrainingSetError(f"{name}: every row is 'heldout', nothing to train on")
    return TrainingSet(inputs, one_hot(labels), labels, heldout)


def main(argv: list[str] | None = None) -> int:
    """`python -m nav.teacher [path]`: write the training set (default resources/...)."""
    args = sys.argv[1:] if argv is None else argv
    path = Path(args[0]) if args else DEFAULT_TRAINING_SET
    training_set = make_training_set()
    write_training_set(training_set, path)
    print(f"wrote {path}: {training_set.labels.size} patterns, "
          f"{int(training_set.heldout.sum())} held back")
    return 0


if __name__ == "__main__":
    sys.exit(main())
