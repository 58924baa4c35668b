"""Method comparison on BARN maps, with the BARN score (the scenarios: evaluation/scenarios.py).

BARN score of one run = success x optimal_time / clip(actual_time, 2 optimal, 8 optimal),
optimal_time = straight-line start-goal distance / 2 m/s (`evaluation.runs.barn_score`).
Every map of the index is run with the index's own goal tolerance and time limit, collision =
failure (the index loader sets stop_on_collision), robot radius `EvalConfig.barn_robot_radius_m`.
"""

from __future__ import annotations

import math

from evaluation import figures
from evaluation.claims import Section, _fig_link
from evaluation.context import SENSOR_SUITES, EvalConfig, EvaluationError, Runner, repo_relative
from evaluation.runs import CAUSES, run_traced
from evaluation.stats import group_by, mean, method_summary
from evaluation.tables import markdown_table, pct
from sim.batch import expand_sources
from sim.scenario import ScenarioError

DWA_SUCCESS = 0.88  # published BARN baseline: DWA with a 270-degree laser (Perille et al. 2020)


def sensor_layout_text(radius_m: float) -> str:
    """The robot of the runs and its sensor suites, from nav.params (so the text follows the
    parameters)."""
    from nav.params import RobotParams, range_sensor_specs

    rp = RobotParams()
    axes = ", ".join(f"{math.degrees(a):+.2f}" for a in rp.sonar_angles_rad)
    suites = []
    for suite in SENSOR_SUITES:
        specs = range_sensor_specs(RobotParams(sensor_suite=suite))
        parts = []
        for spec in specs:
            lo, hi = math.degrees(min(spec.angles_rad)), math.degrees(max(spec.angles_rad))
            parts.append(f"{len(spec.angles_rad)} {spec.kind} ({spec.beam}, "
                         f"{spec.min_range_m:g}-{spec.max_range_m:g} m, axes {lo:+.2f}..{hi:+.2f} "
                         "deg)")
        suites.append(f"`{suite}`: {' + '.join(parts)}")
    return (f"robot radius {radius_m:.2f} m (BARN runs; the scenarios use their own, default "
            f"{rp.radius_m:.2f} m), max speed {rp.max_speed_m_s:g} m/s, 2 PIR, compass, indoor "
            f"GPS and encoders in every suite. Range sensors: {'; '.join(suites)}. The paper "
            f"suite's sonar cones are {math.degrees(rp.sonar_cone_rad):.0f} deg wide on the "
            f"axes [deg] {axes}: nothing looks behind the robot")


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


SANITY_GAP_POINTS = 10.0  # a DWA + lidar figure this far from the published one needs a why


def success_matrix(rows: list[dict], methods: tuple[str, ...], suites: tuple[str, ...]) -> str:
    """Success (collided) per method x sensor suite: the controlled comparison at a glance."""
    groups = group_by(rows, "method", "sensors")
    body = []
    for m in methods:
        cells = []
        for suite in suites:
            g = groups.get((m, suite))
            if not g:
                cells.append("-")
                continue
            s = method_summary(g)
            cells.append(f"{pct(s['success_rate'], 1)} ({pct(s['collision_rate'], 1)})")
        body.append([m] + cells)
    return markdown_table(["method"] + [f"{suite} suite" for suite in suites], body,
                          align="l" + "r" * len(suites))


def suite_table(rows: list[dict], key: str | None = None) -> str:
    """Per (key,) sensor suite and method: success, collisions, time, path, clearance, score."""
    keys = ((key,) if key else ()) + ("sensors", "method")
    body = []
    for group_key, g in group_by(rows, *keys).items():
        s = method_summary(g)
        body.append(list(group_key) + [
            s["runs"], pct(s["success_rate"], 1), pct(s["collision_rate"], 1), s["mean_time_s"],
            s["mean_path_length_m"], s["mean_min_clearance_m"], f"{s['mean_barn_score']:.3f}"])
    headers = ([key] if key else []) + ["sensors", "method", "runs", "success", "collided",
                                        "time [s] (successes)", "path [m] (successes)",
                                        "clearance [m]", "BARN score"]
    return markdown_table(headers, body, align="l" * len(keys) + "r" * 7)


def causes_by_suite(rows: list[dict]) -> str:
    """Counts of each failure cause per (sensor suite, method)."""
    body = []
    for (suite, method), g in group_by(rows, "sensors", "method").items():
        body.append([suite, method, len(g)] + [sum(1 for r in g if r["cause"] == c)
                                               for c in CAUSES])
    return markdown_table(["sensors", "method", "runs"] + list(CAUSES), body)


def sanity_check_text(rows: list[dict]) -> str:
    """DWA with the lidar suite against the published DWA figure (Perille et al. 2020)."""
    g = [r for r in rows if r["method"] == "dwa" and r["sensors"] == "lidar"]
    if not g:
        return "Simulator sanity check: not run (no `dwa` x `lidar` runs in this evaluation)."
    ours = method_summary(g)["success_rate"]
    gap = 100.0 * (ours - DWA_SUCCESS)
    verdict = ("within" if abs(gap) <= SANITY_GAP_POINTS else "more than")
    return (f"Simulator sanity check: `dwa` with the `lidar` suite reaches {pct(ours, 1)} of "
            f"{len(g)} runs against the published {pct(DWA_SUCCESS, 0)} for DWA on BARN "
            f"(Perille et al. 2020, a Jackal with a 270-degree laser in Gazebo): a difference of "
            f"{gap:+.1f} points, {verdict} {SANITY_GAP_POINTS:.0f} points (see the analysis "
            "below).")


def run_barn(cfg: EvalConfig, runner: Runner, cache: dict) -> Section:
    """Every map of cfg.barn_index x cfg.suites x the compared methods x cfg.barn_seeds."""
    try:
        tasks = expand_sources([str(cfg.barn_index)])
    except ScenarioError as exc:
        raise EvaluationError(f"barn_index: {exc}") from None
    if cfg.barn_max_maps is not None:
        tasks = tasks[:cfg.barn_max_maps]
    methods, suites = cfg.compared_methods, cfg.suites
    results = runner.run(tasks, run_traced, methods=methods, seeds=cfg.barn_seeds,
                         robot_radius_m=cfg.barn_robot_radius_m, sensors=suites)
    rows = [r["row"] for r in results]
    maps = list(dict.fromkeys(r["scenario"] for r in rows))
    per_map = group_by(rows, "sensors", "scenario", "method")
    figs = []
    for suite in suites:
        success_by_method = {m: [method_summary(per_map[(suite, mp, m)])["success_rate"]
                                 if (suite, mp, m) in per_map else 0.0 for mp in maps]
                             for m in methods}
        figs.append(figures.bar_figure(
            cfg.figures_dir / f"barn_success_per_map_{suite}.png",
            f"BARN, {suite} suite: success rate per map and method",
            [mp.replace("barn_", "") for mp in maps], success_by_method, "success rate"))
    fig_causes = figures.bar_figure(
        cfg.figures_dir / "barn_causes.png",
        f"BARN: outcome of {len(tasks) * len(cfg.barn_seeds)} runs per method and suite",
        [c.replace("timeout: ", "t/o: ") for c in CAUSES],
        {f"{m} / {suite}": [sum(1 for r in rows if r["method"] == m and r["sensors"] == suite
                                and r["cause"] == c) for c in CAUSES]
         for suite in suites for m in methods}, "runs")
    links = "\n\n".join(_fig_link(cfg, f, f"BARN success per map, {suite} suite")
                         for f, suite in zip(figs, suites, strict=True))
    md = (f"Index `{repo_relative(cfg.barn_index)}` ({len(tasks)} maps) x {len(suites)} sensor "
          f"suites x {len(methods)} methods x {len(cfg.barn_seeds)} seeds; goal tolerance and "
          "time limit from the index; a collision ends the run as a failure. Every method "
          "drives the same body with the same limits and reads the same fused certainty grid; "
          "only the sensor suite or the method changes between two cells of a row or a column. "
          f"Robot: {sensor_layout_text(cfg.barn_robot_radius_m)}.\n\n"
          f"Success (collided) per method and sensor suite:\n\n"
          f"{success_matrix(rows, methods, suites)}\n\n"
          f"{sanity_check_text(rows)}\n\n"
          f"All figures:\n\n{suite_table(rows)}\n\n"
          f"Failure causes (counts of runs):\n\n{causes_by_suite(rows)}\n\n"
          f"From the telemetry (paper suite):\n\n"
          f"{diagnostics_table([r for r in rows if r['sensors'] == 'paper'])}\n\n"
          f"{_fig_link(cfg, fig_causes, 'BARN failure causes')}\n\n{links}")
    return Section("barn", "BARN comparison", md, rows, [fig_causes, *figs])
