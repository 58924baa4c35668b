"""The sensor-suite chooser (run toolbar) and the map's drawing of each suite's beams."""

from __future__ import annotations

import math

import numpy as np

from app.map_shapes import scan_beam_pairs


def test_scan_beam_pairs_draws_each_beam_to_its_echo_or_the_no_echo_range():
    xs, ys = scan_beam_pairs(1.0, 2.0, math.pi / 2, np.array([-math.pi / 2, 0.0, 0.1]),
                             np.array([1.5, math.inf, math.nan]), 4.0)
    # heading +90: beam -90 deg looks along +x (echo at 1.5 m), beam 0 along +y (no echo:
    # drawn 4 m); the NaN beam is left out
    np.testing.assert_allclose(xs, [1.0, 2.5, 1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(ys, [2.0, 2.0, 2.0, 6.0], atol=1e-12)


def test_toolbar_switches_the_suite_and_the_map_draws_its_beams(main_window, load_bundled):
    window = main_window
    window.load_scenario(load_bundled("default"))
    bar = window.run_toolbar
    controller = window.controller
    assert [bar.sensors_combo.itemText(i) for i in range(bar.sensors_combo.count())] == [
        "paper", "sonar-ring", "lidar"]
    assert bar.sensors_combo.currentText() == "paper"
    controller.step()
    window.map_view.set_step(controller.timeline.last)
    assert len(window.map_view.laser_item.getData()[0] or []) == 0  # no scan: nothing drawn
    paper_cones = len(window.map_view.sonar_item.getData()[0])

    bar.sensors_combo.setCurrentText("lidar")
    assert controller.scenario.nav.robot.sensor_suite == "lidar"  # saved with the scenario
    assert controller.modified
    controller.step()
    record = controller.timeline.last
    assert record.frame.laser_range_m.shape == (1081,)
    window.map_view.set_step(record)
    xs, _ys = window.map_view.laser_item.getData()
    assert len(xs) == 2 * 1081  # one path, a segment per beam
    assert len(window.map_view.sonar_item.getData()[0] or []) == 0  # the lidar has no sonar
    window.panels["SensorsPanel"].set_step(record)  # no sonar/IR bars to fill: empty, no error

    bar.sensors_combo.setCurrentText("sonar-ring")
    controller.step()
    window.map_view.set_step(controller.timeline.last)
    assert len(window.map_view.laser_item.getData()[0] or []) == 0
    assert len(window.map_view.sonar_item.getData()[0]) == 2 * paper_cones  # 16 cones, not 8

    controller.scenario.nav = controller.scenario.nav.replace_in("robot", sensor_suite="paper")
    controller.reset()
    assert bar.sensors_combo.currentText() == "paper"  # the toolbar mirrors the scenario
