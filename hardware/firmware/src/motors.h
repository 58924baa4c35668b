/* The dual H-bridge: PWM + direction per wheel, speed limits and the acceleration ramp. */
#ifndef FN_MOTORS_H
#define FN_MOTORS_H
#include <stdint.h>

/* Pins low, PWM disconnected: called first thing after reset. */
void motors_off_at_reset(void);
void motors_init(void);
/* New wheel-speed targets [mm/s]; limited to the robot's maxima, reached at MAX_ACCEL. */
void motors_set_target(int16_t left_mm_s, int16_t right_mm_s);
/* Stop now (STOP, watchdog): no ramp, duty 0 on both sides. */
void motors_stop_now(void);
/* One 1 ms step of the ramp; writes the PWM registers when the duty changes. */
void motors_tick_1ms(void);
uint8_t motors_moving(void);
#endif
