"""SessionController: run control, pacing, parameters, errors (real Simulation underneath)."""

from __future__ import annotations

import math

import pytest

from app.controller import ControllerError, SessionController
from app.resources import scenario_path
from sim.scenario_file import load_scenario


class FakeClock:
    """A clock the test advances by hand (no sleeping)."""

    def __init__(self) -> None:
        self.now_s = 100.0

    def __call__(self) -> float:
        return self.now_s


@pytest.fixture
def controller(qtbot):
    clock = FakeClock()
    c = SessionController(clock=clock)
    c.clock = clock
    c.load_scenario(load_scenario(scenario_path("fig11_obstacle")))
    yield c
    c.shutdown()


def test_step_emits_the_record_and_moves_the_robot(controller, qtbot):
    start = controller.scenario.start
    with qtbot.waitSignal(controller.sigStep, timeout=1000) as blocker:
        first = controller.step()
    assert blocker.args[0] is first
    assert first.index == 0
    assert controller.state == "paused"
    for _ in range(19):
        record = controller.step()
    assert record.index == 19
    assert record.time_s == pytest.approx(19 * controller.scenario.sim.control_dt_s)
    moved = math.hypot(record.true_pose.x_m - start.x_m, record.true_pose.y_m - start.y_m)
    assert moved > 0.1  # 2 s of driving toward the goal
    assert len(controller.timeline) == 20


def test_reset_clears_the_timeline_and_returns_to_idle(controller, qtbot):
    for _ in range(5):
        controller.step()
    with qtbot.waitSignal(controller.sigReset, timeout=1000) as blocker:
        controller.reset()
    assert blocker.args[0] is controller.scenario
    assert controller.state == "idle"
    assert len(controller.timeline) == 0
    assert controller.step().index == 0


def test_same_seed_same_run_other_seed_other_run(controller):
    poses = []
    for seed in (3, 3, 4):
        controller.reset(seed=seed)
        for _ in range(15):
            record = controller.step()
        poses.append((record.true_pose.x_m, record.true_pose.y_m))
    assert poses[0] == poses[1]
    assert poses[0] != poses[2]


def test_pacing_runs_speed_times_real_time_in_one_tick(controller):
    """At 2x and 0.1 s per step, one real second owes 20 steps; they run in one tick and only
    the newest is emitted (the views redraw once per frame)."""
    emitted = []
    controller.sigStep.connect(emitted.append)
    controller.set_speed(2.0)
    controller.run()
    controller._on_tick()  # first tick starts moving at once: one step
    assert len(controller.timeline) == 1
    controller.clock.now_s += 1.0
    controller._on_tick()
    assert len(controller.timeline) == 1 + 20
    assert [r.index for r in emitted] == [0, 20]
    stats = controller.stats()  # 20 steps of 0.1 s in 1 real second
    assert stats["step_rate_hz"] == pytest.approx(20.0)
    assert stats["real_time_factor"] == pytest.approx(2.0)
    # 21 steps (0..20) of 0.1 s: the clock after the last one's move, as the metrics count it
    assert stats["sim_time_s"] == pytest.approx(2.1)
    controller.pause()
    assert controller.state == "paused"


def run_at_max_on_a_ticking_clock(controller) -> dict[str, float]:
    """Give the controller a clock whose every reading advances 2 ms (a step at "max" reads
    it once, for the tick's deadline: a step costs 2 ms), run it at "max" and take the first
    tick; returns the clock ({"now": s}), which a test advances by the time a frame spends
    drawing."""
    clock = {"now": 100.0}

    def read() -> float:
        clock["now"] += 0.002
        return clock["now"]

    controller._clock = read
    controller.set_speed(None)
    controller.run()
    controller._on_tick()
    return clock


def test_max_speed_steps_for_a_frame_period_less_the_drawing_time(controller):
    """speed None = as fast as possible: a tick steps for one frame period (1/26 s) less the
    smoothed time the last frame spent drawing, so the views keep their refresh rate."""
    from app.controller import MAX_SPEED_FRAME_S

    clock = run_at_max_on_a_ticking_clock(controller)
    first = len(controller.timeline)
    # No drawing measured yet: the whole 38.5 ms frame steps, 2 ms a step -> 19 or 20 steps.
    assert first == pytest.approx(MAX_SPEED_FRAME_S / 0.002, abs=1.0)
    clock["now"] += 0.050  # the frame took 50 ms to draw
    controller._on_tick()
    second = len(controller.timeline) - first
    # overhead = 0.3 * (50 ms + the readings since the loop ended, two: 4 ms) = ~16.2 ms:
    # (38.5 - 16.2) ms / 2 ms = ~11 steps
    assert second == pytest.approx((MAX_SPEED_FRAME_S - 0.3 * 0.054) / 0.002, abs=1.5)
    # A machine that draws for 200 ms a frame: the smoothed overhead climbs toward 200 ms and
    # stepping gets MIN_STEPPING_SHARE_OF_DRAWING (0.2) of it instead of the 4 ms floor.
    from app.controller import MIN_STEPPING_SHARE_OF_DRAWING

    assert MIN_STEPPING_SHARE_OF_DRAWING == 0.2
    overhead = controller._frame_overhead_s
    for _ in range(3):
        clock["now"] += 0.200
        overhead = 0.7 * overhead + 0.3 * 0.204
        before = len(controller.timeline)
        controller._on_tick()
    assert overhead > 0.13
    assert len(controller.timeline) - before == pytest.approx(0.2 * overhead / 0.002, abs=2)
    controller.pause()


def test_max_speed_holds_the_frame_period_when_drawing_takes_most_of_it(controller):
    """28 ms of drawing a frame: stepping gets the 38.5 - 28 = 10.5 ms left of the 1/26 s
    period (5 steps of 2 ms), so the frame rate holds 26/s; the old rule gave stepping 0.6 x
    28 = 16.8 ms and the frames came every 45 ms (22/s)."""
    from app.controller import MAX_SPEED_FRAME_S

    clock = run_at_max_on_a_ticking_clock(controller)
    controller._frame_overhead_s = 0.028  # the smoothed drawing of the frames before
    for _ in range(4):
        before = len(controller.timeline)
        clock["now"] += 0.024  # this frame's drawing (with the two readings after the loop: 28 ms)
        controller._on_tick()
        stepped = len(controller.timeline) - before
        drawing = controller._frame_overhead_s
        assert drawing == pytest.approx(0.028, abs=0.0015)
        # (38.5 - 28) ms / 2 ms a step = ~5 steps (the step that crosses the budget ends it);
        # the old rule's 0.6 x 28 ms would be 8 or 9
        assert stepped == pytest.approx((MAX_SPEED_FRAME_S - drawing) / 0.002, abs=1.0)
        assert stepped <= 6
    controller.pause()


def test_max_speed_ticks_come_back_to_back_and_a_set_speed_at_60_per_second(controller):
    """At "max" a tick is a whole frame (its budget paces it): the timer does not wait 16 ms
    before a run's first frame or between frames; a set speed ticks every 16 ms."""
    from app.controller import TICK_INTERVAL_MS

    controller.set_speed(None)
    controller.run()
    assert controller._timer.interval() == 0 and controller._timer.isActive()
    controller.pause()
    controller.set_speed(10.0)
    assert controller._timer.interval() == TICK_INTERVAL_MS == 16
    controller.run()
    assert controller._timer.interval() == 16
    controller.pause()


def test_bad_speed_and_seed_are_refused_with_the_field_named(controller):
    with pytest.raises(ControllerError, match="speed"):
        controller.set_speed(float("nan"))
    with pytest.raises(ControllerError, match="speed"):
        controller.set_speed(-1.0)
    with pytest.raises(ControllerError, match="seed"):
        controller.set_seed(-2)
    assert controller.speed == 1.0 and controller.seed == 0


def test_parameters_reach_the_navigator(controller):
    nav = controller.scenario.nav.replace_in("vfh", threshold=321.0)
    nav = nav.replace_in("steering", collision_radius_m=1.3)
    assert controller.set_parameters(nav, controller.scenario.sim)
    record = controller.step()
    assert record.telemetry.pod_threshold == pytest.approx(321.0)
    assert record.telemetry.collision_radius_m == pytest.approx(1.3)
    assert controller.modified


def test_invalid_parameters_are_reported_and_change_nothing(controller, qtbot):
    bad = controller.scenario.nav.replace_in("vfh", threshold=float("nan"))
    before = controller.scenario.nav
    with qtbot.waitSignal(controller.sigError, timeout=1000) as blocker:
        assert not controller.set_parameters(bad, controller.scenario.sim)
    assert "threshold" in blocker.args[0]
    assert controller.scenario.nav is before


@pytest.mark.parametrize("method_params, message", [
    ({"nope": None}, "method_params.nope: unknown method 'nope'"),
    ({"vfh": None}, "method_params.vfh: vfh has no parameters of its own"),
    ({"paper": 3}, "method_params.paper: must be a PaperParams, got int"),
    ("paper", "method_params: must be a dict of method name -> parameters"),
])
def test_bad_method_parameters_are_refused_naming_the_path(controller, qtbot, method_params,
                                                           message):
    before = dict(controller.scenario.method_params)
    with qtbot.waitSignal(controller.sigError, timeout=1000) as blocker:
        assert not controller.set_parameters(controller.scenario.nav, controller.scenario.sim,
                                             method_params)
    assert message in blocker.args[0]
    assert controller.scenario.method_params == before


def test_an_invalid_method_set_is_refused_by_its_validate(controller, qtbot):
    import dataclasses

    from nav.methods.human_brake import PaperParams

    bad = PaperParams()
    bad = dataclasses.replace(bad, human_speed=dataclasses.replace(bad.human_speed,
                                                                   hold_s=-1.0))
    with qtbot.waitSignal(controller.sigError, timeout=1000) as blocker:
        assert not controller.set_parameters(controller.scenario.nav, controller.scenario.sim,
                                             {"paper": bad})
    assert "method_params.paper: human_speed.hold_s: must be" in blocker.args[0]
    assert "paper" not in controller.scenario.method_params


def test_a_failing_session_step_is_reported_and_pauses(qtbot):
    class Broken:
        done = False

        def step(self):
            raise RuntimeError("sensor model exploded")

        def metrics(self):
            return None

    c = SessionController(simulation_factory=lambda *a, **k: Broken())
    c.load_scenario(load_scenario(scenario_path("fig11_obstacle")))
    with qtbot.waitSignal(c.sigError, timeout=1000) as blocker:
        assert c.step() is None
    assert "sensor model exploded" in blocker.args[0]
    assert c.state == "paused"
    c.shutdown()


def test_bad_weights_file_keeps_the_old_network(controller, qtbot, tmp_path):
    bad = tmp_path / "weights.npz"
    bad.write_bytes(b"not a zip file")
    old = controller.network
    with qtbot.waitSignal(controller.sigError, timeout=1000) as blocker:
        assert not controller.load_network(str(bad))
    assert "weights" in blocker.args[0]
    assert controller.network is old


def test_finished_run_reports_metrics(controller, qtbot):
    controller.scenario.time_limit_s = 0.5  # 5 steps, then timeout
    controller.reset()
    received = []
    controller.sigMetrics.connect(received.append)
    for _ in range(10):
        controller.step()
    assert controller.state == "finished"
    assert controller.timeline.last.outcome == "timeout"
    assert len(controller.timeline) == 5
    assert received[-1] is controller.last_metrics
    assert received[-1].success is False
    assert controller.step() is None  # nothing more to run


def test_max_speed_measures_the_drawing_of_runs_that_end_in_their_first_tick(controller):
    """Runs of 10 steps at 2 ms a step end in the first tick of the 38.5 ms budget: no next
    tick measured the frame's drawing (here 20 ms, in the tick's paint pass), so every tick
    stepped for the whole period and the drawing came on top. The tick that ends a run now
    measures it itself: the next runs' ticks leave it room, and a run takes two frames."""
    from dataclasses import replace

    from app.controller import MAX_SPEED_FRAME_S

    controller.load_scenario(replace(controller.scenario, time_limit_s=1.0))  # 10 steps
    clock = run_at_max_on_a_ticking_clock(controller)  # the first run, drawn in no time
    assert controller.state == "finished" and len(controller.timeline) == 10
    assert controller._frame_overhead_s < 0.002

    def draw() -> None:
        clock["now"] += 0.020

    controller.paint_frame = draw
    ticks_per_run = []
    for _ in range(6):
        controller.reset()
        controller.run()
        ticks = 0
        while controller.state == "running":
            budget_s = controller._max_speed_budget_s(clock["now"])
            before = len(controller.timeline)
            controller._on_tick()
            ticks += 1
            # a tick steps for its budget (the step that crosses it ends the tick)
            assert len(controller.timeline) - before <= budget_s / 0.002 + 1
        ticks_per_run.append(ticks)
    # each run's last tick measured its frame: the paint's 20 ms and the stats' readings
    assert 0.020 < controller._frame_overhead_s < 0.030
    assert ticks_per_run[0] == 1 and ticks_per_run[-1] == 2
    assert controller._max_speed_budget_s(clock["now"]) < MAX_SPEED_FRAME_S - 0.020
