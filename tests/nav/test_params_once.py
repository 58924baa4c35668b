"""Parameter sets check themselves once per instance (`nav.params._checks_once`): the fields of a
frozen set cannot change, so a second validate() is free, returns what the first did, and a
bad set fails every time; the mark changes nothing of the set's value."""

from __future__ import annotations

import dataclasses
import pickle

import pytest

import nav.params as params_module
from nav.params import NavParams, RobotParams, VfhParams


def test_a_valid_set_runs_its_checks_once(monkeypatch):
    calls = []
    real = params_module.check_ranges
    monkeypatch.setattr(params_module, "check_ranges",
                        lambda obj, ranges=None: (calls.append(type(obj).__name__),
                                                  real(obj, ranges))[1])
    nav = NavParams()
    assert nav.validate() is nav
    first = len(calls)
    assert first == 6  # robot, vfh, network, steering, agpm, localization
    assert nav.validate() is nav  # the cached answer: still the set itself
    nav.robot.validate()
    assert len(calls) == first
    assert RobotParams().validate() is None  # a new instance is checked (and returns None)
    assert len(calls) == first + 1


def test_a_bad_set_fails_every_time():
    bad = VfhParams(window_cells=4)
    for _ in range(3):
        with pytest.raises(ValueError, match="window_cells"):
            bad.validate()
    nav = NavParams(vfh=bad)
    for _ in range(2):
        with pytest.raises(ValueError, match="vfh.window_cells"):
            nav.validate()


def test_the_mark_is_not_part_of_the_value():
    checked, fresh = NavParams(), NavParams()
    checked.validate()
    assert checked == fresh and hash(checked) == hash(fresh) and repr(checked) == repr(fresh)
    changed = dataclasses.replace(checked.vfh, window_cells=4)  # a new set: checked anew
    with pytest.raises(ValueError, match="window_cells"):
        changed.validate()
    copy = pickle.loads(pickle.dumps(checked))
    assert copy == checked and copy.validate() is copy
