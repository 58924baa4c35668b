"""Small Qt signal helpers shared by the widgets."""

from __future__ import annotations

import warnings
from collections.abc import Iterable
from typing import Any


def disconnect_all(connections: Iterable[tuple[Any, Any]]) -> None:
    """Disconnect each (signal, slot) pair; pairs already disconnected, or whose object Qt has
    deleted, are skipped, so every cleanup() can be called twice."""
    for signal, slot in connections:
        with warnings.catch_warnings():
            # PySide reports a pair that is no longer connected with a RuntimeWarning
            # ("Failed to disconnect"); for a cleanup that is the expected case.
            warnings.simplefilter("ignore", RuntimeWarning)
            try:
                signal.disconnect(slot)
            except (RuntimeError, TypeError):
                pass
