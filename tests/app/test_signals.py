"""disconnect_all: the one cleanup loop every widget uses."""

from __future__ import annotations

import warnings

from PySide6.QtCore import QObject, Signal

from app.signals import disconnect_all


class Source(QObject):
    sigValue = Signal(int)


def test_disconnect_all_stops_delivery_and_tolerates_a_second_call(qtbot):
    source = Source()
    received: list[int] = []
    source.sigValue.connect(received.append)
    source.sigValue.emit(1)
    disconnect_all([(source.sigValue, received.append)])
    source.sigValue.emit(2)
    assert received == [1]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # already gone: neither an error nor a warning
        disconnect_all([(source.sigValue, received.append)])
