#include "motors.h"

#include <avr/io.h>
#include <stdlib.h>

#include "board.h"

/* Speeds are kept in um/s so one 1 ms ramp step (MAX_ACCEL mm/s^2 x 1 ms) is an integer. */
static int32_t target_um_s[2], current_um_s[2];
static uint16_t duty_now[2];
static uint8_t forward_now[2];

void motors_off_at_reset(void)
{
    /* PWM pins (PE3, PE5) and DIR pins (PH4, PH5) driven low; pull-downs on the bridge's
     * inputs keep them low while the pins float during reset and the bootloader. */
    PORTE &= (uint8_t)~(_BV(PE3) | _BV(PE5));
    DDRE |= _BV(PE3) | _BV(PE5);
    PORTH &= (uint8_t)~(_BV(DIR_LEFT_BIT) | _BV(DIR_RIGHT_BIT));
    DDRH |= _BV(DIR_LEFT_BIT) | _BV(DIR_RIGHT_BIT);
}

void motors_init(void)
{
    /* Timer3, fast PWM with ICR3 as TOP (mode 14), no prescaler: 20 kHz, inaudible. The
     * compare outputs stay disconnected while the duty is 0 (fast PWM would still emit a
     * one-cycle spike at OCR = 0). */
    ICR3 = PWM_TOP;
    OCR3A = 0;
    OCR3C = 0;
    TCCR3A = _BV(WGM31);
    TCCR3B = _BV(WGM33) | _BV(WGM32) | _BV(CS30);
}

static void write_side(uint8_t side, uint16_t duty, uint8_t forward)
{
    if (duty == duty_now[side] && forward == forward_now[side]) return;
    uint8_t dir_bit = side ? DIR_RIGHT_BIT : DIR_LEFT_BIT;
    if (forward) PORTH |= _BV(dir_bit);
    else PORTH &= (uint8_t)~_BV(dir_bit);
    uint8_t com = side ? _BV(COM3C1) : _BV(COM3A1);
    if (side) OCR3C = duty; else OCR3A = duty;
    if (duty) TCCR3A |= com;
    else TCCR3A &= (uint8_t)~com; /* pin falls back to PORTE = low */
    duty_now[side] = duty;
    forward_now[side] = forward;
}

static void apply(void)
{
    for (uint8_t side = 0; side < 2; side++) {
        int32_t v = current_um_s[side];
        uint32_t mag = (uint32_t)labs(v);
        /* Feed-forward: full duty at MAX_WHEEL_SPEED, rounded to the nearest step. */
        uint16_t duty = (uint16_t)((mag * (PWM_TOP + 1UL) + MAX_WHEEL_SPEED_MM_S * 500UL)
                                   / (MAX_WHEEL_SPEED_MM_S * 1000UL));
        if (duty > PWM_TOP) duty = PWM_TOP;
        write_side(side, duty, v > 0 || (v == 0 && forward_now[side]));
    }
}

static int32_t clamp(int32_t v, int32_t limit) { return v > limit ? limit : v < -limit ? -limit : v; }

void motors_set_target(int16_t left_mm_s, int16_t right_mm_s)
{
    int32_t l = clamp(left_mm_s, MAX_WHEEL_SPEED_MM_S), r = clamp(right_mm_s, MAX_WHEEL_SPEED_MM_S);
    /* w = (r - l) / wheelbase <= MAX_ANGULAR: shrink the difference about the mean speed. */
    int32_t max_diff = (int32_t)((int32_t)MAX_ANGULAR_SPEED_MRAD_S * WHEELBASE_MM10 / 10000L);
    int32_t diff = r - l;
    if (diff > max_diff || diff < -max_diff) {
        int32_t mean2 = l + r; /* twice the mean, keeps the half-millimetre */
        diff = clamp(diff, max_diff);
        l = (mean2 - diff) / 2;
        r = (mean2 + diff) / 2;
    }
    target_um_s[0] = l * 1000;
    target_um_s[1] = r * 1000;
    motors_tick_1ms(); /* the first step at once: the PWM changes within the command's pass */
}

void motors_stop_now(void)
{
    for (uint8_t side = 0; side < 2; side++) target_um_s[side] = current_um_s[side] = 0;
    write_side(0, 0, forward_now[0]);
    write_side(1, 0, forward_now[1]);
}

void motors_tick_1ms(void)
{
    const int32_t step = MAX_ACCEL_MM_S2; /* mm/s^2 x 1 ms = um/s */
    for (uint8_t side = 0; side < 2; side++) {
        int32_t err = target_um_s[side] - current_um_s[side];
        current_um_s[side] += clamp(err, step);
    }
    apply();
}

uint8_t motors_moving(void) { return duty_now[0] || duty_now[1]; }
