"""GUI benchmarks (offscreen): the real-time factor at "max" with every panel refreshed, the
CPU of drawing one frame against one step, a 100,000-obstacle world's load and frame time, the Training panel against `fusionnav train`,
frames per second with all panels live at 10x, and the redraw time of a 1,000-obstacle map
while one obstacle is dragged.

    QT_QPA_PLATFORM=offscreen .venv/bin/python -m benchmarks.bench_gui [--quick]
        [--screenshot docs/screenshot-main-window.png]

Targets (DESIGN.md section 6, issue 12): >= 500x real time at "max" with all panels refreshed
>= 25 times a second; 100,000 obstacles: load <= 2 s, <= 40 ms a frame at 1x; training in the
panel within 1.5x of `fusionnav train`; >= 30 frames/s at 10x; <= 16 ms per drag redraw.
Each figure is printed with a reference measured in the same run (the core headless, the
default scenario's frame, the training function called directly, rebuilding the whole
obstacle batch on every drag move).
"""

from __future__ import annotations

import os
import statistics
import sys
import time

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np  # noqa: E402


def _app():
    import pyqtgraph as pg
    from PySide6.QtWidgets import QApplication

    app = QApplication.instance() or QApplication([])
    # Antialiasing costs a third of the frame rate at 10x (measured: 24 vs 32 frames/s offscreen,
    # benchmarks/bench_gui.py); the live views favour the rate, evaluation figures keep it.
    pg.setConfigOptions(antialias=False)
    return app


def _window():
    from app.dialogs import ScriptedDialogs
    from app.dock_layout import arrange_default
    from app.main_window import MainWindow
    from app.resources import default_scenario_path
    from sim.scenario_file import load_scenario

    window = MainWindow(dialogs=ScriptedDialogs(), recovery_file=os.devnull + ".fusionnav",
                        autosave_interval_ms=0)
    # The layout of a 1920x1080 screen, where all six live panels are visible at once (on a
    # short screen some share tabs, and a panel behind a tab is not redrawn).
    arrange_default(window, window.docks, "roomy")
    window.resize(1600, 1000)
    window.load_scenario(load_scenario(default_scenario_path()))
    window.show()
    return window


def bench_fps(seconds: float) -> tuple[float, float, int, float]:
    """Run the default scenario at 10x with every panel docked; count paints of the map.

    Returns (map frames per second, median frame interval [ms], steps run, panel refreshes
    per second (PanelBinding rate-limits panels to 10 Hz while running))."""
    from PySide6.QtCore import QEvent, QEventLoop, QObject, QTimer

    app = _app()
    window = _window()
    paints: list[float] = []

    class PaintCounter(QObject):
        def eventFilter(self, obj, event):  # noqa: N802 - Qt override
            if event.type() == QEvent.Type.Paint:
                paints.append(time.perf_counter())
            return False

    counter = PaintCounter()
    window.map_view.viewport().installEventFilter(counter)
    app.processEvents()
    window.controller.set_speed(10.0)
    updates0 = {name: b.updates for name, b in window.bindings.items()}
    loop = QEventLoop()
    # Measure while the run runs: the default scenario reaches its goal in about 26 s of sim
    # time (2.6 s at 10x), after which nothing is painted; counting that idle time would
    # understate the frame rate. So the window closes at `seconds` or when the run finishes.
    window.controller.sigRunStateChanged.connect(
        lambda state: loop.quit() if state != "running" else None)
    QTimer.singleShot(int(seconds * 1000), loop.quit)
    t0 = time.perf_counter()
    window.controller.run()
    loop.exec()
    elapsed = time.perf_counter() - t0
    window.controller.pause()
    steps = len(window.controller.timeline)
    panel_hz = min(b.updates - updates0[name] for name, b in window.bindings.items()
                   if name in ("HistogramPanel", "NetworkPanel", "SensorsPanel")) / elapsed
    paints_in = [t for t in paints if t >= t0]
    intervals = np.diff(paints_in) * 1000.0
    window.controller.modified = False
    window.cleanup()
    window.close()
    median_ms = float(np.median(intervals)) if intervals.size else float("inf")
    return len(paints_in) / elapsed, median_ms, steps, panel_hz


LIVE_PANELS = ("HistogramPanel", "NetworkPanel", "SensorsPanel", "AgpmPanel",
               "LocalizationPanel", "MetricsPanel")


def live_views(window) -> dict[str, object]:
    """The window's pyqtgraph views by name: "map" and "<Panel>.<attribute>" for each plot
    of a live panel."""
    from pyqtgraph import GraphicsView

    views: dict[str, object] = {"map": window.map_view}
    for name in LIVE_PANELS:
        panel = window.panels.get(name)
        for attribute, value in vars(panel or object()).items():
            if isinstance(value, GraphicsView):
                views[f"{name}.{attribute}"] = value
    return views


def _paint_timer(view, times: list[float]):
    """An event filter on `view`'s viewport that paints it itself, timed: each paint's CPU
    seconds (this thread's: other processes on a loaded machine do not count) are appended
    to `times` (the view's own paint, without the rest of the window)."""
    from PySide6.QtCore import QEvent, QObject

    class PaintTimer(QObject):
        def eventFilter(self, obj, event):  # noqa: N802 - Qt override
            if event.type() != QEvent.Type.Paint:
                return False
            t0 = time.thread_time()
            view.viewportEvent(event)
            times.append(time.thread_time() - t0)
            return True

    timer = PaintTimer(view)
    view.viewport().installEventFilter(timer)
    return timer


def bench_max(seconds: float) -> dict[str, object]:
    """Run default.json at "max" again and again (reset on each finish) with every panel docked.

    Returns the real-time factor while running (sim seconds / wall seconds from the start of
    a run to the drawing of its last frame; the resets between runs, with the drawing of the
    reset views, are left out and reported apart), the slowest live panel's refreshes per
    running second, map frames per running second, the share of running time spent stepping, each view's paint
    and each panel's update CPU time per frame, and the headless reference: the same
    scenario stepped by sim.engine.Simulation alone, in the same process.
    """
    import gc

    from pyqtgraph.util.garbage_collector import GarbageCollector
    from PySide6.QtCore import QEventLoop, QTimer

    from sim.engine import Simulation

    app = _app()
    # Python's garbage collection as app.main sets it: automatic collection off, collected on
    # a 1 s timer in the GUI thread (the figure is what the app gives; with automatic
    # collection the records a run makes trigger passes over the window's and timeline's heap)
    gc_was_enabled = gc.isenabled()
    collector = GarbageCollector(interval=1.0)
    window = _window()
    c = window.controller
    c.step()  # compile/warm the kernels before timing
    c.reset()
    paint_times = {name: [] for name in live_views(window)}
    timers = [_paint_timer(view, paint_times[name]) for name, view in live_views(window).items()]
    app.processEvents()
    c.set_speed(None)
    # Where a frame's time goes: the controller's tick (stepping, the sigStep fan-out to the
    # views and panels, the one repaint pass), each timed in wall seconds.
    frame_parts = {"tick_s": 0.0, "paint_pass_s": 0.0, "ticks": 0}
    paint_pass = c.paint_frame

    def timed_paint_pass() -> None:
        t0 = time.perf_counter()
        paint_pass()
        frame_parts["paint_pass_s"] += time.perf_counter() - t0

    c.paint_frame = timed_paint_pass
    tick = c._on_tick
    c._timer.timeout.disconnect(tick)

    def timed_tick() -> None:
        t0 = time.perf_counter()
        tick()
        frame_parts["tick_s"] += time.perf_counter() - t0
        frame_parts["ticks"] += 1

    c._timer.timeout.connect(timed_tick)
    run_wall = {"running_s": 0.0, "reset_s": 0.0, "sim_s": 0.0, "runs": 0, "steps": 0,
                "started": 0.0}
    # This thread's CPU while running, and the part of it in the session's steps: the rest
    # is the drawing's CPU (a figure the load of other processes does not move as much).
    run_cpu = {"running_s": 0.0, "steps_s": 0.0, "started": 0.0}

    def time_the_steps(session) -> None:
        step = session.step

        def timed_step():
            t0 = time.thread_time()
            try:
                return step()
            finally:
                run_cpu["steps_s"] += time.thread_time() - t0

        session.step = timed_step
    loop = QEventLoop()
    t_end = time.perf_counter() + seconds
    counted: dict[str, float] = {}

    def snapshot() -> dict[str, float]:
        state = {f"paints:{n}": len(t) for n, t in paint_times.items()}
        state.update({f"paint_s:{n}": sum(t) for n, t in paint_times.items()})
        state.update({f"updates:{n}": b.updates for n, b in window.bindings.items()})
        state.update({f"update_s:{n}": b.update_cpu_s for n, b in window.bindings.items()})
        state["stepping_s"] = c.stepping_time_s
        state["tick_s"] = frame_parts["tick_s"]
        state["paint_pass_s"] = frame_parts["paint_pass_s"]
        return state

    def on_state(state: str) -> None:
        now = time.perf_counter()
        if state == "running":
            run_wall["started"] = now
            time_the_steps(c.session)
            run_cpu["started"] = time.thread_time()
            counted["start"] = snapshot()  # what the reset drew is not the run's
            return
        if state == "finished":
            # The run's last frame (its final step, drawn by the same tick) is one of its
            # refreshes: it is counted once the tick has drawn it.
            QTimer.singleShot(0, finish)

    def finish() -> None:
        now = time.perf_counter()
        run_wall["running_s"] += now - run_wall["started"]
        run_cpu["running_s"] += time.thread_time() - run_cpu["started"]
        run_wall["sim_s"] += c.timeline.last.time_s
        run_wall["steps"] += len(c.timeline)
        run_wall["runs"] += 1
        end = snapshot()
        for key, value in end.items():
            counted[key] = counted.get(key, 0.0) + value - counted["start"][key]
        if now >= t_end:
            loop.quit()
            return
        QTimer.singleShot(0, restart)

    def restart() -> None:
        t0 = time.perf_counter()
        c.reset()
        app.processEvents()  # the views draw the reset (cleared panels, the map's static layer)
        run_wall["reset_s"] += time.perf_counter() - t0
        c.run()

    c.sigRunStateChanged.connect(on_state)
    t0 = time.perf_counter()
    c.run()
    loop.exec()
    elapsed = time.perf_counter() - t0
    c.sigRunStateChanged.disconnect(on_state)
    running = max(run_wall["running_s"], 1e-9)
    frames = max(counted.get("updates:MetricsPanel", 0.0), 1.0)
    panel_hz = min(counted.get(f"updates:{n}", 0.0) for n in LIVE_PANELS
                   if n in window.bindings) / running
    view_ms = {n: 1000.0 * counted.get(f"paint_s:{n}", 0.0) / frames for n in paint_times}
    view_paints = {n: counted.get(f"paints:{n}", 0.0) / frames for n in paint_times}
    panel_ms = {n: 1000.0 * counted.get(f"update_s:{n}", 0.0) / frames for n in window.bindings
                if counted.get(f"updates:{n}", 0.0)}
    map_ms = sorted(paint_times["map"])
    c._timer.timeout.disconnect(timed_tick)
    c._timer.timeout.connect(tick)
    c.paint_frame = paint_pass
    for timer in timers:
        timer.parent().viewport().removeEventFilter(timer)
    c.modified = False
    window.cleanup()
    window.close()
    collector.timer.stop()
    if gc_was_enabled:
        gc.enable()
    # Headless reference: the same scenario, the same seed, no GUI.
    from app.resources import default_scenario_path
    from sim.scenario_file import load_scenario

    scenario = load_scenario(default_scenario_path())
    sim_s = 0.0
    headless = {"steps": 0, "cpu_s": 0.0}
    h0 = time.perf_counter()
    while time.perf_counter() - h0 < min(seconds, 2.0):
        sim = Simulation(scenario, seed=0)
        c0 = time.thread_time()
        sim.run()
        headless["cpu_s"] += time.thread_time() - c0
        headless["steps"] += sim.index
        sim_s += sim.metrics().time_s
    headless_rtf = sim_s / (time.perf_counter() - h0)
    rtf = run_wall["sim_s"] / running
    return {"rtf": rtf, "runs": run_wall["runs"],
            # frames a run: with a run's stepping S and a frame's drawing d, a run lasts
            # S + frames * d, and a frame comes at most every MAX_SPEED_FRAME_S
            "frames_per_run": frames / max(run_wall["runs"], 1),
            "steps_per_run": run_wall["steps"] / max(run_wall["runs"], 1),
            "reset_ms": 1000.0 * run_wall["reset_s"] / max(run_wall["runs"], 1),
            "overall_rtf": run_wall["sim_s"] / elapsed, "panel_hz": panel_hz,
            "map_hz": counted.get("paints:map", 0.0) / running, "headless_rtf": headless_rtf,
            "headless_fraction": rtf / headless_rtf,
            "stepping_share": counted.get("stepping_s", 0.0) / running,
            # CPU a step between frames against the same steps headless: what the frames'
            # drawing costs the steps after it (their data evicted from the caches)
            "step_cpu_us": 1e6 * run_cpu["steps_s"] / max(run_wall["steps"], 1),
            "headless_step_cpu_us": 1e6 * headless["cpu_s"] / max(headless["steps"], 1),
            "frame_ms": 1000.0 * running / frames, "view_ms": view_ms, "view_paints": view_paints,
            # this thread's CPU a frame while running, less the session's steps: the drawing
            # (updates, paint pass, the event loop's other passes and timers)
            "drawing_cpu_ms": 1000.0 * (run_cpu["running_s"] - run_cpu["steps_s"]) / frames,
            # per frame, wall: stepping; the tick's fan-out to the views and panels (its
            # time less the stepping and the paint pass); the one repaint pass; and the rest
            # of the frame, outside the tick (the event loop: timers, other events)
            "frame_parts_ms": {
                "stepping": 1000.0 * counted.get("stepping_s", 0.0) / frames,
                "updates": 1000.0 * (counted.get("tick_s", 0.0) - counted.get("stepping_s", 0.0)
                                     - counted.get("paint_pass_s", 0.0)) / frames,
                "paint pass": 1000.0 * counted.get("paint_pass_s", 0.0) / frames,
                "outside the tick": 1000.0 * (running - counted.get("tick_s", 0.0)) / frames},
            "panel_ms": panel_ms,
            "map_paint_median_ms": 1000.0 * statistics.median(map_ms) if map_ms else 0.0}


def bench_frame_cpu(every: int = 5) -> dict[str, object]:
    """CPU (this thread's) of drawing one frame, and of one step, without the event loop's
    timing or other processes in the way: default.json is stepped to its end (CPU per step,
    the reference), then every `every`-th step is shown as a frame at "max" shows it (the
    controller's sigStep: each panel, the map, the timeline; the panels that keep a history
    get the skipped steps) and painted at once. Returns ms a frame for the updates, the
    painting (all widgets), each view's paint, and ms a step."""
    app = _app()
    window = _window()
    c = window.controller
    c.step()  # warm the kernels
    c.reset()
    app.processEvents()
    records, step_cpu = [], 0.0
    while not c.session.done:
        t0 = time.thread_time()
        record = c.session.step()
        step_cpu += time.thread_time() - t0
        c.timeline.append(record)
        records.append(record)
    paint_times = {name: [] for name in live_views(window)}
    timers = [_paint_timer(view, paint_times[name]) for name, view in live_views(window).items()]
    shown = records[every::every]
    update_s = paint_s = 0.0
    for record in shown:
        t0 = time.thread_time()
        c.sigStep.emit(record)
        t1 = time.thread_time()
        app.processEvents()
        app.processEvents()
        update_s += t1 - t0
        paint_s += time.thread_time() - t1
    for timer in timers:
        timer.parent().viewport().removeEventFilter(timer)
    c.modified = False
    window.cleanup()
    window.close()
    n = max(len(shown), 1)
    return {"frames": len(shown), "update_ms": 1000.0 * update_s / n,
            "paint_ms": 1000.0 * paint_s / n,
            "view_ms": {k: 1000.0 * sum(v) / n for k, v in paint_times.items()},
            "step_ms": 1000.0 * step_cpu / max(len(records), 1)}


def _many_obstacles(n: int, rng: np.random.Generator):
    from sim.scenario import CircleObstacle, PolygonObstacle, Scenario, WallObstacle

    obstacles = []
    for i in range(n):
        x, y = rng.uniform(1.0, 49.0, size=2)
        kind = i % 3
        if kind == 0:
            obstacles.append(CircleObstacle(float(x), float(y), float(rng.uniform(0.05, 0.3))))
        elif kind == 1:
            s = float(rng.uniform(0.1, 0.4))
            obstacles.append(PolygonObstacle(points=[(x, y), (x + s, y), (x + s, y + s), (x, y + s)]))
        else:
            obstacles.append(WallObstacle(float(x), float(y), float(x + 0.8), float(y + 0.3), 0.1))
    return Scenario(name=f"{n} obstacles", bounds_m=(0.0, 0.0, 50.0, 50.0), obstacles=obstacles,
                    start=__import__("nav.types", fromlist=["Pose2D"]).Pose2D(0.5, 0.5, 0.0),
                    goal=(49.5, 49.5))


def bench_many(n_obstacles: int, frames: int) -> dict[str, float]:
    """Load a world of `n_obstacles` (circles, boxes and walls over 50 m x 50 m) into the
    window, then step and redraw it `frames` times at 1x (one step, every visible view
    repainted). Reference in the same run: the same frames on default.json.

    Returns load seconds (all), the part spent building sim.world.World (sim/, measured apart
    on the same scenario) and the map's static batch, and median frame ms for both worlds."""
    import gc

    from pyqtgraph.util.garbage_collector import GarbageCollector

    from sim.world import World

    app = _app()
    # the garbage collection of app.main (see bench_max): the stalls below are the app's
    gc_was_enabled = gc.isenabled()
    collector = GarbageCollector(interval=1.0)
    window = _window()
    c = window.controller

    def frame_ms(count: int) -> float:
        c.step()
        app.processEvents()
        times = []
        for _ in range(count):
            t0 = time.perf_counter()
            c.step()
            window.repaint()
            app.processEvents()
            times.append((time.perf_counter() - t0) * 1000.0)
        return statistics.median(times)

    reference_ms = frame_ms(frames)
    scenario = _many_obstacles(n_obstacles, np.random.default_rng(1))
    t0 = time.perf_counter()
    window.load_scenario(scenario)
    app.processEvents()  # the first paint of the static layer belongs to the load
    load_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    World.from_scenario(scenario)
    world_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    window.map_view.redraw_static()
    static_s = time.perf_counter() - t0
    many_ms = frame_ms(frames)
    # The same world as a user has it: saved to a file (File > Save as), opened again (File >
    # Open: the file read, parsed and checked, then loaded into the window as above).
    import tempfile

    from sim.scenario_file import load_scenario, save_scenario

    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "many.json")
        t0 = time.perf_counter()
        save_scenario(scenario, path)
        save_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        load_scenario(path)
        read_s = time.perf_counter() - t0
        c.modified = False  # nothing to ask about before opening
        t0 = time.perf_counter()
        opened = window.file_actions.open_scenario(path)
        app.processEvents()
        open_s = time.perf_counter() - t0
        if not opened:
            raise RuntimeError("bench_many: File > Open of the saved world failed")
        # The menu's way: the file read, and the world built, in the background
        # (app/file_jobs.py). How long until the world is shown, and the GUI thread's longest
        # stall while the job's work ran and over the whole open (the showing included).
        c.modified = False
        fa = window.file_actions
        background = _gui_stalls(app, lambda: fa.open_scenario(path, background=True),
                                 fa.jobs)
        c.modified = True
        saving = _gui_stalls(app, lambda: fa.save_as(path, background=True), fa.jobs)
    c.modified = False
    window.cleanup()
    window.close()
    collector.timer.stop()
    if gc_was_enabled:
        gc.enable()
    return {"load_s": load_s, "world_s": world_s, "static_s": static_s,
            "frame_ms": many_ms, "reference_frame_ms": reference_ms,
            "save_s": save_s, "read_s": read_s, "open_s": open_s,
            "open_bg_s": background["total_s"],
            "open_bg_read_stall_ms": background["work_stall_ms"],
            "open_bg_stall_ms": background["stall_ms"],
            "save_bg_s": saving["total_s"], "save_bg_stall_ms": saving["stall_ms"]}


def _gui_stalls(app, start, jobs, tick_ms: int = 5) -> dict[str, float]:
    """Run `start()` (a job of the window's FileJobs `jobs`), then the event loop until the
    job has ended, with a `tick_ms` timer: seconds in all, and the longest gap between ticks
    (a stall of the GUI thread) while the job's work ran and over the whole."""
    from PySide6.QtCore import QTimer

    ticks: list[tuple[float, bool]] = []
    timer = QTimer()
    timer.setInterval(tick_ms)
    timer.timeout.connect(lambda: ticks.append((time.perf_counter(), jobs.work_done)))
    t0 = time.perf_counter()
    if not start():
        raise RuntimeError("bench_many: a background file job did not start")
    timer.start()
    ticks.append((t0, False))
    while jobs.busy:
        app.processEvents()
        time.sleep(0.0005)
    total_s = time.perf_counter() - t0
    timer.stop()
    ticks.append((time.perf_counter(), True))
    gaps = [(b - a, was_done) for (a, was_done), (b, _) in zip(ticks[:-1], ticks[1:], strict=True)]
    return {"total_s": total_s,
            "work_stall_ms": 1000.0 * max((g for g, was_done in gaps if not was_done),
                                          default=0.0),
            "stall_ms": 1000.0 * max(g for g, _ in gaps)}


def bench_training_panel(epochs: int) -> tuple[float, float, float]:
    """Seconds to train `epochs` epochs in the Training panel (its thread, the live curve, the
    GUI event loop running) and with `fusionnav train`'s function called directly, same
    process, same defaults; and the panel run's final MSE."""
    from PySide6.QtCore import QEventLoop

    from app.panels import TrainingPanel
    from nav.params import NetworkParams
    from nav.teacher import DEFAULT_TRAINING_SET, load_training_set
    from nav.train_cli import DEFAULT_INIT_SEED, train_network

    _app()
    params = NetworkParams()
    t0 = time.perf_counter()
    train_network(load_training_set(DEFAULT_TRAINING_SET), epochs, params.learning_rate,
                  params.momentum, DEFAULT_INIT_SEED)
    cli_s = time.perf_counter() - t0
    panel = TrainingPanel()
    panel.resize(900, 500)
    panel.show()
    panel.epochs.setValue(epochs)
    loop = QEventLoop()
    results = []
    panel.sigTrainingFinished.connect(lambda r: (results.append(r), loop.quit()))
    t0 = time.perf_counter()
    panel.start_training()
    loop.exec()
    panel_s = time.perf_counter() - t0
    panel.cleanup()
    panel.close()
    return panel_s, cli_s, float(results[0].final_mse)


def bench_drag(n_obstacles: int, moves: int) -> tuple[float, float]:
    """Median ms per drag move (update + synchronous repaint): overlay vs. full rebuild."""
    from PySide6.QtCore import QEvent, QObject

    from app.controller import SessionController
    from app.map_editor import MapEditor, translated
    from app.map_shapes import outlines_of, shapes_path
    from app.map_view import MapView

    app = _app()
    controller = SessionController()
    controller.scenario = _many_obstacles(n_obstacles, np.random.default_rng(1))
    view = MapView()
    view.resize(1000, 800)
    view.set_scenario(controller.scenario, fit=True)
    view.show()
    app.processEvents()
    paints = []

    class PaintCounter(QObject):
        def eventFilter(self, obj, event):  # noqa: N802 - Qt override
            if event.type() == QEvent.Type.Paint:
                paints.append(1)
            return False

    counter = PaintCounter()
    view.viewport().installEventFilter(counter)
    editor = MapEditor(controller, view)
    editor.set_tool("select")
    target = controller.scenario.obstacles[0]
    viewport = view.viewport()
    viewport.repaint()
    assert editor.press(target.x_m, target.y_m)
    overlay_ms = []
    for k in range(moves):
        t0 = time.perf_counter()
        editor.drag(target.x_m + 0.01 * k, target.y_m + 0.02 * k)
        viewport.repaint()
        overlay_ms.append((time.perf_counter() - t0) * 1000.0)
    if len(paints) < moves:
        raise RuntimeError(f"drag benchmark: only {len(paints)} paints for {moves} moves")
    view.end_drag()
    editor._press_xy = None
    editor._drag_ref = None
    # Reference: rebuild the whole batch on every move (what the overlay avoids).
    rebuild_ms = []
    shapes = view.static_shapes()
    for k in range(moves):
        t0 = time.perf_counter()
        moved = outlines_of(translated(target, 0.01 * k, 0.02 * k))
        view.obstacles_item.setPath(shapes_path(shapes[1:] + moved))
        viewport.repaint()
        rebuild_ms.append((time.perf_counter() - t0) * 1000.0)
    view.close()
    return statistics.median(overlay_ms), statistics.median(rebuild_ms)


def save_screenshot(path: str, steps: int = 150) -> None:
    """The main window mid-run on the default scenario, 1600 x 1000."""
    app = _app()
    window = _window()
    for _ in range(steps):
        window.controller.step()
    app.processEvents()
    window.grab().save(path)
    window.controller.modified = False
    window.cleanup()
    window.close()


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    quick = "--quick" in args
    if "--screenshot" in args:
        target = args[args.index("--screenshot") + 1]
        save_screenshot(target)
        print(f"screenshot written to {target}")
        return 0
    m = bench_max(2.0 if quick else 6.0)
    print(f"default.json at max, all panels docked: {m['rtf']:.0f}x real time while running "
          f"({m['runs']} runs; {m['overall_rtf']:.0f}x counting the resets between runs, "
          f"{m['reset_ms']:.0f} ms each), slowest panel refreshed {m['panel_hz']:.1f}/s, map "
          f"{m['map_hz']:.1f} frames/s; targets >= 500x and >= 25/s. Reference, the core "
          f"headless in this process: {m['headless_rtf']:.0f}x, so the GUI runs at "
          f"{100 * m['headless_fraction']:.0f} % of it; the run spent "
          f"{100 * m['stepping_share']:.0f} % of its time stepping, the rest drawing "
          f"(a frame every {m['frame_ms']:.1f} ms; {m['frames_per_run']:.1f} frames and "
          f"{m['steps_per_run']:.0f} steps a run)")
    parts = m["frame_parts_ms"]
    print("  a frame, wall: " + ", ".join(f"{name} {ms:.1f} ms" for name, ms in parts.items())
          + f"; drawing CPU (this thread's, less the steps) {m['drawing_cpu_ms']:.1f} ms")
    drawn = sum(m["view_ms"].values()) + sum(m["panel_ms"].values())
    print(f"  CPU per frame: views painted {sum(m['view_ms'].values()):.1f} ms, panels "
          f"updated {sum(m['panel_ms'].values()):.1f} ms (together {drawn:.1f} ms; the "
          f"window's other widgets and Qt's own work come on top)")
    for name, ms in sorted(m["view_ms"].items(), key=lambda kv: -kv[1]):
        print(f"    paint {name:34s} {ms:5.2f} ms a frame ({m['view_paints'][name]:.1f} paints)")
    for name, ms in sorted(m["panel_ms"].items(), key=lambda kv: -kv[1]):
        print(f"    update {name:33s} {ms:5.2f} ms a frame")
    f = bench_frame_cpu()
    frame_cpu = f["update_ms"] + f["paint_ms"]
    print(f"one frame of default.json drawn at once (every 5th step shown, {f['frames']} "
          f"frames): {frame_cpu:.1f} ms CPU (updates {f['update_ms']:.1f}, painting "
          f"{f['paint_ms']:.1f}, of which the views "
          f"{sum(f['view_ms'].values()):.1f}); reference, one step headless: "
          f"{f['step_ms']:.2f} ms CPU, so a frame costs {frame_cpu / f['step_ms']:.0f} "
          f"steps; target <= 10 ms ({10.0 / f['step_ms']:.0f} steps: 25 frames/s with 75 % "
          f"of the time stepping)")
    fps, frame_ms, steps, panel_hz = bench_fps(2.0 if quick else 5.0)
    print(f"all panels live at 10x: {fps:.1f} map frames/s (median frame {frame_ms:.1f} ms, "
          f"{steps} steps; panels refreshed {panel_hz:.1f}/s), target >= 30")
    many = bench_many(100_000, 10 if quick else 30)
    print(f"100,000 obstacles: load {many['load_s']:.2f} s (of which sim.world.World "
          f"{many['world_s']:.2f} s, the map's static layer {many['static_s']:.2f} s), "
          f"target <= 2 s; frame at 1x median {many['frame_ms']:.1f} ms (reference, "
          f"default.json in the same run: {many['reference_frame_ms']:.1f} ms), target <= 40 ms")
    print(f"100,000 obstacles as a file: File > Open {many['open_s']:.2f} s (of which reading, "
          f"parsing and checking the file {many['read_s']:.2f} s); File > Save "
          f"{many['save_s']:.2f} s")
    print(f"  from the menu, in the background: Open {many['open_bg_s']:.2f} s until shown, "
          f"the GUI's longest stall {many['open_bg_read_stall_ms']:.0f} ms while the file "
          f"was read, {many['open_bg_stall_ms']:.0f} ms in all (with the window showing "
          f"the world); Save {many['save_bg_s']:.2f} s, longest stall "
          f"{many['save_bg_stall_ms']:.0f} ms")
    panel_s, cli_s, panel_mse = bench_training_panel(50_000)
    print(f"Training panel, 50,000 epochs: {panel_s:.2f} s (fusionnav train's function in the "
          f"same process: {cli_s:.2f} s, ratio {panel_s / cli_s:.2f}), final MSE "
          f"{panel_mse:.5f}; target <= 1.5x")
    overlay, rebuild = bench_drag(1000, 20 if quick else 60)
    print(f"drag one of 1000 obstacles: median {overlay:.2f} ms per move "
          f"(reference, rebuild the batch each move: {rebuild:.2f} ms), target <= 16 ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
