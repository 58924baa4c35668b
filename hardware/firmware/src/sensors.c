#include "sensors.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/pgmspace.h>
#include <util/atomic.h>
#include <util/delay.h>

#include "board.h"

/* ---------------------------------------------------------------- sonar (HC-SR04) */
/* Timer1 runs free at 2 MHz (0.5 us per count, wraps every 32.8 ms > one 20 ms slot). */
static volatile uint16_t echo_rise[8], echo_width[8];
static volatile uint8_t echo_state; /* bit i: echo i seen rising in this slot */
static volatile uint8_t echo_done;  /* bit i: echo i fell in this slot */
static volatile uint8_t last_pinb;
static uint8_t stuck;               /* bit i: echo already high at the trigger: module fault */
static uint16_t sonar_mm[8];
static const uint8_t pair_order[4] = SONAR_PAIR_ORDER;

ISR(PCINT0_vect)
{
    uint16_t now = TCNT1;
    uint8_t pins = PINB, changed = (uint8_t)(pins ^ last_pinb);
    last_pinb = pins;
    for (uint8_t i = 0; i < 8; i++) {
        uint8_t bit = (uint8_t)(1u << i);
        if (!(changed & bit)) continue;
        if (pins & bit) {
            echo_rise[i] = now;
            echo_state |= bit;
        } else if (echo_state & bit) {
            echo_width[i] = (uint16_t)(now - echo_rise[i]);
            echo_done |= bit;
        }
    }
}

static void sonar_fire(uint8_t pair)
{
    uint8_t mask = (uint8_t)((1u << pair) | (1u << (pair + 4)));
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        echo_state &= (uint8_t)~mask;
        echo_done &= (uint8_t)~mask;
        last_pinb = PINB;
    }
    stuck = (uint8_t)((stuck & ~mask) | (PINB & mask));
    PORTA |= mask; /* 10 us trigger pulse on both */
    _delay_us(10);
    PORTA &= (uint8_t)~mask;
}

static uint16_t sonar_code(uint8_t i)
{
    uint8_t bit = (uint8_t)(1u << i);
    if (stuck & bit) return FN_SONAR_INVALID;
    if (!(echo_done & bit)) return FN_SONAR_NO_ECHO; /* still high at the slot end: no echo */
    /* Round trip: mm = counts x 0.5 us x 343 mm/ms / 2 = counts x 343 / 4000. */
    uint32_t mm = ((uint32_t)echo_width[i] * (SPEED_OF_SOUND_MM_S / 1000) + 2000) / 4000;
    return mm > SONAR_MAX_RANGE_MM ? FN_SONAR_NO_ECHO : (uint16_t)mm;
}

static void sonar_close(uint8_t pair)
{
    sonar_mm[pair] = sonar_code(pair);
    sonar_mm[pair + 4] = sonar_code((uint8_t)(pair + 4));
}

/* ---------------------------------------------------------------- ADC: IR and battery */
#define ADC_CHANNELS 9 /* IR 0..7, battery */
static volatile uint32_t adc_sum[ADC_CHANNELS];
static volatile uint8_t adc_count[ADC_CHANNELS];
static volatile uint8_t adc_channel;
static uint16_t battery_mv;

static void adc_select(uint8_t ch)
{
    ADMUX = (uint8_t)(_BV(REFS0) | (ch & 0x07)); /* AVCC reference (5 V) */
    if (ch & 0x08) ADCSRB |= _BV(MUX5); else ADCSRB &= (uint8_t)~_BV(MUX5);
}

ISR(ADC_vect)
{
    uint16_t value = ADC;
    uint8_t ch = adc_channel;
    if (adc_count[ch] < 255) { /* the 10 samples of each cycle are averaged */
        adc_sum[ch] += value;
        adc_count[ch]++;
    }
    if (++ch == ADC_CHANNELS) ch = 0; /* one round done: the next starts on the next tick */
    adc_channel = ch;
    adc_select(ch);
    if (ch) ADCSRA |= _BV(ADSC);
}

static uint16_t adc_take_mv(uint8_t ch)
{
    uint32_t sum;
    uint8_t n;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        sum = adc_sum[ch];
        n = adc_count[ch];
        adc_sum[ch] = 0;
        adc_count[ch] = 0;
    }
    if (!n) return 0xFFFF;
    return (uint16_t)((sum * 5000UL + 512UL * n) / (1024UL * n));
}

/* GP2Y0A21YK0F output voltage vs distance, read off the datasheet's typical curve (Fig. 2,
 * white paper): descending in mV. Between points the curve is interpolated linearly. */
static const uint16_t ir_curve_mm[] PROGMEM = {100, 150, 200, 250, 300, 400, 500, 600, 700, 800};
static const uint16_t ir_curve_mv[] PROGMEM = {2300, 1650, 1300, 1080, 920, 740, 610, 510, 450, 400};
#define IR_POINTS (sizeof ir_curve_mm / sizeof ir_curve_mm[0])

uint8_t ir_code_from_mv(uint16_t mv)
{
    if (mv == 0xFFFF) return FN_IR_INVALID;
    uint16_t mm;
    if (mv >= pgm_read_word(&ir_curve_mv[0])) {
        mm = 100; /* nearer than 10 cm the output folds back: report the nearest sure range */
    } else if (mv < pgm_read_word(&ir_curve_mv[IR_POINTS - 1])) {
        return FN_IR_NO_ECHO; /* beyond 80 cm */
    } else {
        uint8_t i = 1;
        while (mv < pgm_read_word(&ir_curve_mv[i])) i++;
        uint16_t v0 = pgm_read_word(&ir_curve_mv[i - 1]), v1 = pgm_read_word(&ir_curve_mv[i]);
        uint16_t d0 = pgm_read_word(&ir_curve_mm[i - 1]), d1 = pgm_read_word(&ir_curve_mm[i]);
        mm = (uint16_t)(d0 + ((uint32_t)(v0 - mv) * (d1 - d0) + (v0 - v1) / 2) / (v0 - v1));
    }
    return (uint8_t)((mm + 2) / 4);
}

/* ---------------------------------------------------------------- encoders */
static volatile uint16_t ticks[2];

ISR(INT2_vect) /* left A rising */
{
    if (PINC & _BV(ENC_LEFT_B_BIT)) ticks[0]--; else ticks[0]++;
}

ISR(INT3_vect) /* right A rising */
{
    if (PINC & _BV(ENC_RIGHT_B_BIT)) ticks[1]--; else ticks[1]++;
}

/* ---------------------------------------------------------------- indoor GPS */
static volatile uint16_t gps_t0_timer4, gps_t0_timer5;
static volatile uint16_t gps_heard_at[4];
static volatile uint8_t gps_listening, gps_heard; /* bit i: receiver i */

ISR(TIMER4_CAPT_vect)
{
    if (gps_listening & 0x01) { gps_heard_at[0] = (uint16_t)(ICR4 - gps_t0_timer4); gps_heard |= 0x01; }
    gps_listening &= (uint8_t)~0x01;
}

ISR(TIMER5_CAPT_vect)
{
    if (gps_listening & 0x02) { gps_heard_at[1] = (uint16_t)(ICR5 - gps_t0_timer5); gps_heard |= 0x02; }
    gps_listening &= (uint8_t)~0x02;
}

ISR(PCINT1_vect) /* receivers 2 (PJ0) and 3 (PJ1): timestamped here, a few us of latency */
{
    uint16_t now = TCNT5;
    uint8_t pins = PINJ;
    for (uint8_t i = 2; i < 4; i++) {
        uint8_t bit = (uint8_t)(1u << i);
        if ((pins & _BV(i - 2)) && (gps_listening & bit)) {
            gps_heard_at[i] = (uint16_t)(now - gps_t0_timer5);
            gps_heard |= bit;
            gps_listening &= (uint8_t)~bit;
        }
    }
}

static void gps_fire(void)
{
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        gps_heard = 0;
        gps_listening = (uint8_t)((1u << GPS_RECEIVERS) - 1);
        gps_t0_timer4 = TCNT4;
        gps_t0_timer5 = TCNT5;
        TIFR4 = _BV(ICF4); /* forget edges from before the ping */
        TIFR5 = _BV(ICF5);
        PCIFR = _BV(PCIF1);
    }
    PORTL |= _BV(GPS_TRIGGER_BIT);
    _delay_us(10);
    PORTL &= (uint8_t)~_BV(GPS_TRIGGER_BIT);
}

/* ---------------------------------------------------------------- init and schedule */
void sensors_init(void)
{
    DDRA = 0xFF; /* sonar triggers */
    PORTA = 0;
    DDRB = 0;    /* sonar echoes (PB5/PB6/PB7 are not used as PWM here) */
    PCMSK0 = 0xFF;
    DDRC &= (uint8_t)~(_BV(PIR_RIGHT_BIT) | _BV(PIR_LEFT_BIT) | _BV(ENC_LEFT_B_BIT) | _BV(ENC_RIGHT_B_BIT));
    DDRL |= _BV(GPS_TRIGGER_BIT);
    DDRL &= (uint8_t)~(_BV(PL0) | _BV(PL1));
    DDRJ &= (uint8_t)~(_BV(PJ0) | _BV(PJ1));
    PCMSK1 = _BV(PCINT9) | _BV(PCINT10);
    PCICR = _BV(PCIE0) | _BV(PCIE1);
    /* Encoders: rising edges of channel A. */
    EICRA = _BV(ISC21) | _BV(ISC20) | _BV(ISC31) | _BV(ISC30);
    EIMSK = _BV(INT2) | _BV(INT3);
    /* Timers 1, 4, 5: normal mode at 16 MHz / 8 = 2 MHz; 4 and 5 capture rising edges. */
    TCCR1A = 0;
    TCCR1B = _BV(CS11);
    TCCR4A = 0;
    TCCR4B = _BV(ICNC4) | _BV(ICES4) | _BV(CS41);
    TCCR5A = 0;
    TCCR5B = _BV(ICNC5) | _BV(ICES5) | _BV(CS51);
    TIMSK4 = _BV(ICIE4);
    TIMSK5 = _BV(ICIE5);
    /* ADC: 16 MHz / 128 = 125 kHz, 104 us per conversion, rounds over 9 channels. */
    adc_channel = 0;
    adc_select(0);
    ADCSRA = _BV(ADEN) | _BV(ADIE) | _BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0);
    for (uint8_t i = 0; i < 8; i++) sonar_mm[i] = FN_SONAR_NO_ECHO;
}

void sensors_tick(uint8_t ms, uint8_t gps_cycle)
{
    /* A round of 9 conversions (0.94 ms) every 10 ms: the Sharp sensors refresh their output
     * only every ~39 ms, so 10 samples per cycle average out their ripple. */
    if (ms % 10 == 5 && adc_channel == 0) ADCSRA |= _BV(ADSC);
    if (ms % SLOT_MS) return;
    uint8_t slot = (uint8_t)(ms / SLOT_MS);
    if (slot > 0 && slot <= 4) sonar_close(pair_order[slot - 1]);
    if (slot < 4) sonar_fire(pair_order[slot]);
    else if (gps_cycle) gps_fire();
}

void sensors_fill_frame(fn_sensor_frame_t *f, uint8_t gps_cycle)
{
    for (uint8_t i = 0; i < 8; i++) {
        f->sonar_codes[i] = sonar_mm[i];
        f->ir_codes[i] = ir_code_from_mv(adc_take_mv(i));
    }
    uint16_t pin_mv = adc_take_mv(BATTERY_CHANNEL);
    battery_mv = pin_mv == 0xFFFF ? 0 : (uint16_t)(pin_mv * BATTERY_DIVIDER);
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        f->ticks_left = ticks[0];
        f->ticks_right = ticks[1];
    }
    uint8_t pins = PINC;
    f->pir_right = (pins >> PIR_RIGHT_BIT) & 1;
    f->pir_left = (pins >> PIR_LEFT_BIT) & 1;
    f->gps_fired = gps_cycle;
    f->gps_receivers = gps_cycle ? GPS_RECEIVERS : 0;
    uint8_t heard;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        heard = gps_heard;
        gps_listening = 0;
        for (uint8_t i = 0; i < FN_GPS_MAX_RECEIVERS; i++) {
            /* 2 MHz counts -> the 1 MHz counter clock HELLO announces, rounded */
            uint16_t c = (uint16_t)(((uint32_t)gps_heard_at[i] + 1) >> 1);
            f->gps_counts[i] = (heard & (1u << i)) ? (c > 0xFFFE ? 0xFFFE : c) : FN_GPS_NONE;
        }
    }
}

uint16_t sensors_battery_mv(void) { return battery_mv; }
