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
    nav, sim, _method_params = blocker.args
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


# ---------------------------------------------------------------------- a method's own parameters
def test_method_specs_flatten_nested_sets_with_units_and_presence_boxes():
    from app.panels.param_specs import method_specs
    from nav.methods.dwa import DwaParams
    from nav.methods.human_brake import PaperParams

    paper = {s.name: s for s in method_specs(PaperParams())}
    assert list(paper) == ["human_speed.enabled", "human_speed.approach_m_s",
                           "human_speed.approach_accel_m_s2", "human_speed.rate_window_s",
                           "human_speed.margin_m", "human_speed.hold_s", "human_speed.reach_m",
                           "brake_straight"]
    assert paper["human_speed.enabled"].kind == "bool"
    assert paper["human_speed.approach_m_s"].unit == "m/s"
    assert paper["human_speed.approach_m_s"].label == "human speed: approach"
    assert paper["human_speed.approach_m_s"].key == "method.human_speed.approach_m_s"
    dwa = {s.name: s for s in method_specs(DwaParams())}
    assert dwa["plan"].kind == "present" and dwa["recovery"].kind == "present"
    assert dwa["plan.lethal_m"].kind == "float"
    # radians shown in degrees, angular acceleration too
    assert dwa["recovery.rotate_rad"].format_value(math.pi) == "180"
    assert dwa["brake_rad_s2"].unit == "deg/s²"
    assert dwa["brake_rad_s2"].optional  # float | None: empty text = None
    assert dwa["brake_rad_s2"].parse("") is None
    # inf passes (the set's validate decides; the plan's lethal_factor inf = never), NaN not
    assert dwa["plan.lethal_factor"].parse("inf") == math.inf
    with pytest.raises(ParamValueError, match="method.plan.lethal_factor: must be a number"):
        dwa["plan.lethal_factor"].parse("nan")


def test_method_params_with_sets_nested_values_and_drops_or_restores_optional_sets():
    from app.panels.param_specs import method_params_with, method_value
    from nav.methods.dwa import DwaParams, DwaRecoveryParams
    from nav.methods.grid_plan import GridPlanParams
    from nav.methods.human_brake import PaperParams

    literal = method_params_with(PaperParams(), {"human_speed.enabled": False})
    assert literal.human_speed.enabled is False
    assert literal.human_speed.hold_s == PaperParams().human_speed.hold_s
    assert literal.brake_straight is True
    dwa = DwaParams()
    no_plan = method_params_with(dwa, {"plan": False, "recovery.patience_s": 2.5})
    assert no_plan.plan is None
    assert no_plan.recovery == DwaRecoveryParams(patience_s=2.5)
    assert no_plan.v_samples == dwa.v_samples
    # an unused set shows its class's defaults; switched on again it starts from them
    assert method_value(no_plan, "plan.lethal_m") == GridPlanParams().lethal_m
    assert method_value(no_plan, "plan") is None
    again = method_params_with(no_plan, {"plan": True, "plan.lookahead_m": 1.5})
    assert again.plan == GridPlanParams(lookahead_m=1.5)


def _scenario(method, method_params=None):
    from types import SimpleNamespace

    return SimpleNamespace(nav=NavParams(), sim=SimParams(), method=method,
                           method_params=method_params or {})


def test_method_tab_shows_the_method_and_apply_emits_its_changed_set(qtbot):
    from app.panels import ParametersPanel
    from nav.methods.human_brake import PaperParams

    panel = ParametersPanel()
    qtbot.addWidget(panel)
    panel.set_scenario(_scenario("paper"))
    titles = [panel.tabs.tabText(i) for i in range(panel.tabs.count())]
    assert titles[-1] == "Method: paper"
    assert panel.editor("method.human_speed.enabled").isChecked()
    assert panel.editor("method.human_speed.hold_s").text() == "1"
    panel.editor("method.human_speed.enabled").setChecked(False)
    _type(qtbot, panel, "method.human_speed.hold_s", "0.5")
    with qtbot.waitSignal(panel.sigParametersChanged) as blocker:
        panel.apply_button.click()
    nav, sim, method_params = blocker.args
    assert nav == NavParams() and sim == SimParams()
    expected = PaperParams()
    expected = dataclasses.replace(expected, human_speed=dataclasses.replace(
        expected.human_speed, enabled=False, hold_s=0.5))
    assert method_params == {"paper": expected}
    assert panel.method_params() == {"paper": expected}


def test_method_tab_refuses_bad_text_and_what_the_set_validate_refuses(qtbot):
    from app.panels import ParametersPanel

    panel = ParametersPanel()
    qtbot.addWidget(panel)
    panel.set_scenario(_scenario("paper"))
    _type(qtbot, panel, "method.human_speed.margin_m", "abc")
    assert "method.human_speed.margin_m: must be a number" in panel.message.text()
    with qtbot.assertNotEmitted(panel.sigParametersChanged):
        assert panel.apply() is None
    _type(qtbot, panel, "method.human_speed.margin_m", "0.05")
    _type(qtbot, panel, "method.human_speed.hold_s", "-1")
    with qtbot.assertNotEmitted(panel.sigParametersChanged):
        assert panel.apply() is None
    assert "Not applied: method_params.paper.human_speed.hold_s" in panel.message.text()
    assert panel.method_params() == {}  # nothing stored


def test_an_unused_optional_set_greys_its_fields_and_applies_as_none(qtbot):
    from app.panels import ParametersPanel

    panel = ParametersPanel()
    qtbot.addWidget(panel)
    panel.set_scenario(_scenario("dwa"))
    plan_box = panel.editor("method.plan")
    assert plan_box.isChecked() and panel.editor("method.plan.lethal_m").isEnabled()
    plan_box.setChecked(False)
    assert not panel.editor("method.plan.lethal_m").isEnabled()
    assert panel.editor("method.recovery.patience_s").isEnabled()
    # what a greyed-out field says does not matter: the set is not used
    panel.editor("method.plan.lethal_m").setText("abc")
    with qtbot.waitSignal(panel.sigParametersChanged) as blocker:
        panel.apply()
    assert blocker.args[2]["dwa"].plan is None
    panel.set_scenario(_scenario("dwa", blocker.args[2]))
    assert not panel.editor("method.plan").isChecked()
    assert not panel.editor("method.plan.lethal_m").isEnabled()


def test_a_method_without_parameters_has_no_method_tab_and_switching_rebuilds(qtbot):
    from app.panels import ParametersPanel
    from nav.methods.human_brake import PaperParams

    panel = ParametersPanel()
    qtbot.addWidget(panel)
    literal = {"paper": dataclasses.replace(PaperParams(), brake_straight=False)}
    panel.set_scenario(_scenario("vfh", literal))
    titles = [panel.tabs.tabText(i) for i in range(panel.tabs.count())]
    assert not any(t.startswith("Method") for t in titles)
    with pytest.raises(KeyError):
        panel.editor("method.brake_straight")
    with qtbot.waitSignal(panel.sigParametersChanged) as blocker:
        panel.apply()
    assert blocker.args[2] == literal  # the other methods' sets are kept
    panel.set_method("paper", literal)
    assert not panel.editor("method.brake_straight").isChecked()
    assert panel.tabs.tabText(panel.tabs.count() - 1) == "Method: paper"
