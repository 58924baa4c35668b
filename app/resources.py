"""Path helpers for the app: the project's resources folder and per-user locations.

Pure functions of the install layout (and Qt's QStandardPaths for the per-user folder), so no
module keeps mutable state.
"""

from __future__ import annotations

from pathlib import Path

RECOVERY_FILE_NAME = "recovery-scenario.json"  # autosaved copy of the scenario being edited


def project_root() -> Path:
    """The repository / install root (the folder that holds app/, nav/, resources/)."""
    return Path(__file__).resolve().parent.parent


def resources_dir() -> Path:
    return project_root() / "resources"


def scenarios_dir() -> Path:
    return resources_dir() / "scenarios"


def default_scenario_path() -> Path:
    """resources/scenarios/default.json (it may not exist in a partial checkout)."""
    return scenarios_dir() / "default.json"


def scenario_path(name: str) -> Path:
    """resources/scenarios/<name>.json for a bundled scenario name such as "fig11_obstacle"."""
    return scenarios_dir() / f"{name}.json"


def documents_dir() -> Path:
    """Where file dialogs start: the user's documents folder (QStandardPaths), else home."""
    from PySide6.QtCore import QStandardPaths

    location = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.DocumentsLocation)
    folder = Path(location) if location else Path.home()
    return folder if folder.is_dir() else Path.home()


def is_shipped(path: str | Path) -> bool:
    """True for a file inside the project's resources/ folder (a shipped example)."""
    try:
        Path(path).resolve().relative_to(resources_dir().resolve())
    except ValueError:
        return False
    return True


def recovery_dir() -> Path:
    """Per-user folder for the autosaved recovery copy (QStandardPaths AppDataLocation).

    Falls back to ~/.local/share/fusionnav when Qt reports no writable location.
    """
    from PySide6.QtCore import QStandardPaths

    location = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.AppDataLocation)
    base = Path(location) if location else Path.home() / ".local" / "share" / "fusionnav"
    return base


def recovery_path() -> Path:
    return recovery_dir() / RECOVERY_FILE_NAME
