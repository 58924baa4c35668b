"""AGPM (paper 3.4): Avoid-Trap-Mode, Check-Trap-Situation, Escape-Trap-Mode on synthetic poses."""

from __future__ import annotations

import math

import pytest

from nav.agpm import (
    EVENT_ENTER_AVOID,
    EVENT_ESCAPE_TIMEOUT,
    EVENT_ESCAPED,
    EVENT_LEAVE_AVOID,
    EVENT_NEW_GOAL,
    EVENT_TRAP,
    EVENT_VIRTUAL_REACHED,
    Agpm,
    AgpmInputError,
)
from nav.params import AgpmParams
from nav.types import AGPM_AVOID, AGPM_ESCAPE, AGPM_GOAL, Pose2D

GOAL = (5.0, 0.0)
LEFT = math.pi / 2  # the free side in these scenarios: the wall is straight ahead, +x


def pose(x: float, y: float, heading_deg: float) -> Pose2D:
    return Pose2D(x, y, math.radians(heading_deg))


def entered() -> Agpm:
    """Facing a wall on the way to the goal: Avoid-Trap-Mode with the trap point at (0, 0)."""
    agpm = Agpm(AgpmParams())
    agpm.reset(GOAL)
    agpm.update(pose(0.0, 0.0, 0.0), GOAL, wall_ahead=True, free_direction_rad=LEFT)
    return agpm


def test_wall_ahead_enters_avoid_trap_mode_with_a_virtual_goal_toward_the_free_side():
    agpm = Agpm(AgpmParams())
    agpm.reset(GOAL)
    state = agpm.update(pose(0.0, 0.0, 0.0), GOAL, wall_ahead=True, free_direction_rad=LEFT)
    assert state.mode == AGPM_AVOID
    assert state.events == (EVENT_ENTER_AVOID,)
    assert state.virtual_goal == pytest.approx((0.0, 1.5))  # virtual_goal_distance_m to the left
    assert state.active_goal == state.virtual_goal
    assert state.trap_point == (0.0, 0.0)
    assert state.theta_target_rad == pytest.approx(math.pi / 2)
    assert state.trap_count == 0 and state.direction_error_accum_rad == 0.0


def test_no_avoid_mode_without_a_wall_with_a_large_gap_or_without_a_free_direction():
    agpm = Agpm(AgpmParams())
    agpm.reset(GOAL)
    assert agpm.update(pose(0, 0, 0), GOAL, False, LEFT).mode == AGPM_GOAL
    # goal behind: |target - heading| = 180 deg >= 90 deg
    assert agpm.update(pose(0, 0, 180), GOAL, True, LEFT).mode == AGPM_GOAL
    assert agpm.update(pose(0, 0, 0), GOAL, True, None).mode == AGPM_GOAL
    state = agpm.update(pose(0, 0, 89), GOAL, True, LEFT)  # 89 deg < 90 deg: enters
    assert state.mode == AGPM_AVOID
    assert state.theta_target_rad == pytest.approx(math.atan2(1.5, 0.0))


def test_avoid_mode_ends_when_the_gap_to_the_real_target_exceeds_90_deg():
    agpm = entered()
    assert agpm.update(pose(0, 0, 90), GOAL, False, LEFT).mode == AGPM_AVOID  # exactly 90
    state = agpm.update(pose(0, 0, 95), GOAL, False, LEFT)
    assert state.mode == AGPM_GOAL
    assert state.events == (EVENT_LEAVE_AVOID,)
    assert state.active_goal == GOAL and state.virtual_goal is None
    assert state.trap_point == (0.0, 0.0)  # kept: Check-Trap-Situation goes on


def test_avoid_mode_ends_at_the_virtual_goal():
    agpm = entered()
    state = agpm.update(pose(0.0, 1.3, 45), GOAL, False, LEFT)  # 0.2 m from (0, 1.5)
    assert state.mode == AGPM_GOAL
    assert state.events == (EVENT_VIRTUAL_REACHED,)


def test_direction_error_adds_the_signed_change_of_the_error_to_the_real_goal():
    agpm = entered()
    # rotate in place 10 deg left (error -10 deg), then 30 deg right (error +30 deg): net +20
    agpm.update(pose(0, 0, 10), GOAL, False, LEFT)
    state = agpm.update(pose(0, 0, -20), GOAL, False, LEFT)
    assert state.direction_error_accum_rad == pytest.approx(math.radians(20))
    # a swing away and back to the goal direction cancels
    state = agpm.update(pose(0, 0, 0), GOAL, False, LEFT)
    assert state.direction_error_accum_rad == pytest.approx(0.0, abs=1e-12)


def test_the_absolute_variant_adds_the_magnitude_of_each_change():
    agpm = Agpm(AgpmParams(direction_error_sum="absolute"))
    agpm.reset(GOAL)
    agpm.update(pose(0, 0, 0), GOAL, True, LEFT)
    agpm.update(pose(0, 0, 10), GOAL, False, LEFT)
    state = agpm.update(pose(0, 0, -20), GOAL, False, LEFT)
    assert state.direction_error_accum_rad == pytest.approx(math.radians(40))
    with pytest.raises(ValueError, match="direction_error_sum: must be 'signed' or 'absolute'"):
        Agpm(AgpmParams(direction_error_sum="both"))


def test_the_sum_does_not_depend_on_the_control_rate():
    coarse, fine = entered(), entered()
    for k in range(1, 5):
        coarse.update(pose(0, 0, 30 * k), GOAL, False, LEFT)
    for k in range(1, 41):
        fine.update(pose(0, 0, 3 * k), GOAL, False, LEFT)
    # turning left makes the error to the goal (bearing 0) negative: -120 deg either way
    assert coarse.state.direction_error_accum_rad == pytest.approx(math.radians(-120))
    assert fine.state.direction_error_accum_rad == pytest.approx(math.radians(-120))


def test_turning_near_the_trap_point_trips_check_trap_then_the_count_grows_and_goal_moves_out():
    agpm = entered()
    modes = []
    # Rotate in place at (0.1, 0), 0.1 m from the trap point, 30 deg per step: the direction
    # error to the goal (bearing 0) changes by 30 deg a step.
    for k in range(1, 7):
        state = agpm.update(pose(0.1, 0.0, 30 * k), GOAL, False, LEFT)
        modes.append(state.mode)
        if k < 6:
            assert state.direction_error_accum_rad == pytest.approx(math.radians(-30 * k))
    # 120 deg > 90 deg left Avoid-Trap-Mode at k = 4; 180 deg > 150 deg tripped at k = 6
    assert modes == [AGPM_AVOID, AGPM_AVOID, AGPM_AVOID, AGPM_GOAL, AGPM_GOAL, AGPM_ESCAPE]
    assert state.events == (EVENT_TRAP,)
    assert state.trap_count == 1
    assert state.direction_error_accum_rad == 0.0  # restarts for the next check
    # sideways from the trap point (0, 0): goal bearing 0, free side left: 1.5 + 1 x 1.0 m up
    assert state.virtual_goal == pytest.approx((0.0, 2.5))
    assert state.active_goal == state.virtual_goal

    # Still turning on the spot: trapped again, farther virtual goal.
    for k in range(7, 13):
        state = agpm.update(pose(0.1, 0.0, 30 * k), GOAL, False, LEFT)
    assert state.mode == AGPM_ESCAPE and state.trap_count == 2
    assert state.virtual_goal == pytest.approx((0.0, 3.5))  # 1.5 + 2 x 1.0 m

    # 2.2 m out is not enough any more: the escape distance has grown to 3.5 m.
    assert agpm.update(pose(0.1, 2.2, 90), GOAL, False, LEFT).mode == AGPM_ESCAPE
    # Out: 3.6 m from the trap point (>= max(escape_clear_distance_m, 3.5)): the goal returns.
    state = agpm.update(pose(0.1, 3.6, 90), GOAL, False, LEFT)
    assert state.events == (EVENT_ESCAPED,)
    assert state.mode == AGPM_GOAL and state.active_goal == GOAL
    assert state.virtual_goal is None and state.trap_point is None
    assert state.direction_error_accum_rad == 0.0
    assert state.escape_count == 1 and state.trap_count == 2  # count kept until reset
    assert state.theta_target_rad == pytest.approx(math.atan2(-3.6, 4.9))


def test_free_variant_puts_the_escape_goal_along_the_free_direction_from_the_robot():
    agpm = Agpm(AgpmParams(escape_direction="free"))
    agpm.reset(GOAL)
    agpm.update(pose(0.0, 0.0, 0.0), GOAL, wall_ahead=True, free_direction_rad=LEFT)
    for k in range(1, 7):
        state = agpm.update(pose(0.1, 0.0, 30 * k), GOAL, False, LEFT)
    assert state.mode == AGPM_ESCAPE
    assert state.virtual_goal == pytest.approx((0.1, 2.5))  # from the robot, 2.5 m to the left


def test_circling_near_the_trap_point_is_detected_within_one_loop():
    agpm = entered()
    trapped_at = None
    for k in range(1, 37):  # a 0.2 m circle through the trap point, 10 deg per step
        angle = math.radians(10 * k)
        x, y = 0.2 * math.sin(angle), 0.2 * (1 - math.cos(angle))
        state = agpm.update(Pose2D(x, y, angle), GOAL, False, LEFT)
        if EVENT_TRAP in state.events:
            trapped_at = k
            break
    assert trapped_at is not None and trapped_at < 36
    assert agpm.state.mode == AGPM_ESCAPE and agpm.state.trap_count == 1


def test_far_from_the_trap_point_there_is_no_trap_and_the_point_is_forgotten():
    agpm = entered()
    agpm.update(pose(0, 0, 120), GOAL, False, LEFT)  # leaves avoid mode; error -120 deg
    state = agpm.update(pose(1.0, 0.0, -60), GOAL, False, LEFT)  # -180 deg more, but 1 m away
    assert state.direction_error_accum_rad == pytest.approx(math.radians(-300))
    assert state.mode == AGPM_GOAL and state.trap_count == 0
    state = agpm.update(pose(2.5, 0.0, 0), GOAL, False, LEFT)
    assert state.trap_point is None and state.direction_error_accum_rad == 0.0


def test_escape_by_reaching_the_virtual_goal_keeps_the_trap_point():
    agpm = entered()
    for k in range(1, 7):
        agpm.update(pose(0.1, 0.0, 30 * k), GOAL, False, LEFT)
    assert agpm.state.mode == AGPM_ESCAPE
    params = AgpmParams(escape_clear_distance_m=5.0)
    far = Agpm(params)
    far.reset(GOAL)
    far.update(pose(0, 0, 0), GOAL, True, LEFT)
    for k in range(1, 7):
        far.update(pose(0.1, 0.0, 30 * k), GOAL, False, LEFT)
    state = far.update(pose(0.1, 2.4, 90), GOAL, False, LEFT)  # 0.1 m from (0.1, 2.5)
    assert state.events == (EVENT_ESCAPED,)
    assert state.trap_point == (0.0, 0.0)


def test_a_new_goal_resets_and_bad_input_is_named():
    agpm = entered()
    state = agpm.update(pose(0, 0, 0), (0.0, 5.0), False, None)
    assert state.events == (EVENT_NEW_GOAL,)
    assert state.mode == AGPM_GOAL and state.trap_point is None and state.goal == (0.0, 5.0)
    with pytest.raises(AgpmInputError, match="goal_xy"):
        agpm.reset((math.nan, 0.0))
    with pytest.raises(AgpmInputError, match="heading_rad"):
        agpm.update(Pose2D(0.0, 0.0, math.inf), GOAL, False, None)
    with pytest.raises(AgpmInputError, match="free_direction_rad"):
        agpm.update(pose(0, 0, 0), GOAL, True, math.nan)
    with pytest.raises(ValueError, match="trap_epsilon_m"):
        Agpm(AgpmParams(trap_epsilon_m=-1.0))


def test_an_unreachable_escape_goal_times_out_and_the_next_goes_the_other_way():
    agpm = Agpm(AgpmParams(escape_timeout_s=20.0))
    agpm.reset(GOAL)
    agpm.update(pose(0.0, 0.0, 0.0), GOAL, True, LEFT, time_s=0.0)
    for k in range(1, 7):  # turn on the spot near the trap point: trapped at k = 6
        state = agpm.update(pose(0.1, 0.0, 30 * k), GOAL, False, LEFT, time_s=0.1 * k)
    assert state.mode == AGPM_ESCAPE and state.virtual_goal == pytest.approx((0.0, 2.5))
    # 20.6 s later, still 0.1 m from the trap point: give up
    state = agpm.update(pose(0.1, 0.0, 180), GOAL, False, LEFT, time_s=21.0)
    assert state.mode == AGPM_GOAL and state.events == (EVENT_ESCAPE_TIMEOUT,)
    assert state.virtual_goal is None and state.trap_count == 1
    # trapped again: 1.5 + 2 x 1.0 m, now on the right of the goal direction
    for k in range(1, 7):
        state = agpm.update(pose(0.1, 0.0, 180 + 30 * k), GOAL, False, LEFT, time_s=21 + 0.1 * k)
    assert state.mode == AGPM_ESCAPE and state.trap_count == 2
    assert state.virtual_goal == pytest.approx((0.0, -3.5))
