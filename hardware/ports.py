"""Serial ports present on this machine, for the connection panel's port chooser."""

from __future__ import annotations

from typing import NamedTuple

from serial.tools import list_ports as _list_ports


class PortInfo(NamedTuple):
    device: str  # what SerialLink(url=...) opens, e.g. "/dev/ttyUSB0" or "COM3"
    description: str  # human-readable, e.g. "FT232R USB UART"
    vid_pid: str  # "0403:6001" for USB devices, "" otherwise


def list_ports() -> list[PortInfo]:
    """All serial ports pyserial finds, sorted by device name."""
    ports = []
    for info in _list_ports.comports():
        vid_pid = (f"{info.vid:04X}:{info.pid:04X}"
                   if info.vid is not None and info.pid is not None else "")
        description = info.description if info.description and info.description != "n/a" else ""
        ports.append(PortInfo(info.device, description, vid_pid))
    return sorted(ports, key=lambda p: p.device)
