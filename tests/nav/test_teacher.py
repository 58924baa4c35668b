"""Teacher rule and training-set files (nav/teacher.py)."""

from __future__ import annotations

import numpy as np
import pytest

from nav.teacher import (
    CSV_COLUMNS,
    TrainingSetError,
    load_training_set,
    make_training_set,
    teacher_rule,
    write_training_set,
)

# Classes of Table 1: 0..3 = right 10/20/45/90 deg, 4..7 = left 10/20/45/90 deg.
R10, R20, R45, R90, L10, L20, L45, L90 = range(8)


def pattern(*blocked: int, human_right: int = 0, human_left: int = 0) -> list[int]:
    bits = [0] * 10
    for wedge in blocked:
        bits[wedge] = 1
    bits[8], bits[9] = human_right, human_left
    return bits


@pytest.mark.parametrize(("bits", "expected"), [
    (pattern(4), R10),  # front-left wedge blocked, front-right free: small right turn
    (pattern(3), L10),  # mirror image
    (pattern(3, 4), L20),  # both front wedges blocked, 2 and 5 free: tie -> left, 20 deg
    (pattern(3, 4, 5), R20),  # ... left side blocked further out: go right to wedge 2
    (pattern(3, 4, 2, 5, 1), L45),  # wedge 6 is the nearest free one: +45
    (pattern(3, 4, 2, 5, 6), R45),  # wedge 1 is: -45
    (pattern(*range(8)), L90),  # everything blocked: 90 deg, tie -> left
    (pattern(*range(7)), L90),  # everything but the far-left wedge: +90
    (pattern(*range(1, 8)), R90),  # everything but the far-right wedge: -90
    (pattern(0), L10),  # front free, right side blocked: veer away left, small
    (pattern(7), R10),  # front free, left side blocked: veer right
    (pattern(5, 6, 7), R10),  # still only the small correction: the front is free
])
def test_obvious_patterns(bits: list[int], expected: int) -> None:
    assert teacher_rule(bits) == expected


def test_human_steps_magnitude_up_one_level_per_human() -> None:
    assert teacher_rule(pattern(4)) == R10
    assert teacher_rule(pattern(4, human_left=1)) == R20
    assert teacher_rule(pattern(4, human_right=1)) == R20  # side kept: wedge 3 is the free one
    assert teacher_rule(pattern(4, human_right=1, human_left=1)) == R45
    assert teacher_rule(pattern(3, 4, 2, 5, 6, human_left=1)) == R90
    assert teacher_rule(pattern(*range(8), human_left=1)) == R90  # capped, away from the human


def test_human_breaks_ties_against_its_side() -> None:
    assert teacher_rule(pattern(3, 4)) == L20  # symmetric: left by default
    assert teacher_rule(pattern(3, 4, human_left=1)) == R45  # human on the left: go right
    assert teacher_rule(pattern(human_right=1)) == L20  # nothing blocked, human right: veer left


def test_rule_rejects_non_bits() -> None:
    with pytest.raises(TrainingSetError, match="bits10"):
        teacher_rule([0.5] + [0] * 9)
    with pytest.raises(TrainingSetError, match="bits10"):
        teacher_rule([0] * 9)


def test_training_set_shapes_and_stratified_split() -> None:
    ts = make_training_set(seed=7)
    assert ts.inputs.shape == (1024, 10) and ts.targets.shape == (1024, 8)
    assert len({tuple(row) for row in ts.inputs.astype(int)}) == 1024  # every pattern once
    np.testing.assert_array_equal(ts.targets.argmax(axis=1), ts.labels)
    np.testing.assert_array_equal(ts.targets.sum(axis=1), np.ones(1024))
    for label in range(8):
        members = ts.labels == label
        held = int((ts.heldout & members).sum())
        assert held == round(0.2 * members.sum())
    assert 190 <= ts.heldout.sum() <= 220
    np.testing.assert_array_equal(make_training_set(seed=7).heldout, ts.heldout)
    assert not np.array_equal(make_training_set(seed=8).heldout, ts.heldout)


def test_csv_round_trip(tmp_path) -> None:
    ts = make_training_set()
    path = write_training_set(ts, tmp_path / "set.csv")
    loaded = load_training_set(path)
    np.testing.assert_array_equal(loaded.inputs, ts.inputs)
    np.testing.assert_array_equal(loaded.labels, ts.labels)
    np.testing.assert_array_equal(loaded.heldout, ts.heldout)


def test_shipped_training_set_matches_rule() -> None:
    ts = load_training_set("resources/training_set.csv")
    expected = [teacher_rule(row) for row in ts.inputs.astype(int)]
    np.testing.assert_array_equal(ts.labels, expected)


def _write(tmp_path, lines: list[str]):
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(lines) + "\n")
    return path


HEADER = ",".join(CSV_COLUMNS)


@pytest.mark.parametrize(("lines", "message"), [
    (["a,b,c"], "header must be"),
    ([HEADER], "no data rows"),
    ([HEADER, "0,0,0,0,0,0,0,0,0,0,4,train", "0,1,0,0,0,0,0,0,0,0"], "row 3: has 10 columns"),
    ([HEADER, "0,0,2,0,0,0,0,0,0,0,4,train"], "row 2, column s2: must be 0 or 1"),
    ([HEADER, "0,0,0,0,0,0,0,0,0,x,4,train"], "row 2, column h_left"),
    ([HEADER, "0,0,0,0,0,0,0,0,0,0,8,train"], "row 2, column target"),
    ([HEADER, "0,0,0,0,0,0,0,0,0,0,4,test"], "row 2, column split"),
    ([HEADER, "0,0,0,0,0,0,0,0,0,0,4,heldout"], "nothing to train on"),
])
def test_bad_csv_names_row_and_column(tmp_path, lines: list[str], message: str) -> None:
    with pytest.raises(TrainingSetError, match=message):
        load_training_set(_write(tmp_path, lines))


def test_missing_file(tmp_path) -> None:
    with pytest.raises(TrainingSetError, match="cannot read"):
        load_training_set(tmp_path / "nope.csv")
