#include "compass.h"

#include <avr/io.h>
#include <math.h>
#include <util/twi.h>

#include "board.h"
#include "protocol.h"

#define QMC_ADDR 0x0D
#define HMC_ADDR 0x1E
#define TWI_SPINS 2000 /* ~0.75 ms at 16 MHz: a byte at 400 kHz takes 23 us */

static uint8_t chip; /* 0 none, else its address */

static uint8_t twi_wait(void)
{
    for (uint16_t n = 0; n < TWI_SPINS; n++)
        if (TWCR & _BV(TWINT)) return 1;
    return 0;
}

static uint8_t twi_start(uint8_t addr_rw)
{
    TWCR = _BV(TWINT) | _BV(TWSTA) | _BV(TWEN);
    if (!twi_wait()) return 0;
    if (TW_STATUS != TW_START && TW_STATUS != TW_REP_START) return 0;
    TWDR = addr_rw;
    TWCR = _BV(TWINT) | _BV(TWEN);
    if (!twi_wait()) return 0;
    return TW_STATUS == TW_MT_SLA_ACK || TW_STATUS == TW_MR_SLA_ACK;
}

static void twi_stop(void) { TWCR = _BV(TWINT) | _BV(TWSTO) | _BV(TWEN); }

static uint8_t twi_write(uint8_t b)
{
    TWDR = b;
    TWCR = _BV(TWINT) | _BV(TWEN);
    return twi_wait() && TW_STATUS == TW_MT_DATA_ACK;
}

static uint8_t write_reg(uint8_t addr, uint8_t reg, uint8_t value)
{
    uint8_t ok = twi_start((uint8_t)(addr << 1)) && twi_write(reg) && twi_write(value);
    twi_stop();
    return ok;
}

static uint8_t read_regs(uint8_t addr, uint8_t reg, uint8_t *out, uint8_t n)
{
    uint8_t ok = twi_start((uint8_t)(addr << 1)) && twi_write(reg)
                 && twi_start((uint8_t)((addr << 1) | 1));
    for (uint8_t i = 0; ok && i < n; i++) {
        TWCR = (uint8_t)(_BV(TWINT) | _BV(TWEN) | (i + 1 < n ? _BV(TWEA) : 0)); /* NACK the last */
        ok = twi_wait();
        out[i] = TWDR;
    }
    twi_stop();
    return ok;
}

uint8_t compass_init(void)
{
    TWSR = 0;
    TWBR = 12; /* 16 MHz / (16 + 2 x 12) = 400 kHz */
    /* QMC5883L: SET/RESET period 1, then continuous mode, 200 Hz, 8 G range, 512 oversampling. */
    if (write_reg(QMC_ADDR, 0x0B, 0x01) && write_reg(QMC_ADDR, 0x09, 0x1D)) {
        chip = QMC_ADDR;
    } else if (write_reg(HMC_ADDR, 0x00, 0x70) && write_reg(HMC_ADDR, 0x01, 0x20)
               && write_reg(HMC_ADDR, 0x02, 0x00)) { /* 8-sample average, 15 Hz, continuous */
        chip = HMC_ADDR;
    } else {
        chip = 0;
    }
    return chip != 0;
}

uint16_t compass_read_cdeg(void)
{
    uint8_t raw[6];
    int16_t x, y;
    if (chip == QMC_ADDR) { /* X, Y, Z little-endian from register 0 */
        if (!read_regs(QMC_ADDR, 0x00, raw, 6)) return FN_COMPASS_NONE;
        x = (int16_t)(raw[0] | (raw[1] << 8));
        y = (int16_t)(raw[2] | (raw[3] << 8));
    } else if (chip == HMC_ADDR) { /* X, Z, Y big-endian from register 3 */
        if (!read_regs(HMC_ADDR, 0x03, raw, 6)) return FN_COMPASS_NONE;
        x = (int16_t)((raw[0] << 8) | raw[1]);
        y = (int16_t)((raw[4] << 8) | raw[5]);
    } else {
        return FN_COMPASS_NONE;
    }
    float fx = (float)(x - COMPASS_X_OFFSET), fy = (float)(y - COMPASS_Y_OFFSET);
    if (fx == 0.0f && fy == 0.0f) return FN_COMPASS_NONE;
    /* The field points to magnetic north; seen from the robot (x forward, y left) it lies at
     * north - heading, so heading = north - atan2(y, x). */
    float cdeg = (float)COMPASS_NORTH_CDEG - atan2f(fy, fx) * (18000.0f / (float)M_PI);
    int32_t c = (int32_t)lroundf(cdeg) % 36000L;
    if (c < 0) c += 36000L;
    return (uint16_t)c;
}
