"""`python -m evaluation`: a quick run of a tiny setup writes its figures, CSVs and markdown."""

import json
import shutil
from pathlib import Path

import pytest

from evaluation.__main__ import main
from evaluation.tables import read_section

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "resources" / "scenarios"
EXPECTED_FIGURES = {"training_error.png", "generalisation.png", "fig11_obstacle.png",
                    "fig12_human_obstacle.png", "fig7_trap.png", "localisation_error.png",
                    "barn_causes.png", "barn_success_per_map_paper.png",
                    "barn_success_per_map_sonar-ring.png", "barn_success_per_map_lidar.png",
                    "scenarios_success_paper.png", "scenarios_success_sonar-ring.png",
                    "scenarios_success_lidar.png"}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def tiny(tmp_path):
    """Scenario folder of the three paper scenes and a one-map BARN index."""
    scen = tmp_path / "scenarios"
    scen.mkdir()
    for name in ("fig11_obstacle", "fig12_human_obstacle", "fig7_trap"):
        shutil.copy(SCENARIOS / f"{name}.json", scen / f"{name}.json")
    barn = tmp_path / "barn"
    barn.mkdir()
    for suffix in ("yaml", "pgm"):
        shutil.copy(SCENARIOS / f"barn_example.{suffix}", barn / f"barn_example.{suffix}")
    (barn / "index.json").write_text(json.dumps([{
        "map": "barn_example.yaml", "start": [2.5, 0.8, 90.0], "goal": [2.5, 7.4],
        "goal_tolerance_m": 0.5, "time_limit_s": 100.0}]))
    return tmp_path, scen, barn / "index.json"


def test_quick_run_writes_figures_csvs_and_markdown(tiny, capsys):
    root, scen, index = tiny
    out = root / "docs"
    argv = ["--out", str(out), "--quick", "--seeds", "1", "--workers", "1", "--epochs", "300",
            "--time-limit", "4", "--scenarios-dir", str(scen), "--barn-index", str(index)]
    assert main(argv) == 0
    figs = {p.name for p in (out / "figures").glob("*.png")}
    assert figs == EXPECTED_FIGURES
    for name in figs:
        assert (out / "figures" / name).read_bytes()[:8] == PNG_MAGIC
    text = (out / "results.md").read_text()
    for section in ("training", "generalisation", "fig11", "fig12", "trap", "localisation",
                    "barn", "scenarios", "run-info", "before-after"):
        assert read_section(text, section), section
    assert "300 epochs" in read_section(text, "training")
    barn = read_section(text, "barn")
    assert "the published 88 % for DWA on BARN" in barn  # the simulator sanity check
    assert "| method | paper suite | sonar-ring suite | lidar suite |" in barn
    assert "robot radius 0.25 m" in read_section(text, "barn")
    # one row per (sensor suite, method, seed) of the 1-map index; the CSV keeps the cause
    from evaluation.context import SENSOR_SUITES, compared_methods

    barn_csv = (out / "eval-data" / "barn.csv").read_text().splitlines()
    assert len(barn_csv) == 1 + len(SENSOR_SUITES) * len(compared_methods())
    assert "cause" in barn_csv[0] and "barn_score" in barn_csv[0]
    # the scenarios as BARN: every method x every suite, one success table per suite
    scenarios = read_section(text, "scenarios")
    assert "| method | paper suite | sonar-ring suite | lidar suite |" in scenarios
    for suite in SENSOR_SUITES:
        assert f"`{suite}` suite:\n\n| scenario | {' | '.join(compared_methods())} |" in scenarios
    scen_csv = (out / "eval-data" / "scenarios.csv").read_text().splitlines()
    quick_scenarios = 1  # of --quick's two, only fig7_trap is in the tiny folder
    assert len(scen_csv) == 1 + quick_scenarios * len(SENSOR_SUITES) * len(compared_methods())
    # the first run saved itself as the baseline; a rerun keeps the hand-written text
    assert (out / "eval-data" / "baseline" / "fig11.csv").is_file()
    (out / "results.md").write_text(text + "\nMy analysis.\n")
    assert main(argv[:-4] + ["--only", "fig11"] + argv[-4:]) == 0
    text2 = (out / "results.md").read_text()
    assert "My analysis." in text2
    assert read_section(text2, "barn") == read_section(text, "barn")


@pytest.mark.parametrize("argv, message", [
    (["--only", "nonsense"], "--only: unknown part(s) nonsense"),
    (["--seeds", "0"], "--seeds"),
    (["--time-limit", "nan"], "--time-limit"),
])
def test_bad_options_give_a_clear_error(tmp_path, capsys, argv, message):
    assert main(["--out", str(tmp_path)] + argv) == 2
    assert message in capsys.readouterr().err


def test_the_crowd_section_runs_every_method_on_the_crowd_scenarios(tmp_path):
    """The `crowds` part: one row per crowd scenario x method x seed, with social metrics; a
    scenarios folder without crowd scenarios gets a section that says so."""
    from evaluation.context import EvalConfig, Runner
    from evaluation.crowd import SOCIAL_KEYS, run_crowds
    from nav.methods import available_methods

    scen = tmp_path / "scenarios"
    scen.mkdir()
    shutil.copy(SCENARIOS / "crowd_standing_group.json", scen / "crowd_standing_group.json")
    cfg = EvalConfig(out_dir=tmp_path / "docs", seeds=(0,), workers=1, scenarios_dir=scen,
                     progress=None)
    cfg.time_limit_s = 3.0
    with Runner(cfg) as runner:
        section = run_crowds(cfg, runner, {})
    assert len(section.rows) == len(available_methods())  # every method by default
    for row in section.rows:
        assert row["scenario"] == "crowd_standing_group" and row["humans"] == 5
        assert set(SOCIAL_KEYS) <= set(row)
    assert "| crowd_standing_group | paper | 1 |" in section.markdown
    empty = tmp_path / "empty"
    empty.mkdir()
    cfg.scenarios_dir = empty
    with Runner(cfg) as runner:
        assert "not run" in run_crowds(cfg, runner, {}).markdown
