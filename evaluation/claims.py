"""The paper's claims (issue 6), each as a figure (PNG) and a markdown table.

Each `claim_*` takes the EvalConfig and the shared Runner and returns a `Section`: the markdown
that goes between the `generated:<name>` markers of docs/results.md, the per-run rows kept as CSV
under docs/eval-data/, and the figures written.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from evaluation import figures
from evaluation.context import FUSIONS, METHODS, EvalConfig, Runner
from evaluation.runs import run_patrol, run_traced
from evaluation.stats import group_by, mean, method_summary, minimum, std
from evaluation.tables import fmt, markdown_table, pct
from sim.batch import Task, load_task

PAPER_MSE = 0.012  # paper 5.2: 50,000 epochs reach MSE 0.012 in 15 s
PAPER_TRAINING_S = 15.0
TRAINING_HISTORY_EVERY = 100  # epochs between MSE samples of the error curve


@dataclass
class Section:
    """A generated section: markdown body, per-run CSV rows, figure paths."""

    name: str
    title: str
    markdown: str
    rows: list[dict] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)
    facts: dict = field(default_factory=dict)  # headline numbers for the summary


def _fig_link(cfg: EvalConfig, path: Path, caption: str) -> str:
    rel = path.relative_to(cfg.out_dir) if path.is_relative_to(cfg.out_dir) else path
    return f"![{caption}]({rel.as_posix()})"


def _map_of(task: Task, radius_m: float | None = None):
    """(segments (M,4), circles (C,3), bounds, start_xy, goal_xy, tolerance) of a task."""
    from sim.world import World

    sc = load_task(task, radius_m)
    world = World.from_scenario(sc)
    return (np.asarray(world.segments), np.asarray(world.circles), sc.bounds_m,
            (sc.start.x_m, sc.start.y_m), tuple(sc.goal), sc.goal_tolerance_m)


def _human_radius(task: Task) -> float:
    sc = load_task(task)
    return float(sc.humans[0].radius_m) if sc.humans else 0.25


def _paths(results: list[dict], method: str) -> list[np.ndarray]:
    return [np.asarray(r["trace"]["xy"], float) for r in results if r["row"]["method"] == method]


def _method_table(rows: list[dict], methods=METHODS) -> str:
    groups = group_by(rows, "method")
    body = []
    for m in methods:
        g = groups.get((m,), [])
        if not g:
            continue
        s = method_summary(g)
        body.append([m, s["runs"], pct(s["success_rate"]), pct(s["collision_rate"]),
                     s["mean_collisions"], s["mean_time_s"], s["mean_path_length_m"],
                     s["mean_min_clearance_m"], s["min_min_clearance_m"]])
    return markdown_table(["method", "runs", "success", "runs with a collision",
                           "collisions / run", "time [s] (successes)", "path [m] (successes)",
                           "min clearance [m] (mean)", "min clearance [m] (worst)"], body)


def _causes_line(rows: list[dict]) -> str:
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["cause"]] = counts.get(r["cause"], 0) + 1
    return ", ".join(f"{k}: {v}" for k, v in sorted(counts.items(), key=lambda kv: -kv[1]))


# ---------------------------------------------------------------------------------------------
# 1, 2: training and generalisation


def _train(cfg: EvalConfig):
    from nav.neural import SteeringNetwork, train
    from nav.params import NetworkParams
    from nav.teacher import DEFAULT_TRAINING_SET, load_training_set
    from nav.train_cli import DEFAULT_INIT_SEED

    params = NetworkParams()
    ts = load_training_set(DEFAULT_TRAINING_SET)
    net = SteeringNetwork.initial(np.random.default_rng(DEFAULT_INIT_SEED))
    result = train(net, ts.train_inputs, ts.train_targets, cfg.training_epochs,
                   params.learning_rate, params.momentum,
                   callback_every=min(TRAINING_HISTORY_EVERY, cfg.training_epochs))
    return ts, result, params, DEFAULT_INIT_SEED


def claim_training(cfg: EvalConfig, runner: Runner, cache: dict) -> Section:
    """Claim 1: 50,000 epochs of batch backprop reach MSE <= 0.012 (paper: in 15 s)."""
    if "training" not in cache:
        cache["training"] = _train(cfg)
    ts, result, params, init_seed = cache["training"]
    hist_e, hist_mse = result.history_epochs, result.mse_history
    below = np.nonzero(hist_mse <= PAPER_MSE)[0]
    first = int(hist_e[below[0]]) if below.size else None
    fig = figures.curve_figure(cfg.figures_dir / "training_error.png",
                               f"Training error, 10-5-8 network ({result.epochs_run} epochs)",
                               hist_e, hist_mse, "epoch", "MSE", log_y=True, hline=PAPER_MSE,
                               hline_label="paper: 0.012")
    table = markdown_table(
        ["quantity", "ours", "paper (5.2)"],
        [["epochs", result.epochs_run, 50_000],
         ["final MSE (training patterns)", fmt(result.final_mse, 5), fmt(PAPER_MSE, 3)],
         ["first epoch with MSE <= 0.012", first if first is not None else "never", "-"],
         ["wall-clock seconds", fmt(result.seconds, 2), fmt(PAPER_TRAINING_S, 0)],
         ["training patterns", int(ts.train_inputs.shape[0]), "-"]])
    verdict = "reproduced" if result.final_mse <= PAPER_MSE else "NOT reproduced"
    md = (f"Batch backpropagation with momentum (learning rate {params.learning_rate}, momentum "
          f"{params.momentum}, initial weights from seed {init_seed}) on the shipped training "
          f"set `resources/training_set.csv`. Claim **{verdict}**: final MSE "
          f"{result.final_mse:.5f} after {result.epochs_run} epochs in {result.seconds:.2f} s.\n\n"
          f"{table}\n\n{_fig_link(cfg, fig, 'training error curve')}")
    rows = [{"epoch": int(e), "mse": float(m)} for e, m in zip(hist_e, hist_mse, strict=True)]
    return Section("training", "1. Training (paper 5.2)", md, rows, [fig],
                   {"final_mse": result.final_mse, "seconds": result.seconds})


def claim_generalisation(cfg: EvalConfig, runner: Runner, cache: dict) -> Section:
    """Claim 2: the net answers held-back patterns with the teacher's (or the closest) class."""
    from nav.neural import SteeringNetwork, evaluate, evaluate_labels
    from nav.teacher import N_OUTPUTS

    if "training" not in cache:
        cache["training"] = _train(cfg)
    ts, result, params, _ = cache["training"]
    nets = {"trained here": result.network, "shipped weights": SteeringNetwork.load_default()}
    rows, body = [], []
    per_class: dict[str, list[float]] = {}
    held_x, held_y = ts.heldout_inputs, ts.heldout_labels
    for label, net in nets.items():
        ev = evaluate(net, ts)
        body.append([label, ev.heldout_count, pct(ev.train_accuracy, 1),
                     pct(ev.heldout_accuracy, 1), pct(ev.heldout_near_accuracy, 1)])
        pred = np.asarray(net.predict(held_x))
        exact_by_class = []
        for k in range(N_OUTPUTS):
            sel = held_y == k
            exact, near = evaluate_labels(pred[sel], held_y[sel])
            rows.append({"network": label, "class": k, "correction_deg":
                         params.output_corrections_deg[k], "heldout_patterns": int(sel.sum()),
                         "exact": exact, "near": near})
            exact_by_class.append(exact)
        per_class[f"{label}: exact"] = exact_by_class
    overall = markdown_table(["network", "held-back patterns", "train accuracy",
                              "held-back exact", "held-back near"], body)
    cls_rows = [[r["class"], fmt(r["correction_deg"], 0), r["heldout_patterns"],
                 pct(r["exact"], 1), pct(r["near"], 1)]
                for r in rows if r["network"] == "trained here"]
    cls_table = markdown_table(["class", "theta [deg]", "held-back patterns", "exact", "near"],
                               cls_rows)
    fig = figures.bar_figure(cfg.figures_dir / "generalisation.png",
                             "Held-back patterns answered exactly, per teacher class",
                             [f"{k}: {params.output_corrections_deg[k]:+.0f} deg"
                              for k in range(N_OUTPUTS)],
                             {k: [0.0 if math.isnan(v) else v for v in vals]
                              for k, vals in per_class.items()}, "fraction exact")
    md = ("Accuracy against the teacher rule (`nav/teacher.py`) on the patterns held back from "
          "training. *Exact* = the teacher's class; *near* = the same turn side and a magnitude "
          "within one step of Table 1 (the paper's \"closest output\").\n\n"
          f"{overall}\n\nPer class (network trained here):\n\n{cls_table}\n\n"
          f"{_fig_link(cfg, fig, 'held-back accuracy per class')}")
    return Section("generalisation", "2. Generalisation to unseen patterns (paper 3.2)", md,
                   rows, [fig])


# ---------------------------------------------------------------------------------------------
# 3, 4, 5: the paper's figures in the simulator


def _scenario_runs(cfg: EvalConfig, runner: Runner, name: str, methods=METHODS):
    path = str(cfg.scenario(name))
    # the same Task as sim.batch.expand_sources makes, so the scenario comparison reuses these runs
    task = Task(source=path, scenario_path=path)
    return task, runner.run([task], run_traced, methods=methods)


def claim_fig11(cfg: EvalConfig, runner: Runner, cache: dict) -> Section:
    """Claim 3: Fig. 11, one obstacle between start and goal: avoided, goal reached."""
    task, results = _scenario_runs(cfg, runner, "fig11_obstacle")
    rows = [r["row"] for r in results]
    seg, circ, bounds, start, goal, tol = _map_of(task)
    fig = figures.trajectories_figure(
        cfg.figures_dir / "fig11_obstacle.png", "Fig. 11: obstacle avoidance, method paper",
        seg, circ, bounds, start, goal, {"paper": _paths(results, "paper")}, goal_tolerance_m=tol)
    paper = [r for r in rows if r["method"] == "paper"]
    md = (f"`resources/scenarios/fig11_obstacle.json`, {len(cfg.seeds)} seeds per method. "
          f"Outcomes of the paper method: {_causes_line(paper)}.\n\n{_method_table(rows)}\n\n"
          f"{_fig_link(cfg, fig, 'Fig. 11 trajectories')}")
    return Section("fig11", "3. Fig. 11: one obstacle", md, rows, [fig],
                   {"paper_success": method_summary(paper)["success_rate"]})


def claim_fig12(cfg: EvalConfig, runner: Runner, cache: dict) -> Section:
    """Claim 4: Fig. 12, a human and an obstacle: the human is passed more widely."""
    task, results = _scenario_runs(cfg, runner, "fig12_human_obstacle")
    rows = [r["row"] for r in results]
    body = []
    for m in METHODS:
        g = [r for r in rows if r["method"] == m]
        if not g:
            continue
        wider = sum(1 for r in g if float(r["min_human_clearance_m"]) >
                    float(r["min_clearance_m"]))
        body.append([m, len(g), pct(method_summary(g)["success_rate"]),
                     mean(r["min_human_clearance_m"] for r in g),
                     minimum(r["min_human_clearance_m"] for r in g),
                     mean(r["min_clearance_m"] for r in g), minimum(r["min_clearance_m"] for r in g),
                     f"{wider}/{len(g)}"])
    table = markdown_table(["method", "runs", "success", "human clearance [m] (mean)",
                            "human (worst)", "obstacle clearance [m] (mean)", "obstacle (worst)",
                            "runs passing the human more widely"], body)
    seg, circ, bounds, start, goal, tol = _map_of(task)
    paper = [r for r in results if r["row"]["method"] == "paper"]
    human_paths = []
    if paper:
        h = np.asarray(paper[0]["trace"]["humans"], float)
        human_paths = [h[:, 2 * i:2 * i + 2] for i in range(h.shape[1] // 2)] if h.size else []
    fig = figures.trajectories_figure(
        cfg.figures_dir / "fig12_human_obstacle.png",
        "Fig. 12: human and obstacle, method paper", seg, circ, bounds, start, goal,
        {"paper": _paths(results, "paper")}, human_paths, goal_tolerance_m=tol,
        human_radius_m=_human_radius(task))
    md = (f"`resources/scenarios/fig12_human_obstacle.json`, {len(cfg.seeds)} seeds per method. "
          "Clearances are body surface to surface, minimum over each run.\n\n"
          f"{table}\n\n{_method_table(rows)}\n\n{_fig_link(cfg, fig, 'Fig. 12 trajectories')}")
    return Section("fig12", "4. Fig. 12: a human and an obstacle", md, rows, [fig])


def claim_trap(cfg: EvalConfig, runner: Runner, cache: dict) -> Section:
    """Claim 5: the U trap of Fig. 7: vfh is caught, paper (AGPM) escapes and arrives."""
    task, results = _scenario_runs(cfg, runner, "fig7_trap")
    rows = [r["row"] for r in results]
    body = []
    for m in METHODS:
        g = [r for r in rows if r["method"] == m]
        if not g:
            continue
        body.append([m, len(g), pct(method_summary(g)["success_rate"]),
                     mean(r["trap_detections"] for r in g), mean(r["trap_escapes"] for r in g),
                     mean(r["final_goal_m"] for r in g), _causes_line(g)])
    table = markdown_table(["method", "runs", "success", "trap detections / run",
                            "escapes / run", "final distance to goal [m]", "outcomes"], body,
                           align="lrrrrrl")
    seg, circ, bounds, start, goal, tol = _map_of(task)
    fig = figures.trajectories_figure(
        cfg.figures_dir / "fig7_trap.png", "U trap: vfh vs paper (AGPM)", seg, circ, bounds,
        start, goal, {"vfh": _paths(results, "vfh"), "paper": _paths(results, "paper")},
        goal_tolerance_m=tol)
    md = (f"`resources/scenarios/fig7_trap.json`, {len(cfg.seeds)} seeds per method.\n\n"
          f"{table}\n\n{_method_table(rows)}\n\n{_fig_link(cfg, fig, 'trap trajectories')}")
    return Section("trap", "5. Trap recovery (AGPM, paper 3.4)", md, rows, [fig])


# ---------------------------------------------------------------------------------------------
# 6: localisation


def _error_matrix(results: list[dict], t_grid: np.ndarray) -> np.ndarray:
    """(R, T) error of each run sampled on t_grid (NaN after a run ended)."""
    out = np.full((len(results), len(t_grid)), np.nan)
    for i, r in enumerate(results):
        t = np.asarray(r["trace"]["err_t_s"], float)
        e = np.asarray(r["trace"]["err_m"], float)
        if t.size:
            vals = np.interp(t_grid, t, e)
            out[i] = np.where(t_grid <= t[-1] + 1e-9, vals, np.nan)
    return out


def claim_localisation(cfg: EvalConfig, runner: Runner, cache: dict) -> Section:
    """Claim 6 (section 4): GPS + compass keep the position error bounded; odometry drifts."""
    from evaluation.runs import PATROL_WAYPOINTS

    task = Task(source="patrol")
    limit = cfg.patrol_time_s if cfg.time_limit_s is None else cfg.time_limit_s
    results = runner.run([task], run_patrol, methods=("paper",), fusions=FUSIONS,
                         time_limit_s=limit)
    rows = [r["row"] for r in results]
    t_grid = np.arange(0.0, limit + 1e-9, 1.0)
    series, body = {}, []
    for f in FUSIONS:
        res = [r for r in results if r["row"]["fusion"] == f]
        series[f] = _error_matrix(res, t_grid)
        g = [r["row"] for r in res]
        body.append([f, len(g), mean(r["localization_rms_m"] for r in g),
                     std(r["localization_rms_m"] for r in g),
                     mean(r["final_position_error_m"] for r in g),
                     std(r["final_position_error_m"] for r in g),
                     mean(r["waypoints_reached"] for r in g), mean(r["collisions"] for r in g)])
    table = markdown_table(["fusion", "runs", "RMS error [m] (mean)", "RMS (sd)",
                            "final error [m] (mean)", "final (sd)", "waypoints reached / run",
                            "collisions / run"], body, digits=3)
    fig = figures.band_figure(cfg.figures_dir / "localisation_error.png",
                              f"Position error on a {limit:.0f} s patrol (method paper)",
                              t_grid, series, y_label="position error [m] (log)",
                              log_y=True)
    route = " -> ".join(f"({x:g}, {y:g})" for x, y in PATROL_WAYPOINTS)
    md = (f"A {limit:.0f} s patrol built in code (`evaluation.runs.patrol_scenario`: open "
          f"12 m x 10 m hall, 4 ceiling receivers, two pillars; waypoints {route} repeated, the "
          "next one chosen when the robot's *estimate* is within 0.6 m), method paper, "
          f"{len(cfg.seeds)} seeds per fusion mode. Error = |estimated - true position|.\n\n"
          f"{table}\n\n{_fig_link(cfg, fig, 'localisation error vs time')}")
    return Section("localisation", "6. Localisation (paper section 4)", md, rows, [fig])


CLAIMS: dict[str, Callable[[EvalConfig, Runner, dict], Section]] = {
    "training": claim_training, "generalisation": claim_generalisation, "fig11": claim_fig11,
    "fig12": claim_fig12, "trap": claim_trap, "localisation": claim_localisation}
