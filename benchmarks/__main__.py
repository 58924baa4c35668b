"""`python -m benchmarks [NAME ...]`: run every benchmark module (bench_*.py), or the named ones.

Each benchmark prints its own figures (medians, with a same-run reference where one exists).
`--quick` asks each for its small CI-sized version where it has one.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import platform
import sys
import time
from pathlib import Path


def main(argv: list[str]) -> int:
    quick = "--quick" in argv
    names = [a for a in argv if not a.startswith("--")]
    here = Path(__file__).resolve().parent
    modules = sorted(m.name for m in pkgutil.iter_modules([str(here)])
                     if m.name.startswith("bench_"))
    if names:
        unknown = [n for n in names if n not in modules and f"bench_{n}" not in modules]
        if unknown:
            print(f"benchmarks: unknown benchmark(s) {', '.join(unknown)}; "
                  f"available: {', '.join(modules)}", file=sys.stderr)
            return 2
        modules = [n if n in modules else f"bench_{n}" for n in names]
    print(f"# machine: {platform.machine()}, {platform.processor() or 'cpu'}, "
          f"Python {platform.python_version()}, {platform.system()}")
    failed = 0
    for name in modules:
        print(f"\n## {name}")
        start = time.perf_counter()
        module = importlib.import_module(f"benchmarks.{name}")
        try:
            takes_argv = bool(inspect.signature(module.main).parameters)
            result = module.main(["--quick"] if quick else []) if takes_argv else module.main()
        except Exception as exc:  # report and carry on with the other benchmarks
            print(f"FAILED: {type(exc).__name__}: {exc}")
            failed += 1
            continue
        failed += int(bool(result))
        print(f"({time.perf_counter() - start:.1f} s)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
