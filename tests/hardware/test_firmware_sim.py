"""The reference firmware end to end: hardware/firmware's .elf runs in simavr (the harness in
hardware/firmware/sim/harness.c), its UART0 bridged to a pseudo-terminal, and the project's own
SerialLink and RobotSession talk to it at 9600 baud.

The harness plays the parts on the simulated pins: HC-SR04 echoes of a given width, Sharp IR
voltages on the ADC, PIR levels, a QMC5883L on I2C, the GPS receivers' edges, encoder pulses
from the PWM. It prints what the firmware does in simulated time (PWM duty and direction,
frames sent and received), so every figure here is in robot time, never wall time. Run with
`-s` to see the figures printed.
"""

from __future__ import annotations

import math
import re
import signal
import statistics
import subprocess
import threading
import time

import pytest

from hardware import protocol as p
from hardware.link import SerialLink
from hardware.session import RobotSession
from nav.params import NavParams
from nav.types import MotionCommand
from tests.hardware.firmware_tools import build

WAIT_S = 60.0  # wall-clock ceiling for one awaited event (simavr on a loaded 2-core machine)
PWM_TOP = 799
MAX_WHEEL_MM_S = 600

# What the harness puts on the pins, and what the firmware must make of it.
SONAR_MM = [500, 1000, 0, 3000, 2200, 151, 1500, -1]  # 0: no echo; -1: echo stuck high (fault)
IR_MV = [2300, 1300, 300, 420, 610, 920, 740, 1475]
# The GP2Y0A21 curve points the firmware interpolates (datasheet Fig. 2): 2300 mV = 10 cm,
# 1300 = 20 cm, 610 = 50, 920 = 30, 740 = 40; below 400 mV (80 cm) nothing in range;
# 420 mV lies 30/50 of the way from 450 mV (70 cm) to 400 (80 cm): 76 cm; 1475 mV is halfway
# between 1650 (15 cm) and 1300 (20 cm): 17.5 cm. Allowed error: one 4 mm code plus one 4.9 mV
# ADC step times the curve's slope there (2 mm/mV between 70 and 80 cm: 10 mm; 1 mm/mV
# between 50 and 60 cm: 5 mm; under 0.3 mm/mV nearer).
IR_EXPECTED_M = [0.100, 0.200, math.inf, 0.760, 0.500, 0.300, 0.400, 0.175]
IR_TOLERANCE_M = [0.006, 0.006, 0.0, 0.014, 0.009, 0.006, 0.006, 0.006]
HEADING_CDEG = 27000  # the QMC5883L's field for a robot heading -90 deg (north = world +y)
GPS_US = [5000, 7000, 6000]  # receivers 0, 1 on input capture, 2 on a pin-change line


class Harness:
    """The simavr harness process and the events it prints."""

    def __init__(self, cmd: list[str]) -> None:
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                     text=True)
        self.events: list[tuple[str, dict[str, int]]] = []
        self.pty = ""
        self.cond = threading.Condition()
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            words = line.split()
            if not words:
                continue
            if words[0] == "READY":
                self.pty = words[1].split("=", 1)[1]
            pairs = (w.split("=", 1) for w in words[1:] if "=" in w)
            fields = {k: int(v) for k, v in pairs if re.fullmatch(r"-?\d+", v)}
            with self.cond:
                self.events.append((words[0], fields))
                self.cond.notify_all()
        with self.cond:
            self.events.append(("EOF", {}))
            self.cond.notify_all()

    def wait_for(self, predicate, what: str):
        """The first event (kind, fields) since the start matching predicate; fails after WAIT_S."""
        deadline = time.monotonic() + WAIT_S
        with self.cond:
            while True:
                for event in self.events:
                    if predicate(*event):
                        return event
                if self.events and self.events[-1][0] == "EOF":
                    pytest.fail(f"harness ended before {what}")
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    pytest.fail(f"no {what} within {WAIT_S:g} s")
                self.cond.wait(remaining)

    def after(self, t_us: int, kind: str) -> list[dict[str, int]]:
        with self.cond:
            return [f for k, f in self.events if k == kind and f["t_us"] >= t_us]

    def of_kind(self, kind: str) -> list[dict[str, int]]:
        return self.after(0, kind)

    def stop(self) -> dict[str, int]:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        self.proc.wait(timeout=10)
        self.thread.join(timeout=5)
        return self.wait_for(lambda k, f: k == "END", "END line")[1]


@pytest.fixture(scope="module")
def binaries(tmp_path_factory):
    build_dir = tmp_path_factory.mktemp("firmware-avr")
    elf = build("firmware", build_dir)
    harness = build("harness", build_dir)
    return elf, harness, (build_dir / "size.txt").read_text()


class FixedNavigator:
    """Drives the robot with one wheel command (left backward, right forward) and keeps the
    frames it was given: the navigator contract of RobotSession, nothing more."""

    def __init__(self, command: MotionCommand, frames_wanted: int) -> None:
        self.params = NavParams()  # the configured robot the session compares HELLO with
        self.command = command
        self.frames = []
        self.enough = threading.Event()
        self.frames_wanted = frames_wanted

    def reset(self, pose, goal_xy) -> None:
        self.frames.clear()

    def step(self, frame):
        self.frames.append(frame)
        if len(self.frames) >= self.frames_wanted:
            self.enough.set()
        return self.command, None


class Inbox:
    """The robot's STATUS and HELLO messages, as the link's on_message callback."""

    def __init__(self) -> None:
        self.statuses: list[p.Status] = []
        self.hellos: list[p.Hello] = []
        self.cond = threading.Condition()

    def __call__(self, message: p.Message) -> None:
        with self.cond:
            if isinstance(message, p.Status):
                self.statuses.append(message)
            elif isinstance(message, p.Hello):
                self.hellos.append(message)
            self.cond.notify_all()

    def wait_for(self, predicate, what: str) -> list[p.Status]:
        """The statuses so far, once predicate(statuses, hellos) holds; fails after WAIT_S."""
        with self.cond:
            ok = self.cond.wait_for(lambda: self.statuses and predicate(self.statuses, self.hellos),
                                    WAIT_S)
            assert ok, f"no {what} within {WAIT_S:g} s"
            return list(self.statuses)


def expected_duty(mm_s: int) -> int:
    return round(abs(mm_s) * (PWM_TOP + 1) / MAX_WHEEL_MM_S)


def first_pwm_after(harness: Harness, t_us: int, predicate) -> dict[str, int]:
    _, event = harness.wait_for(lambda k, f: k == "PWM" and f["t_us"] >= t_us and predicate(f),
                                "PWM change")
    return event


def test_firmware_in_simavr_with_the_link_and_session(binaries, tmp_path):
    elf, harness_exe, size_report = binaries
    link_path = tmp_path / "robot-tty"
    harness = Harness([
        str(harness_exe), str(elf), "--link", str(link_path), "--speed", "1",
        "--sonar-mm", ",".join(map(str, SONAR_MM)), "--ir-mv", ",".join(map(str, IR_MV)),
        "--pir", "1,0", "--heading-cdeg", str(HEADING_CDEG),
        "--gps-us", ",".join(map(str, GPS_US)),
        "--flip-rx-byte", "8"])  # a line error in the PC's first frame: the firmware drops it
    figures: dict[str, str] = {}
    link = SerialLink(str(link_path), 9600, lost_after_s=5.0)
    try:
        harness.wait_for(lambda k, f: k == "READY", "READY")
        # Motors off from reset: the first PWM report (at t = 0) is zero on both sides.
        _, boot = harness.wait_for(lambda k, f: k == "PWM", "the reset PWM state")
        assert boot["left"] == boot["right"] == 0

        # ---- 1. RobotSession: HELLO, sensor frames, a command on the PWM pins.
        left_mm_s, right_mm_s = -200, 300
        navigator = FixedNavigator(MotionCommand(left_mm_s / 1000, right_mm_s / 1000, 0.05, 1.667),
                                   frames_wanted=12)
        session = RobotSession(link, navigator, goal_xy=(5.0, 0.0))
        session.start()
        try:
            assert navigator.enough.wait(WAIT_S), "fewer than 12 sensor frames navigated"
            # The firmware describes the configured robot (nav.params defaults): the session
            # finds nothing to adopt and says so with an empty note.
            assert session.robot_description.protocol_version == p.PROTOCOL_VERSION
            assert session.robot_geometry_note == ""
            frame = navigator.frames[-1]
            assert frame.sonar_range_m[:7] == pytest.approx(
                [0.5, 1.0, math.inf, 3.0, 2.2, 0.151, 1.5], abs=0.002)
            assert frame.sonar_valid == (True,) * 7 + (False,)  # the stuck echo is a fault
            for got, want, tol in zip(frame.ir_range_m, IR_EXPECTED_M, IR_TOLERANCE_M, strict=True):
                assert got == pytest.approx(want, abs=tol), frame.ir_range_m
            assert frame.pir_detected == (True, False)
            # 270.00 deg on the wire, wrapped to -90 deg; the chip's 1500-count field resolves 0.04 deg
            assert frame.compass_heading_rad == pytest.approx(-math.pi / 2, abs=math.radians(0.05))
            frames = list(navigator.frames)
            gps_stamps_ms = [round(f.time_s * 1000) for f in frames if f.gps_counts is not None]
            assert len(gps_stamps_ms) >= 2  # every 5th frame: 2 Hz
            assert {b - a for a, b in zip(gps_stamps_ms[:-1], gps_stamps_ms[1:], strict=True)} == {500}
            for counts in (f.gps_counts for f in frames if f.gps_counts is not None):
                # counted at 2 MHz, halved to the 1 MHz clock HELLO announces; the trigger rises
                # a few us after the timers are read, the pin-change ISR adds its latency: 6 us
                assert counts == pytest.approx(GPS_US, abs=6)
            ticks = [(f.ticks_left, f.ticks_right) for f in navigator.frames]
            # The encoders (pulses from the harness's motor model): left counts down, right up,
            # about 200 : 300 (both ramp at 1 m/s^2, so the left is a little ahead of 2/3).
            back, ahead = (-ticks[-1][0]) % 65536, ticks[-1][1]
            assert back > 1000 and ahead > 1000 and 0.6 < back / ahead < 0.75, ticks[-1]

            # The wheels: duty = |speed| / 600 mm/s x 800 steps, reached at 1 m/s^2.
            _, first_command = harness.wait_for(lambda k, f: k == "RX" and f["type"] == 3,
                                                "the first MOTION_COMMAND")
            first = first_pwm_after(harness, first_command["t_us"], lambda f: f["right"] > 0)
            assert first["left_fwd"] == 0 and first["right_fwd"] == 1
            full = first_pwm_after(harness, first_command["t_us"],
                                   lambda f: f["right"] == expected_duty(right_mm_s))
            assert full["left"] == expected_duty(left_mm_s) and full["left_fwd"] == 0
            ramp_ms = (full["t_us"] - first_command["t_us"]) / 1000
            assert 290 <= ramp_ms <= 320  # 300 mm/s at 1000 mm/s^2
            figures["command -> PWM (first change)"] = f"{(first['t_us'] - first_command['t_us']) / 1000:.3f} ms"
            figures["command -> full duty (1 m/s^2 ramp)"] = f"{ramp_ms:.1f} ms"
            assert first["t_us"] - first_command["t_us"] <= 5000

            # 10 Hz: the firmware stamps a frame every 100 ms of its clock, sensor reads
            # included, and the 9600 bit/s line carries every one at that rate. (A HELLO queued
            # in front of a frame delays that one frame; the next is on time again.)
            stamps = [round(f.time_s * 1000) for f in navigator.frames]
            assert all(b - a == 100 for a, b in zip(stamps[:-1], stamps[1:], strict=True)), stamps
            sent = [f["t_us"] for f in harness.of_kind("TX") if f["type"] == p.TYPE_SENSOR_FRAME]
            intervals_ms = [(b - a) / 1000 for a, b in zip(sent[:-1], sent[1:], strict=True)]
            median_ms = statistics.median(intervals_ms)
            assert len(sent) >= 10 and abs(median_ms - 100) <= 0.5, intervals_ms
            assert max(intervals_ms) < 200, intervals_ms  # the line never falls behind
            figures["sensor frames on the 9600 bit/s line"] = (
                f"{1000 / median_ms:.3f} Hz (median interval {median_ms:.2f} ms, {len(sent)} frames)")
            assert session.link.stats().crc_errors == 0
        finally:
            # ---- 2. The PC goes silent: the firmware's watchdog must stop the motors.
            inbox = Inbox()
            link.on_message = inbox
        last_command = max(f["t_us"] for f in harness.of_kind("RX") if f["type"] == 3)
        stopped = first_pwm_after(harness, last_command, lambda f: f["left"] == f["right"] == 0)
        # A command already on its way when the session fell silent counts as the last one.
        last_command = max(f["t_us"] for f in harness.of_kind("RX")
                           if f["type"] == 3 and f["t_us"] < stopped["t_us"])
        silence_ms = (stopped["t_us"] - last_command) / 1000
        assert 500 <= silence_ms <= 503, silence_ms
        figures["watchdog: last command -> motors off"] = f"{silence_ms:.1f} ms"
        harness.wait_for(lambda k, f: k == "TX" and f["type"] == p.TYPE_STATUS
                         and f["t_us"] >= stopped["t_us"], "the watchdog STATUS")
        inbox.wait_for(lambda st, he: any(s.watchdog_tripped for s in st),
                       "STATUS with the watchdog bit")

        # ---- 3. Back: a HEARTBEAT clears the bit and brings HELLO; STOP stops at once.
        link.write(p.Heartbeat())
        statuses = inbox.wait_for(lambda st, he: he and not st[-1].watchdog_tripped,
                                  "HELLO and a cleared watchdog bit")
        assert statuses[-1].error_code == 0  # the compass answered on I2C
        assert statuses[-1].rx_crc_errors == 1  # the flipped bit, and nothing else
        link.write(p.MotionCommandMessage(150, 150))
        t_move = harness.wait_for(lambda k, f: k == "RX" and f["type"] == 3
                                  and f["t_us"] > stopped["t_us"], "the new command")[1]["t_us"]
        moving = first_pwm_after(harness, t_move, lambda f: f["left"] >= expected_duty(100))
        link.write(p.Stop())
        t_stop = harness.wait_for(lambda k, f: k == "RX" and f["type"] == p.TYPE_STOP
                                  and f["t_us"] > moving["t_us"], "the STOP")[1]["t_us"]
        halted = first_pwm_after(harness, t_stop, lambda f: f["left"] == f["right"] == 0)
        assert halted["t_us"] - t_stop <= 5000
        figures["STOP -> PWM 0"] = f"{(halted['t_us'] - t_stop) / 1000:.3f} ms"
        inbox.wait_for(lambda st, he: st[-1].motors_stopped, "STATUS with the STOP bit")

        # ---- 4. After STOP a command moves the motors again, within the robot's limits: -600 /
        # +600 mm/s turns at (r - l) / 0.3 m = 4 rad/s > 2.5, so the difference shrinks to
        # 2.5 x 0.3 = 0.75 m/s about the mean 0: -375 / +375 mm/s = 500 duty steps each side.
        link.write(p.MotionCommandMessage(-600, 600))
        spin = first_pwm_after(harness, halted["t_us"], lambda f: f["right"] == expected_duty(375))
        assert spin["left"] == expected_duty(375) == 500
        assert (spin["left_fwd"], spin["right_fwd"]) == (0, 1)
        inbox.wait_for(lambda st, he: not st[-1].motors_stopped, "STATUS without the STOP bit")
    finally:
        link.close()
        end = harness.stop()
    # The AVR watchdog is armed (WDE, 250 ms: WDP2) and never fired: one run of the firmware,
    # its frames numbered 0, 1, 2, ... without a restart, HELLO at power-up and after each
    # silence only.
    assert end["wdtcsr"] & 0x08 and end["wdtcsr"] & 0x27 == 0x04, hex(end["wdtcsr"])
    sequences = [f["seq"] for f in harness.of_kind("TX")]
    assert sequences == [i % 256 for i in range(len(sequences))]
    assert sum(f["type"] == p.TYPE_HELLO for f in harness.of_kind("TX")) == 3
    flash, ram = (int(v) for v in re.search(r"flash (\d+) bytes.*static RAM (\d+) bytes",
                                            size_report).groups())
    figures["flash"] = f"{flash} bytes of 65536 (256 KiB part; target <= 64 KB)"
    figures["RAM"] = (f"{ram} static + {end['stack_bytes']} deepest stack = "
                      f"{ram + end['stack_bytes']} bytes (target <= 4096)")
    assert flash <= 65536 and ram + end["stack_bytes"] <= 4096
    print("\nfirmware figures (simulated ATmega2560 at 16 MHz, simavr; robot time):")
    for name, value in figures.items():
        print(f"  {name}: {value}")


HANG_AT_MS = 1000


@pytest.fixture(scope="module")
def hanging_binaries(tmp_path_factory, binaries):
    """A test build whose main loop stalls 1 s after reset (make TEST_HANG_AT_MS=1000)."""
    build_dir = tmp_path_factory.mktemp("firmware-hang")
    elf = build("firmware", build_dir, extra=(f"TEST_HANG_AT_MS={HANG_AT_MS}",))
    return elf, binaries[1]


def test_the_avr_watchdog_resets_a_stalled_firmware_with_the_motors_off(hanging_binaries,
                                                                         tmp_path):
    elf, harness_exe = hanging_binaries
    link_path = tmp_path / "robot-tty"
    harness = Harness([str(harness_exe), str(elf), "--link", str(link_path), "--speed", "1"])
    inbox = Inbox()
    command = p.MotionCommandMessage(300, 300)

    def on_message(message: p.Message) -> None:
        inbox(message)
        if isinstance(message, p.SensorFrameMessage):
            link.write(command)  # keep the motors running, as a PC would

    link = SerialLink(str(link_path), 9600, lost_after_s=5.0, on_message=on_message)
    try:
        harness.wait_for(lambda k, f: k == "READY", "READY")
        link.start()
        running = first_pwm_after(harness, 0, lambda f: f["left"] == f["right"] == expected_duty(300))
        assert running["t_us"] < HANG_AT_MS * 1000  # full speed before the loop stalls
        # The loop stalls at 1 s: the PWM hardware keeps driving until the watchdog (nominal
        # 250 ms; simavr counts 32768 periods of the 128 kHz oscillator: 256 ms) resets the
        # chip, and the reset leaves the motors off.
        off = first_pwm_after(harness, running["t_us"], lambda f: f["left"] == f["right"] == 0)
        stalled_ms = off["t_us"] / 1000 - HANG_AT_MS
        assert 240 <= stalled_ms <= 270, stalled_ms
        # The firmware starts again: a new HELLO (numbered 0) and STATUS error code 2.
        harness.wait_for(lambda k, f: k == "TX" and f["type"] == p.TYPE_HELLO and f["seq"] == 0
                         and f["t_us"] > off["t_us"], "the HELLO after the reset")
        statuses = inbox.wait_for(lambda st, he: len(he) >= 2 and st[-1].error_code == 2,
                                  "STATUS error code 2 (watchdog reset)")
        assert statuses[0].error_code == 0  # the first power-up was a clean one
        print(f"\nAVR watchdog: loop stalled -> motors off after {stalled_ms:.1f} ms (robot time)")
    finally:
        link.close()
        harness.stop()
