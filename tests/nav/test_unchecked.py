"""The navigator's unchecked fast paths against their checked forms.

- `frozen_from_fields` builds the per-step frozen dataclasses (MethodContext, SteeringDecision,
  AgpmState, MotionCommand) without their __init__: each call site must pass exactly the
  class's fields, and the result must equal (and be as frozen as) the normal construction.
  Navigator.step sets the NavTelemetry fields one by one: all of them, none else.
- `Agpm.update_unchecked` is `Agpm.update` without the input checks.
- `density_ahead_unchecked` gathers the sectors ahead as one or two slices.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from nav.agpm import Agpm, AgpmState
from nav.methods import MethodContext, SteeringDecision
from nav.navigator import Navigator
from nav.params import AgpmParams, NavParams
from nav.steering import density_ahead, density_ahead_unchecked
from nav.types import (
    MotionCommand,
    NavTelemetry,
    Pose2D,
    SensorFrame,
    frozen_from_dict,
    frozen_from_fields,
)


def field_names(cls) -> set[str]:
    return {f.name for f in dataclasses.fields(cls)}


def assert_like_constructed(obj, cls, frozen: bool = True) -> None:
    """obj has exactly cls's fields, equals cls(**fields) and (frozen) refuses assignment."""
    assert type(obj) is cls
    if hasattr(obj, "__dict__"):
        assert set(vars(obj)) == field_names(cls)
    values = {name: getattr(obj, name) for name in field_names(cls)}  # raises if one is unset
    rebuilt = cls(**values)
    for name in field_names(cls):
        a, b = getattr(obj, name), getattr(rebuilt, name)
        assert a is b, name
    assert repr(obj) == repr(rebuilt)
    if not frozen:
        return
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(obj, next(iter(field_names(cls))), None)


def test_frozen_from_fields_by_hand() -> None:
    command = frozen_from_fields(MotionCommand, left_m_s=0.1, right_m_s=0.2, v_m_s=0.15,
                                 omega_rad_s=0.5, stop=False)
    assert command == MotionCommand(0.1, 0.2, 0.15, 0.5)
    assert hash(command) == hash(MotionCommand(0.1, 0.2, 0.15, 0.5))
    assert_like_constructed(command, MotionCommand)
    missing = frozen_from_fields(MotionCommand, left_m_s=0.1, right_m_s=0.2, v_m_s=0.15,
                                 omega_rad_s=0.5)  # "stop" left out: the check must see it
    assert set(vars(missing)) != field_names(MotionCommand)


def test_frozen_from_dict_by_hand() -> None:
    values = {"left_m_s": 0.1, "right_m_s": 0.2, "v_m_s": 0.15, "omega_rad_s": 0.5,
              "stop": False}
    command = frozen_from_dict(MotionCommand, values)
    assert command == MotionCommand(0.1, 0.2, 0.15, 0.5)
    assert_like_constructed(command, MotionCommand)
    assert vars(command) is values  # handed over, not copied


@pytest.mark.parametrize("method", ["paper", "vfh-nn", "vfh", "paper*"])
def test_every_per_step_object_has_exactly_its_fields(method: str) -> None:
    nav = Navigator(NavParams(), method=method, fusion="odometry")
    nav.reset(Pose2D(0.0, 0.0, 0.0), (5.0, 0.0))
    seen: list[tuple[MethodContext, SteeringDecision]] = []
    decide = nav._method.decide

    def recording_decide(ctx: MethodContext) -> SteeringDecision:
        decision = decide(ctx)
        seen.append((ctx, decision))
        return decision

    nav._method.decide = recording_decide
    wall = (0.6, 0.5, 0.4, 0.35, 0.35, 0.4, 0.5, 0.6)  # an obstacle ahead: the network answers
    for k in range(30):
        sonar = wall if k >= 10 else (math.inf,) * 8
        frame = SensorFrame(time_s=0.1 * k, ticks_left=30 * k, ticks_right=30 * k,
                            sonar_range_m=sonar, ir_range_m=(math.inf,) * 8)
        command, telemetry = nav.step(frame)
        assert_like_constructed(command, MotionCommand)
        assert_like_constructed(telemetry, NavTelemetry, frozen=False)  # built field by field
        assert not hasattr(telemetry, "__dict__")  # slots: no field can be misspelt
    for ctx, decision in seen:
        assert_like_constructed(ctx, MethodContext)
        assert_like_constructed(decision, SteeringDecision)
        if decision.agpm is not None:
            assert_like_constructed(decision.agpm, AgpmState)
    # (paper* follows its path on this open floor: the network is not consulted)
    assert any(decision.nn_choice >= 0 for _, decision in seen) or method in ("vfh", "paper*")
    assert (method in ("paper", "paper*")) == all(decision.agpm is not None
                                                  for _, decision in seen)


@pytest.mark.parametrize("method", ["vfh+", "vfh*"])
def test_the_vfh_plus_decisions_and_views_have_exactly_their_fields(method: str) -> None:
    from nav.methods.views import VfhPlusView, VfhStarView

    nav = Navigator(NavParams(), method=method, fusion="odometry")
    nav.reset(Pose2D(0.0, 0.0, 0.0), (5.0, 0.0))
    seen: list[SteeringDecision] = []
    decide = nav._method.decide
    nav._method.decide = lambda ctx: seen.append(decide(ctx)) or seen[-1]
    wall = (0.6, 0.5, 0.4, 0.35, 0.35, 0.4, 0.5, 0.6)
    for k in range(30):
        sonar = wall if k >= 10 else (math.inf,) * 8
        nav.step(SensorFrame(time_s=0.1 * k, ticks_left=30 * k, ticks_right=30 * k,
                             sonar_range_m=sonar, ir_range_m=(math.inf,) * 8))
    for decision in seen:
        assert_like_constructed(decision, SteeringDecision)
        # the network fields (no network) are shared zeros nobody can write into
        for name in ("sector_bits", "nn_inputs", "nn_hidden", "nn_outputs"):
            value = getattr(decision, name)
            assert not value.flags.writeable and not value.any()
        view = decision.method_view
        if method == "vfh*":
            assert_like_constructed(view, VfhStarView)
            view = view.root
        assert_like_constructed(view, VfhPlusView)


def test_agpm_update_unchecked_equals_update() -> None:
    rng = np.random.default_rng(2)
    params = AgpmParams()
    checked, fast = Agpm(params), Agpm(params)
    goal = (3.0, 1.0)
    for agpm in (checked, fast):
        agpm.reset(goal)
    x = y = heading = 0.0
    events = set()
    for k in range(600):
        # wander and circle near the start so that avoid, trap and escape all happen
        heading = heading + float(rng.uniform(-0.2, 0.6))
        x += 0.05 * math.cos(heading)
        y += 0.05 * math.sin(heading)
        heading = math.remainder(heading, 2 * math.pi)
        wall = bool(rng.random() < 0.6)
        free = None if rng.random() < 0.1 else float(rng.uniform(-math.pi, math.pi))
        if k == 400:
            goal = (-2.0, 2.0)  # a new goal resets both
        want = checked.update(Pose2D(x, y, heading), goal, wall, free, 0.1 * k)
        got = fast.update_unchecked(x, y, heading, goal, wall, free, 0.1 * k)
        assert got == want
        events.update(want.events)
    assert {"enter avoid-trap", "trap detected", "new goal"} <= events


def test_density_ahead_matches_the_sector_by_sector_definition() -> None:
    rng = np.random.default_rng(4)
    half = math.radians(22.5)
    wrapped = 0
    for trial in range(3000):
        n = int(rng.choice([72, 36, 16, 8]))
        spod = rng.uniform(0.0, 900.0, n) * (rng.random(n) < 0.6)
        heading = float(rng.uniform(-2 * math.pi, 2 * math.pi))
        if trial % 10 == 0:  # exactly on a sector centre or border
            heading = (int(rng.integers(-n, n)) + 0.5 * int(rng.integers(0, 2))) * 2 * math.pi / n
        alpha = 2 * math.pi / n
        first = math.ceil((heading - half) / alpha - 0.5 - 1e-9)
        last = math.floor((heading + half) / alpha - 0.5 + 1e-9)
        # the previous form: every k of the range, modulo n, one at a time
        expected = float(max(spod[k % n] for k in range(first, last + 1))) if last >= first else 0.0
        assert density_ahead_unchecked(spod, heading) == expected
        assert density_ahead_unchecked(spod.tolist(), heading) == expected
        assert density_ahead(spod, heading) == expected
        wrapped += first % n > last % n
        # and the definition: the largest value among sectors whose centre is within the half
        # width of the heading (away from the 1e-9 borders)
        gaps = [abs(math.remainder((k + 0.5) * alpha - heading, 2 * math.pi)) for k in range(n)]
        if all(abs(g - half) > 1e-6 for g in gaps):
            ahead = [float(spod[k]) for k in range(n) if gaps[k] <= half]
            assert expected == (max(ahead) if ahead else 0.0)
    assert wrapped > 200
