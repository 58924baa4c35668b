"""Every numeric parameter has a documented range, checked by validate() (issue 11, item 2)."""

from __future__ import annotations

import argparse
import math
import typing
from dataclasses import fields, replace

import pytest

from nav.params import PARAM_RANGES, NavParams, Range
from sim.param_docs import DOC, ranges_markdown
from sim.params import SIM_RANGES, SimParams

SECTIONS = [(type(getattr(NavParams(), s)), dict(PARAM_RANGES[type(getattr(NavParams(), s))]))
            for s in ("robot", "vfh", "network", "steering", "agpm", "localization")]
ALL = SECTIONS + [(SimParams, dict(SIM_RANGES))]
DERIVED = {"gps_receivers_m"}  # filled from the scenario's gps_receivers, checked there


def _numeric(cls) -> list[str]:
    hints = typing.get_type_hints(cls)
    out = []
    for f in fields(cls):
        text = str(hints[f.name])
        if f.name not in DERIVED and ("float" in text or "int" in text) and "bool" not in text:
            out.append(f.name)
    return out


@pytest.mark.parametrize(("cls", "ranges"), ALL, ids=lambda v: getattr(v, "__name__", ""))
def test_every_numeric_parameter_has_a_range_and_its_default_is_inside(cls, ranges):
    assert sorted(_numeric(cls)) == sorted(ranges), "a numeric parameter without a Range"
    cls().validate()  # the defaults are inside their ranges


@pytest.mark.parametrize(("cls", "ranges"), ALL, ids=lambda v: getattr(v, "__name__", ""))
def test_a_value_just_outside_each_range_is_refused_naming_the_field(cls, ranges):
    for name, rng in ranges.items():
        value = getattr(cls(), name)
        outside = rng.hi + (1 if rng.integer else rng.hi * 1e-6 + 1e-9)
        if name.endswith("_rad"):
            outside = math.radians(outside)
        bad = tuple(outside for _ in value) if isinstance(value, tuple) else (
            int(outside) if rng.integer else outside)
        with pytest.raises(ValueError) as err:
            replace(cls(), **{name: bad}).validate()
        shown = name[:-4] + "_deg" if name.endswith("_rad") else name
        assert str(err.value).startswith(shown), (name, str(err.value))


def test_range_edges_by_hand():
    unit = Range(0.0, 1.0, hi_open=True)
    assert unit.contains(0.0) and unit.contains(0.999) and not unit.contains(1.0)
    positive = Range(0.0, 5.0, lo_open=True)
    assert not positive.contains(0.0) and positive.contains(5.0) and not positive.contains(5.1)
    steps = Range(1, 100, integer=True)
    assert steps.contains(100) and not steps.contains(4.0) and not steps.contains(True)
    assert not steps.contains(10**400) and not positive.contains(10**400)  # no OverflowError
    assert not positive.contains(math.nan) and not positive.contains(math.inf)
    assert steps.describe() == "an integer in 1..100"
    assert positive.describe() == "a number in (0, 5]"


def test_range_as_an_argparse_type_parses_and_refuses_with_the_range_in_the_message():
    probability = Range(0.0, 1.0).argparse_type()
    assert probability("0.25") == 0.25
    for text in ("1.5", "nan", "inf", "-0.1"):
        with pytest.raises(argparse.ArgumentTypeError, match=r"must be a number in \[0, 1\], got"):
            probability(text)
    with pytest.raises(argparse.ArgumentTypeError, match="must be a number, got 'half'"):
        probability("half")
    baud = Range(300, 4_000_000, integer=True).argparse_type()
    assert baud("9600") == 9600 and isinstance(baud("9600"), int)
    with pytest.raises(argparse.ArgumentTypeError, match="must be an integer, got '9600.5'"):
        baud("9600.5")
    with pytest.raises(argparse.ArgumentTypeError, match=r"must be an integer in 300\.\.4000000, got '299'"):
        baud("299")
    with pytest.raises(argparse.ArgumentTypeError, match=r"must be a number in \(0, 2\], got '0'"):
        Range(0.0, 2.0, lo_open=True).argparse_type()("0")


def test_the_scenario_format_document_lists_every_range():
    assert ranges_markdown() in DOC.read_text(encoding="utf-8"), \
        "docs/scenario-format.md is stale: run python -m sim.param_docs"
    for _cls, ranges in ALL:
        for name in ranges:
            shown = name[:-4] + "_deg" if name.endswith("_rad") else name
            assert f"{shown}` |" in ranges_markdown()
