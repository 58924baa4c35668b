"""Differential-drive kinematics (paper 2.2-2.8): numbers worked by hand."""

import math

import numpy as np
import pytest

from nav.kinematics import (
    STRAIGHT_LINE_EPS_RAD,
    body_velocity,
    integrate_pose,
    wheel_angular_speeds,
    wheel_speeds,
)


def test_body_velocity_from_wheel_speeds():
    # v = (0.2 + 0.4)/2 = 0.3 m/s; w = (0.4 - 0.2)/0.3 = 2/3 rad/s
    v, w = body_velocity(0.2, 0.4, 0.3)
    assert v == pytest.approx(0.3)
    assert w == pytest.approx(2.0 / 3.0)


def test_wheel_speeds_inverse():
    # left = 0.3 - 0.3*0.5/2 = 0.225, right = 0.3 + 0.075 = 0.375
    left, right = wheel_speeds(0.3, 0.5, 0.3)
    assert (left, right) == pytest.approx((0.225, 0.375))
    assert body_velocity(left, right, 0.3) == pytest.approx((0.3, 0.5))


def test_wheel_angular_speeds_2_5_and_2_6():
    # w_r = (2*0.3 + 0.3*0.5)/(2*0.05) = 0.75/0.1 = 7.5; w_l = (0.6 - 0.15)/0.1 = 4.5 rad/s
    w_right, w_left = wheel_angular_speeds(0.3, 0.5, 0.3, 0.05)
    assert w_right == pytest.approx(7.5)
    assert w_left == pytest.approx(4.5)


def test_quarter_circle_exact_arc():
    # v = 1 m/s, w = pi/2 rad/s for 1 s: radius 2/pi, quarter turn CCW from heading 0
    pose = integrate_pose(np.array([0.0, 0.0, 0.0]), 1.0, math.pi / 2, 1.0)
    assert pose == pytest.approx([2 / math.pi, 2 / math.pi, math.pi / 2])


def test_half_circle_from_offset_pose():
    # start (1, 2) heading +y; v = 0.5, w = 0.5 for 2*pi s: half circle of radius 1 turning left
    pose = integrate_pose(np.array([1.0, 2.0, math.pi / 2]), 0.5, 0.5, 2 * math.pi)
    assert pose[:2] == pytest.approx([-1.0, 2.0], abs=1e-12)
    assert pose[2] == pytest.approx(-math.pi / 2)  # pi/2 + pi, wrapped: now heading -y


def test_straight_line_and_its_limit():
    straight = integrate_pose(np.array([0.0, 0.0, math.pi / 4]), 0.4, 0.0, 2.0)
    assert straight == pytest.approx([0.8 / math.sqrt(2), 0.8 / math.sqrt(2), math.pi / 4])
    # Either side of the epsilon the arc is the chord v dt sinc(a/2) along heading + a/2, and
    # sinc(a/2) = 1 - a^2/24 = 1 to double precision: both branches give the chord v dt.
    for turn in (0.5 * STRAIGHT_LINE_EPS_RAD, 2.0 * STRAIGHT_LINE_EPS_RAD):
        pose = integrate_pose(np.array([0.0, 0.0, 0.3]), 0.4, turn / 2.0, 2.0)
        mid = 0.3 + turn / 2
        assert pose == pytest.approx([0.8 * math.cos(mid), 0.8 * math.sin(mid), 0.3 + turn],
                                     rel=1e-15, abs=1e-15)


def test_spin_in_place_keeps_position():
    pose = integrate_pose(np.array([3.0, -1.0, 0.0]), 0.0, -1.0, 1.0)
    assert pose == pytest.approx([3.0, -1.0, -1.0])


@pytest.mark.parametrize("call, field", [
    (lambda: body_velocity(math.nan, 0.1, 0.3), "left_m_s"),
    (lambda: body_velocity(0.1, 0.1, 0.0), "wheelbase_m"),
    (lambda: wheel_speeds(0.1, math.inf, 0.3), "omega_rad_s"),
    (lambda: wheel_angular_speeds(0.1, 0.1, 0.3, -0.05), "wheel_radius_m"),
    (lambda: integrate_pose(np.zeros(2), 0.1, 0.1, 0.1), "pose"),
    (lambda: integrate_pose(np.array([0.0, math.nan, 0.0]), 0.1, 0.1, 0.1), "pose"),
    (lambda: integrate_pose(np.zeros(3), 0.1, 0.1, -1.0), "dt_s"),
    (lambda: integrate_pose(np.zeros(3), "fast", 0.1, 1.0), "v_m_s"),
])
def test_bad_input_names_the_field(call, field):
    with pytest.raises(ValueError, match=f"^{field}:"):
        call()
