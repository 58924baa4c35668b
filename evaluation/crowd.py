"""The crowd section of docs/results.md: every method x crowd scenario x seed, social metrics.

The crowd scenarios (sim/crowd_library.py) are run with `run_crowd`, which adds the social
metrics of sim.metrics.SocialMetrics (gap, Hall's zones, contacts by who closed the distance,
the humans' detour and delay against the same crowd run without the robot) to the batch row.
"""

from __future__ import annotations

from evaluation.claims import Section
from evaluation.context import EvalConfig, Runner
from evaluation.stats import group_by, mean, minimum, truthy
from evaluation.tables import markdown_table, pct
from sim.batch import Job, expand_sources, load_task
from sim.crowd_library import CROWD_BUILDERS

CROWD_SCENARIOS = tuple(CROWD_BUILDERS)
SOCIAL_KEYS = ("humans", "min_human_gap_m", "intimate_time_s", "personal_time_s", "contacts",
               "robot_contacts", "human_contacts", "humans_extra_path_m", "humans_delay_s")


def run_crowd(job: Job) -> dict:
    """One crowd run in this process: {"row": batch row + the social metrics}."""
    from sim.crowd import run_with_social_metrics
    from sim.engine import Simulation

    scenario = load_task(job.task, job.robot_radius_m)
    sim = Simulation(scenario, method=job.method, fusion=job.fusion, seed=job.seed)
    metrics, social = run_with_social_metrics(sim, time_limit_s=job.time_limit_s)
    row = {"source": job.task.source, "scenario": scenario.name, "method": sim.method,
           "fusion": sim.fusion, "sensors": sim.nav_params.robot.sensor_suite, "seed": job.seed}
    row.update(metrics.to_dict())
    row.update({k: getattr(social, k) for k in SOCIAL_KEYS})
    return {"row": row}


def crowd_table(rows: list[dict]) -> str:
    body = []
    for (name, method), g in group_by(rows, "scenario", "method").items():
        ok = [r for r in g if truthy(r["success"])]
        body.append([name, method, len(g), pct(len(ok) / len(g)), mean(r["time_s"] for r in ok),
                     minimum(r["min_human_gap_m"] for r in g),
                     mean(r["min_human_gap_m"] for r in g),
                     mean(r["intimate_time_s"] for r in g), mean(r["personal_time_s"] for r in g),
                     sum(int(r["robot_contacts"]) for r in g),
                     sum(int(r["human_contacts"]) for r in g),
                     mean(r["humans_extra_path_m"] for r in g),
                     mean(r["humans_delay_s"] for r in g)])
    return markdown_table(
        ["scenario", "method", "runs", "success", "time [s] (successes)", "min gap [m]",
         "mean min gap [m]", "intimate [s]", "personal [s]", "robot's contacts",
         "humans' contacts", "humans' detour [m]", "humans' delay [s]"], body,
        align="llrrrrrrrrrrr")


def run_crowds(cfg: EvalConfig, runner: Runner, cache: dict) -> Section:
    """CROWD_SCENARIOS (those in cfg.scenarios_dir) x every method x cfg.seeds."""
    present = [n for n in CROWD_SCENARIOS if (cfg.scenarios_dir / f"{n}.json").is_file()]
    if not present:
        return Section("crowds", "Crowds: social humans",
                       f"No crowd scenario ({', '.join(CROWD_SCENARIOS)}) in "
                       f"`{cfg.scenarios_dir.name}/`: not run.")
    paths = [str(cfg.scenario(n)) for n in present]
    methods = cfg.compared_methods
    results = runner.run(expand_sources(paths), run_crowd, methods=methods)
    rows = [r["row"] for r in results]
    robot_contacts = {m: sum(int(r["robot_contacts"]) for r in rows if r["method"] == m)
                      for m in methods}
    md = (f"The crowd scenarios ({', '.join(f'`{n}`' for n in present)}) x "
          f"{len(methods)} methods x {len(cfg.seeds)} seeds. Every human is `social`: a social "
          "force pedestrian (Helbing & Molnar 1995, sim/crowd.py) that walks its route and "
          "steps around the others, the walls and the robot. Gaps are body surface to body "
          "surface, sampled at 10 Hz; intimate / personal = robot time inside a human's 0.45 m "
          "/ 1.2 m zone, summed over the humans, per run; a contact (gap <= 2 cm) is the "
          "robot's when its speed toward the human exceeded the human's speed toward it over "
          "the step that closed it (both along the step's chord, so that they add up to the "
          "distance closed), else the human's (a walker closing on a robot that waits "
          "or drives away); detour and delay are what the robot cost the humans, summed over "
          "them, against the same crowd run without the robot for as long (means per run; a crowd is "
          "chaotic, so a small robot-made change can also spare the humans some of their own "
          "encounters: a negative detour or delay)."
          f"\n\n{crowd_table(rows)}\n\nContacts the robot caused, all crowd runs: "
          + ", ".join(f"{m} {n}" for m, n in robot_contacts.items()) + ".")
    return Section("crowds", "Crowds: social humans", md, rows,
                   facts={"robot_contacts": robot_contacts})
