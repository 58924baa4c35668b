"""Scenario comparison: the shipped scenarios x the sensor suites x the compared methods.

As the BARN comparison does for its worlds (evaluation/barn.py), every scenario of
cfg.scenarios_dir but the crowds (evaluation/crowd.py has a section of their own) runs with
every sensor suite and every compared method over cfg.seeds, each with the scenario's own body,
limits and tolerance; collisions are counted but do not end these runs. The section shows the
success matrix (method x suite, all scenarios together), per suite the success of each
scenario (rows) and method (columns), every figure per suite and method, the failure causes
per suite and method, and one figure of success per scenario per suite; the per-run rows go
to eval-data/scenarios.csv.
"""

from __future__ import annotations

from evaluation import figures
from evaluation.barn import causes_by_suite, diagnostics_table, success_matrix, suite_table
from evaluation.claims import Section, _fig_link
from evaluation.context import EvalConfig, EvaluationError, Runner, repo_relative
from evaluation.crowd import CROWD_SCENARIOS
from evaluation.runs import run_traced
from evaluation.stats import group_by, method_summary
from evaluation.tables import markdown_table, pct
from sim.batch import expand_sources


def comparison_paths(cfg: EvalConfig) -> list[str]:
    """The scenario files of the comparison: cfg.comparison_scenarios, or every *.json of
    cfg.scenarios_dir that is not a crowd scenario."""
    if cfg.comparison_scenarios is None:
        paths = [str(p) for p in sorted(cfg.scenarios_dir.glob("*.json"))
                 if p.stem not in CROWD_SCENARIOS]
    else:
        paths = [str(cfg.scenario(n)) for n in cfg.comparison_scenarios]
    if not paths:
        raise EvaluationError(f"scenarios_dir: no scenario *.json (other than the crowds) in "
                              f"{repo_relative(cfg.scenarios_dir)}")
    return paths


def success_cell(rows: list[dict] | None) -> str:
    """"success (collided)" of a group of runs as percentages; "-" for no runs."""
    if not rows:
        return "-"
    s = method_summary(rows)
    return f"{pct(s['success_rate'])} ({pct(s['collision_rate'])})"


def per_scenario_table(rows: list[dict], suite: str, methods: tuple[str, ...],
                       scenarios: list[str]) -> str:
    """Success (collided) of each scenario (rows) and method (columns) with one sensor suite."""
    groups = group_by([r for r in rows if r["sensors"] == suite], "scenario", "method")
    body = [[name] + [success_cell(groups.get((name, m))) for m in methods]
            for name in scenarios]
    return markdown_table(["scenario"] + list(methods), body,
                          align="l" + "r" * len(methods))


def success_by_method(rows: list[dict], suite: str, methods: tuple[str, ...],
                      scenarios: list[str]) -> dict[str, list[float]]:
    """method -> success rate per scenario with one suite (0 where a method did not run):
    the bars of the suite's figure."""
    groups = group_by([r for r in rows if r["sensors"] == suite], "scenario", "method")
    return {m: [method_summary(groups[(n, m)])["success_rate"] if (n, m) in groups else 0.0
                for n in scenarios] for m in methods}


def run_scenarios(cfg: EvalConfig, runner: Runner, cache: dict) -> Section:
    """Every comparison scenario x cfg.suites x the compared methods x cfg.seeds."""
    tasks = expand_sources(comparison_paths(cfg))
    methods, suites = cfg.compared_methods, cfg.suites
    results = runner.run(tasks, run_traced, methods=methods, sensors=suites)
    rows = [r["row"] for r in results]
    names = list(dict.fromkeys(r["scenario"] for r in rows))
    figs = [figures.bar_figure(
        cfg.figures_dir / f"scenarios_success_{suite}.png",
        f"Scenarios, {suite} suite: success rate per scenario and method", names,
        success_by_method(rows, suite, methods, names), "success rate") for suite in suites]
    per_suite = "\n\n".join(
        f"`{suite}` suite:\n\n{per_scenario_table(rows, suite, methods, names)}"
        for suite in suites)
    links = "\n\n".join(_fig_link(cfg, f, f"success per scenario, {suite} suite")
                        for f, suite in zip(figs, suites, strict=True))
    paper_rows = [r for r in rows if r["sensors"] == "paper"]
    telemetry = (f"From the telemetry (paper suite):\n\n{diagnostics_table(paper_rows)}\n\n"
                 if paper_rows else "")
    md = (f"Every scenario of `{repo_relative(cfg.scenarios_dir)}/` but the crowds "
          f"({len(names)}) x {len(suites)} sensor suites x {len(methods)} methods x "
          f"{len(cfg.seeds)} seeds (the scenario's own robot body, limits and tolerance; "
          "collisions are counted but do not stop these runs; the crowds have their own "
          "section). BARN score as defined above. Per-run rows: `eval-data/scenarios.csv`.\n\n"
          f"Success (collided) per method and sensor suite, all scenarios together:\n\n"
          f"{success_matrix(rows, methods, suites)}\n\n"
          f"Success (collided) per scenario and method:\n\n{per_suite}\n\n"
          f"All figures, all scenarios together:\n\n{suite_table(rows)}\n\n"
          f"Failure causes (counts of runs):\n\n{causes_by_suite(rows)}\n\n"
          f"{telemetry}{links}")
    return Section("scenarios", "Scenario comparison", md, rows, figs)
