"""`python -m evaluation --out docs [--quick] [--seeds N] [--workers N] [--only claim,...]`

Runs the paper's claims and the method comparisons, writes docs/figures/*.png, per-run CSVs in
docs/eval-data/ and the generated sections of docs/results.md. `--bench` runs the benchmarks
instead and rewrites the performance section. Exit status 0 = done, 2 = bad options or input.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

from evaluation.barn import run_barn
from evaluation.claims import CLAIMS
from evaluation.context import (
    BARN_INDEX,
    REPO,
    SCENARIOS_DIR,
    SENSOR_SUITES,
    EvalConfig,
    EvaluationError,
    Runner,
    compared_methods,
)
from evaluation.crowd import run_crowds
from evaluation.report import (
    BASELINE_DIR_NAME,
    ReportError,
    before_after,
    ensure_baseline,
    save_rows,
    update_results,
)
from evaluation.scenarios import run_scenarios

COMPARISONS = {"barn": run_barn, "scenarios": run_scenarios}
CROWDS = {"crowds": run_crowds}  # evaluation/crowd.py: the crowd scenarios, social metrics
ALL_PARTS = tuple(CLAIMS) + tuple(COMPARISONS) + tuple(CROWDS)
QUICK_TRAINING_EPOCHS = 2000
QUICK_BARN_MAPS = 2
QUICK_PATROL_S = 60.0
QUICK_SCENARIOS = ("fig7_trap", "cluttered_field")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:
        raise EvaluationError(message)


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m evaluation", description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=REPO / "docs", help="docs folder (results.md)")
    p.add_argument("--quick", action="store_true",
                   help="1 seed, short training, 2 BARN maps, 2 scenarios (about a minute)")
    p.add_argument("--seeds", type=_positive, default=None, help="seeds 0..N-1 (default 20)")
    p.add_argument("--barn-seeds", type=_positive, default=None, help="BARN seeds (default 5)")
    p.add_argument("--workers", type=_positive, default=2, help="process-pool size (1 = serial)")
    p.add_argument("--only", default=None,
                   help=f"comma-separated parts to run: {','.join(ALL_PARTS)}")
    p.add_argument("--methods", default=None,
                   help="comma-separated methods of the comparisons (default: every one)")
    p.add_argument("--suites", default=",".join(SENSOR_SUITES),
                   help=f"comma-separated sensor suites of the comparisons "
                        f"(default {','.join(SENSOR_SUITES)})")
    p.add_argument("--barn-index", type=Path, default=BARN_INDEX)
    p.add_argument("--scenarios-dir", type=Path, default=SCENARIOS_DIR)
    p.add_argument("--epochs", type=_positive, default=None, help="training epochs")
    p.add_argument("--time-limit", type=float, default=None, metavar="S",
                   help="override every run's time limit [s] (smoke tests only)")
    p.add_argument("--before", type=Path, default=None,
                   help="folder of an earlier run's CSVs (default docs/eval-data/baseline)")
    p.add_argument("--bench", action="store_true",
                   help="run `python -m benchmarks` and rewrite the performance section")
    return p


def _config(args: argparse.Namespace) -> EvalConfig:
    n_seeds = args.seeds if args.seeds is not None else (1 if args.quick else 20)
    barn_seeds = args.barn_seeds if args.barn_seeds is not None else (1 if args.quick else 5)
    epochs = args.epochs or (QUICK_TRAINING_EPOCHS if args.quick else 50_000)
    cfg = EvalConfig(out_dir=args.out, seeds=tuple(range(n_seeds)),
                     barn_seeds=tuple(range(barn_seeds)), workers=args.workers,
                     quick=args.quick, scenarios_dir=args.scenarios_dir,
                     barn_index=args.barn_index, training_epochs=epochs,
                     before_dir=args.before,
                     methods=_names(args.methods, compared_methods(), "--methods"),
                     suites=_names(args.suites, SENSOR_SUITES, "--suites"))
    if args.time_limit is not None:
        if not (math.isfinite(args.time_limit) and args.time_limit > 0):
            raise EvaluationError(f"--time-limit: must be a finite number > 0, got "
                                  f"{args.time_limit}")
        cfg.time_limit_s = float(args.time_limit)
    if args.quick:
        cfg.barn_max_maps = QUICK_BARN_MAPS
        cfg.patrol_time_s = QUICK_PATROL_S
        cfg.comparison_scenarios = tuple(n for n in QUICK_SCENARIOS
                                         if (cfg.scenarios_dir / f"{n}.json").is_file()) or None
    return cfg


def _names(text: str | None, known: tuple[str, ...], option: str) -> tuple[str, ...] | None:
    """A comma-separated choice among `known` (None when the option was not given)."""
    if text is None:
        return None
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    unknown = [n for n in names if n not in known]
    if unknown or not names:
        raise EvaluationError(f"{option}: unknown name(s) {', '.join(unknown) or '(none)'}; "
                              f"choose from {','.join(known)}")
    return names


def _parts(only: str | None) -> list[str]:
    if only is None:
        return list(ALL_PARTS)
    names = [n.strip() for n in only.split(",") if n.strip()]
    unknown = [n for n in names if n not in ALL_PARTS]
    if unknown or not names:
        raise EvaluationError(f"--only: unknown part(s) {', '.join(unknown) or '(none)'}; "
                              f"choose from {','.join(ALL_PARTS)}")
    return names


def run(args: argparse.Namespace) -> int:
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    results_md = out / "results.md"
    if args.bench:
        from evaluation.bench import bench_section

        update_results(results_md, [("performance", "Performance", bench_section(REPO))])
        print(f"wrote the performance section of {results_md}")
        return 0
    cfg = _config(args)
    parts = _parts(args.only)
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    started = time.perf_counter()
    sections, cache = [], {}
    with Runner(cfg) as runner:
        for name in parts:
            t0 = time.perf_counter()
            fn = CLAIMS.get(name) or COMPARISONS.get(name) or CROWDS[name]
            section = fn(cfg, runner, cache)
            sections.append(section)
            print(f"{name}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    current = {}
    for s in sections:
        save_rows(cfg.data_dir, s.name, s.rows)
        current[s.name] = s.rows
    before = cfg.before_dir if cfg.before_dir is not None \
        else ensure_baseline(cfg.data_dir, [s.name for s in sections])
    if before is not None and not before.is_dir():
        raise EvaluationError(f"--before: {before} is not a folder")
    elapsed = time.perf_counter() - started
    cmd = "python -m evaluation " + " ".join(args.argv_shown)
    meta = (f"Generated by `{cmd}` in {elapsed:.0f} s ({cfg.workers} worker processes); "
            f"seeds 0..{len(cfg.seeds) - 1} for the claims and scenarios, "
            f"{len(cfg.barn_seeds)} per BARN map. Per-run CSVs: `{cfg.data_dir.name}/`.")
    generated = [(s.name, s.title, s.markdown) for s in sections]
    generated.append(("run-info", "How these numbers were made", meta))
    rel = before.relative_to(out) if before.is_relative_to(out) else before
    generated.append(("before-after", "Before / after",
                      f"Earlier run: `{rel.as_posix()}/` "
                      f"({'the saved baseline' if before.name == BASELINE_DIR_NAME else 'given'}"
                      f").\n\n{before_after(before, current)}"))
    update_results(results_md, generated)
    print(f"wrote {results_md} ({len(sections)} sections) in {elapsed:.0f} s")
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = build_parser().parse_args(argv)
        args.argv_shown = argv
        return run(args)
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    except (EvaluationError, ReportError, ValueError) as exc:
        print(f"evaluation: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
