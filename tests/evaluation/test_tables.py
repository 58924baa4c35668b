"""Markdown tables, generated sections, before/after and the benchmark table."""

import math

import pytest

from evaluation.bench import parse_benchmarks
from evaluation.report import ReportError, before_after, save_rows, update_results
from evaluation.tables import TableError, fmt, markdown_table, pct, read_section, replace_section


def test_fmt_cells():
    assert fmt(None) == "-"
    assert fmt(math.nan) == "-"
    assert fmt(math.inf) == "inf"
    assert fmt(True) == "yes"
    assert fmt(3) == "3"
    assert fmt(0.12345, 3) == "0.123"
    assert fmt("a|b") == "a\\|b"
    assert pct(0.875, 1) == "87.5 %"
    assert pct(math.nan) == "-"


def test_markdown_table_exact_text():
    text = markdown_table(["method", "success"], [["paper", 0.5], ["vfh", math.nan]])
    assert text == ("| method | success |\n"
                    "| :--- | ---: |\n"
                    "| paper | 0.50 |\n"
                    "| vfh | - |")


def test_markdown_table_rejects_ragged_rows_and_bad_align():
    with pytest.raises(TableError, match=r"rows\[1\]: has 1 cells, expected 2"):
        markdown_table(["a", "b"], [[1, 2], [3]])
    with pytest.raises(TableError, match="align"):
        markdown_table(["a", "b"], [[1, 2]], align="lx")


def test_replace_section_keeps_the_text_around_it():
    text = "intro\n<!-- BEGIN generated:x -->\nold\n<!-- END generated:x -->\nanalysis\n"
    new = replace_section(text, "x", "new table")
    assert new == "intro\n<!-- BEGIN generated:x -->\nnew table\n<!-- END generated:x -->\nanalysis\n"
    assert replace_section(new, "x", "new table") == new  # idempotent
    assert read_section(new, "x") == "new table"


def test_replace_section_appends_a_missing_section_and_rejects_bad_names():
    out = replace_section("head\n", "y", "body")
    assert out == "head\n\n<!-- BEGIN generated:y -->\nbody\n<!-- END generated:y -->\n"
    assert read_section("no markers", "y") is None
    with pytest.raises(TableError, match="name"):
        replace_section("", "bad name", "x")


def test_update_results_adds_a_heading_once_and_keeps_hand_text(tmp_path):
    path = tmp_path / "results.md"
    update_results(path, [("a", "Part A", "first")])
    path.write_text(path.read_text() + "\nHand-written analysis.\n")
    update_results(path, [("a", "Part A", "second")])
    text = path.read_text()
    assert text.count("## Part A") == 1
    assert read_section(text, "a") == "second"
    assert "Hand-written analysis." in text


def _rows(successes, method="paper"):
    return [{"scenario": "s", "method": method, "fusion": "ekf", "success": ok,
             "collisions": 0, "time_s": t} for ok, t in successes]


def test_before_after_compares_success_and_time(tmp_path):
    save_rows(tmp_path, "fig11", _rows([(False, 120.0), (True, 30.0)]))
    md = before_after(tmp_path, {"fig11": _rows([(True, 20.0), (True, 24.0)])})
    # before: 1/2 success, 30 s mean over successes; now: 2/2, 22 s
    assert "| fig11 | paper | 50 % | 100 % | 30.00 | 22.00 |" in md


def test_before_after_without_earlier_csv_says_so(tmp_path):
    assert before_after(tmp_path, {"fig11": _rows([(True, 1.0)])}) == \
        "No earlier run to compare with."


def test_before_after_names_missing_columns(tmp_path):
    (tmp_path / "fig11.csv").write_text("scenario,method\ns,paper\n")
    with pytest.raises(ReportError, match="fig11.csv: missing columns collisions, success"):
        before_after(tmp_path, {"fig11": _rows([(True, 1.0)])})


def test_parse_benchmarks_splits_blocks():
    out = ("# machine: x86_64\n\n## bench_vfh\nVFH: median 30.0 us (target <= 40 us)\n(1.5 s)\n"
           "\n## bench_link\nFAILED: OSError: no pty\n")
    assert parse_benchmarks(out) == [
        ("bench_vfh", ["VFH: median 30.0 us (target <= 40 us)"], "1.5"),
        ("bench_link", ["FAILED: OSError: no pty"], "")]


def test_save_rows_rounds_floats_and_keeps_inf(tmp_path):
    from evaluation.report import load_rows

    path = save_rows(tmp_path, "x", [{"a": 1.234567891, "b": math.inf, "c": "paper"}])
    assert load_rows(path) == [{"a": "1.2346", "b": "inf", "c": "paper"}]
    assert save_rows(tmp_path, "empty", []) is None


def test_the_success_matrix_and_the_sanity_check_count_each_suite_and_method():
    from evaluation.barn import sanity_check_text, success_matrix

    def row(method, suite, success, collisions=0):
        return {"method": method, "sensors": suite, "success": success,
                "collisions": collisions, "time_s": 20.0}

    rows = ([row("dwa", "lidar", True)] * 3 + [row("dwa", "lidar", False, 1)]
            + [row("paper", "paper", True), row("paper", "paper", False)])
    table = success_matrix(rows, ("paper", "dwa"), ("paper", "lidar"))
    assert "| paper | 50.0 % (0.0 %) | - |" in table
    assert "| dwa | - | 75.0 % (25.0 %) |" in table
    text = sanity_check_text(rows)  # 75 % of 4 runs against 88 %: -13 points
    assert "75.0 % of 4 runs" in text and "-13.0 points, more than 10 points" in text
    assert "not run" in sanity_check_text([r for r in rows if r["method"] == "paper"])


def test_the_scenario_tables_count_each_scenario_suite_and_method():
    from evaluation.scenarios import per_scenario_table, success_by_method, success_cell

    def row(scenario, method, suite, success, collisions=0):
        return {"scenario": scenario, "method": method, "sensors": suite, "success": success,
                "collisions": collisions, "time_s": 20.0}

    rows = ([row("trap", "paper", "paper", True)] * 3 + [row("trap", "paper", "paper", False, 2)]
            + [row("trap", "vfh*", "paper", False)] * 2
            + [row("field", "paper", "paper", True), row("field", "vfh*", "lidar", True)])
    # trap x paper, paper suite: 3 of 4 succeed, 1 of 4 collided
    assert success_cell(rows[:4]) == "75 % (25 %)" and success_cell([]) == "-"
    table = per_scenario_table(rows, "paper", ("paper", "vfh*"), ["trap", "field"])
    assert table.splitlines() == ["| scenario | paper | vfh* |", "| :--- | ---: | ---: |",
                                  "| trap | 75 % (25 %) | 0 % (0 %) |",
                                  "| field | 100 % (0 %) | - |"]
    lidar = per_scenario_table(rows, "lidar", ("paper", "vfh*"), ["trap", "field"])
    assert "| trap | - | - |" in lidar and "| field | - | 100 % (0 %) |" in lidar
    # the figure's bars: 0 where a method did not run
    assert success_by_method(rows, "paper", ("paper", "vfh*"), ["trap", "field"]) == {
        "paper": [0.75, 1.0], "vfh*": [0.0, 0.0]}


def test_the_scenario_comparison_leaves_the_crowds_out(tmp_path):
    from evaluation.context import EvalConfig, EvaluationError
    from evaluation.scenarios import comparison_paths

    for name in ("fig7_trap", "crowd_corridor", "default"):
        (tmp_path / f"{name}.json").write_text("{}")
    cfg = EvalConfig(scenarios_dir=tmp_path)
    assert [p.rsplit("/", 1)[-1] for p in comparison_paths(cfg)] == ["default.json",
                                                                     "fig7_trap.json"]
    only_crowds = tmp_path / "crowds"
    only_crowds.mkdir()
    (only_crowds / "crowd_doorway.json").write_text("{}")
    with pytest.raises(EvaluationError, match="no scenario"):
        comparison_paths(EvalConfig(scenarios_dir=only_crowds))
