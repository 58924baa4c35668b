"""File > Open and start-up on files that used to raise (issue 11): one line, old scenario kept."""

from __future__ import annotations

import json

from app.resources import scenario_path

BAD_FILES = {
    "huge.json": lambda text: text.replace('"x_m": 1.0', '"x_m": 1' + "0" * 400, 1),
    "deep.json": lambda text: '{"format": "fusionnav-scenario", "name": ' + "[" * 50_000
                              + "]" * 50_000 + "}",
}


def test_open_reports_one_line_and_keeps_the_scenario(main_window, load_bundled, dialogs,
                                                      tmp_path):
    window = main_window
    window.load_scenario(load_bundled("fig11_obstacle"))
    before = window.controller.scenario
    text = scenario_path("fig11_obstacle").read_text()
    for name, damage in BAD_FILES.items():
        bad = tmp_path / name
        bad.write_text(damage(text))
        assert bad.read_text() != text
        assert not window.file_actions.open_scenario(bad)
        assert window.controller.scenario is before
        message = dialogs.errors[-1]
        assert message.startswith(f"open: {name}: ") and "\n" not in message
        assert ("start.x_m" in message) if name == "huge.json" else ("nested deeper" in message)


def test_start_up_on_such_a_file_falls_back_with_one_line(tmp_path):
    from app.main import initial_scenario

    bad = tmp_path / "huge.json"
    data = json.loads(scenario_path("fig11_obstacle").read_text())
    bad.write_text(json.dumps(data).replace('"x_m": 1.0', '"x_m": 1' + "0" * 400, 1))
    scenario, path, error = initial_scenario(str(bad))
    assert path is None and scenario.name == "built-in demo"
    assert error.startswith("open: huge.json: start.x_m: must be a finite number")
