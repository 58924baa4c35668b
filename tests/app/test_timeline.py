"""TimelineStore: bounded memory, scrub lookup, trace rows; the TimelineWidget scrubs the window."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.timeline_store import TRACE_COLUMNS, TimelineStore, trace_row
from nav.types import MotionCommand, NavTelemetry, Pose2D, SensorFrame
from sim.engine import StepRecord


def make_record(index: int, dt_s: float = 0.1) -> StepRecord:
    """A StepRecord whose numbers follow from its index: x = index / 10 m, y = 2x, heading 0.1 rad."""
    x = index / 10.0
    tel = NavTelemetry(
        time_s=index * dt_s, method="paper", fusion="ekf",
        pose=Pose2D(x + 0.01, 2 * x, 0.1), pose_covariance=np.eye(3) * 0.01,
        dead_reckoning_pose=Pose2D(x + 0.05, 2 * x, 0.1),
        gps_fix=None, gps_residual_m=None, gps_status="none", compass_used=False,
        grid_window=np.full((33, 33), 3.0), grid_window_origin_m=(x - 1.6, 2 * x - 1.6),
        grid_cell_m=0.1, pod=np.zeros(72), spod=np.zeros(72), pod_threshold=500.0,
        pod_binary=np.zeros(72, bool), sector_bits=np.zeros(8), human_bits=np.zeros(2),
        nn_inputs=np.zeros(10), nn_hidden=np.zeros(5), nn_outputs=np.zeros(8), nn_choice=-1,
        correction_rad=0.0, theta_target_rad=0.2, theta_steer_rad=0.2,
        collision_radius_m=0.8, nearest_obstacle_m=math.inf, agpm_mode="goal",
        goal=(9.0, 9.0), active_goal=(9.0, 9.0), virtual_goal=None, trap_point=None,
        trap_count=0, direction_error_accum_rad=0.0,
        command=MotionCommand(0.3, 0.5, 0.4, 0.6667), goal_reached=False)
    frame = SensorFrame(time_s=index * dt_s, ticks_left=0, ticks_right=0,
                        sonar_range_m=(math.inf,) * 8, ir_range_m=(math.inf,) * 8)
    return StepRecord(index=index, time_s=index * dt_s, true_pose=Pose2D(x, 2 * x, 0.1),
                      frame=frame, command=tel.command, telemetry=tel,
                      human_positions=np.zeros((0, 2)), collided=False, collisions=0,
                      outcome="running", done=False)


def test_trace_row_holds_the_record_numbers():
    row = trace_row(make_record(20))
    col = {name: i for i, name in enumerate(TRACE_COLUMNS)}
    assert row[col["index"]] == 20
    assert row[col["time_s"]] == pytest.approx(2.0)
    assert row[col["true_x_m"]] == pytest.approx(2.0)
    assert row[col["true_y_m"]] == pytest.approx(4.0)
    assert row[col["est_x_m"]] == pytest.approx(2.01)
    assert row[col["dr_x_m"]] == pytest.approx(2.05)
    assert row[col["v_m_s"]] == pytest.approx(0.4)
    assert row[col["nn_choice"]] == -1
    assert math.isinf(row[col["nearest_obstacle_m"]])


def test_store_keeps_every_record_below_the_cap_and_strips_old_heavy_arrays():
    store = TimelineStore(max_records=100, full_records=10, max_trace_rows=1000)
    for i in range(50):
        store.append(make_record(i))
    assert len(store) == 50
    assert store.indices == list(range(50))
    # The newest 10 keep their 33x33 window; the 40 older ones lost it.
    assert store.record_at(49).telemetry.grid_window.shape == (33, 33)
    assert store.record_at(40).telemetry.grid_window.shape == (33, 33)
    assert store.record_at(39).telemetry.grid_window.shape == (0, 0)
    # ...but kept everything else.
    assert store.record_at(5).telemetry.pose.x_m == pytest.approx(0.51)
    assert store.trace.shape == (50, len(TRACE_COLUMNS))


def test_store_is_bounded_by_decimating_the_older_half():
    store = TimelineStore(max_records=20, full_records=5, max_trace_rows=30)
    for i in range(200):
        store.append(make_record(i))
    assert len(store) <= 20
    assert store.last_index == 199
    assert store.first_index == 0  # the start of the run survives decimation
    indices = store.indices
    assert indices == sorted(indices)
    # The newest steps are kept one by one; scrubbing to a dropped step shows the one before.
    assert indices[-5:] == [195, 196, 197, 198, 199]
    dropped = next(i for i in range(200) if i not in indices)
    assert store.record_at(dropped).index == max(i for i in indices if i < dropped)
    trace = store.trace
    assert trace.shape[0] <= 30
    assert trace[-1, 0] == 199 and trace[0, 0] == 0
    assert np.all(np.diff(trace[:, 0]) > 0)


def test_store_rejects_out_of_order_and_bad_caps():
    store = TimelineStore()
    store.append(make_record(3))
    with pytest.raises(ValueError, match="record.index"):
        store.append(make_record(3))
    with pytest.raises(ValueError, match="max_records"):
        TimelineStore(max_records=1)
    with pytest.raises(IndexError):
        TimelineStore().record_at(0)


def test_trace_upto_cuts_at_the_scrubbed_step():
    store = TimelineStore()
    for i in range(10):
        store.append(make_record(i))
    assert store.trace_upto(4).shape[0] == 5
    assert store.trace_upto(4)[-1, store.column("true_x_m")] == pytest.approx(0.4)


def test_scrub_shows_the_earlier_step_on_map_and_panels(main_window, qtbot, load_bundled):
    window = main_window
    window.load_scenario(load_bundled("default"))
    controller = window.controller
    for _ in range(30):
        controller.step()
    live = controller.timeline.last
    assert live.index == 29
    with qtbot.waitSignal(controller.sigStep, timeout=2000) as blocker:
        window.timeline_widget.scrub_to(10)
    shown = blocker.args[0]
    assert shown.index == 10
    assert controller.viewing_index == 10
    assert window.map_view.last_record.index == 10
    for name, binding in window.bindings.items():
        if callable(getattr(binding.panel, "set_step", None)):
            assert binding.last_index == 10, name
    # The map's robot is at step 10's true pose, not the live one, and the trail stops there.
    x, y = window.map_view.robot_true_item.getData()
    pose10 = controller.timeline.record_at(10).true_pose
    # The last two points are the heading line from the robot's centre to its nose.
    assert (x[-2], y[-2]) == pytest.approx((pose10.x_m, pose10.y_m))
    assert (x[-2], y[-2]) != pytest.approx((live.true_pose.x_m, live.true_pose.y_m))
    tx, _ = window.map_view.trail_true.getData()
    assert len(tx) == 11
    assert "scrubbed" in window.timeline_widget.label.text()
    controller.go_live()
    assert window.map_view.last_record.index == 29
