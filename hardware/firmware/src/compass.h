/* QMC5883L (0x0D) or HMC5883L (0x1E) magnetometer on I2C: heading for the SENSOR_FRAME. */
#ifndef FN_COMPASS_H
#define FN_COMPASS_H
#include <stdint.h>

/* Probe and configure; 1 when a chip answered. */
uint8_t compass_init(void);
/* Heading [0.01 deg] CCW from the world +x axis, or FN_COMPASS_NONE (no chip, bus error,
 * no field). Blocks for one 7-byte I2C transfer at 400 kHz (~0.2 ms), with timeouts. */
uint16_t compass_read_cdeg(void);
#endif
