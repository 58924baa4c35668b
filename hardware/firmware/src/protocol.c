/* The FusionNav wire protocol in C: see protocol.h and docs/protocol.md. */
#include "protocol.h"

#include <string.h>

uint16_t fn_crc16(const uint8_t *data, uint8_t n, uint16_t crc)
{
    /* Bitwise, MSB first: 8 shifts per byte cost ~0.3 ms for a 46-byte frame at 16 MHz,
     * cheaper in flash and RAM than a 512-byte table. */
    while (n--) {
        crc ^= (uint16_t)(*data++) << 8;
        for (uint8_t i = 0; i < 8; i++)
            crc = (crc & 0x8000) ? (uint16_t)((crc << 1) ^ 0x1021) : (uint16_t)(crc << 1);
    }
    return crc;
}

int fn_payload_bytes(uint8_t type)
{
    switch (type) {
    case FN_TYPE_HELLO: return FN_HELLO_PAYLOAD;
    case FN_TYPE_SENSOR_FRAME: return FN_SENSOR_PAYLOAD;
    case FN_TYPE_MOTION_COMMAND: return FN_MOTION_PAYLOAD;
    case FN_TYPE_HEARTBEAT: return 0;
    case FN_TYPE_STOP: return 0;
    case FN_TYPE_STATUS: return FN_STATUS_PAYLOAD;
    default: return -1;
    }
}

/* Little-endian writers and readers: explicit bytes, whatever the machine's byte order. */
static uint8_t *put16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    return p + 2;
}

static uint8_t *put32(uint8_t *p, uint32_t v)
{
    p = put16(p, (uint16_t)v);
    return put16(p, (uint16_t)(v >> 16));
}

static uint16_t get16(const uint8_t *p) { return (uint16_t)(p[0] | ((uint16_t)p[1] << 8)); }

static uint32_t get32(const uint8_t *p) { return get16(p) | ((uint32_t)get16(p + 2) << 16); }

/* Header and CRC around a payload already written at out + FN_HEADER_BYTES. */
static uint8_t finish(uint8_t *out, uint8_t type, uint8_t seq, uint8_t n)
{
    out[0] = FN_SYNC0;
    out[1] = FN_SYNC1;
    out[2] = n;
    out[3] = type;
    out[4] = seq;
    put16(out + FN_HEADER_BYTES + n, fn_crc16(out + 2, (uint8_t)(3 + n), 0xFFFF));
    return (uint8_t)(FN_OVERHEAD_BYTES + n);
}

uint8_t fn_encode_hello(uint8_t *out, uint8_t seq, const fn_hello_t *m)
{
    uint8_t *p = out + FN_HEADER_BYTES;
    *p++ = m->protocol_version;
    p = put16(p, m->robot_radius_mm);
    p = put16(p, m->wheel_radius_mm100);
    p = put16(p, m->wheelbase_mm10);
    p = put16(p, m->encoder_pulses_per_rev);
    p = put16(p, m->gear_ratio_x100);
    *p++ = m->encoder_counter_bits;
    for (uint8_t i = 0; i < 8; i++) p = put16(p, (uint16_t)m->sonar_angles_cdeg[i]);
    for (uint8_t i = 0; i < 8; i++) p = put16(p, (uint16_t)m->ir_angles_cdeg[i]);
    for (uint8_t i = 0; i < 2; i++) p = put16(p, (uint16_t)m->pir_angles_cdeg[i]);
    p = put16(p, m->sonar_max_range_mm);
    p = put16(p, m->ir_max_range_mm);
#if FN_PROTOCOL_VERSION >= 2
    p = put16(p, m->max_wheel_speed_mm_s);
    p = put16(p, m->max_angular_speed_mrad_s);
    p = put16(p, m->max_accel_mm_s2);
    p = put32(p, m->gps_counter_clock_hz);
#else
    (void)put32;
#endif
    return finish(out, FN_TYPE_HELLO, seq, FN_HELLO_PAYLOAD);
}

uint8_t fn_encode_sensor(uint8_t *out, uint8_t seq, const fn_sensor_frame_t *m)
{
    uint8_t *p = out + FN_HEADER_BYTES;
    p = put32(p, m->time_ms);
    p = put16(p, m->ticks_left);
    p = put16(p, m->ticks_right);
    for (uint8_t k = 0; k < 8; k += 2) { /* pair (a, b) = 24-bit a | b << 12, 3 bytes LE */
        uint16_t a = m->sonar_codes[k] & 0x0FFF, b = m->sonar_codes[k + 1] & 0x0FFF;
        *p++ = (uint8_t)a;
        *p++ = (uint8_t)((a >> 8) | (b << 4));
        *p++ = (uint8_t)(b >> 4);
    }
    memcpy(p, m->ir_codes, 8);
    p += 8;
    uint8_t g = m->gps_fired ? m->gps_receivers : 0;
    *p++ = (uint8_t)((m->pir_right ? 0x01 : 0) | (m->pir_left ? 0x02 : 0)
                     | (m->gps_fired ? 0x04 : 0) | (uint8_t)(g << 3));
    p = put16(p, m->compass_cdeg);
    for (uint8_t i = 0; i < FN_GPS_MAX_RECEIVERS; i++)
        p = put16(p, i < g ? m->gps_counts[i] : FN_GPS_NONE);
    return finish(out, FN_TYPE_SENSOR_FRAME, seq, FN_SENSOR_PAYLOAD);
}

uint8_t fn_encode_motion(uint8_t *out, uint8_t seq, const fn_motion_t *m)
{
    uint8_t *p = out + FN_HEADER_BYTES;
    p = put16(p, (uint16_t)m->left_mm_s);
    p = put16(p, (uint16_t)m->right_mm_s);
    *p = m->stop ? 1 : 0;
    return finish(out, FN_TYPE_MOTION_COMMAND, seq, FN_MOTION_PAYLOAD);
}

uint8_t fn_encode_status(uint8_t *out, uint8_t seq, const fn_status_t *m)
{
    uint8_t *p = out + FN_HEADER_BYTES;
    *p++ = m->flags;
    *p++ = m->error_code;
    p = put16(p, m->battery_mv);
    put16(p, m->rx_crc_errors);
    return finish(out, FN_TYPE_STATUS, seq, FN_STATUS_PAYLOAD);
}

uint8_t fn_encode_empty(uint8_t *out, uint8_t seq, uint8_t type)
{
    return finish(out, type, seq, 0);
}

uint8_t fn_decode_payload(uint8_t type, const uint8_t *p, fn_message_t *out)
{
    out->type = type;
    if (type == FN_TYPE_SENSOR_FRAME) {
        fn_sensor_frame_t *m = &out->u.sensor;
        m->time_ms = get32(p);
        m->ticks_left = get16(p + 4);
        m->ticks_right = get16(p + 6);
        for (uint8_t k = 0; k < 4; k++) {
            const uint8_t *q = p + 8 + 3 * k;
            m->sonar_codes[2 * k] = (uint16_t)(q[0] | ((q[1] & 0x0F) << 8));
            m->sonar_codes[2 * k + 1] = (uint16_t)((q[1] >> 4) | (q[2] << 4));
        }
        memcpy(m->ir_codes, p + 20, 8);
        uint8_t flags = p[28];
        m->pir_right = flags & 0x01;
        m->pir_left = (flags >> 1) & 0x01;
        m->gps_fired = (flags >> 2) & 0x01;
        m->gps_receivers = (flags >> 3) & 0x07;
        m->compass_cdeg = get16(p + 29);
        for (uint8_t i = 0; i < FN_GPS_MAX_RECEIVERS; i++) m->gps_counts[i] = get16(p + 31 + 2 * i);
        if (flags & 0xC0) return 0;
        if (m->gps_receivers > FN_GPS_MAX_RECEIVERS || (m->gps_receivers && !m->gps_fired)) return 0;
        if (m->compass_cdeg != FN_COMPASS_NONE && m->compass_cdeg >= 36000) return 0;
        return 1;
    }
    if (type == FN_TYPE_MOTION_COMMAND) {
        out->u.motion.left_mm_s = (int16_t)get16(p);
        out->u.motion.right_mm_s = (int16_t)get16(p + 2);
        out->u.motion.stop = p[4] & 0x01;
        return (p[4] & 0xFE) == 0;
    }
    if (type == FN_TYPE_HELLO) {
        fn_hello_t *m = &out->u.hello;
        m->protocol_version = p[0];
        m->robot_radius_mm = get16(p + 1);
        m->wheel_radius_mm100 = get16(p + 3);
        m->wheelbase_mm10 = get16(p + 5);
        m->encoder_pulses_per_rev = get16(p + 7);
        m->gear_ratio_x100 = get16(p + 9);
        m->encoder_counter_bits = p[11];
        for (uint8_t i = 0; i < 8; i++) m->sonar_angles_cdeg[i] = (int16_t)get16(p + 12 + 2 * i);
        for (uint8_t i = 0; i < 8; i++) m->ir_angles_cdeg[i] = (int16_t)get16(p + 28 + 2 * i);
        for (uint8_t i = 0; i < 2; i++) m->pir_angles_cdeg[i] = (int16_t)get16(p + 44 + 2 * i);
        m->sonar_max_range_mm = get16(p + 48);
        m->ir_max_range_mm = get16(p + 50);
#if FN_PROTOCOL_VERSION >= 2
        m->max_wheel_speed_mm_s = get16(p + 52);
        m->max_angular_speed_mrad_s = get16(p + 54);
        m->max_accel_mm_s2 = get16(p + 56);
        m->gps_counter_clock_hz = get32(p + 58);
#endif
        return 1;
    }
    if (type == FN_TYPE_STATUS) {
        out->u.status.flags = p[0];
        out->u.status.error_code = p[1];
        out->u.status.battery_mv = get16(p + 2);
        out->u.status.rx_crc_errors = get16(p + 4);
        return 1;
    }
    return type == FN_TYPE_HEARTBEAT || type == FN_TYPE_STOP;
}

void fn_decoder_init(fn_decoder_t *d) { memset(d, 0, sizeof *d); }

static void drop(fn_decoder_t *d, uint8_t n)
{
    memmove(d->buf, d->buf + n, (size_t)(d->len - n));
    d->len = (uint8_t)(d->len - n);
    d->bytes_discarded = (uint16_t)(d->bytes_discarded + n);
}

void fn_decoder_push(fn_decoder_t *d, uint8_t byte)
{
    if (d->len >= sizeof d->buf) drop(d, 1); /* cannot happen if fn_decoder_next is drained */
    d->buf[d->len++] = byte;
}

uint8_t fn_decoder_next(fn_decoder_t *d, fn_message_t *out)
{
    for (;;) {
        uint8_t start = 0;
        while (start + 1 < d->len && !(d->buf[start] == FN_SYNC0 && d->buf[start + 1] == FN_SYNC1))
            start++;
        if (start + 1 >= d->len) {
            /* No sync pair: keep only a trailing first sync byte (its partner may follow). */
            uint8_t keep = (d->len && d->buf[d->len - 1] == FN_SYNC0) ? 1 : 0;
            drop(d, (uint8_t)(d->len - keep));
            return 0;
        }
        if (start) drop(d, start);
        if (d->len < FN_HEADER_BYTES) return 0;
        uint8_t length = d->buf[2], type = d->buf[3];
        if (fn_payload_bytes(type) != (int)length) { /* false sync */
            drop(d, 1);
            continue;
        }
        uint8_t total = (uint8_t)(FN_OVERHEAD_BYTES + length);
        if (d->len < total) return 0;
        uint16_t crc = fn_crc16(d->buf + 2, (uint8_t)(3 + length), 0xFFFF);
        if (crc != get16(d->buf + total - 2)) {
            d->crc_errors++;
            drop(d, 1);
            continue;
        }
        if (!fn_decode_payload(type, d->buf + FN_HEADER_BYTES, out)) {
            d->malformed++;
            drop(d, 1);
            continue;
        }
        out->sequence = d->buf[4];
        memmove(d->buf, d->buf + total, (size_t)(d->len - total));
        d->len = (uint8_t)(d->len - total);
        d->frames_ok++;
        return 1;
    }
}
