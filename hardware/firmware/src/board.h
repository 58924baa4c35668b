/* The robot this firmware drives: wiring (Arduino Mega 2560 pin numbers in the comments),
 * geometry announced in HELLO, and the timing of the sensor cycle. docs/firmware.md has the
 * wiring table; the simavr harness (sim/harness.c) reads the same pin assignments from here.
 */
#ifndef FN_BOARD_H
#define FN_BOARD_H

/* ---- Geometry and limits (HELLO): the defaults of nav.params.RobotParams. ---- */
#define ROBOT_RADIUS_MM 200
#define WHEEL_RADIUS_MM100 5000     /* 50.00 mm */
#define WHEELBASE_MM10 3000         /* 300.0 mm */
#define ENCODER_PULSES_PER_REV 500  /* per motor revolution, channel A rising edges */
#define GEAR_RATIO_X100 1900
#define ENCODER_COUNTER_BITS 16
#define SONAR_MAX_RANGE_MM 3000
#define IR_MAX_RANGE_MM 800
#define MAX_WHEEL_SPEED_MM_S 600    /* at full PWM duty (calibrate: feed-forward, no PI loop) */
#define MAX_ANGULAR_SPEED_MRAD_S 2500
#define MAX_ACCEL_MM_S2 1000
#define GPS_COUNTER_CLOCK_HZ 1000000UL
#define GPS_RECEIVERS 3             /* ceiling receivers wired (1..4), in the PC's order */
/* Sensor axes, CCW from forward [0.01 deg], right to left: the 8 front sectors' centres. */
#define FRONT_RING_CDEG {-7875, -5625, -3375, -1125, 1125, 3375, 5625, 7875}
#define PIR_ANGLES_CDEG {-4000, 4000}

/* ---- Timing. ---- */
#define CYCLE_MS 100                /* one SENSOR_FRAME per cycle: 10 Hz */
#define SLOT_MS 20                  /* 5 slots: 4 sonar pairs, then the GPS ping (or quiet) */
#define GPS_EVERY_CYCLES 5          /* GPS ping every 5th cycle: 2 Hz */
#define COMMAND_WATCHDOG_MS 500     /* docs/protocol.md: no command for 500 ms -> stop */
#define STATUS_INTERVAL_MS 1000
#define SPEED_OF_SOUND_MM_S 343000UL
#define BAUD 9600UL

/* ---- Motors: dual H-bridge, PWM + direction per side (Timer3, 20 kHz). ---- */
#define PWM_TOP 799                 /* 16 MHz / (799 + 1) = 20 kHz, 800 duty steps */
/* left PWM: pin 5 = PE3 = OC3A; right PWM: pin 3 = PE5 = OC3C */
/* left DIR: pin 7 = PH4; right DIR: pin 8 = PH5 (high = forward) */
#define DIR_LEFT_BIT 4
#define DIR_RIGHT_BIT 5

/* ---- Sonar: 8 x HC-SR04. Trigger i on PAi (pins 22..29), echo i on PBi (PCINT i):
 * pins 53, 52, 51, 50, 10, 11, 12, 13. Pairs fired together, 90 deg apart, in this order. */
#define SONAR_PAIR_ORDER {0, 2, 1, 3} /* pair k = sensors k and k + 4 */

/* ---- Sharp GP2Y0A21 IR i on ADCi (A0..A7); battery divider (20k / 10k) on ADC8 (A8). ---- */
#define BATTERY_CHANNEL 8
#define BATTERY_DIVIDER 3            /* battery mV = 3 x pin mV */
#define LOW_BATTERY_MV 11000

/* ---- PIR (HC-SR501): right on PC0 (pin 37), left on PC1 (pin 36), high = motion. ---- */
#define PIR_RIGHT_BIT 0
#define PIR_LEFT_BIT 1

/* ---- Encoders: A on INT2 (pin 19, PD2) left / INT3 (pin 18, PD3) right; B on PC2 (pin 35)
 * left / PC3 (pin 34) right. B low at A's rising edge = forward (swap A/B if a wheel counts
 * backwards). */
#define ENC_LEFT_B_BIT 2
#define ENC_RIGHT_B_BIT 3

/* ---- Compass QMC5883L (0x0D) or HMC5883L (0x1E) on I2C: SDA pin 20, SCL pin 21.
 * Mounted with its X axis forward and Y to the left. ---- */
#define COMPASS_NORTH_CDEG 9000      /* magnetic north in the world frame, CCW from +x */
#define COMPASS_X_OFFSET 0           /* hard-iron calibration [raw counts] */
#define COMPASS_Y_OFFSET 0

/* ---- Indoor GPS: the transmitter's trigger on PL2 (pin 47); the ceiling receivers' "heard"
 * lines: 0 on ICP4 (pin 49, PL0), 1 on ICP5 (pin 48, PL1), 2 on PCINT9 (pin 15, PJ0),
 * 3 on PCINT10 (pin 14, PJ1). Timers 4 and 5 count at 2 MHz. ---- */
#define GPS_TRIGGER_BIT 2

/* ---- STATUS error codes (robot-specific, shown to the user). ---- */
#define ERROR_NONE 0
#define ERROR_COMPASS_MISSING 1      /* no QMC5883L / HMC5883L answered on I2C */
#define ERROR_WATCHDOG_RESET 2       /* the last reset came from the AVR hardware watchdog */

#endif
