"""The `fusionnav` command: no arguments opens the desktop app; subcommands run headless.

Each subcommand lives with the package it belongs to and is imported lazily, so the headless
commands never import Qt. Adding one is one line in SUBCOMMANDS (module, function(argv) -> int).

Every subcommand runs inside one error boundary (`run_subcommand`):
- input problems are the subcommand's own business: one line naming the file, field and why on
  stderr, exit status 2;
- Ctrl-C: the subcommand stops cleanly (a batch keeps its finished rows), then exit status 130
  with one line, no traceback;
- anything else is an internal error: one line on stderr saying where the full traceback was
  written (a file in the temporary folder), exit status 1; `--debug` prints the traceback too.
"""

from __future__ import annotations

import os
import sys
import tempfile
import traceback
from pathlib import Path

SUBCOMMANDS = {
    "train": ("nav.train_cli", "main"),
    "run": ("sim.cli", "run_main"),
    "batch": ("sim.cli", "batch_main"),
    "emulate": ("hardware.emulator_cli", "main"),
    "drive": ("hardware.drive_cli", "main"),
}

EXIT_INTERNAL_ERROR = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for a Ctrl-C'd program

USAGE = """usage: fusionnav [SUBCOMMAND] [options] [--debug]
       fusionnav [SCENARIO.json]

With no subcommand, opens the FusionNav desktop workbench (on SCENARIO.json if given).

subcommands:
  run       run one scenario or ROS map headless and print metrics
  batch     run scenarios x seeds x methods x fusion modes, write a CSV table
  train     train the 10-5-8 steering network and write its weights
  emulate   run a simulated robot that speaks the wire protocol
  drive     drive a real robot to a goal without the app (telemetry for monitors)

'fusionnav SUBCOMMAND --help' describes each one. --debug prints the traceback of an internal
error (otherwise it is written to a file and one line names that file).
"""


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())[:300] or type(exc).__name__


def write_traceback(name: str, exc: BaseException) -> Path | None:
    """Write the traceback of `exc` to a new file in the temporary folder; its path (or None)."""
    try:
        fd, path = tempfile.mkstemp(prefix=f"fusionnav-{name}-", suffix=".traceback.txt")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(f"fusionnav {name} {' '.join(sys.argv[2:])}\n\n")
            fh.writelines(traceback.format_exception(type(exc), exc, exc.__traceback__))
    except OSError:
        return None
    return Path(path)


def run_subcommand(name: str, argv: list[str], debug: bool = False) -> int:
    """Run SUBCOMMANDS[name](argv) inside the error boundary; returns the exit status."""
    import importlib

    module_name, func_name = SUBCOMMANDS[name]
    try:
        func = getattr(importlib.import_module(module_name), func_name)
        return int(func(argv) or 0)
    except KeyboardInterrupt:
        print(f"fusionnav {name}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemExit as exc:  # argparse --help, or a subcommand that exits
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    except BrokenPipeError:  # stdout closed early (`fusionnav run --json | head -c 10`)
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_INTERNAL_ERROR
    except Exception as exc:  # noqa: BLE001 - the boundary: one line, traceback to a file
        from sim.batch import caused_by_interrupt

        if caused_by_interrupt(exc):  # Ctrl-C inside a compiled kernel
            print(f"fusionnav {name}: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        if debug:
            traceback.print_exc()
        where = write_traceback(name, exc)
        place = f"traceback in {where}" if where is not None else "no traceback file"
        print(f"fusionnav {name}: internal error: {type(exc).__name__}: {_one_line(exc)} "
              f"({place}; --debug prints it)", file=sys.stderr)
        return EXIT_INTERNAL_ERROR


def looks_like_scenario(arg: str) -> bool:
    """`fusionnav my.json` opens the app on that file (a first argument that is no subcommand)."""
    return arg.lower().endswith(".json") or os.path.isfile(arg)


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args
    args = [a for a in args if a != "--debug"]
    if args and args[0] in ("-h", "--help"):
        print(USAGE)
        return 0
    if not args or args[0].startswith("-") or (args[0] not in SUBCOMMANDS
                                               and looks_like_scenario(args[0])):
        from app.main import main as gui_main

        return gui_main(args)
    name, rest = args[0], args[1:]
    if name not in SUBCOMMANDS:
        print(f"fusionnav: unknown subcommand '{name}' (choose from {', '.join(SUBCOMMANDS)}, "
              "or give a scenario .json to open in the app)", file=sys.stderr)
        return EXIT_BAD_INPUT
    return run_subcommand(name, rest, debug)


if __name__ == "__main__":
    sys.exit(main())
