/* FusionNav reference firmware: the paper's robot on an Arduino Mega 2560 (ATmega2560, 16 MHz).
 *
 * The loop: every 1 ms tick (Timer0) run the motor ramp, the command watchdog and the sensor
 * schedule; every 100 ms send the SENSOR_FRAME of the cycle just measured; in between decode
 * what the PC sends and act on it at once. Nothing in the loop waits for a sensor: echoes,
 * captures and conversions arrive by interrupt, so a command reaches the PWM registers within
 * one pass of the loop. The AVR watchdog resets the chip if the loop ever stalls for 250 ms.
 * docs/protocol.md is the contract; docs/firmware.md the wiring and the figures.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <avr/wdt.h>
#include <util/atomic.h>

#include "board.h"
#include "compass.h"
#include "motors.h"
#include "protocol.h"
#include "sensors.h"
#include "serial.h"

/* Runs before main and before the C runtime clears RAM: motors off, hardware watchdog off (a
 * watchdog reset leaves it running at its shortest period), the reset cause kept. */
static uint8_t reset_cause __attribute__((section(".noinit")));
void early_init(void) __attribute__((naked, used, section(".init3")));
void early_init(void)
{
    reset_cause = MCUSR;
    MCUSR = 0;
    wdt_disable();
    motors_off_at_reset();
}

static volatile uint32_t clock_ms;
static volatile uint8_t ticks_pending;

ISR(TIMER0_COMPA_vect)
{
    clock_ms++;
    ticks_pending++;
}

static uint32_t now_ms(void)
{
    uint32_t t;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { t = clock_ms; }
    return t;
}

/* Protocol state. */
static uint8_t seq;
static uint8_t hello_due = 1;      /* answer the PC's first command / heartbeat with HELLO */
static uint8_t watchdog_tripped;
static uint8_t stopped_by_stop;
static uint8_t error_code;
static uint8_t low_battery_reported;
static uint32_t last_feed_ms, next_status_ms;
static fn_decoder_t decoder;
static uint8_t frame[FN_MAX_FRAME];

static void send_hello(void)
{
    static const int16_t ring[8] = FRONT_RING_CDEG;
    static const int16_t pir[2] = PIR_ANGLES_CDEG;
    fn_hello_t h = {
        .protocol_version = FN_PROTOCOL_VERSION,
        .robot_radius_mm = ROBOT_RADIUS_MM,
        .wheel_radius_mm100 = WHEEL_RADIUS_MM100,
        .wheelbase_mm10 = WHEELBASE_MM10,
        .encoder_pulses_per_rev = ENCODER_PULSES_PER_REV,
        .gear_ratio_x100 = GEAR_RATIO_X100,
        .encoder_counter_bits = ENCODER_COUNTER_BITS,
        .sonar_max_range_mm = SONAR_MAX_RANGE_MM,
        .ir_max_range_mm = IR_MAX_RANGE_MM,
#if FN_PROTOCOL_VERSION >= 2
        .max_wheel_speed_mm_s = MAX_WHEEL_SPEED_MM_S,
        .max_angular_speed_mrad_s = MAX_ANGULAR_SPEED_MRAD_S,
        .max_accel_mm_s2 = MAX_ACCEL_MM_S2,
        .gps_counter_clock_hz = GPS_COUNTER_CLOCK_HZ,
#endif
    };
    for (uint8_t i = 0; i < 8; i++) h.sonar_angles_cdeg[i] = h.ir_angles_cdeg[i] = ring[i];
    h.pir_angles_cdeg[0] = pir[0];
    h.pir_angles_cdeg[1] = pir[1];
    if (serial_write(frame, fn_encode_hello(frame, seq, &h))) seq++;
}

static void send_status(void)
{
    uint16_t battery = sensors_battery_mv();
    low_battery_reported = battery && battery < LOW_BATTERY_MV;
    fn_status_t s = {
        .flags = (uint8_t)((watchdog_tripped ? FN_STATUS_WATCHDOG_TRIPPED : 0)
                           | (low_battery_reported ? FN_STATUS_LOW_BATTERY : 0)
                           | (stopped_by_stop ? FN_STATUS_MOTORS_STOPPED : 0)),
        .error_code = error_code,
        .battery_mv = battery,
        .rx_crc_errors = decoder.crc_errors,
    };
    next_status_ms = now_ms() + STATUS_INTERVAL_MS;
    if (serial_write(frame, fn_encode_status(frame, seq, &s))) seq++;
}

static void feed_watchdog(void)
{
    last_feed_ms = now_ms();
    if (watchdog_tripped) {
        watchdog_tripped = 0;
        send_status();
    }
}

static void handle(const fn_message_t *m)
{
    if (hello_due && (m->type == FN_TYPE_MOTION_COMMAND || m->type == FN_TYPE_HEARTBEAT)) {
        hello_due = 0; /* a PC that opened the port late still learns the robot */
        send_hello();
    }
    if (m->type == FN_TYPE_MOTION_COMMAND) {
        if (m->u.motion.stop) {
            motors_stop_now();
        } else {
            motors_set_target(m->u.motion.left_mm_s, m->u.motion.right_mm_s);
        }
        uint8_t was_stopped = stopped_by_stop;
        stopped_by_stop = m->u.motion.stop;
        feed_watchdog();
        if (was_stopped != stopped_by_stop) send_status();
    } else if (m->type == FN_TYPE_HEARTBEAT) {
        feed_watchdog();
    } else if (m->type == FN_TYPE_STOP) {
        motors_stop_now();
        stopped_by_stop = 1;
        send_status();
    }
}

static void check_command_watchdog(void)
{
    if (!watchdog_tripped && now_ms() - last_feed_ms > COMMAND_WATCHDOG_MS) {
        motors_stop_now();
        watchdog_tripped = 1;
        hello_due = 1; /* a PC that comes back after a silence gets HELLO again */
        send_status();
    }
}

static void send_sensor_frame(uint8_t gps_cycle, uint32_t time_ms)
{
    fn_sensor_frame_t f;
    sensors_fill_frame(&f, gps_cycle);
    f.time_ms = time_ms;
    f.compass_cdeg = compass_read_cdeg();
    if (serial_write(frame, fn_encode_sensor(frame, seq, &f))) seq++;
    uint16_t battery = sensors_battery_mv();
    if ((battery && battery < LOW_BATTERY_MV) != low_battery_reported) send_status(); /* a change */
}

int main(void)
{
    motors_init();
    serial_init();
    sensors_init();
    fn_decoder_init(&decoder);
    /* Timer0: CTC, 16 MHz / 64 / 250 = 1 kHz tick. */
    TCCR0A = _BV(WGM01);
    OCR0A = 249;
    TCCR0B = _BV(CS01) | _BV(CS00);
    TIMSK0 = _BV(OCIE0A);
    sei();
    error_code = (reset_cause & _BV(WDRF)) ? ERROR_WATCHDOG_RESET : ERROR_NONE;
    if (!compass_init() && error_code == ERROR_NONE) error_code = ERROR_COMPASS_MISSING;
    set_sleep_mode(SLEEP_MODE_IDLE);
    wdt_enable(WDTO_250MS);
    send_hello();

    uint8_t ms_in_cycle = 0, cycle = 0;
    for (;;) {
#ifdef FN_TEST_HANG_AT_MS
        /* Test builds only (make TEST_HANG_AT_MS=...): the loop stalls, the AVR watchdog must
         * reset the chip with the motors off. */
        if (now_ms() >= FN_TEST_HANG_AT_MS) for (;;) {}
#endif
        wdt_reset();
        uint8_t byte;
        fn_message_t m;
        while (serial_read(&byte)) {
            fn_decoder_push(&decoder, byte);
            while (fn_decoder_next(&decoder, &m)) handle(&m);
        }
        uint8_t pending;
        ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
            pending = ticks_pending;
            ticks_pending = 0;
        }
        while (pending--) {
            motors_tick_1ms();
            check_command_watchdog();
            if (++ms_in_cycle == CYCLE_MS) { /* the cycle just measured is complete */
                ms_in_cycle = 0;
                send_sensor_frame((uint8_t)(cycle == 0), now_ms());
                cycle = (uint8_t)((cycle + 1) % GPS_EVERY_CYCLES);
            }
            sensors_tick(ms_in_cycle, (uint8_t)(cycle == 0));
            if ((int32_t)(now_ms() - next_status_ms) >= 0) send_status();
        }
        /* Idle until the next interrupt (tick, byte, echo, conversion): checked with interrupts
         * off, and sei + sleep run as one, so no wake-up is lost between check and sleep. */
        cli();
        if (!ticks_pending && !serial_rx_waiting()) {
            sleep_enable();
            sei();
            sleep_cpu();
            sleep_disable();
        }
        sei();
    }
}
