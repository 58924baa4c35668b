"""Builds the reference firmware's host and AVR targets for the tests (hardware/firmware/).

The tests build into a temporary folder (never into the source tree) with the protocol version
that `hardware.protocol` speaks, so the C codec is checked against the Python one as it is on
this branch. A missing toolchain skips the tests with the reason, except in CI (CI=true), where
`make setup` installs gcc-avr, avr-libc and libsimavr-dev, so a missing tool is a failure.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from hardware import protocol as p

FIRMWARE_DIR = Path(__file__).resolve().parents[2] / "hardware" / "firmware"

# What each make target needs on the PATH or in the include path.
NEEDS = {
    "host": ("make", "cc"),
    "firmware": ("make", "avr-gcc", "avr-objcopy", "avr-size"),
    "harness": ("make", "cc", "pkg-config"),
}
SIMAVR_HEADER = Path("/usr/include/simavr/sim_avr.h")


def missing_tools(target: str) -> list[str]:
    missing = [tool for tool in NEEDS[target] if shutil.which(tool) is None]
    if target == "harness" and not SIMAVR_HEADER.exists():
        missing.append("libsimavr-dev (simavr headers)")
    return missing


def build(target: str, build_dir: Path, protocol_version: int | None = None,
          extra: tuple[str, ...] = ()) -> Path:
    """Run `make <target>` into build_dir for `protocol_version` (default: the version
    hardware.protocol speaks), with extra make variables; the output's path."""
    version = p.PROTOCOL_VERSION if protocol_version is None else protocol_version
    missing = missing_tools(target)
    if missing:
        reason = (f"firmware {target}: {', '.join(missing)} not installed "
                  "(`make setup` installs gcc-avr, avr-libc, simavr, libsimavr-dev)")
        if os.environ.get("CI"):
            pytest.fail(reason)
        pytest.skip(reason)
    result = subprocess.run(
        ["make", "-s", "-C", str(FIRMWARE_DIR), target, f"BUILD={build_dir}",
         f"PROTOCOL_VERSION={version}", *extra],
        capture_output=True, text=True, timeout=240)
    assert result.returncode == 0, f"make {target} failed:\n{result.stdout}\n{result.stderr}"
    outputs = {"host": "codec_cli", "firmware": "fusionnav.elf", "harness": "simavr_harness"}
    path = build_dir / outputs[target]
    assert path.exists(), f"make {target} did not write {path.name}"
    if target == "firmware":
        (build_dir / "size.txt").write_text(result.stdout)
    return path
