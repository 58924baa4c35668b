"""A read-only telemetry stream of a robot session: JSON lines over loopback TCP.

A robot session (`fusionnav drive`, or a workbench driving a robot) publishes every navigated
step and every state change to a `TelemetryServer`; any number of `TelemetryClient`s (the
workbench's monitor) attach and detach at any time and see the steps as they happen.

Read-only by construction: the server never interprets a byte a client sends (it reads them
only to notice a hang-up), and it holds no reference to the link or the session, so nothing a
monitor does can reach the robot.

Stream (UTF-8, one JSON object per line; Python's json, so inf/nan appear as Infinity/NaN):

    {"kind": "hello", "format": "fusionnav-telemetry", "version": 1, "goal": [x, y],
     "method": str, "fusion": str}                               first line to each client
    {"kind": "step", "sent_unix_s": float, "record": <StepRecord>}   one per navigated frame
    {"kind": "state", "sent_unix_s": float, "state": str, "reason": str}

A StepRecord is written as nested objects: a dataclass as {"__type__": "Pose2D", field: ...}
(only the seam's types: StepRecord, SensorFrame, MotionCommand, NavTelemetry, Pose2D), a numpy
array as {"__nd__": dtype, "shape": [...], "data": [...]}, a tuple as a list. Decoding rebuilds
the same objects (tuples come back as tuples), so a monitor's panels get what a session's get.

A slow client never slows the session: each client has a bounded backlog (MAX_BACKLOG_BYTES);
a client that falls further behind is dropped (it can attach again).
"""

from __future__ import annotations

import contextlib
import json
import logging
import select
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, fields, is_dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from nav.types import MotionCommand, NavTelemetry, Pose2D, SensorFrame
from sim.engine import StepRecord

log = logging.getLogger(__name__)

FORMAT = "fusionnav-telemetry"
VERSION = 1
MAX_BACKLOG_BYTES = 2_000_000  # about 40 s of steps at 10 Hz; beyond it the client is dropped
MAX_LINE_BYTES = 1_000_000  # a client refuses a longer line (not a telemetry stream)

_TYPES = MappingProxyType({cls.__name__: cls for cls in
                            (StepRecord, SensorFrame, MotionCommand, NavTelemetry, Pose2D)})


class TelemetryError(ValueError):
    """A bad address, or a stream that is not FusionNav telemetry ("what: why")."""


# ---------------------------------------------------------------------------------------------
# Encoding


def to_jsonable(value: Any) -> Any:
    """Plain JSON values for a StepRecord (or any of the seam's objects); see the module doc."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, np.ndarray):
        return {"__nd__": value.dtype.str, "shape": list(value.shape),
                "data": value.ravel().tolist()}
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (tuple, list)):
        return [to_jsonable(v) for v in value]
    if is_dataclass(value) and type(value).__name__ in _TYPES:
        out = {"__type__": type(value).__name__}
        for f in fields(value):
            out[f.name] = to_jsonable(getattr(value, f.name))
        return out
    raise TelemetryError(f"telemetry: cannot send a {type(value).__name__}")


def from_jsonable(value: Any) -> Any:
    """The objects to_jsonable wrote (lists become tuples, as the seam's dataclasses hold)."""
    if isinstance(value, list):
        return tuple(from_jsonable(v) for v in value)
    if not isinstance(value, dict):
        return value
    if "__nd__" in value:
        try:
            return np.asarray(value["data"], dtype=np.dtype(value["__nd__"])).reshape(
                value["shape"])
        except (TypeError, ValueError) as exc:
            raise TelemetryError(f"telemetry: bad array ({exc})") from None
    name = value.get("__type__")
    cls = _TYPES.get(name)  # type: ignore[arg-type]
    if cls is None:
        raise TelemetryError(f"telemetry: unknown object type {name!r}")
    names = {f.name for f in fields(cls)}
    given = {k: from_jsonable(v) for k, v in value.items() if k != "__type__"}
    if set(given) != names:
        raise TelemetryError(f"telemetry: {name} fields differ "
                             f"(missing {sorted(names - set(given))}, "
                             f"unknown {sorted(set(given) - names)})")
    try:
        return cls(**given)
    except (TypeError, ValueError) as exc:
        raise TelemetryError(f"telemetry: bad {name} ({exc})") from None


def encode_line(obj: dict[str, Any]) -> bytes:
    return (json.dumps(obj, separators=(",", ":")) + "\n").encode("utf-8")


# ---------------------------------------------------------------------------------------------
# Server


def parse_address(text: str, *, loopback_only: bool = False) -> tuple[str, int]:
    """'HOST:PORT' -> (host, port); TelemetryError naming what is wrong."""
    host, sep, port = str(text).rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise TelemetryError(f"telemetry: expected HOST:PORT, got {text!r}")
    if loopback_only and host not in ("127.0.0.1", "localhost", "::1"):
        raise TelemetryError(f"telemetry: {host} is not a loopback address; the stream is "
                             f"served on 127.0.0.1 only (tunnel it, e.g. ssh -L, to watch "
                             f"from another computer)")
    return host, int(port)


class _Client:
    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock
        self.backlog = bytearray()


class TelemetryServer:
    """Serves the stream on a loopback TCP port to any number of read-only clients.

    publish_step / publish_state are called from the session's thread and never block: bytes
    a client cannot take at once wait in its backlog, which a small thread drains.
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 0, *, goal_xy=(0.0, 0.0),
                 method: str = "", fusion: str = "") -> None:
        parse_address(f"{host}:{port}", loopback_only=True)
        self._hello = {"kind": "hello", "format": FORMAT, "version": VERSION,
                       "goal": [float(goal_xy[0]), float(goal_xy[1])], "method": method,
                       "fusion": fusion}
        self._server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._server.bind(("127.0.0.1" if host == "localhost" else host, port))
        self._server.listen(8)
        self._server.setblocking(False)
        self.host, self.port = self._server.getsockname()[:2]
        self._clients: list[_Client] = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._wake_r, self._wake_w = socket.socketpair()
        self.steps_published = 0
        self.clients_dropped = 0  # clients cut off for falling MAX_BACKLOG_BYTES behind
        self._thread = threading.Thread(target=self._run, name="TelemetryServer", daemon=True)
        self._thread.start()

    @property
    def address(self) -> str:
        return f"{self.host}:{self.port}"

    @property
    def client_count(self) -> int:
        with self._lock:
            return len(self._clients)

    def set_goal(self, goal_xy) -> None:
        self._hello = {**self._hello, "goal": [float(goal_xy[0]), float(goal_xy[1])]}

    def publish_step(self, record: StepRecord) -> None:
        self.steps_published += 1
        with self._lock:
            if not self._clients:
                return  # nobody attached: no encoding cost on the session's thread
        line = encode_line({"kind": "step", "sent_unix_s": time.time(),
                            "record": to_jsonable(record)})
        self._broadcast(line)

    def publish_state(self, state: str, reason: str) -> None:
        self._broadcast(encode_line({"kind": "state", "sent_unix_s": time.time(),
                                     "state": state, "reason": reason}))

    def close(self) -> None:
        self._stop.set()
        with contextlib.suppress(OSError):
            self._wake_w.send(b"x")
        self._thread.join(2.0)
        with self._lock:
            clients, self._clients = self._clients, []
        for client in clients:
            with contextlib.suppress(OSError):
                client.sock.close()
        for sock in (self._server, self._wake_r, self._wake_w):
            with contextlib.suppress(OSError):
                sock.close()

    def __enter__(self) -> TelemetryServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---------------------------------------------------------------- internals

    def _broadcast(self, line: bytes) -> None:
        with self._lock:
            for client in list(self._clients):
                client.backlog += line
                self._flush(client)
        with contextlib.suppress(OSError):
            self._wake_w.send(b"x")  # the drain thread also watches for writability

    def _flush(self, client: _Client) -> None:
        """Send what the client takes now (lock held); drop it when it is too far behind."""
        try:
            while client.backlog:
                sent = client.sock.send(client.backlog)
                del client.backlog[:sent]
        except (BlockingIOError, InterruptedError):
            pass
        except OSError:
            self._drop(client)
            return
        if len(client.backlog) > MAX_BACKLOG_BYTES:
            log.warning("telemetry client too slow: dropped")
            self._drop(client)
            self.clients_dropped += 1

    def _drop(self, client: _Client) -> None:
        if client in self._clients:
            self._clients.remove(client)
        with contextlib.suppress(OSError):
            client.sock.close()

    def _run(self) -> None:
        while not self._stop.is_set():
            with self._lock:
                readers = [self._server, self._wake_r] + [c.sock for c in self._clients]
                writers = [c.sock for c in self._clients if c.backlog]
            try:
                readable, writable, _ = select.select(readers, writers, [], 0.5)
            except (OSError, ValueError):
                continue  # a client socket closed under us; the next round has fresh lists
            for sock in readable:
                if sock is self._server:
                    self._accept()
                elif sock is self._wake_r:
                    with contextlib.suppress(OSError):
                        self._wake_r.recv(4096)
                else:
                    self._read_and_discard(sock)
            with self._lock:
                for client in list(self._clients):
                    if client.sock in writable:
                        self._flush(client)

    def _accept(self) -> None:
        try:
            sock, _ = self._server.accept()
        except OSError:
            return
        sock.setblocking(False)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        client = _Client(sock)
        client.backlog += encode_line(self._hello)
        with self._lock:
            self._clients.append(client)
            self._flush(client)

    def _read_and_discard(self, sock: socket.socket) -> None:
        """A client's bytes mean nothing (the stream is read-only); b"" means it hung up."""
        try:
            data = sock.recv(4096)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            data = b""
        if not data:
            with self._lock:
                for client in list(self._clients):
                    if client.sock is sock:
                        self._drop(client)


# ---------------------------------------------------------------------------------------------
# Client


@dataclass(frozen=True)
class TelemetryStep:
    record: StepRecord
    sent_unix_s: float
    received_unix_s: float

    @property
    def latency_s(self) -> float:
        """Published -> decoded here [s] (same machine: both wall clocks are one clock)."""
        return self.received_unix_s - self.sent_unix_s


class TelemetryClient:
    """Attaches to a TelemetryServer; callbacks run on the client's reader thread:

        on_hello(dict)            the stream's first line (goal, method, fusion)
        on_step(TelemetryStep)    one per navigated step
        on_state(str, str)        the session's states, then ("detached", why) at the end
    """

    def __init__(self, address: str, *, on_hello: Callable[[dict], None] | None = None,
                 on_step: Callable[[TelemetryStep], None] | None = None,
                 on_state: Callable[[str, str], None] | None = None,
                 connect_timeout_s: float = 2.0) -> None:
        self.host, self.port = parse_address(address)
        self.on_hello, self.on_step, self.on_state = on_hello, on_step, on_state
        self._connect_timeout_s = float(connect_timeout_s)
        self._sock: socket.socket | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.steps_received = 0
        self.bad_lines = 0

    def start(self) -> TelemetryClient:
        """Connect (raises TelemetryError when nothing listens) and start reading."""
        try:
            sock = socket.create_connection((self.host, self.port), self._connect_timeout_s)
        except OSError as exc:
            raise TelemetryError(f"telemetry: cannot attach to {self.host}:{self.port} "
                                 f"({exc.strerror or exc})") from None
        sock.settimeout(0.2)
        self._sock = sock
        self._thread = threading.Thread(target=self._run, name="TelemetryClient", daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(2.0)
        if self._sock is not None:
            with contextlib.suppress(OSError):
                self._sock.close()

    def _emit(self, callback, *args) -> None:
        if callback is not None:
            try:
                callback(*args)
            except Exception:
                log.exception("telemetry callback failed")

    def _run(self) -> None:
        buf = bytearray()
        why = "closed by the monitor"
        first = True
        while not self._stop.is_set():
            try:
                data = self._sock.recv(65536)
            except TimeoutError:
                continue
            except OSError as exc:
                why = f"stream error: {exc}"
                break
            if not data:
                why = "the session ended the stream"
                break
            buf += data
            while (end := buf.find(b"\n")) >= 0:
                line, buf[:] = bytes(buf[:end]), buf[end + 1:]
                if first:
                    first = False
                    if not self._hello(line):
                        why = "not a FusionNav telemetry stream"
                        self._stop.set()
                        break
                    continue
                self._line(line)
            if len(buf) > MAX_LINE_BYTES:
                why = "not a FusionNav telemetry stream (line too long)"
                break
        self._emit(self.on_state, "detached", why)

    def _hello(self, line: bytes) -> bool:
        try:
            obj = json.loads(line)
        except ValueError:
            return False
        if not isinstance(obj, dict) or obj.get("format") != FORMAT or obj.get("version") != VERSION:
            return False
        self._emit(self.on_hello, obj)
        return True

    def _line(self, line: bytes) -> None:
        received = time.time()
        try:
            obj = json.loads(line)
            kind = obj.get("kind")
            if kind == "step":
                record = from_jsonable(obj["record"])
                if not isinstance(record, StepRecord):
                    raise TelemetryError("telemetry: a step without a StepRecord")
                self.steps_received += 1
                self._emit(self.on_step, TelemetryStep(record, float(obj["sent_unix_s"]),
                                                       received))
            elif kind == "state":
                self._emit(self.on_state, str(obj["state"]), str(obj["reason"]))
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            self.bad_lines += 1
            log.warning("telemetry: bad line skipped (%s)", exc)
