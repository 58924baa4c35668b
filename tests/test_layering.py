"""The dependency rule app -> hardware -> sim -> nav, enforced.

nav, sim and hardware must import (every module in them) in a process where PySide6, pyqtgraph
and app cannot be imported at all; and nav must not import sim/hardware, sim must not import
hardware.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

BLOCKER = textwrap.dedent(
    """
    import importlib.abc, pkgutil, sys

    class Block(importlib.abc.MetaPathFinder):
        def __init__(self, names):
            self.names = names
        def find_spec(self, fullname, path=None, target=None):
            if fullname.split(".")[0] in self.names:
                raise ImportError(f"layering: {fullname} may not be imported here")
            return None

    def import_all(package):
        pkg = __import__(package)
        for info in pkgutil.walk_packages(pkg.__path__, package + "."):
            if info.name.endswith("__main__"):
                continue
            __import__(info.name)
    """
)


def run_isolated(blocked: list[str], packages: list[str]) -> subprocess.CompletedProcess:
    code = BLOCKER + textwrap.dedent(
        f"""
        sys.meta_path.insert(0, Block({blocked!r}))
        for name in {packages!r}:
            import_all(name)
        leaked = sorted(m for m in sys.modules if m.split(".")[0] in {blocked!r})
        assert not leaked, leaked
        print("ok")
        """
    )
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)


def test_core_packages_import_without_qt_or_app():
    result = run_isolated(["PySide6", "pyqtgraph", "app", "shiboken6"], ["nav", "sim", "hardware"])
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"


def test_nav_imports_neither_sim_nor_hardware():
    result = run_isolated(["PySide6", "pyqtgraph", "app", "sim", "hardware"], ["nav"])
    assert result.returncode == 0, result.stderr


def test_sim_does_not_import_hardware():
    result = run_isolated(["PySide6", "pyqtgraph", "app", "hardware"], ["nav", "sim"])
    assert result.returncode == 0, result.stderr


def test_the_blocker_really_blocks():
    # The check above means something only if an import of a blocked package fails.
    result = subprocess.run(
        [sys.executable, "-c", BLOCKER + "sys.meta_path.insert(0, Block(['pyqtgraph']))\n"
         "import pyqtgraph"], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert result.returncode != 0
    assert "layering: pyqtgraph may not be imported here" in result.stderr
