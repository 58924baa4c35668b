"""Navigator.step's fast path for healthy frames against its general path.

A healthy frame (tuples of 8 float ranges, none NaN or negative, every flag True) skips the
per-reading checks; the same readings in other containers (lists, numpy flags) or with ints go
through `_clean_ranges`. Both must give the same telemetry, field for field.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from nav.navigator import Navigator, _healthy_ranges
from nav.params import NavParams
from nav.types import Pose2D, SensorFrame

ALL_VALID = ((True,) * 8, (True,) * 8)


def frame(t: float, sonar, ir, **kw) -> SensorFrame:
    return SensorFrame(time_s=t, ticks_left=int(40 * t), ticks_right=int(44 * t),
                       sonar_range_m=sonar, ir_range_m=ir, **kw)


def same(a, b) -> bool:
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and np.array_equal(a, b)
    if dataclasses.is_dataclass(a):
        return all(same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    return type(a) is type(b) and a == b


def test_healthy_ranges_accepts_only_clean_tuples() -> None:
    sonar, ir = (1.0,) * 8, (math.inf,) * 8
    assert _healthy_ranges(frame(0.0, sonar, ir), ALL_VALID, 16) == (sonar + ir, 1.0)
    near = (2.0, 0.75) + (1.5,) * 6  # the nearest reading comes back with the ranges
    assert _healthy_ranges(frame(0.0, near, ir), ALL_VALID, 16) == (near + ir, 0.75)
    for bad_sonar in ((math.nan,) + (1.0,) * 7, (1.0,) * 7 + (math.nan,), (1.0,) * 7 + (-0.5,),
                      (1,) + (1.0,) * 7, list(sonar), (1.0,) * 7, (True,) + (1.0,) * 7):
        assert _healthy_ranges(frame(0.0, bad_sonar, ir), ALL_VALID, 16) is None, bad_sonar
    flagged = frame(0.0, sonar, ir, sonar_valid=(True,) * 7 + (False,))
    assert _healthy_ranges(flagged, ALL_VALID, 16) is None
    as_array = frame(0.0, sonar, ir, ir_valid=np.ones(8, dtype=bool))
    assert _healthy_ranges(as_array, ALL_VALID, 16) is None
    # 7 sonar + 9 IR readings are 16 in all but not a healthy frame
    assert _healthy_ranges(frame(0.0, (1.0,) * 7, (1.0,) * 9), ALL_VALID, 16) is None


@pytest.mark.parametrize("method", ["paper", "vfh-nn", "vfh"])
def test_fast_and_general_paths_give_the_same_telemetry(method: str) -> None:
    rng = np.random.default_rng(3)
    fast, general = (Navigator(NavParams(), method=method, fusion="odometry")
                     for _ in range(2))
    for nav in (fast, general):
        nav.reset(Pose2D(0.0, 0.0, 0.1), (4.0, 1.0))
    for k in range(80):
        ranges = np.round(rng.uniform(0.2, 2.5, 16), 1)
        ranges[rng.random(16) < 0.4] = math.inf
        sonar, ir = tuple(ranges[:8].tolist()), tuple(ranges[8:].tolist())
        pir = (bool(k % 20 == 3), False)
        variant = k % 3  # the same readings as lists, with numpy flags, or with numpy PIR
        if variant == 0:
            other = frame(0.1 * k, list(sonar), list(ir), pir_detected=pir)
        elif variant == 1:
            other = frame(0.1 * k, sonar, ir, sonar_valid=np.ones(8, dtype=bool),
                          pir_detected=pir)
        else:
            other = frame(0.1 * k, sonar, ir, pir_detected=np.array(pir))
        command_a, tel_a = fast.step(frame(0.1 * k, sonar, ir, pir_detected=pir))
        command_b, tel_b = general.step(other)
        assert same(command_a, command_b)
        for field in dataclasses.fields(tel_a):
            assert same(getattr(tel_a, field.name), getattr(tel_b, field.name)), field.name
    assert tel_a.invalid_readings == () and tel_a.grid_window.sum() > 0


def test_human_bits_are_the_pir_flags_shared_read_only_per_pattern() -> None:
    """Each pair of PIR flags gives human_bits [right, left] as 1.0 / 0.0; a tuple of two
    flags (bools, ints, numpy bools) takes the one read-only array of its pattern (no flag:
    NO_HUMAN_BITS, which the methods test by identity); other containers a fresh array of
    the same values."""
    from nav.methods.base import NO_HUMAN_BITS

    nav = Navigator(NavParams(), method="paper", fusion="odometry")
    nav.reset(Pose2D(0.0, 0.0, 0.0), (5.0, 0.0))
    sonar, ir = (math.inf,) * 8, (math.inf,) * 8
    seen = {}
    for k, (pir, want) in enumerate([((False, False), [0.0, 0.0]), ((True, False), [1.0, 0.0]),
                                     ((False, True), [0.0, 1.0]), ((True, True), [1.0, 1.0]),
                                     ((1, 0), [1.0, 0.0]),
                                     ((np.True_, np.True_), [1.0, 1.0]),
                                     ((True, False), [1.0, 0.0])]):
        bits = nav.step(frame(0.1 * k, sonar, ir, pir_detected=pir))[1].human_bits
        assert bits.tolist() == want and bits.dtype == np.float64
        assert not bits.flags.writeable
        assert seen.setdefault(tuple(want), bits) is bits  # one array per pattern
    assert seen[(0.0, 0.0)] is NO_HUMAN_BITS
    listed = nav.step(frame(0.8, sonar, ir, pir_detected=[True, False]))[1].human_bits
    assert listed.tolist() == [1.0, 0.0] and listed is not seen[(1.0, 0.0)]
    unhashable = nav.step(frame(0.9, sonar, ir, pir_detected=(np.array(True), False)))[1]
    assert unhashable.human_bits.tolist() == [1.0, 0.0]
