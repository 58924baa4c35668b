"""The firmware's C codec (hardware/firmware/src/protocol.c), built for the PC, against the
Python codec: every frame the Python side encodes, C encodes byte for byte; every byte stream
(clean, with garbage, bit flips, truncations, reserved bits) both decoders read the same way.

Nothing is hand-copied: the messages come from hardware.protocol (its worked examples and a
seeded random sample), and the C build speaks the version hardware.protocol speaks.
"""

from __future__ import annotations

import dataclasses
import random
import struct
import subprocess

import pytest

from hardware import protocol as p
from nav.params import RobotParams
from tests.hardware.firmware_tools import build


@pytest.fixture(scope="module")
def codec(tmp_path_factory):
    exe = build("host", tmp_path_factory.mktemp("firmware-host"))
    proc = subprocess.Popen([str(exe)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def ask(line: str, answers: int = 1) -> list[str]:
        proc.stdin.write(line + "\n")
        proc.stdin.flush()
        return [proc.stdout.readline().strip() for _ in range(answers)]

    def decode(data: bytes) -> tuple[list[list[int]], list[int]]:
        proc.stdin.write("D " + data.hex() + "\n")
        proc.stdin.flush()
        messages = []
        while True:
            words = proc.stdout.readline().split()
            if words[0] == "S":
                return messages, [int(w) for w in words[1:]]
            assert words[0] == "M", words
            messages.append([int(w) for w in words[1:]])

    yield ask, decode
    proc.stdin.close()
    proc.wait(timeout=5)


def flatten(message: p.Message) -> list[int]:
    """The message's fields in wire order, tuples flattened, booleans as 0/1 (as the C CLI)."""
    out: list[int] = []
    for f in dataclasses.fields(message):
        value = getattr(message, f.name)
        out.extend(int(v) for v in value) if isinstance(value, tuple) else out.append(int(value))
    return out


def type_code(message: p.Message) -> int:
    return p.encode_payload(message)[0]


def c_encode(ask, message: p.Message, sequence: int) -> bytes:
    fields = " ".join(str(v) for v in flatten(message))
    (answer,) = ask(f"E {type_code(message)} {sequence} {fields}")
    assert answer.startswith("F "), answer
    return bytes.fromhex(answer[2:])


def worked_examples() -> list[p.Message]:
    """The messages of docs/protocol.md's examples, built by the Python side."""
    sensor = p.SensorFrameMessage(
        time_ms=12345, ticks_left=1000, ticks_right=65535,
        sonar_codes=(500, 1000, p.SONAR_NO_ECHO, 3000, 2200, 151, 1500, p.SONAR_INVALID),
        ir_codes=(25, 50, p.IR_NO_ECHO, 200, 125, 75, 101, 30), pir_right=True, pir_left=False,
        compass_cdeg=27000, gps_fired=True, gps_counts=(5000, p.GPS_NONE, 7000))
    return [sensor, p.hello_from_robot_params(RobotParams()), p.MotionCommandMessage(200, 400),
            p.MotionCommandMessage(0, 0, stop=True), p.Heartbeat(), p.Stop(),
            p.Status(flags=p.STATUS_WATCHDOG_TRIPPED, battery_mv=12000)]


def random_message(rng: random.Random) -> p.Message:
    kind = rng.randrange(6)
    if kind == 0:
        fired = rng.random() < 0.5
        gps = tuple(rng.choice([rng.randrange(0xFFFF), p.GPS_NONE])
                    for _ in range(rng.randrange(5) if fired else 0))
        return p.SensorFrameMessage(
            time_ms=rng.randrange(1 << 32), ticks_left=rng.randrange(1 << 16),
            ticks_right=rng.randrange(1 << 16),
            sonar_codes=tuple(rng.randrange(0x1000) for _ in range(8)),
            ir_codes=tuple(rng.randrange(0x100) for _ in range(8)),
            pir_right=rng.random() < 0.5, pir_left=rng.random() < 0.5,
            compass_cdeg=rng.choice([rng.randrange(36000), p.COMPASS_NONE]),
            gps_fired=fired, gps_counts=gps)
    if kind == 1:
        return p.MotionCommandMessage(rng.randrange(-32768, 32768), rng.randrange(-32768, 32768),
                                      stop=rng.random() < 0.2)
    if kind == 2:
        return p.Status(rng.randrange(8), rng.randrange(256), rng.randrange(1 << 16),
                        rng.randrange(1 << 16))
    if kind == 3:
        base = p.hello_from_robot_params(RobotParams())
        values = {}
        for f in dataclasses.fields(base):
            value = getattr(base, f.name)
            if f.name == "protocol_version":
                values[f.name] = value
            elif isinstance(value, tuple):
                values[f.name] = tuple(rng.randrange(-32768, 32768) for _ in value)
            else:
                values[f.name] = rng.randrange(256 if f.name == "encoder_counter_bits" else 1 << 16)
        return dataclasses.replace(base, **values)
    return p.Heartbeat() if kind == 4 else p.Stop()


def test_the_c_build_speaks_the_python_protocol_version(codec):
    ask, _ = codec
    (answer,) = ask("V")
    assert answer.split() == ["V", str(p.PROTOCOL_VERSION), str(p.PAYLOAD_BYTES[p.TYPE_HELLO])]


def test_crc_matches_the_check_value_and_python_on_random_bytes(codec):
    ask, _ = codec
    assert ask("C " + b"123456789".hex()) == [f"C {0x29B1}"]
    rng = random.Random(15)
    for n in (1, 2, 7, 46, 69, 200):
        data = bytes(rng.randrange(256) for _ in range(n))
        assert ask("C " + data.hex()) == [f"C {p.crc16_ccitt_false(data)}"]


def test_c_encodes_the_worked_examples_byte_for_byte(codec):
    ask, _ = codec
    for message in worked_examples():
        assert c_encode(ask, message, 7).hex() == p.encode(message, 7).hex(), message


def test_c_encodes_random_messages_byte_for_byte(codec):
    ask, _ = codec
    rng = random.Random(2560)
    for i in range(300):
        message = random_message(rng)
        sequence = i % 256
        assert c_encode(ask, message, sequence) == p.encode(message, sequence), message


def python_decode(data: bytes, decoder: p.Decoder) -> list[list[int]]:
    return [flatten(m) for m in decoder.feed(data)]


def c_view(messages: list[list[int]]) -> list[list[int]]:
    return [m[2:] for m in messages]  # drop the type and sequence the CLI prints first


def corrupt_stream(rng: random.Random, frames: list[bytes]) -> bytes:
    """Frames with garbage between them, some with a flipped bit, some cut short."""
    out = bytearray()
    for frame in frames:
        roll = rng.random()
        if roll < 0.15:
            out += bytes(rng.randrange(256) for _ in range(rng.randrange(1, 12)))
        if roll < 0.1:
            out += b"\xa5\x5a"  # a false sync right before a real frame
        frame = bytearray(frame)
        if 0.15 <= roll < 0.3:
            frame[rng.randrange(len(frame))] ^= 1 << rng.randrange(8)
        if 0.3 <= roll < 0.35:
            frame = frame[:rng.randrange(1, len(frame))]
        out += frame
    return bytes(out)


def test_both_decoders_read_a_corrupted_stream_the_same_way(codec):
    _, decode = codec
    rng = random.Random(42)
    frames = [p.encode(m, i % 256) for i, m in enumerate(
        worked_examples() + [random_message(rng) for _ in range(300)])]
    stream = corrupt_stream(rng, frames)
    decoder = p.Decoder()
    expected, c_messages = [], []
    # Feed in uneven chunks: the C decoder keeps its state across lines like a UART stream.
    position = 0
    while position < len(stream):
        chunk = stream[position:position + rng.randrange(1, 90)]
        position += len(chunk)
        expected += python_decode(chunk, decoder)
        got, stats = decode(chunk)
        c_messages += got
    assert c_view(c_messages) == expected
    s = decoder.stats
    assert stats == [s.frames_ok, s.crc_errors, s.malformed, s.bytes_discarded]
    assert s.crc_errors > 10 and s.frames_ok > 200  # the stream did exercise resynchronisation


def with_crc(body: bytes) -> bytes:
    return p.SYNC + body + p.crc16_ccitt_false(body).to_bytes(2, "little")


def test_both_decoders_reject_reserved_bits_and_find_the_frame_inside(codec):
    _, decode = codec
    # A MOTION_COMMAND with reserved flag bits (CRC good), then a SENSOR_FRAME claiming GPS
    # receivers without a GPS cycle, then a compass of 360.00 deg: each malformed, each followed
    # by a good HEARTBEAT that must still come through.
    bad_motion = with_crc(bytes([5, p.TYPE_MOTION_COMMAND, 1, 0, 0, 0, 0, 0x02]))
    good_sensor = p.encode(worked_examples()[0], 2)
    bad_gps = bytearray(good_sensor[2:-2])
    bad_gps[3 + 28] = 0b00001000  # G = 1 but "fired" = 0
    bad_compass = bytearray(good_sensor[2:-2])
    bad_compass[3 + 29:3 + 31] = (36000).to_bytes(2, "little")
    heartbeat = p.encode(p.Heartbeat(), 9)
    stream = b"".join([bad_motion, heartbeat, with_crc(bytes(bad_gps)), heartbeat,
                       with_crc(bytes(bad_compass)), heartbeat])
    decoder = p.Decoder()
    expected = python_decode(stream, decoder)
    got, stats = decode(stream)
    assert c_view(got) == expected == [[], [], []]
    assert [m[0] for m in got] == [p.TYPE_HEARTBEAT] * 3
    assert stats[2] == decoder.stats.malformed == 3


# max wheel speed [mm/s], max angular speed [mrad/s], max acceleration [mm/s^2], GPS clock [Hz]
V2_EXTRAS = [(600, 2500, 1000, 1_000_000), (65535, 1, 0, 0xFFFFFFFF)]


@pytest.fixture(scope="module")
def codec_v2(tmp_path_factory):
    exe = build("host", tmp_path_factory.mktemp("firmware-host-v2"), protocol_version=2)
    proc = subprocess.run([str(exe)], input="V\n" + "\n".join(
        f"E {p.TYPE_HELLO} 7 {fields}" for fields in v2_hello_fields()) + "\n",
        capture_output=True, text=True, timeout=10, check=True)
    return proc.stdout.split("\n")


def v2_hello_fields() -> list[str]:
    """Version 2 HELLOs as the C CLI takes them: version 1's 27 fields with version 2, then
    V2_EXTRAS."""
    v1 = flatten(p.hello_from_robot_params(RobotParams()))[:27]
    return [" ".join(str(v) for v in [2, *v1[1:], *e]) for e in V2_EXTRAS]


def test_hello_version_2_appends_limits_and_gps_clock_to_version_1(codec_v2):
    """HELLO v2 (docs/protocol.md, being added on the robot-link branch): the 52 bytes of v1
    with version 2 at offset 0, then u16 max wheel speed, u16 max angular speed, u16 max
    acceleration, u32 GPS counter clock: 62 payload bytes, 69 on the wire."""
    version, *frames = codec_v2
    assert version == "V 2 62"
    base = p.hello_from_robot_params(RobotParams())
    v1_payload = p.encode_payload(base)[1][:52]  # version 1's layout, whatever Python speaks
    assert len(frames) == len(V2_EXTRAS) + 1 and frames[-1] == ""  # the output's last newline
    for frame_line, extras in zip(frames[:-1], V2_EXTRAS, strict=True):
        frame = bytes.fromhex(frame_line[2:])
        assert len(frame) == 69 and frame[:5] == bytes([0xA5, 0x5A, 62, p.TYPE_HELLO, 7])
        payload = frame[5:-2]
        assert payload[0] == 2 and payload[1:52] == v1_payload[1:]
        assert payload[52:] == struct.pack("<HHHI", *extras)
        assert int.from_bytes(frame[-2:], "little") == p.crc16_ccitt_false(frame[2:-2])
