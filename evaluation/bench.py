"""`python -m evaluation --bench`: run `python -m benchmarks` and tabulate its output.

The benchmark runner prints `## bench_name` headers, each benchmark's own lines, then
`(N.N s)`; `parse_benchmarks` turns that into one row per benchmark.
"""

from __future__ import annotations

import os
import platform
import re
import subprocess
import sys
from pathlib import Path

from evaluation.tables import markdown_table

BENCH_TIMEOUT_S = 1200.0


def machine_text() -> str:
    """nproc, CPU model (from /proc/cpuinfo when there is one) and the Python version."""
    model = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.lower().startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"{os.cpu_count()} CPUs ({model}), Python {platform.python_version()}, "
            f"{platform.system()} {platform.machine()}")


def parse_benchmarks(output: str) -> list[tuple[str, list[str], str]]:
    """(name, result lines, seconds text) per `## name` block of the runner's output."""
    blocks: list[tuple[str, list[str], str]] = []
    name, lines, secs = None, [], ""
    for raw in output.splitlines():
        line = raw.rstrip()
        head = re.fullmatch(r"## (\S+)", line)
        if head:
            if name is not None:
                blocks.append((name, lines, secs))
            name, lines, secs = head.group(1), [], ""
            continue
        if name is None or not line:
            continue
        done = re.fullmatch(r"\(([\d.]+) s\)", line)
        if done:
            secs = done.group(1)
        else:
            lines.append(line.strip())
    if name is not None:
        blocks.append((name, lines, secs))
    return blocks


def bench_table(output: str) -> str:
    rows = [[name, "<br>".join(lines) if lines else "-", secs or "-"]
            for name, lines, secs in parse_benchmarks(output)]
    return markdown_table(["benchmark", "result (medians as printed)", "run time [s]"], rows,
                          align="llr")


def run_benchmarks(repo: Path, quick: bool = False) -> tuple[str, str]:
    """(command text, stdout) of the benchmark runner in a subprocess."""
    cmd = [sys.executable, "-m", "benchmarks"] + (["--quick"] if quick else [])
    proc = subprocess.run(cmd, cwd=repo, capture_output=True, text=True, timeout=BENCH_TIMEOUT_S,
                          env={**os.environ, "QT_QPA_PLATFORM": "offscreen"})
    shown = "QT_QPA_PLATFORM=offscreen .venv/bin/python -m benchmarks" + (" --quick" if quick
                                                                         else "")
    return shown, proc.stdout + (f"\n(exit status {proc.returncode})" if proc.returncode else "")


def bench_section(repo: Path, quick: bool = False) -> str:
    shown, out = run_benchmarks(repo, quick)
    return (f"Machine: {machine_text()}. Command: `{shown}` (via `python -m evaluation --bench`)."
            f"\n\n{bench_table(out)}")
