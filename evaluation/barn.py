"""Method comparison on BARN maps and on the trap/cluttered scenarios, with the BARN score.

BARN score of one run = success x optimal_time / clip(actual_time, 2 optimal, 8 optimal),
optimal_time = straight-line start-goal distance / 2 m/s (`evaluation.runs.barn_score`).
Every map of the index is run with the index's own goal tolerance and time limit, collision =
failure (the index loader sets stop_on_collision), robot radius `EvalConfig.barn_robot_radius_m`.
"""

from __future__ import annotations

import math

from evaluation import figures
from evaluation.claims import Section, _fig_link
from evaluation.context import METHODS, EvalConfig, EvaluationError, Runner, repo_relative
from evaluation.runs import CAUSES, run_traced
from evaluation.stats import group_by, mean, method_summary
from evaluation.tables import markdown_table, pct
from sim.batch import expand_sources
from sim.scenario import ScenarioError

DWA_SUCCESS = 0.88  # published BARN baseline: DWA with a 270-degree laser (Perille et al. 2020)


def sensor_layout_text(radius_m: float) -> str:
    """The robot of the run, from nav.params.RobotParams (so the text follows the parameters)."""
    from nav.params import RobotParams

    rp = RobotParams()
    axes = ", ".join(f"{math.degrees(a):+.2f}" for a in rp.sonar_angles_rad)
    return (f"robot radius {radius_m:.2f} m (BARN runs; the scenarios use their own, default "
            f"{rp.radius_m:.2f} m); {len(rp.sonar_angles_rad)} sonars (cone "
            f"{math.degrees(rp.sonar_cone_rad):.0f} deg, {rp.sonar_min_range_m:g}-"
            f"{rp.sonar_max_range_m:g} m) and {len(rp.ir_angles_rad)} IR beams "
            f"({rp.ir_min_range_m:g}-{rp.ir_max_range_m:g} m) on the same axes [deg]: {axes}; "
            f"nothing looks behind the robot; max speed {rp.max_speed_m_s:g} m/s")


def comparison_table(rows: list[dict], key: str) -> str:
    """Per (key, method): success, collisions, time, path, clearance, BARN score."""
    body = []
    for (name, method), g in group_by(rows, key, "method").items():
        s = method_summary(g)
        body.append([name, method, s["runs"], pct(s["success_rate"]), pct(s["collision_rate"]),
                     s["mean_time_s"], s["mean_path_length_m"], s["mean_min_clearance_m"],
                     f"{s['mean_barn_score']:.3f}"])
    return markdown_table([key, "method", "runs", "success", "collided", "time [s]",
                           "path [m]", "clearance [m]", "BARN score"], body,
                          align="llrrrrrrr")


def causes_table(rows: list[dict]) -> str:
    """Counts of each failure cause per method."""
    groups = group_by(rows, "method")
    body = []
    for (method,), g in groups.items():
        body.append([method, len(g)] + [sum(1 for r in g if r["cause"] == c) for c in CAUSES])
    return markdown_table(["method", "runs"] + list(CAUSES), body)


SENSED_HALF_ANGLE_DEG = 90.0  # the 8 sensor axes span -78.75..+78.75 deg (+ half a sector)


def diagnostics_table(rows: list[dict]) -> str:
    """Per method, from the telemetry: where collisions touched (inside the sensed front half
    or beside/behind it), and how far the timeouts ended from the goal."""
    body = []
    for (method,), g in group_by(rows, "method").items():
        hits = [float(r["first_contact_bearing_deg"]) for r in g
                if float(r["collisions"]) > 0 and math.isfinite(float(r["first_contact_bearing_deg"]))]
        front = sum(1 for b in hits if abs(b) <= SENSED_HALF_ANGLE_DEG)
        t_o = [r for r in g if r["outcome"] == "timeout"]
        body.append([method, len(hits), front, len(hits) - front, len(t_o),
                     mean(r["final_goal_m"] for r in t_o),
                     mean(r["moved_last_20s_m"] for r in t_o),
                     mean(r["trap_detections"] for r in t_o)])
    return markdown_table(["method", "runs with a collision", "first contact in the sensed "
                           "front half", "first contact beside/behind", "timeouts",
                           "timeouts: final distance to goal [m]", "timeouts: moved in last "
                           "20 s [m]", "timeouts: trap detections / run"], body)


def run_barn(cfg: EvalConfig, runner: Runner, cache: dict) -> Section:
    """Every map of cfg.barn_index x METHODS x cfg.barn_seeds."""
    try:
        tasks = expand_sources([str(cfg.barn_index)])
    except ScenarioError as exc:
        raise EvaluationError(f"barn_index: {exc}") from None
    if cfg.barn_max_maps is not None:
        tasks = tasks[:cfg.barn_max_maps]
    results = runner.run(tasks, run_traced, methods=METHODS, seeds=cfg.barn_seeds,
                         robot_radius_m=cfg.barn_robot_radius_m)
    rows = [r["row"] for r in results]
    body = []
    for (method,), g in group_by(rows, "method").items():
        s = method_summary(g)
        body.append([method, s["runs"], pct(s["success_rate"], 1), pct(s["collision_rate"], 1),
                     s["mean_time_s"], s["mean_path_length_m"], s["mean_min_clearance_m"],
                     f"{s['mean_barn_score']:.3f}"])
    body.append(["DWA (published, 270-deg laser)", "-", pct(DWA_SUCCESS, 1), "-", "-", "-", "-",
                 "-"])
    table = markdown_table(["method", "runs", "success", "collided", "time [s] (successes)",
                            "path [m] (successes)", "clearance [m]", "BARN score"], body)
    per_map = group_by(rows, "scenario", "method")
    maps = list(dict.fromkeys(r["scenario"] for r in rows))
    success_by_method = {m: [method_summary(per_map[(mp, m)])["success_rate"]
                             if (mp, m) in per_map else 0.0 for mp in maps] for m in METHODS}
    fig_causes = figures.bar_figure(
        cfg.figures_dir / "barn_causes.png",
        f"BARN: outcome of {len(rows) // max(len(METHODS), 1)} runs per method",
        [c.replace("timeout: ", "t/o: ") for c in CAUSES],
        {m: [sum(1 for r in rows if r["method"] == m and r["cause"] == c) for c in CAUSES]
         for m in METHODS}, "runs")
    fig_maps = figures.bar_figure(
        cfg.figures_dir / "barn_success_per_map.png", "BARN: success rate per map",
        [mp.replace("barn_", "") for mp in maps], success_by_method, "success rate")
    md = (f"Index `{repo_relative(cfg.barn_index)}` ({len(tasks)} maps) x {len(METHODS)} methods x "
          f"{len(cfg.barn_seeds)} seeds; goal tolerance and time limit from the index; a "
          "collision ends the run as a failure. Robot: "
          f"{sensor_layout_text(cfg.barn_robot_radius_m)}.\n\n{table}\n\n"
          f"Failure causes (counts of runs):\n\n{causes_table(rows)}\n\n"
          f"From the telemetry:\n\n{diagnostics_table(rows)}\n\n"
          f"{_fig_link(cfg, fig_causes, 'BARN failure causes')}\n\n"
          f"{_fig_link(cfg, fig_maps, 'BARN success per map')}")
    return Section("barn", "BARN comparison", md, rows, [fig_causes, fig_maps])


def run_scenarios(cfg: EvalConfig, runner: Runner, cache: dict) -> Section:
    """The shipped scenarios (trap, cluttered, ...) x METHODS x cfg.seeds."""
    if cfg.comparison_scenarios is None:
        paths = [str(p) for p in sorted(cfg.scenarios_dir.glob("*.json"))]
    else:
        paths = [str(cfg.scenario(n)) for n in cfg.comparison_scenarios]
    if not paths:
        raise EvaluationError(f"scenarios_dir: no scenario *.json in {cfg.scenarios_dir}")
    tasks = expand_sources(paths)
    results = runner.run(tasks, run_traced, methods=METHODS)
    rows = [r["row"] for r in results]
    names = list(dict.fromkeys(r["scenario"] for r in rows))
    groups = group_by(rows, "scenario", "method")
    fig = figures.bar_figure(
        cfg.figures_dir / "scenarios_success.png", "Success rate per scenario", names,
        {m: [method_summary(groups[(n, m)])["success_rate"] if (n, m) in groups else 0.0
             for n in names] for m in METHODS}, "success rate")
    md = (f"Every scenario of `{cfg.scenarios_dir.name}/` x {len(METHODS)} methods x "
          f"{len(cfg.seeds)} seeds (scenario's own robot, limits and tolerance; collisions are "
          "counted but do not stop these runs). BARN score as defined above.\n\n"
          f"{comparison_table(rows, 'scenario')}\n\nFailure causes:\n\n{causes_table(rows)}\n\n"
          f"From the telemetry:\n\n{diagnostics_table(rows)}\n\n"
          f"{_fig_link(cfg, fig, 'success per scenario')}")
    return Section("scenarios", "Scenario comparison", md, rows, [fig])


COMPARISONS = {"barn": run_barn, "scenarios": run_scenarios}
