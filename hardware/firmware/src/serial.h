/* UART0 (pins 0/1, the Mega's USB bridge): interrupt-driven ring buffers, never blocking. */
#ifndef FN_SERIAL_H
#define FN_SERIAL_H
#include <stdint.h>

void serial_init(void);
/* Queue a whole frame; 0 (and nothing queued) when the TX buffer lacks room. */
uint8_t serial_write(const uint8_t *data, uint8_t n);
/* Next received byte: 1 and *byte, or 0 when none is waiting. */
uint8_t serial_read(uint8_t *byte);
uint16_t serial_dropped_frames(void);
uint8_t serial_rx_waiting(void);
#endif
