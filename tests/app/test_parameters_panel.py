"""Parameters panel and param_specs: units, ranges, validation as typed, apply emits params."""

from __future__ import annotations

import dataclasses
import math
import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import pytest  # noqa: E402

from app.panels.param_specs import (  # noqa: E402
    ParamValueError,
    all_specs,
    spec_for,
    unit_for_name,
)
from nav.params import NavParams  # noqa: E402
from sim.params import SimParams  # noqa: E402


# ---------------------------------------------------------------------- specs (no Qt)
def test_every_field_has_a_spec_except_the_map_owned_receivers():
    specs = all_specs(NavParams(), SimParams())
    nav = NavParams()
    for section in ("robot", "vfh", "network", "steering", "agpm", "localization"):
        names = [s.name for s in specs[section]]
        expected = [f.name for f in dataclasses.fields(getattr(nav, section))
                    if (section, f.name) != ("localization", "gps_receivers_m")]
        assert names == expected
    assert [s.name for s in specs["sim"]] == [f.name for f in dataclasses.fields(SimParams)]


def test_units_from_suffix_and_radians_shown_in_degrees():
    assert unit_for_name("max_speed_m_s") == ("m/s", 1.0)
    assert unit_for_name("max_accel_m_s2") == ("m/s²", 1.0)
    assert unit_for_name("control_rate_hz") == ("Hz", 1.0)
    assert unit_for_name("time_limit_s") == ("s", 1.0)
    assert unit_for_name("radius_m") == ("m", 1.0)
    spec = spec_for("robot", "pir_fov_rad", math.radians(80.0))
    assert spec.unit == "deg" and spec.label == "pir fov"
    assert spec.format_value(math.radians(80.0)) == "80"
    assert spec.parse("90") == pytest.approx(math.pi / 2)
    omega = spec_for("robot", "max_omega_rad_s", 2.5)
    assert omega.unit == "deg/s" and omega.parse("180") == pytest.approx(math.pi)


def test_parse_rejects_bad_text_naming_the_field():
    spec = spec_for("vfh", "threshold", 500.0)
    with pytest.raises(ParamValueError, match=r"^vfh\.threshold: must be a number, got 'abc'"):
        spec.parse("abc")
    with pytest.raises(ParamValueError, match=r"^vfh\.threshold: must be a finite number"):
        spec.parse("nan")
    with pytest.raises(ParamValueError, match=r"^vfh\.threshold: must be in"):
        spec.parse("-5")
    cells = spec_for("vfh", "window_cells", 33)
    with pytest.raises(ParamValueError, match=r"^vfh\.window_cells: must be an integer"):
        cells.parse("33.5")
    angles = spec_for("robot", "pir_angles_rad", (-0.5, 0.5))
    assert angles.kind == "floats" and angles.count == 2
    assert angles.parse("-40, 40") == pytest.approx((math.radians(-40), math.radians(40)))
    with pytest.raises(ParamValueError, match=r"^robot\.pir_angles_rad: must list 2"):
        angles.parse("10")
    with pytest.raises(ParamValueError, match=r"^robot\.pir_angles_rad\[1\]: must be a number"):
        angles.parse("10, x")
    mount = spec_for("robot", "sensor_mount_radius_m", None, "float | None")
    assert mount.optional and mount.parse("") is None and mount.parse("0.25") == 0.25


# ---------------------------------------------------------------------- panel
def _type(qtbot, panel, key: str, text: str) -> None:
    editor = panel.editor(key)
    editor.selectAll()
    qtbot.keyClicks(editor, text)


def test_invalid_value_shows_message_and_emits_nothing(qtbot):
    from app.panels import ParametersPanel

    panel = ParametersPanel()
    qtbot.addWidget(panel)
    _type(qtbot, panel, "steering.collision_radius_m", "-1")
    assert "steering.collision_radius_m" in panel.message.text()
    assert "red" in panel.message.styleSheet() or "#d62728" in panel.message.styleSheet()
    assert "d62728" in panel.editor("steering.collision_radius_m").styleSheet()
    assert not panel.apply_button.isEnabled()
    with qtbot.assertNotEmitted(panel.sigParametersChanged):
        assert panel.apply() is None
    assert panel.params()[0].steering.collision_radius_m == 0.8  # unchanged


def test_valid_value_applies_and_emits_params(qtbot):
    from app.panels import ParametersPanel

    panel = ParametersPanel()
    qtbot.addWidget(panel)
    _type(qtbot, panel, "steering.collision_radius_m", "1.25")
    _type(qtbot, panel, "agpm.trap_direction_error_deg", "120")
    _type(qtbot, panel, "robot.max_omega_rad_s", "90")  # deg/s on screen
    _type(qtbot, panel, "sim.gps_rate_hz", "1.5")
    panel.editor("sim.stop_on_collision").setChecked(True)
    assert panel.errors() == {} and panel.message.text() == ""
    with qtbot.waitSignal(panel.sigParametersChanged) as blocker:
        panel.apply_button.click()
    nav, sim = blocker.args
    assert nav.steering.collision_radius_m == 1.25
    assert nav.agpm.trap_direction_error_deg == 120.0
    assert nav.robot.max_omega_rad_s == pytest.approx(math.pi / 2)
    assert sim.gps_rate_hz == 1.5 and sim.stop_on_collision is True
    assert nav.vfh == NavParams().vfh  # untouched sections keep their values


def test_cross_field_rule_is_reported_and_not_applied(qtbot):
    from app.panels import ParametersPanel

    panel = ParametersPanel()
    qtbot.addWidget(panel)
    _type(qtbot, panel, "robot.ir_min_range_m", "1.5")  # above ir_max_range_m = 0.8
    with qtbot.assertNotEmitted(panel.sigParametersChanged):
        assert panel.apply() is None
    assert "robot.ir_min_range_m" in panel.message.text()


def test_set_scenario_loads_values_and_keeps_receivers(qtbot):
    from types import SimpleNamespace

    from app.panels import ParametersPanel

    receivers = ((0.0, 0.0, 2.5), (4.0, 0.0, 2.5), (0.0, 4.0, 2.5))
    nav = NavParams().replace_in("vfh", threshold=300.0).replace_in(
        "localization", gps_receivers_m=receivers)
    sim = dataclasses.replace(SimParams(), control_rate_hz=20.0)
    panel = ParametersPanel()
    qtbot.addWidget(panel)
    panel.set_scenario(SimpleNamespace(nav=nav, sim=sim))
    assert panel.editor("vfh.threshold").text() == "300"
    assert panel.editor("sim.control_rate_hz").text() == "20"
    assert panel.editor("robot.sonar_cone_rad").text() == "30"  # degrees on screen
    with pytest.raises(KeyError):
        panel.editor("localization.gps_receivers_m")
    _type(qtbot, panel, "vfh.threshold", "x")
    panel.revert()
    assert panel.editor("vfh.threshold").text() == "300" and panel.errors() == {}
    with qtbot.waitSignal(panel.sigParametersChanged) as blocker:
        panel.apply()
    assert blocker.args[0] == nav and blocker.args[1] == sim
    if os.environ.get("FUSIONNAV_PANEL_PNG"):
        _type(qtbot, panel, "vfh.threshold", "abc")
        panel.resize(480, 560)
        panel.grab().save(os.path.join(os.environ["FUSIONNAV_PANEL_PNG"], "parameters.png"))


def test_bundled_scenario_round_trips_unchanged(qtbot):
    from app.panels import ParametersPanel
    from app.resources import scenario_path
    from sim.scenario_file import load_scenario

    scenario = load_scenario(scenario_path("fig12_human_obstacle"))
    panel = ParametersPanel()
    qtbot.addWidget(panel)
    panel.set_scenario(scenario)
    with qtbot.waitSignal(panel.sigParametersChanged) as blocker:
        panel.apply()
    # Nothing typed: every value, radians included, comes back bit for bit.
    assert blocker.args[0] == scenario.nav and blocker.args[1] == scenario.sim
