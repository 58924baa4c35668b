"""Test vectors of the wire protocol, made by the Python codec, for any implementation to check.

`python -m hardware.protocol_vectors docs/protocol-vectors.json` writes them; the file is
committed, tests/hardware/test_protocol_vectors.py checks it is what this codec makes, and the
firmware's host tests run the same vectors against the C codec.

File layout (JSON):

    {"format": "fusionnav-protocol-vectors", "protocol_version": 2,
     "frames": [{"name", "type", "type_code", "sequence", "fields", "hex"}, ...],
     "rejects": [{"name", "reason", "counter", "hex"}, ...]}

A "frames" entry is a valid frame: decoding `hex` (bytes as two-digit hex, space separated) gives
a message whose fields are `fields` (wire values: integers and booleans, lists for the sensor
arrays), and encoding `fields` with `sequence` gives `hex`. A "rejects" entry is a frame a
receiver MUST NOT accept; `counter` names the DecoderStats counter that counts it ("crc_errors":
bad CRC; "malformed": good CRC, payload breaks a rule; "bytes_discarded": no frame at all, e.g.
a header whose length is not its type's).
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

from hardware import protocol as p
from nav.params import RobotParams
from nav.types import SensorFrame

FORMAT = "fusionnav-protocol-vectors"

# The worked example of docs/protocol.md.
WORKED_FRAME = SensorFrame(
    time_s=12.345, ticks_left=1000, ticks_right=65535,
    sonar_range_m=(0.5, 1.0, math.inf, 3.0, 2.2, 0.151, 1.5, 0.8),
    ir_range_m=(0.1, 0.2, math.inf, 0.8, 0.5, 0.3, 0.404, 0.12),
    sonar_valid=(True,) * 7 + (False,), pir_detected=(True, False),
    compass_heading_rad=math.radians(-90.0), gps_counts=(5000, None, 7000))

_NAMES = {p.Hello: "HELLO", p.SensorFrameMessage: "SENSOR_FRAME",
          p.MotionCommandMessage: "MOTION_COMMAND", p.Heartbeat: "HEARTBEAT", p.Stop: "STOP",
          p.Status: "STATUS"}


def _hex(data: bytes) -> str:
    return data.hex(" ")


def _frame_with_body(body: bytes) -> bytes:
    """sync + body + the body's correct CRC (for payloads the encoder refuses to make)."""
    return p.SYNC + body + p.crc16_ccitt_false(body).to_bytes(2, "little")


def valid_messages() -> list[tuple[str, p.Message, int]]:
    """(name, message, sequence) of every valid vector."""
    no_reading = p.SensorFrameMessage(100, 0, 0, (p.SONAR_NO_ECHO,) * 8, (p.IR_NO_ECHO,) * 8,
                                      False, False, p.COMPASS_NONE, False, ())
    gps_four = p.SensorFrameMessage(4_294_967_295, 65535, 0, (0, 4093, p.SONAR_INVALID, 1, 2,
                                                              3, 4, 5),
                                    (0, 253, p.IR_INVALID, 1, 2, 3, 4, 5), False, True, 35999,
                                    True, (0, 65534, p.GPS_NONE, 12))
    hello = p.hello_from_robot_params(RobotParams())
    return [
        ("sensor_frame_worked_example", p.sensor_frame_to_message(WORKED_FRAME), 7),
        ("sensor_frame_nothing_seen", no_reading, 0),
        ("sensor_frame_limits_and_four_receivers", gps_four, 255),
        ("motion_command_forward_left_turn", p.MotionCommandMessage(200, 400), 7),
        ("motion_command_reverse", p.MotionCommandMessage(-32768, 32767), 128),
        ("motion_command_stop_flag", p.MotionCommandMessage(0, 0, True), 7),
        ("heartbeat", p.Heartbeat(), 7),
        ("stop", p.Stop(), 7),
        ("status_watchdog_tripped", p.Status(flags=p.STATUS_WATCHDOG_TRIPPED,
                                             battery_mv=12000), 7),
        ("status_stopped_low_battery_error", p.Status(
            flags=p.STATUS_MOTORS_STOPPED | p.STATUS_LOW_BATTERY, error_code=9,
            battery_mv=10500, rx_crc_errors=65535), 7),
        ("hello_v2_default_robot", hello, 7),
        ("hello_v2_other_robot", p.hello_from_robot_params(
            RobotParams(radius_m=0.25, wheel_radius_m=0.04, wheelbase_m=0.35,
                        encoder_pulses_per_rev=1024, gear_ratio=30.0, encoder_counter_bits=12,
                        max_speed_m_s=0.45, max_omega_rad_s=1.8, max_accel_m_s2=0.5),
            gps_counter_clock_hz=2_000_000), 0),
        ("hello_v1_recognised_not_adopted", replace(
            hello, protocol_version=1, max_wheel_speed_mm_s=None, max_omega_mrad_s=None,
            max_accel_mm_s2=None, gps_counter_clock_hz=None), 3),
    ]


def reject_frames() -> list[tuple[str, str, str, bytes]]:
    """(name, reason, counter, frame bytes) a receiver must not accept."""
    good = p.encode(p.sensor_frame_to_message(WORKED_FRAME), 7)
    body = bytearray(good[2:-2])
    flags_at = 3 + 28  # body = length, type, sequence, payload

    def with_payload_byte(offset: int, value: int) -> bytes:
        b = bytearray(body)
        b[3 + offset] = value
        return _frame_with_body(bytes(b))

    bad_crc = bytearray(good)
    bad_crc[-1] ^= 0x01
    compass_36000 = bytearray(body)
    compass_36000[3 + 29:3 + 31] = (36000).to_bytes(2, "little")
    slot_not_empty = bytearray(body)
    slot_not_empty[3 + 37:3 + 39] = (1234).to_bytes(2, "little")  # slot 3 with G = 3
    motion = bytearray(p.encode(p.MotionCommandMessage(1, 2), 0)[2:-2])
    motion[3 + 4] = 0x02  # a reserved flag bit
    status = bytearray(p.encode(p.Status(), 0)[2:-2])
    status[3] = 0x08  # reserved STATUS flag bit 3
    hello_v1_says_2 = bytearray(p.encode(valid_messages()[-1][1], 0)[2:-2])
    hello_v1_says_2[3] = 2
    wrong_length = bytes((6, p.TYPE_STOP, 0)) + bytes(6)
    return [
        ("bad_crc", "CRC does not match", "crc_errors", bytes(bad_crc)),
        ("gps_count_above_4", "G = 5 > 4", "malformed",
         with_payload_byte(28, (body[flags_at] & 0x07) | (5 << 3))),
        ("gps_receivers_without_fire", "G = 3 but bit 2 (GPS fired) = 0", "malformed",
         with_payload_byte(28, body[flags_at] & ~0x04)),
        ("sensor_reserved_flag_bits", "flags bits 6-7 set", "malformed",
         with_payload_byte(28, body[flags_at] | 0x40)),
        ("compass_36000", "compass 36000 is not in 0..35999 nor 0xFFFF", "malformed",
         _frame_with_body(bytes(compass_36000))),
        ("unused_gps_slot_not_ffff", "slot 3 >= G = 3 holds 1234, not 0xFFFF", "malformed",
         _frame_with_body(bytes(slot_not_empty))),
        ("motion_reserved_flag_bit", "MOTION_COMMAND flags bit 1 set", "malformed",
         _frame_with_body(bytes(motion))),
        ("status_reserved_flag_bit", "STATUS flags bit 3 set", "malformed",
         _frame_with_body(bytes(status))),
        ("hello_52_bytes_version_2", "a 52-byte HELLO must say version 1", "malformed",
         _frame_with_body(bytes(hello_v1_says_2))),
        ("stop_with_a_payload", "STOP has no payload: length 6 is a false sync",
         "bytes_discarded", _frame_with_body(wrong_length)),
    ]


def _fields(message: p.Message) -> dict[str, Any]:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(message).items()}


def build_vectors() -> dict[str, Any]:
    frames = []
    for name, message, sequence in valid_messages():
        wire = p.encode(message, sequence)
        frames.append({"name": name, "type": _NAMES[type(message)], "type_code": wire[3],
                       "sequence": sequence, "fields": _fields(message), "hex": _hex(wire)})
    rejects = [{"name": name, "reason": reason, "counter": counter, "hex": _hex(wire)}
               for name, reason, counter, wire in reject_frames()]
    return {"format": FORMAT, "protocol_version": p.PROTOCOL_VERSION, "frames": frames,
            "rejects": rejects}


def message_from_fields(type_name: str, fields: dict[str, Any]) -> p.Message:
    """The message a vector's `fields` describe (lists back to tuples)."""
    cls = {v: k for k, v in _NAMES.items()}[type_name]
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()})


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m hardware.protocol_vectors OUT.json", file=sys.stderr)
        return 2
    Path(args[0]).write_text(json.dumps(build_vectors(), indent=1) + "\n", encoding="utf-8")
    print(f"wrote {args[0]}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
