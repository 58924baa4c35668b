"""Navigator: the pipeline behind the seam, driven with synthetic frames."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.methods import UnknownMethodError, available_methods
from nav.navigator import Navigator, NavigatorError
from nav.params import NavParams
from nav.types import MotionCommand, Pose2D, SensorFrame

FREE = (math.inf,) * 8


def frame(t: float, sonar=FREE, ir=FREE, pir=(False, False), **kw) -> SensorFrame:
    return SensorFrame(time_s=t, ticks_left=kw.pop("ticks_left", 0),
                       ticks_right=kw.pop("ticks_right", 0), sonar_range_m=tuple(sonar),
                       ir_range_m=tuple(ir), pir_detected=pir, **kw)


def with_reading(index: int, range_m: float) -> tuple[float, ...]:
    ranges = list(FREE)
    ranges[index] = range_m
    return tuple(ranges)


def run_frames(nav: Navigator, frames: list[SensorFrame]):
    out = None
    for f in frames:
        out = nav.step(f)
    return out


def make(method: str = "paper", fusion: str = "odometry") -> Navigator:
    nav = Navigator(NavParams(), method=method, fusion=fusion)
    nav.reset(Pose2D(0.0, 0.0, 0.0), (5.0, 0.0))
    return nav


def test_registry_lists_the_three_methods_and_rejects_unknown_names():
    assert {"vfh", "vfh-nn", "paper"} <= set(available_methods())
    with pytest.raises(UnknownMethodError, match=r"unknown method 'vfh\+\+'.*paper"):
        Navigator(NavParams(), method="vfh++")
    with pytest.raises(NavigatorError, match="fusion: unknown fusion mode 'kalman'"):
        Navigator(NavParams(), fusion="kalman")


def test_free_space_drives_straight_at_the_goal():
    nav = make()
    command, tel = run_frames(nav, [frame(0.1 * i) for i in range(3)])
    assert tel.correction_rad == 0.0
    assert tel.theta_target_rad == pytest.approx(0.0)
    assert tel.theta_steer_rad == pytest.approx(0.0)
    assert tel.nn_choice == -1
    assert command.left_m_s == pytest.approx(command.right_m_s)
    assert command.v_m_s > 0


@pytest.mark.parametrize("method", ["paper", "vfh-nn"])
def test_obstacle_ahead_right_turns_left_and_ahead_left_turns_right(method):
    # Sonar 3 looks at -11.25 deg (front right), sonar 4 at +11.25 deg (front left).
    nav = make(method)
    _, right = run_frames(nav, [frame(0.1 * i, sonar=with_reading(3, 0.5)) for i in range(6)])
    assert right.sector_bits[3] == 1
    assert right.correction_rad > 0, "obstacle front-right: turn left (CCW, positive)"
    # correction_reference "heading": the robot-relative correction turns from the heading (0)
    assert right.theta_steer_rad == pytest.approx(0.0 + right.correction_rad)

    nav = make(method)
    _, left = run_frames(nav, [frame(0.1 * i, sonar=with_reading(4, 0.5)) for i in range(6)])
    assert left.sector_bits[4] == 1
    assert left.correction_rad < 0, "obstacle front-left: turn right (CW, negative)"


def test_a_human_at_the_same_place_gets_a_larger_correction():
    wall = run_frames(make(), [frame(0.1 * i, sonar=with_reading(3, 0.6)) for i in range(6)])[1]
    human = run_frames(make(), [frame(0.1 * i, sonar=with_reading(3, 0.6), pir=(True, False))
                                for i in range(6)])[1]
    assert human.human_bits.tolist() == [1.0, 0.0]
    assert human.collision_radius_m > wall.collision_radius_m
    assert abs(human.correction_rad) > abs(wall.correction_rad)
    assert np.sign(human.correction_rad) == np.sign(wall.correction_rad)


def test_classic_vfh_steers_out_of_an_occupied_target_direction():
    nav = make("vfh")
    # A flat wall across the path at x = 0.8 m; sensors sit 0.2 m out on the body edge.
    angles = NavParams().robot.sonar_angles_rad
    sonar = tuple((0.8 - 0.2 * math.cos(a)) / math.cos(a) if abs(a) < 1.2 else math.inf
                  for a in angles)
    _, tel = run_frames(nav, [frame(0.1 * i, sonar=sonar) for i in range(8)])
    target_sector = int((tel.theta_target_rad % (2 * math.pi)) / math.radians(5))
    assert tel.pod_binary[target_sector]
    assert abs(tel.correction_rad) > math.radians(10)
    assert tel.nn_choice == -1


def test_bad_readings_are_listed_as_invalid_and_do_not_move_the_pose():
    nav = make()
    sonar = (math.nan, -1.0, 0.5, "x", math.inf, 1.0, 1.0, 1.0)
    command, tel = run_frames(nav, [frame(0.0, sonar=sonar, compass_heading_rad=math.nan),
                                    frame(0.1, sonar=sonar)])
    assert "sonar[0]: NaN" in tel.invalid_readings
    assert "sonar[1]: negative range -1.0" in tel.invalid_readings
    assert "sonar[3]: 'x' is not a number" in tel.invalid_readings
    assert tel.pose == Pose2D(0.0, 0.0, 0.0)
    assert math.isfinite(command.left_m_s) and math.isfinite(command.right_m_s)


def test_wrong_frame_type_and_nan_time_are_clear_errors():
    nav = make()
    with pytest.raises(NavigatorError, match="frame: expected SensorFrame"):
        nav.step({"time_s": 0.0})
    with pytest.raises(NavigatorError, match="frame.time_s: must be a finite number"):
        nav.step(frame(math.nan))


def test_goal_reached_halts():
    nav = Navigator(NavParams(), method="paper", fusion="odometry")
    nav.reset(Pose2D(4.9, 0.0, 0.0), (5.0, 0.0))
    command, tel = nav.step(frame(0.0))
    assert tel.goal_reached
    assert command == MotionCommand.halt()


def test_same_frames_give_the_same_commands():
    frames = [frame(0.1 * i, sonar=with_reading(2 + i % 3, 0.7), ticks_left=10 * i,
                    ticks_right=12 * i) for i in range(20)]
    a, b = make(), make()
    first = [a.step(f)[0] for f in frames]
    second = [b.step(f)[0] for f in frames]
    assert first == second


def test_literal_reading_of_3_1_adds_the_correction_to_the_target_direction():
    params = NavParams().replace_in("steering", correction_reference="target")
    nav = Navigator(params, method="vfh-nn", fusion="odometry")
    nav.reset(Pose2D(0.0, 0.0, 0.0), (5.0, 5.0))  # target bearing 45 deg, heading 0
    _, tel = run_frames(nav, [frame(0.1 * i, sonar=with_reading(3, 0.5)) for i in range(6)])
    assert tel.theta_target_rad == pytest.approx(math.radians(45))
    assert tel.correction_rad > 0
    assert tel.theta_steer_rad == pytest.approx(tel.theta_target_rad + tel.correction_rad)

    heading_ref = make("vfh-nn")
    heading_ref.reset(Pose2D(0.0, 0.0, 0.0), (5.0, 5.0))
    _, tel2 = run_frames(heading_ref, [frame(0.1 * i, sonar=with_reading(3, 0.5))
                                       for i in range(6)])
    assert tel2.theta_steer_rad == pytest.approx(0.0 + tel2.correction_rad)
