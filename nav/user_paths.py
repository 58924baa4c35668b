"""Per-user data folder: where `fusionnav train` writes a trained network unless told otherwise.

Commands never write into the package (resources/ holds the shipped files). The folder is, in
order: $FUSIONNAV_DATA_DIR; $XDG_DATA_HOME/fusionnav; on Windows %APPDATA%/fusionnav; on macOS
~/Library/Application Support/fusionnav; otherwise ~/.local/share/fusionnav. A scenario uses the
network trained there with `"nav": {"network": {"weights_file": "user"}}`.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

USER_WEIGHTS_NAME = "network_weights.npz"


def user_data_dir() -> Path:
    """The per-user FusionNav data folder (not created here)."""
    explicit = os.environ.get("FUSIONNAV_DATA_DIR")
    if explicit:
        return Path(explicit).expanduser()
    xdg = os.environ.get("XDG_DATA_HOME")
    if xdg:
        return Path(xdg).expanduser() / "fusionnav"
    if sys.platform.startswith("win") and os.environ.get("APPDATA"):
        return Path(os.environ["APPDATA"]) / "fusionnav"
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Application Support" / "fusionnav"
    return Path.home() / ".local" / "share" / "fusionnav"


def user_weights_path() -> Path:
    """Where `fusionnav train` writes by default and `weights_file: "user"` reads."""
    return user_data_dir() / USER_WEIGHTS_NAME
