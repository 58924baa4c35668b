"""The FusionNav wire protocol: a pure bytes <-> message codec (no I/O, no threads, no clocks).

Frame layout (docs/protocol.md describes every byte), little-endian integers::

    sync (0xA5 0x5A) | length (u8, payload bytes) | type (u8) | sequence (u8) | payload | CRC-16

The CRC is CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, xorout 0) over
length, type, sequence and payload (not the sync bytes), sent low byte first. Every message type
has a fixed payload length, which the decoder uses to reject false sync matches quickly.

`encode(message, sequence) -> bytes` builds one frame; `Decoder.feed(data) -> list[Message]`
is a streaming decoder that resynchronises after garbage and never raises.
`sensor_frame_to_message` / `message_to_sensor_frame` map the navigator's `SensorFrame` onto
the 39-byte SENSOR_FRAME payload (46 bytes on the wire) with documented quantisation.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field, replace

from nav.geometry import wrap_to_pi
from nav.params import LocalizationParams, RobotParams
from nav.types import MotionCommand, SensorFrame

PROTOCOL_VERSION = 2
LEGACY_PROTOCOL_VERSION = 1  # its 52-byte HELLO is recognised (to say why) but never adopted
SYNC = b"\xa5\x5a"
HEADER_BYTES = 5  # sync (2) + length + type + sequence
CRC_BYTES = 2
OVERHEAD_BYTES = HEADER_BYTES + CRC_BYTES

# Message type codes.
TYPE_HELLO = 0x01
TYPE_SENSOR_FRAME = 0x02
TYPE_MOTION_COMMAND = 0x03
TYPE_HEARTBEAT = 0x04
TYPE_STOP = 0x05
TYPE_STATUS = 0x06

# SENSOR_FRAME reserved codes.
SONAR_NO_ECHO = 0xFFF  # 12-bit sonar code: no echo within max range (math.inf)
SONAR_INVALID = 0xFFE  # 12-bit sonar code: the robot marks the reading invalid
SONAR_MAX_MM = 0xFFD  # largest transmittable sonar range: 4.093 m
IR_NO_ECHO = 0xFF
IR_INVALID = 0xFE
IR_STEP_M = 0.004  # IR resolution: 4 mm per count
IR_MAX_CODE = 0xFD  # largest transmittable IR range: 253 * 4 mm = 1.012 m
COMPASS_NONE = 0xFFFF  # compass: no reading this cycle
GPS_NONE = 0xFFFF  # GPS receiver: heard nothing this cycle
GPS_MAX_RECEIVERS = 4
GPS_MAX_COUNT = 0xFFFE

# STATUS flag bits.
STATUS_WATCHDOG_TRIPPED = 0x01
STATUS_LOW_BATTERY = 0x02
STATUS_MOTORS_STOPPED = 0x04
STATUS_KNOWN_FLAGS = STATUS_WATCHDOG_TRIPPED | STATUS_LOW_BATTERY | STATUS_MOTORS_STOPPED


class ProtocolError(ValueError):
    """A message cannot be encoded (bad field value) or a payload is malformed."""


# --------------------------------------------------------------------------------------------
# CRC-16/CCITT-FALSE, table driven.


def _make_crc_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return tuple(table)


_CRC_TABLE = _make_crc_table()  # immutable, computed once: not mutable module state


def crc16_ccitt_false(data: bytes, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE of `data` (poly 0x1021, init 0xFFFF, refin/refout false, xorout 0).

    Check value: crc16_ccitt_false(b"123456789") == 0x29B1.
    """
    table = _CRC_TABLE
    for byte in data:
        crc = ((crc << 8) & 0xFFFF) ^ table[((crc >> 8) ^ byte) & 0xFF]
    return crc


# --------------------------------------------------------------------------------------------
# Messages (wire-level values: integers in the units docs/protocol.md gives).


@dataclass(frozen=True)
class Hello:
    """HELLO / robot description (robot -> PC at start-up and on request)."""

    protocol_version: int
    robot_radius_mm: int  # u16 [mm]
    wheel_radius_mm100: int  # u16 [0.01 mm]
    wheelbase_mm10: int  # u16 [0.1 mm]
    encoder_pulses_per_rev: int  # u16
    gear_ratio_x100: int  # u16 [0.01]
    encoder_counter_bits: int  # u8
    sonar_angles_cdeg: tuple[int, ...]  # 8 x i16 [0.01 deg]
    ir_angles_cdeg: tuple[int, ...]  # 8 x i16 [0.01 deg]
    pir_angles_cdeg: tuple[int, ...]  # 2 x i16 [0.01 deg]
    sonar_max_range_mm: int  # u16 [mm]
    ir_max_range_mm: int  # u16 [mm]
    # Version 2 appends these (payload offsets 52..61). A version-1 HELLO has none (all None).
    max_wheel_speed_mm_s: int | None = None  # u16 [mm/s], each wheel's surface speed limit
    max_omega_mrad_s: int | None = None  # u16 [mrad/s], turn-rate limit
    max_accel_mm_s2: int | None = None  # u16 [mm/s^2], each wheel's acceleration limit
    gps_counter_clock_hz: int | None = None  # u32 [Hz], CL in r = count x 340 / CL (paper 4.1)

    @property
    def has_limits(self) -> bool:
        """True for the 62-byte form (version 2): speed limits and GPS clock present."""
        return self.max_wheel_speed_mm_s is not None


@dataclass(frozen=True)
class SensorFrameMessage:
    """SENSOR_FRAME (robot -> PC), wire values; see message_to_sensor_frame for meaning."""

    time_ms: int  # u32 robot clock [ms]
    ticks_left: int  # u16 encoder counter
    ticks_right: int  # u16
    sonar_codes: tuple[int, ...]  # 8 x 12 bit: range [mm] or SONAR_NO_ECHO / SONAR_INVALID
    ir_codes: tuple[int, ...]  # 8 x u8: range [4 mm] or IR_NO_ECHO / IR_INVALID
    pir_right: bool
    pir_left: bool
    compass_cdeg: int  # u16 heading [0.01 deg] in 0..35999, or COMPASS_NONE
    gps_fired: bool  # False: no GPS cycle this frame (SensorFrame.gps_counts is None)
    gps_counts: tuple[int, ...] = ()  # 0..4 x u16 counts, GPS_NONE = receiver heard nothing


@dataclass(frozen=True)
class MotionCommandMessage:
    """MOTION_COMMAND (PC -> robot): wheel surface speeds [mm/s], i16."""

    left_mm_s: int
    right_mm_s: int
    stop: bool = False


@dataclass(frozen=True)
class Heartbeat:
    """HEARTBEAT (PC -> robot): keeps the robot's watchdog fed without changing the motors."""


@dataclass(frozen=True)
class Stop:
    """STOP (PC -> robot): stop the motors now; the next MOTION_COMMAND moves them again."""


@dataclass(frozen=True)
class Status:
    """STATUS / ERROR report (robot -> PC): sent on every change and at least once per second."""

    flags: int = 0  # u8: STATUS_WATCHDOG_TRIPPED | STATUS_LOW_BATTERY | STATUS_MOTORS_STOPPED
    error_code: int = 0  # u8, 0 = no error
    battery_mv: int = 0  # u16 [mV], 0 = not measured
    rx_crc_errors: int = 0  # u16, robot-side count of bad frames received (wraps)

    @property
    def watchdog_tripped(self) -> bool:
        return bool(self.flags & STATUS_WATCHDOG_TRIPPED)

    @property
    def low_battery(self) -> bool:
        return bool(self.flags & STATUS_LOW_BATTERY)

    @property
    def motors_stopped(self) -> bool:
        return bool(self.flags & STATUS_MOTORS_STOPPED)


Message = Hello | SensorFrameMessage | MotionCommandMessage | Heartbeat | Stop | Status

_HELLO_V1_STRUCT = struct.Struct("<BHHHHHB8h8h2hHH")  # 52 bytes: the version-1 HELLO
_HELLO_V2_TAIL = struct.Struct("<HHHI")  # 10 bytes appended by version 2
HELLO_V1_PAYLOAD_BYTES = _HELLO_V1_STRUCT.size  # 52
HELLO_PAYLOAD_BYTES = _HELLO_V1_STRUCT.size + _HELLO_V2_TAIL.size  # 62
_SENSOR_HEAD = struct.Struct("<IHH")  # time, ticks L, ticks R
_SENSOR_TAIL = struct.Struct("<BH4H")  # flags, compass, 4 GPS counts
_MOTION_STRUCT = struct.Struct("<hhB")
_STATUS_STRUCT = struct.Struct("<BBHH")
SENSOR_PAYLOAD_BYTES = _SENSOR_HEAD.size + 12 + 8 + _SENSOR_TAIL.size  # 39

PAYLOAD_BYTES = {
    TYPE_HELLO: HELLO_PAYLOAD_BYTES,
    TYPE_SENSOR_FRAME: SENSOR_PAYLOAD_BYTES,
    TYPE_MOTION_COMMAND: _MOTION_STRUCT.size,
    TYPE_HEARTBEAT: 0,
    TYPE_STOP: 0,
    TYPE_STATUS: _STATUS_STRUCT.size,
}
# Every payload length a receiver accepts per type: PAYLOAD_BYTES plus the version-1 HELLO,
# so a PC can tell the user that the robot speaks version 1 instead of ignoring it as noise.
ACCEPTED_PAYLOAD_BYTES = {type_code: (n,) for type_code, n in PAYLOAD_BYTES.items()}
ACCEPTED_PAYLOAD_BYTES[TYPE_HELLO] = (HELLO_PAYLOAD_BYTES, HELLO_V1_PAYLOAD_BYTES)
MAX_FRAME_BYTES = OVERHEAD_BYTES + max(PAYLOAD_BYTES.values())  # 69 (HELLO)
SENSOR_FRAME_WIRE_BYTES = OVERHEAD_BYTES + SENSOR_PAYLOAD_BYTES  # 46

_TYPE_OF = {Hello: TYPE_HELLO, SensorFrameMessage: TYPE_SENSOR_FRAME,
            MotionCommandMessage: TYPE_MOTION_COMMAND, Heartbeat: TYPE_HEARTBEAT,
            Stop: TYPE_STOP, Status: TYPE_STATUS}


def _require_int(name: str, value: object, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ProtocolError(f"{name}: must be an integer, got {value!r}")
    if not lo <= value <= hi:
        raise ProtocolError(f"{name}: must be in {lo}..{hi}, got {value}")
    return value


def _require_ints(name: str, values: object, count: int, lo: int, hi: int) -> tuple[int, ...]:
    if not isinstance(values, (tuple, list)) or len(values) != count:
        raise ProtocolError(f"{name}: must list {count} integers, got {values!r}")
    return tuple(_require_int(f"{name}[{i}]", v, lo, hi) for i, v in enumerate(values))


def _pack_12bit(codes: tuple[int, ...]) -> bytes:
    """8 x 12-bit codes -> 12 bytes: each pair (a, b) is the 24-bit LE integer a | b << 12."""
    out = bytearray()
    for i in range(0, len(codes), 2):
        word = codes[i] | (codes[i + 1] << 12)
        out += word.to_bytes(3, "little")
    return bytes(out)


def _unpack_12bit(data: bytes) -> tuple[int, ...]:
    codes = []
    for i in range(0, len(data), 3):
        word = int.from_bytes(data[i:i + 3], "little")
        codes += [word & 0xFFF, word >> 12]
    return tuple(codes)


def encode_payload(message: Message) -> tuple[int, bytes]:
    """(type code, payload bytes) of a message; ProtocolError("field: why") on a bad value."""
    if isinstance(message, SensorFrameMessage):
        m = message
        _require_int("time_ms", m.time_ms, 0, 0xFFFFFFFF)
        _require_int("ticks_left", m.ticks_left, 0, 0xFFFF)
        _require_int("ticks_right", m.ticks_right, 0, 0xFFFF)
        sonar = _require_ints("sonar_codes", m.sonar_codes, 8, 0, 0xFFF)
        ir = _require_ints("ir_codes", m.ir_codes, 8, 0, 0xFF)
        compass = _require_int("compass_cdeg", m.compass_cdeg, 0, 0xFFFF)
        if compass != COMPASS_NONE and compass >= 36000:
            raise ProtocolError(f"compass_cdeg: must be in 0..35999 or {COMPASS_NONE}, got {compass}")
        if not isinstance(m.gps_counts, (tuple, list)) or len(m.gps_counts) > GPS_MAX_RECEIVERS:
            raise ProtocolError(f"gps_counts: must list at most {GPS_MAX_RECEIVERS} counts")
        if not m.gps_fired and m.gps_counts:
            raise ProtocolError("gps_counts: must be empty when gps_fired is False")
        gps = _require_ints("gps_counts", m.gps_counts, len(m.gps_counts), 0, 0xFFFF)
        flags = (int(bool(m.pir_right)) | int(bool(m.pir_left)) << 1
                 | int(bool(m.gps_fired)) << 2 | len(gps) << 3)
        padded = gps + (GPS_NONE,) * (GPS_MAX_RECEIVERS - len(gps))
        payload = (_SENSOR_HEAD.pack(m.time_ms, m.ticks_left, m.ticks_right) + _pack_12bit(sonar)
                   + bytes(ir) + _SENSOR_TAIL.pack(flags, compass, *padded))
        return TYPE_SENSOR_FRAME, payload
    if isinstance(message, MotionCommandMessage):
        left = _require_int("left_mm_s", message.left_mm_s, -32768, 32767)
        right = _require_int("right_mm_s", message.right_mm_s, -32768, 32767)
        return TYPE_MOTION_COMMAND, _MOTION_STRUCT.pack(left, right, int(bool(message.stop)))
    if isinstance(message, Hello):
        m = message
        values = [
            _require_int("protocol_version", m.protocol_version, 0, 0xFF),
            _require_int("robot_radius_mm", m.robot_radius_mm, 0, 0xFFFF),
            _require_int("wheel_radius_mm100", m.wheel_radius_mm100, 0, 0xFFFF),
            _require_int("wheelbase_mm10", m.wheelbase_mm10, 0, 0xFFFF),
            _require_int("encoder_pulses_per_rev", m.encoder_pulses_per_rev, 0, 0xFFFF),
            _require_int("gear_ratio_x100", m.gear_ratio_x100, 0, 0xFFFF),
            _require_int("encoder_counter_bits", m.encoder_counter_bits, 0, 0xFF),
            *_require_ints("sonar_angles_cdeg", m.sonar_angles_cdeg, 8, -32768, 32767),
            *_require_ints("ir_angles_cdeg", m.ir_angles_cdeg, 8, -32768, 32767),
            *_require_ints("pir_angles_cdeg", m.pir_angles_cdeg, 2, -32768, 32767),
            _require_int("sonar_max_range_mm", m.sonar_max_range_mm, 0, 0xFFFF),
            _require_int("ir_max_range_mm", m.ir_max_range_mm, 0, 0xFFFF),
        ]
        payload = _HELLO_V1_STRUCT.pack(*values)
        tail = (m.max_wheel_speed_mm_s, m.max_omega_mrad_s, m.max_accel_mm_s2,
                m.gps_counter_clock_hz)
        if all(v is None for v in tail):
            if m.protocol_version != LEGACY_PROTOCOL_VERSION:
                raise ProtocolError("protocol_version: a HELLO without speed limits and GPS "
                                    f"clock is version {LEGACY_PROTOCOL_VERSION}, "
                                    f"got {m.protocol_version}")
            return TYPE_HELLO, payload
        payload += _HELLO_V2_TAIL.pack(
            _require_int("max_wheel_speed_mm_s", m.max_wheel_speed_mm_s, 0, 0xFFFF),
            _require_int("max_omega_mrad_s", m.max_omega_mrad_s, 0, 0xFFFF),
            _require_int("max_accel_mm_s2", m.max_accel_mm_s2, 0, 0xFFFF),
            _require_int("gps_counter_clock_hz", m.gps_counter_clock_hz, 0, 0xFFFFFFFF))
        return TYPE_HELLO, payload
    if isinstance(message, Status):
        return TYPE_STATUS, _STATUS_STRUCT.pack(
            _require_int("flags", message.flags, 0, 0xFF),
            _require_int("error_code", message.error_code, 0, 0xFF),
            _require_int("battery_mv", message.battery_mv, 0, 0xFFFF),
            _require_int("rx_crc_errors", message.rx_crc_errors, 0, 0xFFFF))
    if isinstance(message, Heartbeat):
        return TYPE_HEARTBEAT, b""
    if isinstance(message, Stop):
        return TYPE_STOP, b""
    raise ProtocolError(f"message: unknown message type {type(message).__name__}")


def decode_payload(type_code: int, payload: bytes) -> Message:
    """Message from (type code, payload); ProtocolError on an unknown type or malformed payload."""
    expected = ACCEPTED_PAYLOAD_BYTES.get(type_code)
    if expected is None:
        raise ProtocolError(f"type: unknown message type 0x{type_code:02X}")
    if len(payload) not in expected:
        raise ProtocolError(f"length: type 0x{type_code:02X} needs "
                            f"{' or '.join(map(str, expected))} payload bytes, got {len(payload)}")
    if type_code == TYPE_SENSOR_FRAME:
        time_ms, ticks_left, ticks_right = _SENSOR_HEAD.unpack_from(payload, 0)
        sonar = _unpack_12bit(payload[8:20])
        ir = tuple(payload[20:28])
        flags, compass, *gps = _SENSOR_TAIL.unpack_from(payload, 28)
        n_gps = (flags >> 3) & 0x07
        gps_fired = bool(flags & 0x04)
        if flags & 0xC0:
            raise ProtocolError("flags: reserved bits 6-7 must be 0")
        if n_gps > GPS_MAX_RECEIVERS or (n_gps and not gps_fired):
            raise ProtocolError(f"flags: bad GPS receiver count {n_gps}")
        if compass != COMPASS_NONE and compass >= 36000:
            raise ProtocolError(f"compass_cdeg: out of range ({compass})")
        if any(c != GPS_NONE for c in gps[n_gps:]):
            raise ProtocolError(f"gps_counts: slots >= G = {n_gps} must be 0xFFFF")
        return SensorFrameMessage(time_ms, ticks_left, ticks_right, sonar, ir,
                                  bool(flags & 0x01), bool(flags & 0x02), compass, gps_fired,
                                  tuple(gps[:n_gps]))
    if type_code == TYPE_MOTION_COMMAND:
        left, right, flags = _MOTION_STRUCT.unpack(payload)
        if flags & 0xFE:
            raise ProtocolError("flags: reserved bits 1-7 must be 0")
        return MotionCommandMessage(left, right, bool(flags & 0x01))
    if type_code == TYPE_HELLO:
        v = _HELLO_V1_STRUCT.unpack_from(payload, 0)
        if len(payload) == HELLO_V1_PAYLOAD_BYTES:
            if v[0] != LEGACY_PROTOCOL_VERSION:
                raise ProtocolError(f"protocol_version: a 52-byte HELLO is version "
                                    f"{LEGACY_PROTOCOL_VERSION}, got {v[0]}")
            tail: tuple[int | None, ...] = (None,) * 4
        else:
            tail = _HELLO_V2_TAIL.unpack_from(payload, HELLO_V1_PAYLOAD_BYTES)
        return Hello(v[0], v[1], v[2], v[3], v[4], v[5], v[6], tuple(v[7:15]), tuple(v[15:23]),
                     tuple(v[23:25]), v[25], v[26], *tail)
    if type_code == TYPE_STATUS:
        status = Status(*_STATUS_STRUCT.unpack(payload))
        if status.flags & ~STATUS_KNOWN_FLAGS:
            raise ProtocolError("flags: reserved STATUS bits 3-7 must be 0")
        return status
    if type_code == TYPE_HEARTBEAT:
        return Heartbeat()
    return Stop()


def encode(message: Message, sequence: int) -> bytes:
    """One complete frame on the wire: sync | length | type | sequence | payload | CRC-16 (LE)."""
    _require_int("sequence", sequence, 0, 0xFF)
    type_code, payload = encode_payload(message)
    body = bytes((len(payload), type_code, sequence)) + payload
    return SYNC + body + crc16_ccitt_false(body).to_bytes(2, "little")


# --------------------------------------------------------------------------------------------
# Streaming decoder.


@dataclass
class DecoderStats:
    frames_ok: int = 0
    crc_errors: int = 0
    malformed: int = 0  # CRC good but payload violates the spec (reserved bits, ranges)
    bytes_discarded: int = 0
    sequence_gaps: int = 0  # frames missed, judged from the sequence numbers


@dataclass
class Decoder:
    """Streaming frame decoder: feed(bytes) -> list of messages; never raises on any input.

    Resynchronisation: scan for the sync bytes; a header whose type is unknown or whose length
    is not that type's fixed payload length is a false sync (skip one byte, rescan); a frame whose
    CRC fails is counted and skipped by one byte, so a real frame starting inside it is found.
    A partial frame at the end of the data waits for the next feed (the buffer never holds more
    than one maximum-length frame).
    """

    stats: DecoderStats = field(default_factory=DecoderStats)
    last_sequence: int | None = None
    _buffer: bytearray = field(default_factory=bytearray, repr=False)

    def reset(self) -> None:
        self._buffer.clear()
        self.last_sequence = None

    def feed(self, data: bytes) -> list[Message]:
        buf = self._buffer
        buf += data
        out: list[Message] = []
        stats = self.stats
        while True:
            start = buf.find(SYNC)
            if start < 0:
                # Keep a trailing first sync byte: its partner may come in the next feed.
                keep = 1 if buf[-1:] == SYNC[:1] else 0
                stats.bytes_discarded += len(buf) - keep
                del buf[:len(buf) - keep]
                return out
            if start:
                stats.bytes_discarded += start
                del buf[:start]
            if len(buf) < HEADER_BYTES:
                return out
            length, type_code, sequence = buf[2], buf[3], buf[4]
            if length not in ACCEPTED_PAYLOAD_BYTES.get(type_code, ()):
                stats.bytes_discarded += 1
                del buf[:1]
                continue
            total = OVERHEAD_BYTES + length
            if len(buf) < total:
                return out
            body = bytes(buf[2:HEADER_BYTES + length])
            received_crc = buf[total - 2] | (buf[total - 1] << 8)
            if crc16_ccitt_false(body) != received_crc:
                stats.crc_errors += 1
                stats.bytes_discarded += 1
                del buf[:1]
                continue
            try:
                message = decode_payload(type_code, body[3:])
            except ProtocolError:
                stats.malformed += 1
                stats.bytes_discarded += 1
                del buf[:1]
                continue
            del buf[:total]
            stats.frames_ok += 1
            self._track_sequence(sequence, message)
            out.append(message)

    def _track_sequence(self, sequence: int, message: Message) -> None:
        # A HELLO starts a new sender session: its sequence number is a fresh baseline.
        if self.last_sequence is not None and not isinstance(message, Hello):
            missed = (sequence - self.last_sequence - 1) % 256
            self.stats.sequence_gaps += missed
        self.last_sequence = sequence


@dataclass
class Encoder:
    """Numbers outgoing frames: sequence starts at 0 and increments by one per frame, mod 256."""

    next_sequence: int = 0

    def encode(self, message: Message) -> bytes:
        frame = encode(message, self.next_sequence)
        self.next_sequence = (self.next_sequence + 1) % 256
        return frame


# --------------------------------------------------------------------------------------------
# SensorFrame / MotionCommand / RobotParams <-> wire values.


def _finite(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProtocolError(f"{name}: must be a number, got {value!r}")
    return float(value)


def _sonar_code(name: str, range_m: object, valid: bool) -> int:
    if not valid:
        return SONAR_INVALID
    r = _finite(name, range_m)
    if math.isnan(r) or r < 0:
        raise ProtocolError(f"{name}: must be a range >= 0 or inf, got {range_m!r}")
    mm = round(r * 1000.0) if math.isfinite(r) else SONAR_NO_ECHO
    return SONAR_NO_ECHO if mm > SONAR_MAX_MM else mm


def _ir_code(name: str, range_m: object, valid: bool) -> int:
    if not valid:
        return IR_INVALID
    r = _finite(name, range_m)
    if math.isnan(r) or r < 0:
        raise ProtocolError(f"{name}: must be a range >= 0 or inf, got {range_m!r}")
    code = round(r / IR_STEP_M) if math.isfinite(r) else IR_NO_ECHO
    return IR_NO_ECHO if code > IR_MAX_CODE else code


def sensor_frame_to_message(frame: SensorFrame) -> SensorFrameMessage:
    """Quantise a SensorFrame for the wire (robot side; also the emulator).

    time: 1 ms (u32, 0..49.7 days); ticks: modulo 2**16; sonar: 1 mm, 0..4.093 m (farther -> no
    echo); IR: 4 mm, 0..1.012 m (farther -> no echo); compass: 0.01 deg; an invalid reading
    (valid False) is sent as the invalid code and its range is not transmitted.
    """
    if not isinstance(frame, SensorFrame):
        raise ProtocolError(f"frame: must be a SensorFrame, got {type(frame).__name__}")
    time_s = _finite("time_s", frame.time_s)
    if not math.isfinite(time_s) or time_s < 0 or round(time_s * 1000) > 0xFFFFFFFF:
        raise ProtocolError(f"time_s: must be finite in 0..4294967.295 s, got {frame.time_s!r}")
    for name in ("ticks_left", "ticks_right"):
        value = getattr(frame, name)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ProtocolError(f"{name}: must be an integer, got {value!r}")
    for name in ("sonar_range_m", "ir_range_m", "sonar_valid", "ir_valid"):
        if len(getattr(frame, name)) != 8:
            raise ProtocolError(f"{name}: must have 8 entries")
    if len(frame.pir_detected) != 2:
        raise ProtocolError("pir_detected: must have 2 entries")
    sonar = tuple(_sonar_code(f"sonar_range_m[{i}]", r, bool(v))
                  for i, (r, v) in enumerate(zip(frame.sonar_range_m, frame.sonar_valid, strict=True)))
    ir = tuple(_ir_code(f"ir_range_m[{i}]", r, bool(v))
               for i, (r, v) in enumerate(zip(frame.ir_range_m, frame.ir_valid, strict=True)))
    if frame.compass_heading_rad is None:
        compass = COMPASS_NONE
    else:
        heading = _finite("compass_heading_rad", frame.compass_heading_rad)
        if not math.isfinite(heading):
            raise ProtocolError(f"compass_heading_rad: must be finite or None, got {heading!r}")
        compass = round(math.degrees(heading) * 100.0) % 36000
    if frame.gps_counts is None:
        gps_fired, gps = False, ()
    else:
        if len(frame.gps_counts) > GPS_MAX_RECEIVERS:
            raise ProtocolError(f"gps_counts: at most {GPS_MAX_RECEIVERS} receivers, "
                                f"got {len(frame.gps_counts)}")
        gps_list = []
        for i, count in enumerate(frame.gps_counts):
            if count is None:
                gps_list.append(GPS_NONE)
            else:
                gps_list.append(_require_int(f"gps_counts[{i}]", count, 0, GPS_MAX_COUNT))
        gps_fired, gps = True, tuple(gps_list)
    return SensorFrameMessage(
        time_ms=round(time_s * 1000.0), ticks_left=frame.ticks_left % 0x10000,
        ticks_right=frame.ticks_right % 0x10000, sonar_codes=sonar, ir_codes=ir,
        pir_right=bool(frame.pir_detected[0]), pir_left=bool(frame.pir_detected[1]),
        compass_cdeg=compass, gps_fired=gps_fired, gps_counts=gps)


def message_to_sensor_frame(message: SensorFrameMessage) -> SensorFrame:
    """The SensorFrame a SENSOR_FRAME carries; invalid readings decode as (inf, valid False)."""
    sonar_m = tuple(math.inf if c in (SONAR_NO_ECHO, SONAR_INVALID) else c / 1000.0
                    for c in message.sonar_codes)
    ir_m = tuple(math.inf if c in (IR_NO_ECHO, IR_INVALID) else c * IR_STEP_M
                 for c in message.ir_codes)
    compass = (None if message.compass_cdeg == COMPASS_NONE
               else wrap_to_pi(math.radians(message.compass_cdeg / 100.0)))
    gps = (tuple(None if c == GPS_NONE else c for c in message.gps_counts)
           if message.gps_fired else None)
    return SensorFrame(
        time_s=message.time_ms / 1000.0, ticks_left=message.ticks_left,
        ticks_right=message.ticks_right, sonar_range_m=sonar_m, ir_range_m=ir_m,
        sonar_valid=tuple(c != SONAR_INVALID for c in message.sonar_codes),
        ir_valid=tuple(c != IR_INVALID for c in message.ir_codes),
        pir_detected=(message.pir_right, message.pir_left), compass_heading_rad=compass,
        gps_counts=gps)


def _speed_mm_s(name: str, value: object) -> int:
    speed = _finite(name, value)
    if not math.isfinite(speed):
        raise ProtocolError(f"{name}: must be finite, got {value!r}")
    mm = round(speed * 1000.0)
    if not -32768 <= mm <= 32767:
        raise ProtocolError(f"{name}: {speed} m/s is outside +-32.767 m/s")
    return mm


def motion_command_to_message(command: MotionCommand) -> MotionCommandMessage:
    """Wheel speeds rounded to 1 mm/s; a stop command is sent as zero speeds with the stop flag."""
    if command.stop:
        return MotionCommandMessage(0, 0, stop=True)
    return MotionCommandMessage(_speed_mm_s("left_m_s", command.left_m_s),
                                _speed_mm_s("right_m_s", command.right_m_s))


def message_to_motion_command(message: MotionCommandMessage, wheelbase_m: float) -> MotionCommand:
    """The MotionCommand a robot executes; (v, w) recomputed from the wheels (2.2, 2.3)."""
    left = message.left_mm_s / 1000.0
    right = message.right_mm_s / 1000.0
    if message.stop:
        return MotionCommand.halt()
    return MotionCommand(left, right, (left + right) / 2.0, (right - left) / wheelbase_m)


def _cdeg(angle_rad: float) -> int:
    return round(math.degrees(angle_rad) * 100.0)


def hello_from_robot_params(robot: RobotParams,
                            gps_counter_clock_hz: float = LocalizationParams.gps_counter_clock_hz
                            ) -> Hello:
    """The robot description (version 2) a robot with these parameters announces."""
    clock_hz = _finite("gps_counter_clock_hz", gps_counter_clock_hz)
    if not (math.isfinite(clock_hz) and 0 < round(clock_hz) <= 0xFFFFFFFF):
        raise ProtocolError(f"gps_counter_clock_hz: must be in 1..4294967295 Hz, "
                            f"got {gps_counter_clock_hz!r}")
    return Hello(
        protocol_version=PROTOCOL_VERSION, robot_radius_mm=round(robot.radius_m * 1000),
        wheel_radius_mm100=round(robot.wheel_radius_m * 1e5), wheelbase_mm10=round(robot.wheelbase_m * 1e4),
        encoder_pulses_per_rev=robot.encoder_pulses_per_rev,
        gear_ratio_x100=round(robot.gear_ratio * 100), encoder_counter_bits=robot.encoder_counter_bits,
        sonar_angles_cdeg=tuple(_cdeg(a) for a in robot.sonar_angles_rad),
        ir_angles_cdeg=tuple(_cdeg(a) for a in robot.ir_angles_rad),
        pir_angles_cdeg=tuple(_cdeg(a) for a in robot.pir_angles_rad),
        sonar_max_range_mm=round(robot.sonar_max_range_m * 1000),
        ir_max_range_mm=round(robot.ir_max_range_m * 1000),
        max_wheel_speed_mm_s=round(robot.max_speed_m_s * 1000),
        max_omega_mrad_s=round(robot.max_omega_rad_s * 1000),
        max_accel_mm_s2=round(robot.max_accel_m_s2 * 1000),
        gps_counter_clock_hz=round(clock_hz))


PAPER_SUITE = "paper"  # the only sensor suite the wire carries: 8 sonar + 8 IR + 2 PIR


def paper_suite_problem(robot: RobotParams) -> str:
    """Why this robot cannot be driven over the wire ("" when it can).

    The protocol carries the paper's sensor suite only: 8 sonars and 8 IR sensors in front and
    2 PIR detectors. (RobotParams gains a `sensor_suite` field for `sonar-ring` / `lidar`; until
    then the sensor counts decide.)
    """
    suite = getattr(robot, "sensor_suite", PAPER_SUITE)
    if suite != PAPER_SUITE:
        return (f"sensor suite {suite!r}: the robot link carries only the paper's suite "
                f"(8 sonar + 8 IR + 2 PIR); drive this robot in the simulator")
    counts = (len(robot.sonar_angles_rad), len(robot.ir_angles_rad), len(robot.pir_angles_rad))
    if counts != (8, 8, 2):
        return (f"sensors: {counts[0]} sonar + {counts[1]} IR + {counts[2]} PIR; the robot link "
                f"carries only the paper's suite (8 sonar + 8 IR + 2 PIR)")
    return ""


def hello_to_robot_params(hello: Hello, base: RobotParams | None = None) -> RobotParams:
    """RobotParams described by a version-2 HELLO (fields it does not carry come from `base`).

    The GPS counter clock is a localisation parameter: see hello_gps_counter_clock_hz.
    """
    base = RobotParams() if base is None else base
    if hello.protocol_version != PROTOCOL_VERSION or not hello.has_limits:
        raise ProtocolError(f"hello.protocol_version: this PC speaks version {PROTOCOL_VERSION}, "
                            f"the robot version {hello.protocol_version}")
    params = replace(
        base, radius_m=hello.robot_radius_mm / 1000.0, wheel_radius_m=hello.wheel_radius_mm100 / 1e5,
        wheelbase_m=hello.wheelbase_mm10 / 1e4, encoder_pulses_per_rev=hello.encoder_pulses_per_rev,
        gear_ratio=hello.gear_ratio_x100 / 100.0, encoder_counter_bits=hello.encoder_counter_bits,
        sonar_angles_rad=tuple(math.radians(a / 100.0) for a in hello.sonar_angles_cdeg),
        ir_angles_rad=tuple(math.radians(a / 100.0) for a in hello.ir_angles_cdeg),
        pir_angles_rad=tuple(math.radians(a / 100.0) for a in hello.pir_angles_cdeg),
        sonar_max_range_m=hello.sonar_max_range_mm / 1000.0,
        ir_max_range_m=hello.ir_max_range_mm / 1000.0,
        max_speed_m_s=hello.max_wheel_speed_mm_s / 1000.0,
        max_omega_rad_s=hello.max_omega_mrad_s / 1000.0,
        max_accel_m_s2=hello.max_accel_mm_s2 / 1000.0)
    if hello.gps_counter_clock_hz == 0:
        raise ProtocolError("hello.gps_counter_clock_hz: must be > 0, got 0")
    if not 8 <= hello.encoder_counter_bits <= 16:
        raise ProtocolError(f"hello.encoder_counter_bits: must be 8..16 (the wire carries 16 "
                            f"bits), got {hello.encoder_counter_bits}")
    try:
        params.validate()
    except ValueError as exc:
        raise ProtocolError(f"hello.{exc}") from None
    return params
