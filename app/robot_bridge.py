"""RobotBridge: the GUI's handle on a real (or emulated) robot.

A QObject that owns one `hardware.link.SerialLink` + `hardware.session.RobotSession` at a time and
turns their reader-thread callbacks into signals emitted on the GUI thread:

    sigStep(object)          sim.engine.StepRecord, one per navigated frame (true_pose is None)
    sigLinkState(str, str)   (state, reason): bridge states "connecting" / "error" /
                             "disconnected", link states "open" / "connected" / "lost" /
                             "closed" and session states "running" / "paused" / "estop", in
                             the order they happened
    sigStats(object)         BridgeStats, every `stats_interval_ms` while a session exists
    sigRawFrame(str)         one wire frame: "rx " or "tx " then the bytes in hex
    sigHello(object)         hardware.protocol.Hello, the robot's description
    sigError(str)            a readable message (bad URL, unknown port, permission, ...)

Threads: the reader thread only emits private signals carrying (generation, payload); they are
connected with Qt.QueuedConnection to slots of this object, which lives on the GUI thread, so
every public signal fires on the GUI thread and events from a session that was since closed
(an older generation) are dropped. Opening a port can hang (a dead rfc2217 host, a wedged USB
adapter), so `connect_robot` probes the port and builds the navigator/recorder on a worker
thread and returns at once.
"""

from __future__ import annotations

import errno
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import serial
from PySide6.QtCore import QObject, Qt, QTimer, Signal, Slot

from hardware import protocol as proto
from hardware.link import LinkStats, SerialLink
from hardware.session import SESSION_CLOSED, RobotSession, SessionStats
from nav.types import Pose2D

STATE_DISCONNECTED = "disconnected"
STATE_CONNECTING = "connecting"
STATE_ERROR = "error"
SESSION_STATES = frozenset({"idle", "running", "paused", "estop"})
STATS_INTERVAL_MS = 250  # live statistics refresh; fast enough to look live, cheap to draw
PROBE_TIMEOUT_S = 0.5  # read/write timeouts of the probe port (the open itself may hang longer)


class BridgeError(ValueError):
    """A bad request to the bridge: "field: why"."""


@dataclass(frozen=True)
class BridgeStats:
    """What the connection panel's statistics labels show."""

    state: str
    url: str
    baudrate: int
    link: LinkStats | None
    session: SessionStats | None
    record_path: str | None


# ---------------------------------------------------------------------------------------------
# Raw frame tap (the monitor shows the bytes exactly as they crossed the wire)


class FrameSplitter:
    """Cuts a received byte stream into whole, CRC-valid frames (bytes), as the decoder does.

    The link's decoder keeps no raw copy of a frame, so the monitor re-splits the same bytes.
    Its buffer never exceeds one maximum-length frame plus one read.
    """

    def __init__(self) -> None:
        self._buf = bytearray()
        self._max_total = proto.OVERHEAD_BYTES + max(proto.PAYLOAD_BYTES.values())

    def reset(self) -> None:
        self._buf.clear()

    def feed(self, data: bytes) -> list[bytes]:
        buf = self._buf
        buf += data
        frames: list[bytes] = []
        while True:
            start = buf.find(proto.SYNC)
            if start < 0:
                keep = 1 if buf[-1:] == proto.SYNC[:1] else 0
                del buf[:len(buf) - keep]
                return frames
            del buf[:start]
            if len(buf) < proto.HEADER_BYTES:
                return frames
            length, type_code = buf[2], buf[3]
            if proto.PAYLOAD_BYTES.get(type_code) != length:
                del buf[:1]
                continue
            total = proto.OVERHEAD_BYTES + length
            if len(buf) < total:
                if len(buf) > self._max_total:  # cannot happen with valid lengths; stay bounded
                    del buf[:1]
                    continue
                return frames
            body = bytes(buf[2:total - 2])
            if proto.crc16_ccitt_false(body) != (buf[total - 2] | (buf[total - 1] << 8)):
                del buf[:1]
                continue
            frames.append(bytes(buf[:total]))
            del buf[:total]


def hex_frame(direction: str, frame: bytes) -> str:
    """'rx a5 5a 27 02 ...': the monitor's text for one frame."""
    return f"{direction} {frame.hex(' ')}"


class _TapEncoder(proto.Encoder):
    """Remembers, per thread, the last frame it encoded (the link encodes under its write lock
    and then writes, so the writing thread's own last frame is the one that went out)."""

    def __init__(self) -> None:
        super().__init__()
        self.last = threading.local()

    def encode(self, message: proto.Message) -> bytes:
        frame = super().encode(message)
        self.last.frame = frame
        return frame


class TappedSerialLink(SerialLink):
    """A SerialLink that also reports every whole frame received and every frame sent.

    on_raw(direction "rx"/"tx", frame bytes) runs on the calling thread (reader thread for rx,
    the writer's thread for tx; a write that failed is not reported). It hooks the link's byte
    paths (`_handle_bytes`, the encoder) because SerialLink offers no public raw-byte callback.
    """

    def __init__(self, *args: Any, on_raw: Callable[[str, bytes], None] | None = None,
                 **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.on_raw = on_raw
        self._splitter = FrameSplitter()
        self._tap_encoder = _TapEncoder()
        self._encoder = self._tap_encoder

    def write(self, message: proto.Message) -> bool:
        ok = super().write(message)
        if ok:
            self._tap("tx", self._tap_encoder.last.frame)
        return ok

    def _tap(self, direction: str, frame: bytes) -> None:
        callback = self.on_raw
        if callback is not None:
            try:
                callback(direction, frame)
            except Exception:  # the monitor must never break the link
                self._bump("callback_errors")

    def _opened(self) -> None:
        self._splitter.reset()
        super()._opened()

    def _handle_bytes(self, data: bytes, now: float) -> None:
        for frame in self._splitter.feed(data):
            self._tap("rx", frame)
        super()._handle_bytes(data, now)


# ---------------------------------------------------------------------------------------------
# Port errors in words


def describe_open_error(url: str, exc: BaseException) -> str:
    """A readable reason why `url` could not be opened (for the panel, not a traceback)."""
    code = getattr(exc, "errno", None)
    text = str(exc)
    lowered = text.lower()
    if isinstance(exc, ValueError) and "protocol" in lowered:
        return (f"{url}: not a port URL this build understands ({text}); use a device path "
                "such as /dev/ttyUSB0 or socket://host:port")
    if code == errno.ENOENT or "no such file" in lowered:
        return f"{url}: no such port (unplugged, or a typo?)"
    if code == errno.EACCES or "permission denied" in lowered:
        return (f"{url}: permission denied (on Linux add yourself to the 'dialout' group and "
                "log in again)")
    if code == errno.EBUSY or "busy" in lowered or "exclusively lock" in lowered:
        return f"{url}: the port is in use by another program"
    if "refused" in lowered:
        return f"{url}: connection refused (is the robot or emulator listening?)"
    if "expected a string in the form" in lowered or "invalid" in lowered:
        return f"{url}: malformed URL ({text})"
    return f"{url}: cannot open ({text})"


def probe_port(url: str, baudrate: int) -> None:
    """Open and close `url` once; raises (SerialException, OSError, ValueError) when it fails."""
    kwargs = dict(baudrate=baudrate, timeout=PROBE_TIMEOUT_S, write_timeout=PROBE_TIMEOUT_S)
    try:
        port = serial.serial_for_url(url, exclusive=True, **kwargs)
    except ValueError as exc:
        if "exclusive" not in str(exc).lower():
            raise
        port = serial.serial_for_url(url, **kwargs)  # handler without the exclusive flag
    port.close()


def _check_url(url: Any) -> str:
    if not isinstance(url, str) or not url.strip():
        raise BridgeError(f"url: must be a port name or URL, got {url!r}")
    return url.strip()


def _check_baud(baudrate: Any) -> int:
    if isinstance(baudrate, bool) or not isinstance(baudrate, int) or baudrate <= 0:
        raise BridgeError(f"baudrate: must be a positive integer, got {baudrate!r}")
    return baudrate


# ---------------------------------------------------------------------------------------------
# The bridge


@dataclass
class _Request:
    generation: int
    url: str
    baudrate: int
    nav_params: Any
    method: str
    fusion: str
    goal_xy: tuple[float, float]
    start_pose: Pose2D
    network: Any
    record_path: str | None


class RobotBridge(QObject):
    """Owns the robot link + session; all public methods are called on the GUI thread.

    link_options: extra keyword arguments for SerialLink (lost_after_s, backoff_max_s, ...).
    navigator_factory: callable(nav_params, method, fusion, network) -> navigator; default
        nav.navigator.Navigator.
    """

    sigStep = Signal(object)
    sigLinkState = Signal(str, str)
    sigStats = Signal(object)
    sigRawFrame = Signal(str)
    sigHello = Signal(object)
    sigError = Signal(str)

    # Reader/worker thread -> GUI thread (queued; first argument is the generation).
    _qStep = Signal(int, object)
    _qState = Signal(int, str, str)
    _qRaw = Signal(int, str)
    _qHello = Signal(int, object)
    _qStatus = Signal(int, object)
    _qBuilt = Signal(int, object, str)  # (generation, session or None, error message)

    def __init__(self, parent: QObject | None = None, *, stats_interval_ms: int = STATS_INTERVAL_MS,
                 link_options: dict[str, Any] | None = None,
                 navigator_factory: Callable[..., Any] | None = None) -> None:
        super().__init__(parent)
        self.link_options = dict(link_options or {})
        self._navigator_factory = navigator_factory
        self.session: RobotSession | None = None
        self.state = STATE_DISCONNECTED  # the newest state of either stream
        self.link_state = STATE_DISCONNECTED  # bridge/link: connecting, open, connected, lost...
        self.session_state = ""  # running, paused, estop ("" without a session)
        self.url = ""
        self.baudrate = 9600
        self.record_path: str | None = None
        self.hello: proto.Hello | None = None
        self.last_status: proto.Status | None = None
        self.last_record: Any = None
        self._generation = 0
        self._workers: list[threading.Thread] = []
        queued = Qt.ConnectionType.QueuedConnection
        self._qStep.connect(self._on_step, queued)
        self._qState.connect(self._on_state, queued)
        self._qRaw.connect(self._on_raw, queued)
        self._qHello.connect(self._on_hello, queued)
        self._qStatus.connect(self._on_status, queued)
        self._qBuilt.connect(self._on_built, queued)
        self._stats_timer = QTimer(self)
        self._stats_timer.setInterval(int(stats_interval_ms))
        self._stats_timer.timeout.connect(self.emit_stats)

    # -- connection ------------------------------------------------------------------------
    @property
    def active(self) -> bool:
        """A connection is being made or exists (connect_robot called, not yet disconnected)."""
        return self.state not in (STATE_DISCONNECTED, STATE_ERROR)

    def connect_robot(self, url: str, baudrate: int = 9600, *, nav_params: Any = None,
                      method: str = "paper", fusion: str = "ekf",
                      goal_xy: tuple[float, float] = (0.0, 0.0), start_pose: Pose2D | None = None,
                      network: Any = None, record_path: str | Path | None = None) -> None:
        """Open `url` and start a (paused) session; returns at once.

        Progress arrives as sigLinkState("connecting") then "open"/"connected"/"paused", or
        sigError + sigLinkState("error", message) when the port cannot be opened. The session
        starts paused (the robot is held with heartbeats) until go().
        """
        url = _check_url(url)
        baudrate = _check_baud(baudrate)
        goal = _check_xy(goal_xy, "goal_xy")
        self.disconnect_robot()
        self._generation += 1
        self.url, self.baudrate = url, baudrate
        self.hello, self.last_status, self.last_record = None, None, None
        self.record_path = None if record_path is None else str(record_path)
        request = _Request(self._generation, url, baudrate, nav_params, method, fusion, goal,
                           start_pose if start_pose is not None else Pose2D(0.0, 0.0, 0.0),
                           network, self.record_path)
        self._set_state(STATE_CONNECTING, f"opening {url} at {baudrate} baud")
        worker = threading.Thread(target=self._build, args=(request,), daemon=True,
                                  name=f"RobotBridge-connect({url})")
        self._workers = [w for w in self._workers if w.is_alive()] + [worker]
        worker.start()

    def disconnect_robot(self) -> None:
        """Stop the robot, close the link and the recording; idempotent."""
        self._generation += 1  # anything still queued from the old session is dropped
        self._stats_timer.stop()
        session, self.session = self.session, None
        if session is not None:
            session.close()
            self.emit_stats(session)
        if self.state != STATE_DISCONNECTED:
            self._set_state(STATE_DISCONNECTED, "disconnected by the user")

    def shutdown(self, timeout_s: float = 2.0) -> None:
        """disconnect_robot() and join the connect workers (teardown)."""
        self.disconnect_robot()
        for worker in self._workers:
            worker.join(timeout_s)
        self._workers.clear()

    # -- driving ---------------------------------------------------------------------------
    def go(self, goal_xy: tuple[float, float] | None = None) -> bool:
        """Drive (to `goal_xy` if given). False (and sigError) without a session."""
        session = self._require("go")
        if session is None:
            return False
        if goal_xy is not None:
            self.set_goal(*goal_xy)
        if session.state == "idle":
            session.start()
        session.resume()
        return True

    def pause(self) -> None:
        if self.session is not None:
            self.session.pause()

    def emergency_stop(self) -> None:
        """STOP now. Safe to call at any time, with or without a session."""
        if self.session is not None:
            self.session.emergency_stop()

    def set_goal(self, x_m: float, y_m: float) -> bool:
        session = self._require("goal")
        if session is None:
            return False
        try:
            session.set_goal(x_m, y_m)
        except ValueError as exc:
            self.sigError.emit(str(exc))
            return False
        return True

    @property
    def goal_xy(self) -> tuple[float, float] | None:
        return None if self.session is None else self.session.goal_xy

    def stats(self, session: RobotSession | None = None) -> BridgeStats:
        session = session if session is not None else self.session
        return BridgeStats(state=self.state, url=self.url, baudrate=self.baudrate,
                           link=None if session is None else session.link.stats(),
                           session=None if session is None else session.stats(),
                           record_path=self.record_path)

    def emit_stats(self, session: RobotSession | None = None) -> None:
        self.sigStats.emit(self.stats(session))

    # -- worker thread ---------------------------------------------------------------------
    def _build(self, req: _Request) -> None:
        """Probe the port, build navigator + recorder + link + session (may block: off GUI)."""
        try:
            probe_port(req.url, req.baudrate)
        except Exception as exc:  # any failure to open is a message, never a dead thread
            self._qBuilt.emit(req.generation, None, describe_open_error(req.url, exc))
            return
        recorder = None
        try:
            navigator = self._make_navigator(req)
            if req.record_path is not None:
                from hardware.recording import SessionRecorder

                Path(req.record_path).parent.mkdir(parents=True, exist_ok=True)
                recorder = SessionRecorder(req.record_path, navigator.params, req.method,
                                           req.fusion,
                                           network=getattr(navigator, "network", None))
            gen = req.generation
            link = TappedSerialLink(req.url, req.baudrate,
                                    on_raw=lambda d, f: self._qRaw.emit(gen, hex_frame(d, f)),
                                    **self.link_options)
            session = RobotSession(
                link, navigator, req.goal_xy, start_pose=req.start_pose,
                on_step=lambda r: self._qStep.emit(gen, r),
                on_state=lambda s, why: self._qState.emit(gen, s, why),
                on_status=lambda st: self._qStatus.emit(gen, st),
                on_hello=lambda h: self._qHello.emit(gen, h),
                recorder=recorder,
                # the robot's HELLO geometry replaces the scenario's (same method and network)
                navigator_factory=lambda params: self._make_navigator(
                    replace(req, nav_params=params)))
        except Exception as exc:  # bad parameters, unwritable recording folder, bad weights
            if recorder is not None:
                recorder.close()
            self._qBuilt.emit(req.generation, None, f"session: {exc}")
            return
        self._qBuilt.emit(req.generation, session, "")

    def _make_navigator(self, req: _Request) -> Any:
        if self._navigator_factory is not None:
            return self._navigator_factory(req.nav_params, req.method, req.fusion, req.network)
        from nav.navigator import Navigator

        return Navigator(req.nav_params, method=req.method, fusion=req.fusion,
                         network=req.network)

    # -- GUI-thread slots ------------------------------------------------------------------
    @Slot(int, object, str)
    def _on_built(self, generation: int, session: Any, error: str) -> None:
        if generation != self._generation:  # the user disconnected or reconnected meanwhile
            if session is not None:
                session.close()
            return
        if session is None:
            self.sigError.emit(error)
            self._set_state(STATE_ERROR, error)
            return
        self.session = session
        session.start()
        # Held until go(): the port opens on the reader thread after start() returns, so no
        # frame can be navigated before this pause.
        session.pause()
        self._stats_timer.start()
        self.emit_stats()

    @Slot(int, object)
    def _on_step(self, generation: int, record: Any) -> None:
        if generation == self._generation:
            self.last_record = record
            self.sigStep.emit(record)

    @Slot(int, str, str)
    def _on_state(self, generation: int, state: str, reason: str) -> None:
        if generation == self._generation and state != SESSION_CLOSED:
            self._set_state(state, reason)

    @Slot(int, str)
    def _on_raw(self, generation: int, text: str) -> None:
        if generation == self._generation:
            self.sigRawFrame.emit(text)

    @Slot(int, object)
    def _on_hello(self, generation: int, hello: Any) -> None:
        if generation == self._generation:
            self.hello = hello
            self.sigHello.emit(hello)

    @Slot(int, object)
    def _on_status(self, generation: int, status: Any) -> None:
        if generation == self._generation:
            self.last_status = status

    def _set_state(self, state: str, reason: str) -> None:
        self.state = state
        if state in SESSION_STATES:
            self.session_state = state
        else:
            self.link_state = state
            if state in (STATE_DISCONNECTED, STATE_ERROR, STATE_CONNECTING):
                self.session_state = ""
        self.sigLinkState.emit(state, reason)

    def _require(self, what: str) -> RobotSession | None:
        if self.session is None:
            self.sigError.emit(f"{what}: not connected to a robot")
        return self.session


def _check_xy(value: Any, name: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise BridgeError(f"{name}: must be two numbers (x_m, y_m), got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise BridgeError(f"{name}: must be finite, got {value!r}")
    return (x, y)
