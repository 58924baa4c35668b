"""The wire codec: CRC, every message's round trip, the documented worked example, quantisation,
and a decoder that survives any byte stream."""

from __future__ import annotations

import math
import struct
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hardware import protocol as p
from nav.params import RobotParams
from nav.types import MotionCommand, SensorFrame

# The worked example of docs/protocol.md, byte for byte (sequence 7).
WORKED_EXAMPLE_HEX = (
    "a5 5a 27 02 07 39 30 00 00 e8 03 ff ff f4 81 3e ff 8f bb 98 78 09 dc e5 ff 19 32 ff "
    "c8 7d 4b 65 1e 1d 78 69 88 13 ff ff 58 1b ff ff 0b e4")

WORKED_FRAME = SensorFrame(
    time_s=12.345, ticks_left=1000, ticks_right=65535,
    sonar_range_m=(0.5, 1.0, math.inf, 3.0, 2.2, 0.151, 1.5, 0.8),
    ir_range_m=(0.1, 0.2, math.inf, 0.8, 0.5, 0.3, 0.404, 0.12),
    sonar_valid=(True,) * 7 + (False,), pir_detected=(True, False),
    compass_heading_rad=math.radians(-90.0), gps_counts=(5000, None, 7000))


def sample_messages() -> list[p.Message]:
    return [
        p.hello_from_robot_params(RobotParams()),
        p.sensor_frame_to_message(WORKED_FRAME),
        p.SensorFrameMessage(0, 0, 0, (p.SONAR_NO_ECHO,) * 8, (p.IR_INVALID,) * 8, False, True,
                             p.COMPASS_NONE, False, ()),
        p.MotionCommandMessage(-250, 312, False),
        p.MotionCommandMessage(0, 0, True),
        p.Heartbeat(),
        p.Stop(),
        p.Status(flags=p.STATUS_WATCHDOG_TRIPPED | p.STATUS_MOTORS_STOPPED, error_code=3,
                 battery_mv=11800, rx_crc_errors=2),
    ]


def test_crc_check_value_of_ccitt_false():
    assert p.crc16_ccitt_false(b"123456789") == 0x29B1
    assert p.crc16_ccitt_false(b"") == 0xFFFF  # init, no xorout


def test_crc_table_matches_bitwise_definition():
    def bitwise(data: bytes) -> int:
        crc = 0xFFFF
        for byte in data:
            crc ^= byte << 8
            for _ in range(8):
                crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
        return crc

    data = bytes(range(256)) * 2
    assert p.crc16_ccitt_false(data) == bitwise(data)


@pytest.mark.parametrize("message", sample_messages(), ids=lambda m: type(m).__name__)
def test_every_message_round_trips(message):
    wire = p.encode(message, 200)
    decoder = p.Decoder()
    assert decoder.feed(wire) == [message]
    assert decoder.last_sequence == 200
    assert len(wire) == p.OVERHEAD_BYTES + p.PAYLOAD_BYTES[wire[3]]


def test_sensor_frame_fits_48_bytes_and_20_frames_per_second_at_9600():
    wire = p.encode(p.sensor_frame_to_message(WORKED_FRAME), 0)
    assert len(wire) == p.SENSOR_FRAME_WIRE_BYTES == 46
    assert 9600 / 10 / len(wire) >= 20.0  # 8N1: 10 bits per byte -> 20.87 frames/s


def test_worked_example_byte_for_byte():
    wire = p.encode(p.sensor_frame_to_message(WORKED_FRAME), 7)
    assert wire == bytes.fromhex(WORKED_EXAMPLE_HEX)
    # Spot checks computed by hand: time 12345 ms = 0x3039, ticks 1000 = 0x03E8,
    # sonar[0..1] = 500 | 1000 << 12 = 0x3E81F4, compass 27000 = 0x6978.
    assert wire[5:9] == bytes([0x39, 0x30, 0, 0])
    assert wire[9:11] == bytes([0xE8, 0x03])
    assert wire[13:16] == bytes([0xF4, 0x81, 0x3E])
    assert wire[33] == 0b0001_1101  # PIR right, GPS fired, 3 receivers
    assert wire[34:36] == bytes([0x78, 0x69])
    assert p.crc16_ccitt_false(wire[2:-2]) == struct.unpack("<H", wire[-2:])[0]


def test_sensor_frame_quantisation_is_as_documented():
    frame = p.message_to_sensor_frame(p.sensor_frame_to_message(WORKED_FRAME))
    assert frame.time_s == 12.345
    assert (frame.ticks_left, frame.ticks_right) == (1000, 65535)
    assert frame.sonar_range_m[:7] == (0.5, 1.0, math.inf, 3.0, 2.2, 0.151, 1.5)
    assert frame.sonar_valid == (True,) * 7 + (False,)
    assert frame.sonar_range_m[7] == math.inf  # invalid: the range is not transmitted
    # IR in 4 mm steps: 0.12 m -> 30 counts -> 0.12 m; 0.404 -> 101 -> 0.404
    assert frame.ir_range_m == pytest.approx((0.1, 0.2, math.inf, 0.8, 0.5, 0.3, 0.404, 0.12))
    assert frame.pir_detected == (True, False)
    assert frame.compass_heading_rad == pytest.approx(-math.pi / 2, abs=1e-12)
    assert frame.gps_counts == (5000, None, 7000)


def test_quantisation_rounds_to_nearest_step():
    odd = SensorFrame(
        time_s=1.0004, ticks_left=70000, ticks_right=-1,
        sonar_range_m=(0.1234, 0.1236, 4.093, 4.094, 5.0, 0.0, 2.0, 2.0),
        ir_range_m=(0.101, 0.103, 1.012, 1.014, 0.0, 0.5, 0.5, 0.5),
        compass_heading_rad=math.radians(359.996), gps_counts=None)
    m = p.sensor_frame_to_message(odd)
    assert m.time_ms == 1000  # 1.0004 s -> nearest ms
    assert (m.ticks_left, m.ticks_right) == (70000 - 65536, 65535)  # modulo 2**16
    assert m.sonar_codes[:6] == (123, 124, 4093, p.SONAR_NO_ECHO, p.SONAR_NO_ECHO, 0)
    # IR 0.101 / 0.004 = 25.25 -> 25; 0.103 -> 25.75 -> 26; 1.012 -> 253; 1.014 -> beyond range
    assert m.ir_codes[:5] == (25, 26, 253, p.IR_NO_ECHO, 0)
    assert m.compass_cdeg == 0  # 359.996 deg -> 36000 -> wraps to 0
    assert not m.gps_fired and m.gps_counts == ()
    assert p.message_to_sensor_frame(m).gps_counts is None


@pytest.mark.parametrize("field_name, value, expect", [
    ("time_s", -1.0, "time_s"),
    ("time_s", math.nan, "time_s"),
    ("sonar_range_m", (math.nan,) + (1.0,) * 7, "sonar_range_m[0]"),
    ("ir_range_m", (1.0,) * 7 + (-0.2,), "ir_range_m[7]"),
    ("compass_heading_rad", math.inf, "compass_heading_rad"),
    ("gps_counts", (1, 2, 3, 4, 5), "gps_counts"),
    ("gps_counts", (70000,), "gps_counts[0]"),
    ("ticks_left", 1.5, "ticks_left"),
])
def test_bad_sensor_frames_name_the_field(field_name, value, expect):
    from dataclasses import replace

    with pytest.raises(p.ProtocolError, match=expect.replace("[", r"\[").replace("]", r"\]")):
        p.sensor_frame_to_message(replace(WORKED_FRAME, **{field_name: value}))


def test_motion_command_scaling_and_recomputed_body_velocity():
    msg = p.motion_command_to_message(MotionCommand(0.2004, 0.3996, 0.3, 0.666))
    assert msg == p.MotionCommandMessage(200, 400, False)
    cmd = p.message_to_motion_command(msg, wheelbase_m=0.30)
    assert cmd.v_m_s == pytest.approx((0.2 + 0.4) / 2)
    assert cmd.omega_rad_s == pytest.approx((0.4 - 0.2) / 0.30)
    assert p.motion_command_to_message(MotionCommand.halt()) == p.MotionCommandMessage(0, 0, True)
    assert p.message_to_motion_command(p.MotionCommandMessage(0, 0, True), 0.3).stop
    with pytest.raises(p.ProtocolError, match="left_m_s"):
        p.motion_command_to_message(MotionCommand(math.nan, 0.0, 0.0, 0.0))
    with pytest.raises(p.ProtocolError, match="right_m_s"):
        p.motion_command_to_message(MotionCommand(0.0, 40.0, 0.0, 0.0))


def test_hello_describes_the_robot_params():
    robot = RobotParams()
    hello = p.hello_from_robot_params(robot)
    assert hello.protocol_version == p.PROTOCOL_VERSION
    assert hello.wheel_radius_mm100 == 5000  # 0.05 m in 0.01 mm
    assert hello.wheelbase_mm10 == 3000  # 0.30 m in 0.1 mm
    assert hello.sonar_angles_cdeg[0] == -7875  # -78.75 deg
    back = p.hello_to_robot_params(hello)
    assert back.wheel_radius_m == robot.wheel_radius_m
    assert back.gear_ratio == robot.gear_ratio
    assert back.sonar_angles_rad == pytest.approx(robot.sonar_angles_rad)


def test_hello_v2_carries_limits_and_gps_clock_at_the_documented_offsets():
    robot = RobotParams(max_speed_m_s=0.45, max_omega_rad_s=1.75, max_accel_m_s2=0.8)
    wire = p.encode(p.hello_from_robot_params(robot, gps_counter_clock_hz=2_000_000), 0)
    assert len(wire) == 69 and wire[2] == 62  # 62 payload bytes + 7
    payload = wire[5:-2]
    assert payload[0] == 2  # protocol version 2
    assert struct.unpack_from("<HHHI", payload, 52) == (450, 1750, 800, 2_000_000)
    back = p.Decoder().feed(wire)[0]
    limits = p.hello_to_robot_params(back)
    assert (limits.max_speed_m_s, limits.max_omega_rad_s, limits.max_accel_m_s2) == (0.45, 1.75, 0.8)
    assert back.gps_counter_clock_hz == 2_000_000


def test_version_1_hello_is_decoded_but_never_adopted():
    v1 = replace(p.hello_from_robot_params(RobotParams()), protocol_version=1, max_wheel_speed_mm_s=None,
                 max_omega_mrad_s=None, max_accel_mm_s2=None, gps_counter_clock_hz=None)
    wire = p.encode(v1, 3)
    assert len(wire) == 59 and wire[2] == 52  # the version-1 frame
    d = p.Decoder()
    (decoded,) = d.feed(wire)
    assert decoded.protocol_version == 1 and not decoded.has_limits
    with pytest.raises(p.ProtocolError, match="version 2.*version 1"):
        p.hello_to_robot_params(decoded)
    # A 52-byte HELLO claiming version 2 is malformed (version 2 is 62 bytes).
    body = bytearray(wire[2:-2])
    body[3] = 2
    forged = p.SYNC + bytes(body) + p.crc16_ccitt_false(bytes(body)).to_bytes(2, "little")
    assert d.feed(forged) == [] and d.stats.malformed == 1


def test_hello_of_an_unknown_version_decodes_and_is_refused():
    future = p.encode(replace(p.hello_from_robot_params(RobotParams()), protocol_version=3), 0)
    (decoded,) = p.Decoder().feed(future)
    assert decoded.protocol_version == 3
    with pytest.raises(p.ProtocolError, match="version 3"):
        p.hello_to_robot_params(decoded)


def test_encode_rejects_out_of_range_wire_values():
    with pytest.raises(p.ProtocolError, match="sequence"):
        p.encode(p.Stop(), 256)
    with pytest.raises(p.ProtocolError, match="left_mm_s"):
        p.encode(p.MotionCommandMessage(40000, 0), 0)
    with pytest.raises(p.ProtocolError, match="message"):
        p.encode("not a message", 0)  # type: ignore[arg-type]


def test_decoder_counts_sequence_gaps_and_hello_resets_baseline():
    d = p.Decoder()
    frames = [p.encode(p.Heartbeat(), s) for s in (250, 251, 254, 255, 0, 3)]
    d.feed(b"".join(frames))
    assert d.stats.frames_ok == 6
    assert d.stats.sequence_gaps == 2 + 2  # 252, 253 and 1, 2 missed (wrap 255 -> 0 is no gap)
    d.feed(p.encode(p.hello_from_robot_params(RobotParams()), 0))
    assert d.stats.sequence_gaps == 4


def test_decoder_handles_split_feeds_byte_by_byte():
    wire = b"".join(p.encode(m, i) for i, m in enumerate(sample_messages()))
    d = p.Decoder()
    out = []
    for i in range(len(wire)):
        out += d.feed(wire[i:i + 1])
    assert out == sample_messages()
    assert d.stats.bytes_discarded == 0


def test_decoder_skips_a_bad_crc_frame_and_finds_the_next():
    good = p.encode(p.Stop(), 1)
    bad = bytearray(p.encode(p.MotionCommandMessage(1, 2), 0))
    bad[6] ^= 0x10
    d = p.Decoder()
    assert d.feed(bytes(bad) + good) == [p.Stop()]
    assert d.stats.crc_errors == 1
    assert d.stats.bytes_discarded == len(bad)


def test_decoder_rejects_malformed_payload_with_good_crc():
    body = bytes((5, p.TYPE_MOTION_COMMAND, 0)) + struct.pack("<hhB", 1, 2, 0x80)
    wire = p.SYNC + body + p.crc16_ccitt_false(body).to_bytes(2, "little")
    d = p.Decoder()
    assert d.feed(wire) == []
    assert d.stats.malformed == 1


# -- property-based: any stream --------------------------------------------------------------

messages_st = st.sampled_from(sample_messages())


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=400))
def test_decoder_never_raises_on_random_bytes(data):
    d = p.Decoder()
    for message in d.feed(data):
        assert isinstance(message, tuple(p._TYPE_OF))  # only well-formed messages come out
    assert d.stats.bytes_discarded <= len(data)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.binary(max_size=60), messages_st), min_size=1, max_size=8),
       st.integers(1, 50))
def test_all_frames_after_garbage_are_recovered(chunks, split):
    wire = bytearray()
    expected = []
    for i, (garbage, message) in enumerate(chunks):
        wire += garbage + p.encode(message, i % 256)
        expected.append(message)
    # Trailing zeros complete any false frame that garbage started near the end.
    wire += bytes(p.MAX_FRAME_BYTES)
    d = p.Decoder()
    out = []
    for i in range(0, len(wire), split):
        out += d.feed(bytes(wire[i:i + split]))
    # Garbage might by chance hold a valid frame; every expected one must be there, in order.
    it = iter(out)
    assert all(any(m == e for m in it) for e in expected)


@settings(max_examples=300, deadline=None)
@given(messages_st, st.lists(st.integers(0, 10_000), min_size=1, max_size=3, unique=True))
def test_bit_flips_are_never_accepted(message, positions):
    wire = bytearray(p.encode(message, 9))
    bits = len(wire) * 8
    for pos in {q % bits for q in positions}:
        wire[pos // 8] ^= 1 << (pos % 8)
    d = p.Decoder()
    out = d.feed(bytes(wire) + bytes(p.MAX_FRAME_BYTES))
    # CRC-16/CCITT detects every 1-3 bit error at these lengths (Hamming distance 4).
    assert out == [] or out == [message] and wire == p.encode(message, 9)


@settings(max_examples=200, deadline=None)
@given(messages_st, st.integers(0, 100))
def test_truncated_frame_then_good_frame(message, cut):
    wire = p.encode(message, 1)
    truncated = wire[:cut % len(wire)]
    d = p.Decoder()
    out = d.feed(truncated + p.encode(p.Stop(), 2) + bytes(p.MAX_FRAME_BYTES))
    assert out[-1:] == [p.Stop()]
    assert len(out) == 1
