"""The serial transport: a pyserial port, a framed reader thread, a locked writer.

Shaped like pyserial's `serial.threaded`: bytes are read on a daemon reader thread, decoded by
`hardware.protocol.Decoder`, and handed to callbacks *on that reader thread*:

    on_message(message)          every valid decoded message
    on_state(state, reason)      on every state change

States: "connecting" (no port yet), "open" (port open, no SENSOR_FRAME yet), "connected"
(SENSOR_FRAMEs arriving), "lost" (no valid SENSOR_FRAME for `lost_after_s`, or the port failed:
unplugged), "closed" (close() was called). After a port failure the reader retries opening the
same URL with exponential backoff (a pty path that reappears, a socket:// server that comes
back); silence alone keeps the port open (the robot may come back on it).

Which frames count (docs/protocol.md, "Link loss"): with `peer="robot"` (the default, a PC
talking to a robot) only a SENSOR_FRAME proves the link alive: a robot that sends only STATUS
or HELLO is lost after `lost_after_s`. Frames of the PC's own direction (MOTION_COMMAND,
HEARTBEAT, STOP: an echoing line, a crossed cable) are counted as `wrong_direction` and never
handed on. `peer="any"` (loop:// diagnostics) hands on every frame and every frame counts.

The caller's thread never blocks for long: `write()` takes a lock only around one port write
(with a short write timeout), and `close()` joins the reader within its read timeout.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import serial

from hardware.protocol import Decoder, Encoder, Hello, Message, SensorFrameMessage, Status

try:  # termios exists on POSIX only; a pty unplug can raise termios.error from pyserial.
    import termios

    _PORT_ERRORS: tuple[type[BaseException], ...] = (serial.SerialException, OSError,
                                                     termios.error)
except ImportError:  # pragma: no cover - Windows
    _PORT_ERRORS = (serial.SerialException, OSError)

log = logging.getLogger(__name__)

STATE_CONNECTING = "connecting"
STATE_OPEN = "open"
STATE_CONNECTED = "connected"
STATE_LOST = "lost"
STATE_CLOSED = "closed"

PEER_ROBOT = "robot"
PEER_ANY = "any"
_FROM_ROBOT = (Hello, SensorFrameMessage, Status)  # the robot -> PC message types

MessageCallback = Callable[[Message], None]
StateCallback = Callable[[str, str], None]


@dataclass(frozen=True)
class LinkStats:
    """A snapshot of the link's counters."""

    frames: int = 0  # valid frames decoded
    crc_errors: int = 0
    malformed: int = 0
    sequence_gaps: int = 0  # frames missed according to the sequence numbers
    bytes_in: int = 0
    bytes_out: int = 0
    bytes_discarded: int = 0
    frames_out: int = 0
    write_errors: int = 0
    reconnects: int = 0  # successful re-opens after a port failure
    wrong_direction: int = 0  # valid frames of the PC's own direction (ignored)
    callback_errors: int = 0  # exceptions raised by on_message / on_state (logged, survived)


class LinkError(ValueError):
    """Bad link configuration (unknown URL scheme, bad baud rate...)."""


def _open_port(url: str, baudrate: int, timeout_s: float, write_timeout_s: float
               ) -> serial.SerialBase:
    kwargs = dict(baudrate=baudrate, timeout=timeout_s, write_timeout=write_timeout_s)
    try:
        return serial.serial_for_url(url, exclusive=True, **kwargs)
    except ValueError as exc:
        # Some URL handlers refuse the exclusive flag; others do not support it at all.
        if "exclusive" not in str(exc).lower():
            raise
        return serial.serial_for_url(url, **kwargs)


class SerialLink:
    """A framed, self-healing serial link to a robot.

    url: anything `serial.serial_for_url` accepts: "/dev/ttyUSB0", "socket://127.0.0.1:5760",
        "rfc2217://host:port", "loop://".
    port: an already-open `serial.SerialBase` to use instead of opening `url` (PyMeasure style);
        such a port is not reopened after a failure.
    """

    def __init__(self, url: str | None = None, baudrate: int = 9600, *,
                 port: serial.SerialBase | None = None,
                 on_message: MessageCallback | None = None,
                 on_state: StateCallback | None = None,
                 timeout_s: float = 0.01, write_timeout_s: float = 0.2,
                 lost_after_s: float = 1.0, reconnect: bool = True,
                 backoff_initial_s: float = 0.05, backoff_max_s: float = 1.0,
                 peer: str = PEER_ROBOT) -> None:
        if url is None and port is None:
            raise LinkError("url: give a port URL or an open port")
        if isinstance(baudrate, bool) or not isinstance(baudrate, int) or baudrate <= 0:
            raise LinkError(f"baudrate: must be a positive integer, got {baudrate!r}")
        for name, value in (("timeout_s", timeout_s), ("lost_after_s", lost_after_s),
                            ("backoff_initial_s", backoff_initial_s),
                            ("backoff_max_s", backoff_max_s)):
            if not isinstance(value, (int, float)) or not value > 0:
                raise LinkError(f"{name}: must be a number > 0, got {value!r}")
        if peer not in (PEER_ROBOT, PEER_ANY):
            raise LinkError(f"peer: must be {PEER_ROBOT!r} or {PEER_ANY!r}, got {peer!r}")
        self.peer = peer
        self.url = url if url is not None else getattr(port, "portstr", None) or "<port>"
        self.baudrate = baudrate
        self.on_message = on_message
        self.on_state = on_state
        self._timeout_s = float(timeout_s)
        self._write_timeout_s = float(write_timeout_s)
        self._lost_after_s = float(lost_after_s)
        self._reconnect = reconnect and port is None
        self._backoff_initial_s = float(backoff_initial_s)
        self._backoff_max_s = float(backoff_max_s)
        self._port: serial.SerialBase | None = port
        self._given_port = port is not None
        self._decoder = Decoder()
        self._encoder = Encoder()
        self._write_lock = threading.Lock()
        self._stats_lock = threading.Lock()
        self._state_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._state = STATE_CONNECTING
        self._counts = dict(bytes_in=0, bytes_out=0, frames_out=0, write_errors=0,
                            reconnects=0, callback_errors=0, wrong_direction=0)
        self._last_frame_perf_s = 0.0
        self.last_rx_perf_s = 0.0  # time.perf_counter() when the bytes of the current message arrived

    # ---------------------------------------------------------------- public API

    @property
    def state(self) -> str:
        return self._state

    @property
    def is_connected(self) -> bool:
        return self._state == STATE_CONNECTED

    def start(self) -> SerialLink:
        """Start the reader thread (it opens the port). Returns self."""
        if self._thread is not None:
            raise LinkError("start: the link is already started")
        self._thread = threading.Thread(target=self._run, name=f"SerialLink({self.url})",
                                        daemon=True)
        self._thread.start()
        return self

    def write(self, message: Message) -> bool:
        """Encode and send one message; False when the port is down or the write failed.

        Thread-safe. The OS buffers the bytes, so this returns at once; only a stalled port
        (a full OS buffer) makes it wait, at most write_timeout_s (0.2 s default).
        """
        with self._write_lock:
            # Number and send under one lock, so frames leave in sequence order.
            frame = self._encoder.encode(message)
            port = self._port
            if port is None or not port.is_open:
                self._bump("write_errors")
                return False
            try:
                port.write(frame)
            except _PORT_ERRORS as exc:
                log.debug("write failed on %s: %s", self.url, exc)
                self._bump("write_errors")
                return False
        with self._stats_lock:
            self._counts["bytes_out"] += len(frame)
            self._counts["frames_out"] += 1
        return True

    def stats(self) -> LinkStats:
        d = self._decoder.stats
        with self._stats_lock:
            c = dict(self._counts)
        return LinkStats(frames=d.frames_ok, crc_errors=d.crc_errors, malformed=d.malformed,
                         sequence_gaps=d.sequence_gaps, bytes_discarded=d.bytes_discarded, **c)

    def close(self, timeout_s: float = 2.0) -> None:
        """Stop the reader thread, close the port; idempotent."""
        self._stop.set()
        port = self._port
        if port is not None and hasattr(port, "cancel_read"):
            try:
                port.cancel_read()
            except _PORT_ERRORS:
                pass
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout_s)
        self._close_port()
        self._set_state(STATE_CLOSED, "closed by the application")

    def __enter__(self) -> SerialLink:
        return self if self._thread is not None else self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---------------------------------------------------------------- internals

    def _bump(self, name: str) -> None:
        with self._stats_lock:
            self._counts[name] += 1

    def _set_state(self, state: str, reason: str) -> None:
        with self._state_lock:
            if state == self._state or self._state == STATE_CLOSED:
                return  # report changes only; nothing follows "closed"
            self._state = state
        callback = self.on_state
        if callback is not None:
            try:
                callback(state, reason)
            except Exception:  # a GUI callback must not kill the reader thread
                log.exception("on_state callback failed")
                self._bump("callback_errors")

    def _close_port(self) -> None:
        with self._write_lock:
            port, self._port = self._port, None
        if port is not None:
            try:
                port.close()
            except _PORT_ERRORS:
                pass

    def _try_open(self) -> bool:
        try:
            port = _open_port(self.url, self.baudrate, self._timeout_s, self._write_timeout_s)
        except _PORT_ERRORS as exc:
            log.debug("open %s failed: %s", self.url, exc)
            return False
        with self._write_lock:
            self._port = port
        return True

    def _run(self) -> None:
        backoff_s = self._backoff_initial_s
        ever_opened = self._port is not None
        if ever_opened:
            self._port.timeout = self._timeout_s
            self._opened()
        while not self._stop.is_set():
            if self._port is None:
                if ever_opened and not self._reconnect:
                    return
                if self._try_open():
                    if ever_opened:
                        self._bump("reconnects")
                    ever_opened = True
                    backoff_s = self._backoff_initial_s
                    self._opened()
                else:
                    self._stop.wait(backoff_s)
                    backoff_s = min(backoff_s * 2.0, self._backoff_max_s)
                continue
            try:
                port = self._port
                data = port.read(max(1, port.in_waiting))
            except _PORT_ERRORS as exc:
                if self._stop.is_set():
                    return
                self._close_port()
                self._set_state(STATE_LOST, f"port error: {exc}")
                continue
            now = time.perf_counter()
            if data:
                self._handle_bytes(data, now)
            if (self._state in (STATE_OPEN, STATE_CONNECTED)
                    and now - self._last_frame_perf_s > self._lost_after_s
                    and not self._input_waiting(port)):
                what = "SENSOR_FRAME" if self.peer == PEER_ROBOT else "frame"
                self._set_state(STATE_LOST, f"no valid {what} for {self._lost_after_s:g} s")

    def _input_waiting(self, port: serial.SerialBase) -> bool:
        """Bytes already wait to be read: the robot spoke, we were late reading it."""
        try:
            return bool(port.in_waiting)
        except _PORT_ERRORS:
            return False

    def _opened(self) -> None:
        self._decoder.reset()
        self._last_frame_perf_s = time.perf_counter()
        self._set_state(STATE_OPEN, f"opened {self.url}")

    def _handle_bytes(self, data: bytes, now: float) -> None:
        with self._stats_lock:
            self._counts["bytes_in"] += len(data)
        messages = self._decoder.feed(data)
        if not messages:
            return
        if self.peer == PEER_ROBOT:
            kept = [m for m in messages if isinstance(m, _FROM_ROBOT)]
            if len(kept) != len(messages):
                with self._stats_lock:
                    self._counts["wrong_direction"] += len(messages) - len(kept)
            messages = kept
            alive = any(isinstance(m, SensorFrameMessage) for m in messages)
        else:
            alive = bool(messages)
        self.last_rx_perf_s = now
        if alive:
            self._last_frame_perf_s = now
            self._set_state(STATE_CONNECTED, "receiving sensor frames"
                            if self.peer == PEER_ROBOT else "receiving valid frames")
        callback = self.on_message
        if callback is None:
            return
        for message in messages:
            try:
                callback(message)
            except Exception:
                log.exception("on_message callback failed")
                self._bump("callback_errors")
        if alive:
            # Time spent in our own callbacks (a navigator's first step loads its kernels) is
            # not the robot's silence: the 1-s timer runs from when they return.
            self._last_frame_perf_s = time.perf_counter()
