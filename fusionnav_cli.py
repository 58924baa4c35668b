"""The `fusionnav` command: no arguments opens the desktop app; subcommands run headless.

Each subcommand lives with the package it belongs to and is imported lazily, so the headless
commands never import Qt.
"""

from __future__ import annotations

import sys

SUBCOMMANDS = {
    "train": ("nav.train_cli", "main"),
    "run": ("sim.cli", "run_main"),
    "batch": ("sim.cli", "batch_main"),
    "emulate": ("hardware.emulator_cli", "main"),
    "drive": ("hardware.drive_cli", "main"),
}

USAGE = """usage: fusionnav [SUBCOMMAND] [options]

With no subcommand, opens the FusionNav desktop workbench.

subcommands:
  run       run one scenario or ROS map headless and print metrics
  batch     run scenarios x seeds x methods x fusion modes, write a CSV table
  train     train the 10-5-8 steering network and write its weights
  emulate   run a simulated robot that speaks the wire protocol
  drive     drive a real robot to a goal without the app (telemetry for monitors)

'fusionnav SUBCOMMAND --help' describes each one.
"""


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if args and args[0] in ("-h", "--help"):
        print(USAGE)
        return 0
    if not args or args[0].startswith("-"):
        from app.main import main as gui_main

        return gui_main(args)
    name, rest = args[0], args[1:]
    if name not in SUBCOMMANDS:
        print(f"fusionnav: unknown subcommand '{name}' (choose from {', '.join(SUBCOMMANDS)})",
              file=sys.stderr)
        return 2
    module_name, func_name = SUBCOMMANDS[name]
    import importlib

    module = importlib.import_module(module_name)
    return int(getattr(module, func_name)(rest) or 0)


if __name__ == "__main__":
    sys.exit(main())
