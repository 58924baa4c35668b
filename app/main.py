"""Entry point of the desktop app: `fusionnav` with no subcommand, or `python -m app.main`.

Without a display (no DISPLAY / WAYLAND_DISPLAY and no headless Qt platform chosen) it prints
one line pointing to the headless commands and exits with status 2, instead of Qt's plugin
error dump.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

HEADLESS_PLATFORMS = ("offscreen", "minimal", "vnc", "eglfs", "linuxfb", "vkkhrdisplay")
NO_DISPLAY_MESSAGE = ("fusionnav: no display available (set DISPLAY or QT_QPA_PLATFORM=offscreen); "
                      "for headless use see `fusionnav run --help`, `fusionnav batch --help`, "
                      "`fusionnav train --help`")


def display_available(environ: dict[str, str] | None = None, platform: str | None = None) -> bool:
    """Whether Qt can open a window: always on Windows/macOS; on Linux a display or a headless
    QT_QPA_PLATFORM plugin is needed."""
    env = os.environ if environ is None else environ
    plat = sys.platform if platform is None else platform
    if plat.startswith(("win", "darwin")):
        return True
    qpa = env.get("QT_QPA_PLATFORM", "").split(":")[0].strip().lower()
    if qpa in HEADLESS_PLATFORMS:
        return True
    if qpa in ("xcb",):
        return bool(env.get("DISPLAY"))
    if qpa.startswith("wayland"):
        return bool(env.get("WAYLAND_DISPLAY"))
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


# Qt >= 6.5's X11 plugin cannot load without these (it aborts with a plugin dump otherwise).
XCB_LIBRARIES = {"xcb-cursor": "libxcb-cursor0", "xkbcommon-x11": "libxkbcommon-x11-0"}


def missing_x11_libraries(environ: dict[str, str] | None = None,
                          platform: str | None = None,
                          find_library: Any = None) -> list[str]:
    """Debian package names of the system libraries Qt's X11 (xcb) plugin needs and cannot find;
    empty when the X11 plugin will not be used (another platform, Wayland, not Linux)."""
    import ctypes.util

    env = os.environ if environ is None else environ
    plat = sys.platform if platform is None else platform
    find = ctypes.util.find_library if find_library is None else find_library
    qpa = env.get("QT_QPA_PLATFORM", "").split(":")[0].strip().lower()
    uses_xcb = qpa == "xcb" or (not qpa and bool(env.get("DISPLAY"))
                                and not env.get("WAYLAND_DISPLAY"))
    if not plat.startswith("linux") or not uses_xcb:
        return []
    return [package for library, package in XCB_LIBRARIES.items() if find(library) is None]


def fallback_scenario() -> Any:
    """A small demonstration scenario built in code (when default.json is missing)."""
    from nav.types import Pose2D
    from sim.scenario import CircleObstacle, PolygonObstacle, Scenario, WallObstacle

    return Scenario(
        name="built-in demo",
        description="Fallback scenario: a wall, a box and two pillars between start and goal.",
        bounds_m=(0.0, 0.0, 10.0, 10.0),
        obstacles=[WallObstacle(3.0, 2.0, 3.0, 6.0, 0.15),
                   PolygonObstacle(points=[(5.5, 5.0), (7.0, 5.0), (7.0, 6.0), (5.5, 6.0)]),
                   CircleObstacle(6.0, 2.5, 0.4), CircleObstacle(4.5, 7.5, 0.3)],
        start=Pose2D(1.0, 1.0, 0.785), goal=(9.0, 9.0))


def initial_scenario(path: str | None) -> tuple[Any, Path | None, str | None]:
    """(scenario, its path or None, error text or None) for start-up."""
    from app.resources import default_scenario_path
    from sim.scenario_file import load_scenario

    candidate = Path(path) if path else default_scenario_path()
    if candidate.exists() or path:
        try:
            return load_scenario(candidate), candidate, None
        except ValueError as exc:
            return fallback_scenario(), None, f"open: {exc}"
    return fallback_scenario(), None, None


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="fusionnav",
                                     description="FusionNav desktop workbench")
    parser.add_argument("scenario", nargs="?", help="scenario JSON to open "
                        "(default: resources/scenarios/default.json)")
    parser.add_argument("--seed", type=int, default=0, help="simulation seed (default 0)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    if not display_available():
        print(NO_DISPLAY_MESSAGE)
        return 2
    missing = missing_x11_libraries()
    if missing:
        print(f"fusionnav: Qt's X11 plugin needs the system package(s) {', '.join(missing)} "
              f"(`sudo apt-get install {' '.join(missing)}`, or run `make setup` as root)")
        return 2
    import pyqtgraph as pg
    from pyqtgraph.util.garbage_collector import GarbageCollector
    from PySide6.QtCore import QSettings
    from PySide6.QtWidgets import QApplication

    from app.main_window import MainWindow

    app = QApplication.instance() or QApplication([sys.argv[0]])
    app.setApplicationName("FusionNav")
    app.setOrganizationName("FusionNav")
    # Antialiasing costs a third of the frame rate at 10x (measured: 24 vs 32 frames/s offscreen,
    # benchmarks/bench_gui.py); the live views favour the rate, evaluation figures keep it.
    pg.setConfigOptions(antialias=False)
    # Python's cyclic garbage collector runs in whichever thread happens to allocate. A cycle
    # holding Qt objects, collected in the robot link's reader thread, destroys them there and
    # deadlocks against the GUI thread (~QObject waits for the GIL in one thread and for Qt's
    # lock in the other: seen in the test suite). pyqtgraph's GarbageCollector turns automatic
    # collection off and collects on a timer, in the GUI thread only.
    gui_thread_gc = GarbageCollector(interval=1.0)  # noqa: F841 - kept alive until exit
    window = MainWindow(settings=QSettings())  # the dock layout is kept per user
    scenario, path, error = initial_scenario(args.scenario)
    window.controller.set_seed(max(0, args.seed))
    window.load_scenario(scenario)
    if path is not None:
        window.file_actions.set_opened_path(path)  # a shipped example: an untitled copy
    if error:
        window.show_message(f"error: {error}")
    elif window.file_actions.has_recovery():
        window.show_message("an autosaved recovery copy exists: File > Restore recovery copy")
    window.show()
    return int(app.exec())


if __name__ == "__main__":
    sys.exit(main())
