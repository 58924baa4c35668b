#include "serial.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "board.h"

#define TX_SIZE 256 /* HELLO + STATUS + SENSOR_FRAME = 128 bytes with room to spare */
#define RX_SIZE 64  /* a MOTION_COMMAND is 12 bytes; the main loop drains it every pass */

static volatile uint8_t tx_buf[TX_SIZE];
static volatile uint8_t tx_head, tx_tail; /* uint8_t indices wrap at 256 = TX_SIZE */
static volatile uint8_t rx_buf[RX_SIZE];
static volatile uint8_t rx_head, rx_tail;
static uint16_t dropped;

void serial_init(void)
{
    /* U2X: 16 MHz / (8 x (207 + 1)) = 9615 bit/s, 0.16 % fast. */
    UCSR0A = _BV(U2X0);
    UBRR0 = (uint16_t)(F_CPU / (8UL * BAUD) - 1);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00); /* 8N1 */
    UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
}

uint8_t serial_write(const uint8_t *data, uint8_t n)
{
    uint8_t used;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { used = (uint8_t)(tx_head - tx_tail); }
    if ((uint16_t)used + n > TX_SIZE - 1) {
        dropped++;
        return 0;
    }
    for (uint8_t i = 0; i < n; i++) tx_buf[(uint8_t)(tx_head + i)] = data[i];
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { tx_head = (uint8_t)(tx_head + n); }
    UCSR0B |= _BV(UDRIE0);
    return 1;
}

uint8_t serial_read(uint8_t *byte)
{
    if (rx_head == rx_tail) return 0;
    *byte = rx_buf[rx_tail % RX_SIZE];
    rx_tail = (uint8_t)(rx_tail + 1);
    return 1;
}

uint16_t serial_dropped_frames(void) { return dropped; }

uint8_t serial_rx_waiting(void) { return rx_head != rx_tail; }

ISR(USART0_UDRE_vect)
{
    if (tx_head == tx_tail) {
        UCSR0B &= (uint8_t)~_BV(UDRIE0);
        return;
    }
    UDR0 = tx_buf[tx_tail];
    tx_tail = (uint8_t)(tx_tail + 1);
}

ISR(USART0_RX_vect)
{
    uint8_t b = UDR0;
    if ((uint8_t)(rx_head - rx_tail) < RX_SIZE) { /* full: the byte is lost, the CRC catches it */
        rx_buf[rx_head % RX_SIZE] = b;
        rx_head = (uint8_t)(rx_head + 1);
    }
}
