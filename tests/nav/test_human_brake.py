"""`paper`'s human-aware braking (nav/methods/human_brake.py): the speed cap of paper* and
braking straight while the robot is faster than it, against cases worked by hand; no
detection leaves the decision alone; the traced crowd contact in closed loop."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from nav.methods.base import HUMAN_BITS_BY_FLAGS, NO_HUMAN_BITS, MethodContext, create_method
from nav.methods.human_brake import HumanBrake, PaperParams
from nav.methods.human_speed import HumanSpeedParams
from nav.methods.paper_star import PaperStarParams
from nav.methods.views import HumanSpeedView
from nav.params import NavParams, RobotParams, SteeringParams
from nav.steering import motion_command
from nav.types import MotionCommand, Pose2D

CELL = 0.1
BODY = 0.2 + 0.71 * CELL  # robot radius + a cell's extent (the speed rule's body)
LEFT = np.array([0.0, 1.0])  # PIR right, left


def grid_with(*cells, shape=(20, 20)):
    grid = np.zeros(shape, dtype=np.uint8)
    for row, col in cells:
        grid[row, col] = 10
    return grid


def ctx_at(t, x, grid, bits=LEFT, y=0.55, heading=0.0):
    zeros = np.zeros(8)
    return MethodContext(pose=Pose2D(x, y, heading), goal_xy=(10.0, y), window=zeros,
                         pod=zeros, spod=zeros, binary=zeros.astype(bool), human_bits=bits,
                         polar=None, dt_s=0.1, time_s=t, grid=grid, grid_origin_cell=(0, 0),
                         previous_command=MotionCommand(0.0, 0.0, 0.0, 0.0))


def brake(**kw):
    return HumanBrake(PaperParams(**kw), 0.2, CELL, 1.0, 5)


def decision(speed, steer):
    return {"speed_m_s": speed, "theta_steer_rad": steer, "correction_rad": 0.1}


def test_measured_speed_hand_computed():
    b = brake()
    assert b.measured_speed(ctx_at(0.0, 0.55, None)) == 0.0  # no previous pose
    assert b.measured_speed(ctx_at(0.1, 0.58, None)) == pytest.approx(0.3)  # 0.03 m in 0.1 s
    # heading 60 deg, moved 0.02 m along x: 0.02 cos 60 / 0.1 = 0.1 m/s along the heading
    assert b.measured_speed(ctx_at(0.2, 0.60, None, heading=math.pi / 3)) == pytest.approx(0.1)
    assert b.measured_speed(ctx_at(0.2, 0.70, None)) == 0.0  # a repeated time stamp


def test_human_on_the_left_and_a_left_turn_brakes_straight():
    # the traced case: the left PIR fires with the walker's cell at (0.65, 0.75), 0.224 m from
    # the robot's centre, inside the body's extent: the cap is 0; the robot moves at 0.17 m/s
    # and the network asks 0.12 m/s and a 30 deg turn to the left
    b = brake()
    grid = grid_with((7, 6))
    b.apply(ctx_at(0.0, 0.55 - 0.017, grid, bits=NO_HUMAN_BITS), decision(0.3, 0.0))
    values = decision(0.12, math.radians(30.0))
    b.apply(ctx_at(0.1, 0.55, grid), values)
    assert b.measured_m_s == pytest.approx(0.17)
    assert b.speed_rule.cap_m_s == 0.0
    view = values.pop("method_view")  # what the workbench shows of the braking
    assert values == {"speed_m_s": 0.0, "theta_steer_rad": 0.0, "correction_rad": 0.1}
    assert b.braking_straight
    # the left side holds the walker, seen for the first time: h = a walking 1.3 m/s
    assert view == HumanSpeedView(0.0, (False, True), (None, 1.3), b.measured_m_s, True)
    assert view.measured_m_s == pytest.approx(0.17)
    robot, steering = RobotParams(), SteeringParams()
    braked = motion_command(0.0, values["theta_steer_rad"], values["speed_m_s"], robot,
                            steering)
    assert (braked.left_m_s, braked.right_m_s, braked.omega_rad_s) == (0.0, 0.0, 0.0)
    # without the rule: omega = 2.5/s * 30 deg = 1.309 rad/s (under the 2.5 rad/s limit), the
    # wheels 0.12 -/+ 1.309 * 0.30 / 2: the left one backward, the right one forward
    unbraked = motion_command(0.0, math.radians(30.0), 0.12, robot, steering)
    omega = 2.5 * math.radians(30.0)
    assert unbraked.omega_rad_s == pytest.approx(omega)
    assert unbraked.left_m_s == pytest.approx(0.12 - omega * 0.15)
    assert unbraked.right_m_s == pytest.approx(0.12 + omega * 0.15)


def first_sighting_cap(gap_m):
    """The speed cap at a first sighting (h = 1.3 m/s, the walker speeding up at b = 2 m/s^2,
    a = 1 m/s^2, L = 0.1 s), margin 0.05 m: (a + b)/2 T^2 + h T = gap + a L^2/2, v = a (T - L)."""
    d = gap_m - 0.05 + 0.5 * 0.01
    stand_s = (-1.3 + math.sqrt(1.3 ** 2 + 4.0 * 1.5 * d)) / (2.0 * 1.5)
    return stand_s - 0.1


@pytest.mark.parametrize("moved_m, straight", [(0.02, False), (0.03, True)])
def test_the_cap_and_when_the_turn_is_kept(moved_m, straight):
    # the walker's cell 1.0 m ahead-left (col 15, row 5): the cap for a 1.0 - BODY gap
    cap = first_sighting_cap(1.0 - BODY)
    assert cap == pytest.approx(0.2690, abs=1e-4)
    b = brake()
    grid = grid_with((5, 15))
    b.apply(ctx_at(0.0, 0.55 - moved_m, grid, bits=NO_HUMAN_BITS), decision(0.3, 0.0))
    values = decision(0.5, 0.4)
    b.apply(ctx_at(0.1, 0.55, grid), values)
    assert values["speed_m_s"] == pytest.approx(cap)
    # 0.2 m/s is under the cap: the turn stays; 0.3 m/s is over it: straight
    assert values["theta_steer_rad"] == (0.0 if straight else 0.4)
    assert b.braking_straight is straight


def test_brake_straight_off_keeps_the_turn():
    b = brake(brake_straight=False)
    grid = grid_with((7, 6))
    b.apply(ctx_at(0.0, 0.50, grid, bits=NO_HUMAN_BITS), decision(0.3, 0.0))
    values = decision(0.12, 0.5)
    b.apply(ctx_at(0.1, 0.55, grid), values)
    assert values.pop("method_view").braking_straight is False
    assert values == {"speed_m_s": 0.0, "theta_steer_rad": 0.5, "correction_rad": 0.1}


def test_no_detection_leaves_the_decision_alone():
    b = brake()
    grid = grid_with((7, 6))  # a cell at the body: a wall, no PIR fired
    b.apply(ctx_at(0.0, 0.40, grid, bits=NO_HUMAN_BITS), decision(0.3, 0.0))
    values = decision(0.5, 0.7)
    b.apply(ctx_at(0.1, 0.55, grid, bits=NO_HUMAN_BITS), values)  # 1.5 m/s measured
    assert values == decision(0.5, 0.7) and not b.braking_straight  # and no method_view
    assert b.speed_rule.cap_m_s == math.inf
    # held 1 s after the left PIR fired, then released
    b.apply(ctx_at(0.2, 0.55, grid), decision(0.5, 0.7))
    held = decision(0.5, 0.7)
    b.apply(ctx_at(1.2, 0.55, grid, bits=NO_HUMAN_BITS), held)
    assert held["speed_m_s"] == 0.0 and held["method_view"].held == (False, True)
    released = decision(0.5, 0.7)
    b.apply(ctx_at(1.3, 0.55, grid, bits=NO_HUMAN_BITS), released)
    assert released == decision(0.5, 0.7)


def test_params_and_which_methods_brake():
    with pytest.raises(ValueError, match="brake_straight: must be true or false"):
        PaperParams(brake_straight=1).validate()
    with pytest.raises(ValueError, match="human_speed: must be a HumanSpeedParams"):
        PaperParams(human_speed=None).validate()
    params = NavParams()
    assert create_method("paper", params, None)._human_brake is not None
    off = PaperParams(human_speed=HumanSpeedParams(enabled=False))
    assert create_method("paper", params, None, off)._human_brake is None
    # paper* keeps its own speed rule, vfh-nn (no AGPM) stays literal
    star = create_method("paper*", params, None, PaperStarParams())
    assert star._human_brake is None and star.human_speed is not None
    assert not hasattr(create_method("vfh-nn", params, None), "_human_brake")


def robot_contacts(scenario_name, seed, brake_on):
    from sim.engine import Simulation
    from sim.metrics import SocialAccumulator
    from sim.scenario_file import load_scenario

    scenario = load_scenario(f"resources/scenarios/{scenario_name}.json")
    if not brake_on:  # the literal paper, as a scenario file asks for it
        scenario.method_params = {"paper": PaperParams(human_speed=HumanSpeedParams(
            enabled=False))}
    sim = Simulation(scenario, method="paper", seed=seed)
    assert (sim.navigator._method._human_brake is not None) == brake_on
    acc = SocialAccumulator(scenario.humans, sim.nav_params.robot.radius_m)
    sim.run(60.0, on_step=acc.add)
    return acc.result().robot_contacts


def test_the_traced_crowd_contact_is_gone():
    # crowd_corridor seed 1: the literal paper's robot-caused contact at t = 51.9 s
    assert robot_contacts("crowd_corridor", 1, brake_on=False) == 1
    assert robot_contacts("crowd_corridor", 1, brake_on=True) == 0


def test_shared_human_bits_read_as_fresh_arrays():
    """The navigator's four shared read-only human_bits arrays (told apart by identity) give
    the flags a fresh array of the same bits gives."""
    grid = grid_with((5, 15), (2, 8))  # a cell ahead (left by bearing 0) and one front-right
    results = []
    for shared in (True, False):
        b = brake()
        out = []
        for k, flags in enumerate([(False, False), (True, False), (False, True),
                                   (True, True), (False, False)]):
            bits = HUMAN_BITS_BY_FLAGS[flags]
            if not shared:
                bits = np.array(bits)
            assert (bits is HUMAN_BITS_BY_FLAGS[flags]) is shared
            values = decision(0.5, 0.4)
            b.apply(ctx_at(0.1 * k, 0.55 + 0.02 * k, grid, bits=bits), values)
            out.append((values, b.speed_rule.cap_m_s, list(b.speed_rule.approach_m_s)))
        results.append(out)
    assert repr(results[0]) == repr(results[1])
    assert results[0][0][1] == math.inf and results[0][1][1] < 0.5  # the right PIR capped


@pytest.mark.parametrize("method", ["paper", "paper*"])
def test_the_telemetry_shows_the_cap_while_a_side_holds_a_human(method):
    # what the method panel shows: a HumanSpeedView on the steps where a PIR fired within the
    # last hold_s (1 s), none on the others; the commanded speed never above its cap
    from sim.engine import Simulation
    from sim.scenario_file import load_scenario

    sim = Simulation(load_scenario("resources/scenarios/crowd_corridor.json"), method=method,
                     seed=1)
    last_fired_s = -math.inf
    shown = 0
    for _ in range(400):
        record = sim.step()
        tel = record.telemetry
        if tel.human_bits.any():
            last_fired_s = record.time_s
        view = tel.method_view.human_speed if method == "paper*" else tel.method_view
        held = record.time_s - last_fired_s <= 1.0 + 1e-9
        assert (view is not None) == held, record.time_s
        if view is not None:
            shown += 1
            assert isinstance(view, HumanSpeedView) and (view.held[0] or view.held[1])
            # built without its __init__ (frozen_from_fields): exactly its fields, frozen
            fields = [f.name for f in dataclasses.fields(HumanSpeedView)]
            assert list(vars(view)) == fields
            assert view == HumanSpeedView(**vars(view))
            with pytest.raises(dataclasses.FrozenInstanceError):
                view.cap_m_s = 0.0
            assert tel.command.v_m_s <= view.cap_m_s + 1e-9
            assert (view.braking_straight is None) == (method == "paper*")
    assert shown > 20
