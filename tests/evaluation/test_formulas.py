"""The numbers the evaluation reports: BARN score, optimal time, failure causes, aggregation."""

import math

import numpy as np
import pytest

from evaluation.claims import _error_matrix
from evaluation.runs import CAUSES, barn_score, classify_outcome, optimal_time_s
from evaluation.stats import mean, method_summary, std, truthy


def test_optimal_time_is_straight_line_distance_over_2_m_s():
    # 3-4-5 triangle: 5 m at 2 m/s
    assert optimal_time_s((0.0, 0.0), (3.0, 4.0)) == pytest.approx(2.5)
    # the BARN task of the index: (-2.25, 3) -> (-2.25, 13) is 10 m -> 5 s
    assert optimal_time_s((-2.25, 3.0), (-2.25, 13.0)) == pytest.approx(5.0)


@pytest.mark.parametrize("time_s, expected", [
    (7.0, 5.0 / 10.0),    # faster than 2 x optimal: clipped up to 10 s -> 0.5
    (10.0, 0.5),          # exactly 2 x optimal
    (20.0, 5.0 / 20.0),   # inside the clip range: 0.25
    (50.0, 5.0 / 40.0),   # slower than 8 x optimal: clipped down to 40 s -> 0.125
])
def test_barn_score_clips_time_between_2_and_8_optimal(time_s, expected):
    assert barn_score(True, time_s, 5.0) == pytest.approx(expected)


def test_barn_score_of_a_failure_is_zero_whatever_the_time():
    assert barn_score(False, 12.0, 5.0) == 0.0
    assert barn_score(False, math.inf, 5.0) == 0.0


@pytest.mark.parametrize("opt", [0.0, -1.0, math.nan])
def test_barn_score_rejects_a_bad_optimal_time(opt):
    with pytest.raises(ValueError, match="optimal_time_s"):
        barn_score(True, 10.0, opt)


def test_classify_outcome_covers_each_cause():
    # args: outcome, final distance to goal, tolerance, moved in last 20 s, final clearance
    assert classify_outcome("success", 0.2, 0.5, 3.0, 1.0) == CAUSES[0]
    assert classify_outcome("collision", 5.0, 0.5, 3.0, 0.0) == "collision"
    assert classify_outcome("timeout", 5.0, 0.5, 0.1, 0.05) == "timeout: stuck near an obstacle"
    assert classify_outcome("timeout", 5.0, 0.5, 0.1, 1.50) == "timeout: stuck in the open"
    assert classify_outcome("timeout", 1.2, 0.5, 0.1, 0.05) == "timeout: near the goal"
    assert classify_outcome("timeout", 5.0, 0.5, 2.0, 1.0) == "timeout: moving, far from the goal"


def _row(success, time_s, collisions=0, clearance=0.5, score=0.0):
    return {"success": success, "time_s": time_s, "path_length_m": 2 * time_s,
            "collisions": collisions, "min_clearance_m": clearance, "barn_score": score}


def test_method_summary_by_hand():
    rows = [_row(True, 10.0, 0, 0.4, 0.5), _row(True, 20.0, 1, 0.2, 0.25),
            _row(False, 100.0, 2, math.inf, 0.0)]
    s = method_summary(rows)
    assert s["runs"] == 3
    assert s["success_rate"] == pytest.approx(2 / 3)
    assert s["collision_rate"] == pytest.approx(2 / 3)
    assert s["mean_collisions"] == pytest.approx(1.0)
    assert s["mean_time_s"] == pytest.approx(15.0)  # successes only
    assert s["mean_path_length_m"] == pytest.approx(30.0)
    assert s["mean_min_clearance_m"] == pytest.approx(0.3)  # the inf clearance is skipped
    assert s["min_min_clearance_m"] == pytest.approx(0.2)
    assert s["mean_barn_score"] == pytest.approx(0.25)


def test_summary_reads_csv_strings_like_values():
    rows = [_row("True", "10.0"), _row("False", "100.0")]
    assert method_summary(rows)["success_rate"] == pytest.approx(0.5)
    assert method_summary(rows)["mean_time_s"] == pytest.approx(10.0)
    assert truthy("False") is False and truthy("true") is True


def test_mean_and_std_skip_blanks_and_non_finite():
    assert mean(["", "nan", 1.0, "3"]) == pytest.approx(2.0)
    assert std([1.0, 3.0]) == pytest.approx(math.sqrt(2.0))
    assert math.isnan(std([1.0]))


def test_error_matrix_interpolates_and_blanks_after_the_run():
    runs = [{"trace": {"err_t_s": [0.0, 2.0], "err_m": [0.0, 1.0]}},
            {"trace": {"err_t_s": [0.0, 4.0], "err_m": [2.0, 2.0]}}]
    m = _error_matrix(runs, np.array([0.0, 1.0, 2.0, 3.0]))
    assert m[0, :3] == pytest.approx([0.0, 0.5, 1.0])
    assert math.isnan(m[0, 3])  # the first run ended at 2 s
    assert m[1] == pytest.approx([2.0, 2.0, 2.0, 2.0])


def _world_with_pillar(x_m, y_m, radius_m):
    from nav.types import Pose2D
    from sim.scenario import CircleObstacle, Scenario
    from sim.world import World

    sc = Scenario(bounds_m=(0.0, 0.0, 10.0, 10.0),
                  obstacles=[CircleObstacle(x_m, y_m, radius_m)],
                  start=Pose2D(1.0, 1.0, 0.0), goal=(9.0, 9.0))
    return World.from_scenario(sc.validate())


@pytest.mark.parametrize("heading_deg, expected_deg", [(0.0, 90.0), (90.0, 0.0), (180.0, -90.0)])
def test_contact_bearing_points_at_the_nearest_surface(heading_deg, expected_deg):
    from evaluation.runs import contact_bearing_deg

    # a pillar 1 m north of the robot (surface 0.5 m away): bearing = 90 deg - heading
    world = _world_with_pillar(5.0, 6.0, 0.5)
    bearing = contact_bearing_deg(world, 5.0, 5.0, math.radians(heading_deg), 0.0)
    assert bearing == pytest.approx(expected_deg, abs=1e-6)


def test_contact_bearing_is_nan_with_nothing_in_range():
    from evaluation.runs import contact_bearing_deg

    world = _world_with_pillar(8.0, 8.0, 0.2)
    assert math.isnan(contact_bearing_deg(world, 3.0, 5.0, 0.0, 0.0))
