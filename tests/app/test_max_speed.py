""""max" speed decoupled from drawing: a frame steps the session many times, the views and
panels show only the newest step, hidden panels skip it, and the timeline keeps every step.

Paced by an injected clock (each reading advances 1 ms, so a step costs ~2 ms of it): no
wall-clock time is measured."""

from __future__ import annotations

import math

import pytest

from app.controller import MAX_SPEED_FRAME_S


class SteppingClock:
    """A clock that advances `tick_s` on every reading (a step reads it about twice)."""

    def __init__(self, tick_s: float = 0.001) -> None:
        self.now_s = 1000.0
        self.tick_s = tick_s

    def __call__(self) -> float:
        self.now_s += self.tick_s
        return self.now_s


def _window_with_clock(main_window, load_bundled, qtbot, clock):
    from app.dock_layout import arrange_default

    window = main_window
    arrange_default(window, window.docks, "roomy")  # six live panels visible at once
    window.controller._clock = clock
    for binding in window.bindings.values():
        binding._clock = clock
    window.load_scenario(load_bundled("fig11_obstacle"))
    window.show()
    qtbot.waitExposed(window)
    return window


def test_a_max_speed_frame_runs_many_steps_and_every_panel_shows_the_newest(
        main_window, load_bundled, qtbot):
    clock = SteppingClock()
    window = _window_with_clock(main_window, load_bundled, qtbot, clock)
    c = window.controller
    shown = []
    c.sigStep.connect(lambda record: shown.append(record.index))
    c.set_speed(None)
    c.run()
    c.pause_timer()  # the test drives the frames itself
    visible = [name for name, b in window.bindings.items() if not b._hidden()]
    assert "MetricsPanel" in visible and "HistogramPanel" in visible
    updates_before = {name: window.bindings[name].updates for name in visible}
    for frame in range(1, 4):
        before = len(c.timeline)
        c._on_tick()
        stepped = len(c.timeline) - before
        # one frame period of stepping at ~2 ms a step: many steps, one emitted
        assert stepped >= 0.5 * MAX_SPEED_FRAME_S / 0.002, stepped
        assert shown[-1] == c.timeline.last_index and len(shown) == frame
        qtbot.wait(1)  # the frame is drawn: the event loop gets control
        latest = c.timeline.last_index
        # what the panels show is the session's newest step, not an older one
        assert window.bindings["MetricsPanel"].last_index == latest
        assert window.panels["MetricsPanel"].step_label.text() == str(latest)
        assert window.timeline_widget.label.text().startswith(f"step {latest + 1} / {latest + 1}")
        assert window.map_view.last_record.index == latest
        for name in visible:
            assert window.bindings[name].last_index == latest, name
    # each visible panel drew once a frame, not once a step
    for name in visible:
        assert window.bindings[name].updates - updates_before[name] == 3, name
    c.pause()
    # the timeline kept every step, in order, with its trace row
    assert c.timeline.indices == list(range(len(c.timeline)))
    assert c.timeline.trace.shape[0] == len(c.timeline)
    assert c.session.index == len(c.timeline)  # the session's step count: none missing
    # panels that keep a history got the steps no frame drew: a localisation error per step
    n = len(c.timeline)
    loc = window.panels["LocalizationPanel"]
    assert loc.fused_error.n == n and loc.dr_error.n == n
    records = c.timeline.records()
    expected = [math.hypot(r.telemetry.pose.x_m - r.true_pose.x_m,
                           r.telemetry.pose.y_m - r.true_pose.y_m) for r in records]
    assert loc.fused_error.v.tolist() == pytest.approx(expected)
    assert loc.fused_error.t.tolist() == pytest.approx([r.time_s for r in records])


def test_a_hidden_panel_is_not_drawn_at_max_speed_and_catches_up_when_shown(
        main_window, load_bundled, qtbot):
    clock = SteppingClock()
    window = _window_with_clock(main_window, load_bundled, qtbot, clock)
    c = window.controller
    network, sensors = window.docks["NetworkPanel"], window.docks["SensorsPanel"]
    if not window.tabifiedDockWidgets(network):
        window.tabifyDockWidget(network, sensors)
    network.raise_()
    qtbot.waitUntil(lambda: window.panels["SensorsPanel"].visibleRegion().isEmpty(), timeout=2000)
    hidden = window.bindings["SensorsPanel"]
    shown = window.bindings["NetworkPanel"]
    hidden_before, shown_before = hidden.updates, shown.updates
    c.set_speed(None)
    c.run()
    c.pause_timer()
    for _ in range(3):
        c._on_tick()
        qtbot.wait(1)
    c.pause()
    latest = c.timeline.last_index
    assert latest > 10
    assert hidden.updates == hidden_before and hidden.last_index is None
    assert shown.updates > shown_before and shown.last_index == latest
    sensors.raise_()
    qtbot.waitUntil(lambda: hidden.last_index == latest, timeout=2000)
    assert hidden.updates == hidden_before + 1  # one catch-up drawing, the newest step


def test_scrubbing_after_a_max_speed_run_shows_any_kept_step(main_window, load_bundled, qtbot):
    clock = SteppingClock()
    window = _window_with_clock(main_window, load_bundled, qtbot, clock)
    c = window.controller
    c.set_speed(None)
    c.run()
    c.pause_timer()
    c._on_tick()
    c._on_tick()
    c.pause()
    middle = c.timeline.last_index // 2
    window.timeline_widget.scrub_to(middle)
    qtbot.wait(1)
    assert window.map_view.last_record.index == middle
    assert window.panels["MetricsPanel"].step_label.text() == str(middle)
    assert "scrubbed" in window.timeline_widget.label.text()


def test_a_max_speed_tick_paints_its_frame_before_the_next_tick(main_window, load_bundled, qtbot):
    """A tick at "max" draws what it stepped before it returns, so back-to-back ticks (a
    slow frame) never update the panels twice for one painted frame."""
    from PySide6.QtCore import QEvent, QObject

    clock = SteppingClock()
    window = _window_with_clock(main_window, load_bundled, qtbot, clock)
    c = window.controller
    paints = {"map": 0, "histogram": 0}

    class PaintCounter(QObject):
        def __init__(self, key: str) -> None:
            super().__init__()
            self.key = key

        def eventFilter(self, _obj, event):  # noqa: N802 - Qt override
            if event.type() == QEvent.Type.Paint:
                paints[self.key] += 1
            return False

    counters = [PaintCounter("map"), PaintCounter("histogram")]
    window.map_view.viewport().installEventFilter(counters[0])
    window.panels["HistogramPanel"].chart.viewport().installEventFilter(counters[1])
    qtbot.wait(1)
    c.set_speed(None)
    c.run()
    c.pause_timer()  # the test drives the ticks itself, with no event loop between them
    for frame in range(1, 4):
        before = dict(paints)
        c._on_tick()
        assert paints["map"] > before["map"], frame  # painted inside the tick
        assert paints["histogram"] > before["histogram"], frame
        assert window.map_view.last_record.index == c.timeline.last_index
    c.pause()
    # at a set speed the tick leaves the painting to the event loop
    c.set_speed(10.0)
    c.run()
    c.pause_timer()
    before = dict(paints)
    c._on_tick()
    c._on_tick()
    assert paints == before
    c.pause()


class FrozenClock:
    """A clock that does not move: two frames come "at once" for the panels' rate limit."""

    def __init__(self) -> None:
        self.now_s = 1000.0

    def __call__(self) -> float:
        return self.now_s


def test_at_max_each_frame_updates_every_panel_at_once_while_10x_rate_limits(
        main_window, load_bundled, qtbot):
    # At "max" the controller sends one step per frame and paints it; a panel that deferred
    # it to its own timer was painted in a separate pass (1.7 paints of a view a frame).
    window = _window_with_clock(main_window, load_bundled, qtbot, SteppingClock())
    c = window.controller
    histogram = window.bindings["HistogramPanel"]
    histogram._clock = FrozenClock()  # the two frames come "at once" for its rate limit
    c.set_speed(None)
    c.run()
    c.pause_timer()  # the test drives the frames itself
    before = histogram.updates
    c._on_tick()
    c._on_tick()
    assert histogram.updates == before + 2  # each frame drawn in its own pass, at once
    assert histogram.last_index == c.timeline.last_index
    assert not histogram._timer.isActive()
    c.set_speed(10.0)
    c.run()
    c.pause_timer()
    shown = histogram.last_index
    c._last_tick_s = c._clock() - 1.0  # a second's worth of steps owed
    c._on_tick()
    # 10x: within PANEL_MIN_INTERVAL_S of the last update (frozen clock), so deferred
    assert c.timeline.last_index > shown
    assert histogram.last_index == shown and histogram._timer.isActive()
    c.pause()
    assert histogram.last_index == c.timeline.last_index  # the pause flushes it


def test_a_max_speed_frame_is_painted_in_one_repaint_pass_of_the_window(
        main_window, load_bundled, qtbot):
    """Each graphics scene dispatches the window's pending UpdateRequest as soon as it has
    processed its dirty items, so delivering the posted events in queue order repainted the
    window once per view; the FramePainter holds those back and repaints once, with every
    view and panel in that one pass."""
    from PySide6.QtCore import QEvent, QObject

    from app.frame_painter import deliver_frame

    window = _window_with_clock(main_window, load_bundled, qtbot, SteppingClock())
    c = window.controller
    log: list[str] = []

    class Recorder(QObject):
        def __init__(self, key: str) -> None:
            super().__init__()
            self.key = key

        def eventFilter(self, _obj, event):  # noqa: N802 - Qt override
            if event.type() in (QEvent.Type.UpdateRequest, QEvent.Type.Paint):
                log.append(f"{self.key}:{event.type().name}")
            return False

    # Filters run newest first: the FramePainter goes back on top, so the recorder sees only
    # the UpdateRequests that reach the window (the ones it did not hold back).
    painter = window.frame_painter
    window.removeEventFilter(painter)
    recorders = [Recorder("window"), Recorder("map"), Recorder("histogram")]
    window.installEventFilter(recorders[0])
    window.installEventFilter(painter)
    window.map_view.viewport().installEventFilter(recorders[1])
    window.panels["HistogramPanel"].chart.viewport().installEventFilter(recorders[2])
    qtbot.wait(1)
    c.set_speed(None)
    c.run()
    c.pause_timer()  # the test drives the ticks itself
    for _ in range(3):
        log.clear()
        passes = painter.passes
        c._on_tick()
        assert painter.passes == passes + 1
        assert log.count("window:UpdateRequest") == 1, log
        # both views painted, after the one repaint request, in the same pass
        first = log.index("window:UpdateRequest")
        assert "map:Paint" in log[first:] and "histogram:Paint" in log[first:], log
    # Delivering the posted events in order (the controller's default without a window): one
    # repaint pass per graphics view that changed (nothing held between frames either).
    c.paint_frame = deliver_frame
    painter.release()
    painter._hold_between_frames = lambda: False
    log.clear()
    c._on_tick()
    assert log.count("window:UpdateRequest") >= 3, log
    c.paint_frame = painter.paint
    c.pause()


def test_a_max_speed_run_in_the_event_loop_paints_the_newest_step_in_every_frame(
        main_window, load_bundled, qtbot):
    """The timer drives the run (interval 0 at "max": ticks back to back); at every paint of
    the map and of the histogram during the run, what they show is the newest step the
    session has made, and the timeline keeps all of them. The pacing clock is the injected
    one (~20 steps a frame), so the test does not depend on the machine's speed."""
    from PySide6.QtCore import QEvent, QObject

    window = _window_with_clock(main_window, load_bundled, qtbot, SteppingClock())
    c = window.controller
    histogram = window.bindings["HistogramPanel"]
    seen: list[tuple[str, int, int]] = []

    class Shown(QObject):
        def __init__(self, key: str, shown_index) -> None:
            super().__init__()
            self.key, self.shown_index = key, shown_index

        def eventFilter(self, _obj, event):  # noqa: N802 - Qt override
            if event.type() == QEvent.Type.Paint and c.state == "running":
                seen.append((self.key, self.shown_index(), c.timeline.last_index))
            return False

    filters = [Shown("map", lambda: window.map_view.last_record.index),
               Shown("histogram", lambda: histogram.last_index)]
    window.map_view.viewport().installEventFilter(filters[0])
    window.panels["HistogramPanel"].chart.viewport().installEventFilter(filters[1])
    c.set_speed(None)
    c.run()
    assert c._timer.interval() == 0
    qtbot.waitUntil(lambda: c.state == "finished", timeout=120_000)
    frames = [s for s in seen if s[0] == "map"]
    assert len(frames) >= 3, seen
    for key, shown, newest in seen:
        assert shown == newest, (key, shown, newest)
    assert c.timeline.indices == list(range(len(c.timeline)))
    assert c.timeline.last.done  # kept to the last step, none missing


def test_a_plot_whose_time_range_grows_is_painted_once_in_the_frames_pass(
        main_window, load_bundled, qtbot):
    """A localisation plot's time axis grows in 1-2-5 steps; pyqtgraph settles a new range in
    the scene's prepareForPaint. The FramePainter settles it before its one pass, so the plot
    is painted in that pass, with the new range, and not again once the event loop runs.
    (A new error range may widen the left axis's labels, which pyqtgraph finds out while
    painting them: such frames are left out.)"""
    from PySide6.QtCore import QEvent, QObject
    from PySide6.QtWidgets import QApplication

    window = _window_with_clock(main_window, load_bundled, qtbot, SteppingClock())
    c = window.controller
    panel = window.panels["LocalizationPanel"]
    plot = panel.position_plot
    paints: list[tuple[float, float]] = []

    class Recorder(QObject):
        def eventFilter(self, _obj, event):  # noqa: N802 - Qt override
            if event.type() == QEvent.Type.Paint:
                paints.append(tuple(plot.getViewBox().viewRange()[0]))
            return False

    recorder = Recorder()
    plot.viewport().installEventFilter(recorder)
    QApplication.processEvents()
    c.set_speed(None)
    c.run()
    c.pause_timer()  # the test drives the ticks itself
    grown = 0
    for _ in range(12):
        before = panel._ranges
        paints.clear()
        c._on_tick()
        in_pass = list(paints)
        QApplication.processEvents()
        QApplication.processEvents()
        after = panel._ranges
        if before is not None and after[0] != before[0] and after[1:] == before[1:]:
            grown += 1
            # painted once, already with the new time range (0 .. t_top, 2 % padding), and
            # not again after the frame
            assert len(in_pass) == 1 and paints == in_pass, (before, after, in_pass, paints)
            assert in_pass[0][1] == pytest.approx(after[0] * 1.02, rel=0.01)
        if c.state != "running":
            break
    assert grown >= 1  # fig11 passes 20 s of sim time in these frames, its errors in range
    c.pause()


def test_a_pause_at_max_shows_the_shown_steps_time_in_the_status_bar(
        main_window, load_bundled, qtbot):
    """The status bar's figures are rate-limited to four a second while running; a pause
    brings its time to the step the views show (it read 't = 0.0 s' after a short run)."""
    window = _window_with_clock(main_window, load_bundled, qtbot, SteppingClock())
    c = window.controller
    c.set_speed(None)
    c.run()
    c.pause_timer()  # the test drives the ticks itself
    c._on_tick()
    c._on_tick()
    c.pause()
    last = c.timeline.last
    assert last.index > 10
    assert window.status_time.text() == f"t = {last.end_time_s:.1f} s"
    assert window.status_outcome.text() == "paused"


def test_a_runs_start_at_max_repaints_the_toolbars_in_the_first_frames_pass(
        main_window, load_bundled, qtbot):
    """Starting a run disables the edit tools and the Run button; at "max" the event loop
    used to repaint them in a pass of its own before the first frame. Held, they are painted
    in that frame's one pass; a pause lets what is held go without a frame."""
    from PySide6.QtCore import QEvent, QObject

    window = _window_with_clock(main_window, load_bundled, qtbot, SteppingClock())
    c = window.controller
    painter = window.frame_painter
    tool_button = window.edit_toolbar.widgetForAction(next(iter(window.tool_actions.values())))
    paints: list[int] = []

    class PaintCounter(QObject):
        def eventFilter(self, _obj, event):  # noqa: N802 - Qt override
            if event.type() == QEvent.Type.Paint:
                paints.append(painter.passes)
            return False

    counter = PaintCounter()
    tool_button.installEventFilter(counter)
    c.set_speed(None)
    qtbot.wait(20)  # the window's first paints
    paints.clear()
    c.run()
    c.pause_timer()  # the test drives the ticks itself
    assert not tool_button.isEnabled()
    qtbot.wait(20)  # the event loop runs: it would have repainted the disabled tools here
    assert paints == [] and painter.holding_a_repaint
    passes = painter.passes
    c._on_tick()
    assert painter.passes == passes + 1 and not painter.holding_a_repaint
    assert paints == [passes + 1]  # painted once, in the frame's pass
    # A pause: no frame comes, the held repaint (the Run button enabled again) is let go.
    tool_button.update()  # something to repaint (the Run button is already disabled): held
    qtbot.wait(5)
    assert painter.holding_a_repaint
    c.pause()
    qtbot.waitUntil(lambda: not painter.holding_a_repaint, timeout=2000)
    assert tool_button.isEnabled() and paints[-1] == painter.passes
    tool_button.removeEventFilter(counter)


def test_at_a_set_speed_nothing_is_held_between_frames(main_window, load_bundled, qtbot):
    window = _window_with_clock(main_window, load_bundled, qtbot, SteppingClock())
    c = window.controller
    c.set_speed(10.0)
    c.run()
    c.pause_timer()
    qtbot.wait(20)
    assert not window.frame_painter.holding_a_repaint
    c.pause()
