"""MetricsAccumulator: every metric computed by hand from a few hand-made step records."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import pytest

from nav.types import AGPM_AVOID, AGPM_ESCAPE, AGPM_GOAL, Pose2D
from sim.metrics import METRIC_NAMES, MetricsAccumulator, RunMetrics


def _rec(t, true_xy, est_xy, *, trap_count=0, mode=AGPM_GOAL, collisions=0, outcome="running",
         clearance=None, human=None, path=None):
    tel = SimpleNamespace(pose=Pose2D(est_xy[0], est_xy[1], 0.0), trap_count=trap_count,
                          agpm_mode=mode)
    true = None if true_xy is None else Pose2D(true_xy[0], true_xy[1], 0.0)
    return SimpleNamespace(time_s=t, true_pose=true, telemetry=tel, collisions=collisions,
                           outcome=outcome, clearance_m=clearance, human_clearance_m=human,
                           path_length_m=path)


def test_metrics_by_hand():
    acc = MetricsAccumulator(robot_radius_m=0.2)
    acc.add(_rec(0.0, (0, 0), (0.3, 0.4), clearance=1.0, human=2.0, path=0.0))  # err 0.5
    acc.add(_rec(0.1, (1, 0), (1, 0), trap_count=1, mode=AGPM_AVOID, clearance=0.5,
                 human=0.7, path=1.0))  # err 0
    acc.add(_rec(0.2, (2, 0), (2, 1), trap_count=2, mode=AGPM_ESCAPE, clearance=0.3,
                 collisions=1, human=math.inf, path=2.0))  # err 1
    acc.add(_rec(0.3, (3, 0), (3, 0.2), trap_count=2, mode=AGPM_GOAL, clearance=0.8,
                 collisions=1, outcome="success", path=3.1))  # err 0.2
    m = acc.result()
    assert m.success and m.outcome == "success" and m.steps == 4
    assert m.time_s == 0.3
    assert m.path_length_m == 3.1
    assert m.collisions == 1
    assert m.min_clearance_m == pytest.approx(0.3 - 0.2)  # centre clearance minus radius
    assert m.min_human_clearance_m == pytest.approx(0.7 - 0.2)
    assert m.trap_detections == 2
    assert m.trap_escapes == 1
    assert m.localization_rms_m == pytest.approx(math.sqrt((0.25 + 0 + 1 + 0.04) / 4))
    assert m.final_position_error_m == pytest.approx(0.2)


def test_real_robot_records_without_truth():
    acc = MetricsAccumulator(robot_radius_m=0.2)
    acc.add(_rec(0.0, None, (0, 0)))
    acc.add(_rec(0.1, None, (3, 4)))
    acc.add(_rec(0.2, None, (3, 5), outcome="timeout"))
    m = acc.result()
    assert m.path_length_m == pytest.approx(6.0)  # chords of the estimate: 5 + 1
    assert math.isnan(m.localization_rms_m) and math.isnan(m.final_position_error_m)
    assert m.min_clearance_m == math.inf
    assert not m.success and m.outcome == "timeout"


def test_runmetrics_fields_and_json():
    assert tuple(f for f in RunMetrics.__dataclass_fields__)[:10] == METRIC_NAMES
    m = MetricsAccumulator(0.2).result()
    text = json.dumps(m.to_json_dict(), allow_nan=False)  # strict JSON: inf/nan -> null
    assert json.loads(text)["min_clearance_m"] is None
    assert set(m.to_dict()) == set(METRIC_NAMES) | {"outcome", "steps"}
