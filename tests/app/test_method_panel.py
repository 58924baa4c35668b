"""Method panel and map overlay: each shows the method_view of the record it is given (records
from short real runs of dwa, vfh*, vfh+ and paper*), and the paper's methods show none but
their human-aware braking, on steps where a PIR holds a human (crowd runs)."""

from __future__ import annotations

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import dataclasses  # noqa: E402
import math  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from app.map_view import MapView  # noqa: E402
from app.panels.method_panel import NO_VIEW_TEXT, MethodPanel  # noqa: E402
from nav.methods.views import (  # noqa: E402
    DwaView,
    HumanSpeedView,
    PlanView,
    VfhPlusView,
    VfhStarView,
)
from nav.types import Pose2D  # noqa: E402
from sim.engine import Simulation  # noqa: E402
from sim.scenario import CircleObstacle, Scenario  # noqa: E402


def record_of(method: str, steps: int = 25):
    scenario = Scenario(name="post", bounds_m=(0.0, 0.0, 8.0, 6.0),
                        obstacles=[CircleObstacle(3.0, 3.1, 0.4)], start=Pose2D(1.0, 3.0, 0.0),
                        goal=(7.0, 3.0), time_limit_s=20.0).validate()
    sim = Simulation(scenario, method=method, fusion="odometry", seed=0)
    record = None
    for _ in range(steps):
        record = sim.step()
    return record


@pytest.fixture(scope="module")
def records():
    return {m: record_of(m) for m in ("dwa", "vfh*", "vfh+", "paper*", "paper")}


def test_dwa_samples_are_plotted_in_v_w_and_the_chosen_one_ringed(qtbot, records):
    panel = MethodPanel()
    qtbot.addWidget(panel)
    view = records["dwa"].telemetry.method_view
    assert isinstance(view, DwaView)
    panel.set_step(records["dwa"])
    assert panel.kind == "dwa"
    x, y = panel.samples_item.getData()
    assert np.allclose(x, view.samples[:, 1]) and np.allclose(y, view.samples[:, 0])
    assert view.chosen >= 0
    cx, cy = panel.chosen_item.getData()
    assert (cx[0], cy[0]) == pytest.approx((view.samples[view.chosen, 1],
                                            view.samples[view.chosen, 0]))
    admissible = int(np.count_nonzero(view.admissible))
    assert f"{len(view.samples)} samples, {admissible} admissible" in panel.summary.text()


def test_a_dwa_recovery_is_named_in_the_summary_not_braking(qtbot, records):
    import dataclasses

    panel = MethodPanel()
    qtbot.addWidget(panel)
    record = records["dwa"]
    view = record.telemetry.method_view

    def with_view(**changes):
        telemetry = dataclasses.replace(record.telemetry,
                                        method_view=dataclasses.replace(view, **changes))
        return dataclasses.replace(record, telemetry=telemetry)

    panel.set_step(with_view(chosen=-1, recovery="rotate"))
    assert "recovery: rotating in place" in panel.summary.text()
    assert "braking" not in panel.summary.text()
    assert len(panel.chosen_item.getData()[0]) == 0  # no sample is ringed while it drives
    panel.set_step(with_view(chosen=-1, recovery="backup"))
    assert "recovery: backing up" in panel.summary.text()
    panel.set_step(with_view(chosen=-1, recovery=None))
    assert "none admissible: braking" in panel.summary.text()


def test_vfh_star_histogram_candidates_and_tree_summary(qtbot, records):
    panel = MethodPanel()
    qtbot.addWidget(panel)
    view = records["vfh*"].telemetry.method_view
    assert isinstance(view, VfhStarView)
    panel.set_step(records["vfh*"])
    assert panel.kind == "vfh*"
    _, y = panel.primary_curve.getData()
    assert np.allclose(y, view.root.primary)
    assert len(panel.candidate_lines) == len(view.root.candidates_rad)
    assert panel.chosen_line.value() == pytest.approx(math.degrees(view.root.chosen_rad) % 360)
    assert f"{len(view.nodes_xy)} nodes" in panel.summary.text()
    # vfh+ next: the same histogram items, its own numbers; then a paper step: only a note
    plus = records["vfh+"].telemetry.method_view
    assert isinstance(plus, VfhPlusView)
    panel.set_step(records["vfh+"])
    assert panel.kind == "vfh+"
    assert np.allclose(panel.primary_curve.getData()[1], plus.primary)
    assert len(panel.masked_bars.opts["x"]) == int(np.count_nonzero(plus.masked))
    panel.set_step(records["paper"])
    assert panel.kind == "none" and panel.summary.text() == NO_VIEW_TEXT
    assert not panel.plot.isVisible()
    panel.clear()
    assert panel.title.text() == "—"


def test_map_overlay_draws_dwa_trajectories_the_vfh_star_tree_and_the_grid_path(qtbot, records):
    view = MapView()
    qtbot.addWidget(view)
    overlay = view.method_overlay
    assert not overlay.isVisible()  # empty: hidden, so its items cost a repaint nothing
    dwa = records["dwa"]
    view.set_step(dwa)
    assert overlay.isVisibleTo(view.view_box)
    dv = dwa.telemetry.method_view
    x, y = overlay.chosen_item.getData()
    assert np.allclose(x, dv.trajectories_xy[dv.chosen, :, 0])
    assert np.allclose(y, dv.trajectories_xy[dv.chosen, :, 1])
    # every admissible trajectory is in one of the score colours, the others in grey
    drawn = sum(int(np.count_nonzero(np.isnan(item.getData()[0]))) for item in overlay.score_items
                if item.getData()[0] is not None)
    assert drawn == int(np.count_nonzero(np.isfinite(dv.scores)))
    px, _ = overlay.path_item.getData()
    assert len(px) == len(dv.path_xy) > 0  # dwa aims along the grid path
    star = records["vfh*"]
    view.set_step(star)
    sv = star.telemetry.method_view
    bx, by = overlay.branch_item.getData()
    assert np.allclose(np.column_stack([bx, by]), sv.nodes_xy[sv.branch])
    assert overlay.chosen_item.getData()[0] is None or len(overlay.chosen_item.getData()[0]) == 0
    plan = records["paper*"]
    assert isinstance(plan.telemetry.method_view, PlanView)
    view.set_step(plan)
    px, py = overlay.path_item.getData()
    assert np.allclose(np.column_stack([px, py]), plan.telemetry.method_view.path_xy)
    view.set_step(records["paper"])
    assert all(item.getData()[0] is None or len(item.getData()[0]) == 0
               for item in overlay.items() if hasattr(item, "getData"))
    assert not overlay.isVisibleTo(view.view_box)  # paper has no internals: hidden again
    # paper's view while a PIR side holds a human (its speed cap) draws nothing on the map:
    # the overlay stays hidden and empty
    held = dataclasses.replace(records["paper"], telemetry=dataclasses.replace(
        records["paper"].telemetry, method_view=HumanSpeedView(
            cap_m_s=0.2, held=(True, False), approach_m_s=(0.5, None))))
    view.set_step(held)
    assert not overlay.isVisibleTo(view.view_box) and overlay._empty
    view.set_step(plan)  # and a view that draws shows it again
    assert overlay.isVisibleTo(view.view_box)


def test_the_window_lists_the_new_methods_and_its_method_dock_follows_a_dwa_step(main_window,
                                                                                load_bundled):
    combo = main_window.run_toolbar.method_combo
    names = [combo.itemText(i) for i in range(combo.count())]
    assert {"dwa", "vfh+", "vfh*", "paper*", "paper"} <= set(names)
    panel = main_window.panels["MethodPanel"]
    assert "MethodPanel" in main_window.docks
    main_window.controller.load_scenario(load_bundled("fig11_obstacle"))
    combo.setCurrentText("dwa")  # the toolbar sets the controller's method (and resets)
    for _ in range(3):
        main_window.controller.step()
    assert panel.kind == "dwa"
    assert main_window.map_view.method_overlay.chosen_item.getData()[0] is not None


def test_old_timeline_records_drop_the_method_view(records):
    from app.timeline_store import strip_heavy

    stripped = strip_heavy(records["dwa"])
    assert stripped.telemetry.method_view is None
    assert records["dwa"].telemetry.method_view is not None  # the original is untouched


def crowd_record_with_a_human_held(method: str):
    """The first record of a crowd_corridor run (seed 1) on which a PIR side holds a human."""
    from pathlib import Path

    from sim.scenario_file import load_scenario

    path = Path(__file__).resolve().parents[2] / "resources" / "scenarios" / "crowd_corridor.json"
    sim = Simulation(load_scenario(path), method=method, seed=1)
    for _ in range(600):
        record = sim.step()
        view = record.telemetry.method_view
        if method == "paper*":
            view = view.human_speed
        if view is not None and view.cap_m_s < math.inf:
            return record, view
    raise AssertionError("no PIR detection in 60 s of crowd_corridor")


def test_papers_braking_and_paper_stars_cap_are_named_in_the_summary(qtbot):
    from app.panels.method_panel import human_speed_text
    from nav.methods.views import HumanSpeedView

    panel = MethodPanel()
    qtbot.addWidget(panel)
    record, view = crowd_record_with_a_human_held("paper")
    assert isinstance(view, HumanSpeedView)
    panel.set_step(record)
    text = panel.summary.text()
    assert panel.kind == "human" and not panel.plot.isVisibleTo(panel)
    assert f"speed capped at {view.cap_m_s:.2f} m/s" in text
    assert ("braking straight" if view.braking_straight else "turning as steered") in text
    assert f"measured {view.measured_m_s:.2f} m/s" in text
    # paper*: the plan's line, then the cap's (no braking straight in paper*)
    record, view = crowd_record_with_a_human_held("paper*")
    panel.set_step(record)
    plan_line, cap_line = panel.summary.text().split("\n")
    assert plan_line.startswith(("grid path", "no path")) and "speed capped at" in cap_line
    assert "measured" not in cap_line
    # the words, by hand: both sides held, one with no rate yet (None), and no cell at all
    both = HumanSpeedView(0.25, (True, True), (0.8, None), 0.4, True)
    assert human_speed_text(both) == ("PIR holds a human on the right and left: speed capped at "
                                      "0.25 m/s (approach assumed: right 0.80 m/s); braking "
                                      "straight, measured 0.40 m/s")
    none = HumanSpeedView(math.inf, (False, True), (None, None))
    assert human_speed_text(none) == ("PIR holds a human on the left: nothing on the grid on "
                                      "that side yet, no speed cap")
    panel.set_step(record_of("paper"))  # no human about: the note again
    assert panel.summary.text() == NO_VIEW_TEXT
