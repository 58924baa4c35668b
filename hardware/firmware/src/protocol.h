/* The FusionNav wire protocol in C (docs/protocol.md): frames, CRC-16, a streaming decoder.
 *
 * Shared by the firmware (avr-gcc) and the host build that the test suite runs against the
 * Python codec (hardware/protocol.py), so it uses nothing but <stdint.h> and <string.h>.
 * All multi-byte integers are little-endian on the wire; the code never relies on the
 * machine's byte order.
 */
#ifndef FN_PROTOCOL_H
#define FN_PROTOCOL_H

#include <stdint.h>

/* The protocol version this build speaks. Version 2 appends the robot's motion limits and the
 * GPS counter clock to HELLO; the Makefile's PROTOCOL_VERSION overrides it (the host test builds
 * the version that hardware/protocol.py speaks). */
#ifndef FN_PROTOCOL_VERSION
#define FN_PROTOCOL_VERSION 2
#endif

#define FN_SYNC0 0xA5
#define FN_SYNC1 0x5A
#define FN_HEADER_BYTES 5 /* sync 0, sync 1, length, type, sequence */
#define FN_CRC_BYTES 2
#define FN_OVERHEAD_BYTES (FN_HEADER_BYTES + FN_CRC_BYTES)

enum {
    FN_TYPE_HELLO = 0x01,
    FN_TYPE_SENSOR_FRAME = 0x02,
    FN_TYPE_MOTION_COMMAND = 0x03,
    FN_TYPE_HEARTBEAT = 0x04,
    FN_TYPE_STOP = 0x05,
    FN_TYPE_STATUS = 0x06,
};

#if FN_PROTOCOL_VERSION >= 2
#define FN_HELLO_PAYLOAD 62
#else
#define FN_HELLO_PAYLOAD 52
#endif
#define FN_SENSOR_PAYLOAD 39
#define FN_MOTION_PAYLOAD 5
#define FN_STATUS_PAYLOAD 6
#define FN_MAX_PAYLOAD FN_HELLO_PAYLOAD
#define FN_MAX_FRAME (FN_OVERHEAD_BYTES + FN_MAX_PAYLOAD)

/* SENSOR_FRAME reserved codes. */
#define FN_SONAR_NO_ECHO 0x0FFF /* nothing within range */
#define FN_SONAR_INVALID 0x0FFE /* the robot's own fault flag */
#define FN_SONAR_MAX_MM 0x0FFD  /* largest range on the wire: 4.093 m */
#define FN_IR_NO_ECHO 0xFF
#define FN_IR_INVALID 0xFE
#define FN_IR_MAX_CODE 0xFD /* 253 x 4 mm = 1.012 m */
#define FN_COMPASS_NONE 0xFFFF
#define FN_GPS_NONE 0xFFFF
#define FN_GPS_MAX_RECEIVERS 4

/* STATUS flags. */
#define FN_STATUS_WATCHDOG_TRIPPED 0x01
#define FN_STATUS_LOW_BATTERY 0x02
#define FN_STATUS_MOTORS_STOPPED 0x04

typedef struct {
    uint8_t protocol_version;
    uint16_t robot_radius_mm;
    uint16_t wheel_radius_mm100;   /* [0.01 mm] */
    uint16_t wheelbase_mm10;       /* [0.1 mm] */
    uint16_t encoder_pulses_per_rev;
    uint16_t gear_ratio_x100;      /* [0.01] */
    uint8_t encoder_counter_bits;
    int16_t sonar_angles_cdeg[8];  /* [0.01 deg], CCW from forward */
    int16_t ir_angles_cdeg[8];
    int16_t pir_angles_cdeg[2];    /* right, left */
    uint16_t sonar_max_range_mm;
    uint16_t ir_max_range_mm;
#if FN_PROTOCOL_VERSION >= 2
    uint16_t max_wheel_speed_mm_s;
    uint16_t max_angular_speed_mrad_s;
    uint16_t max_accel_mm_s2;
    uint32_t gps_counter_clock_hz;
#endif
} fn_hello_t;

typedef struct {
    uint32_t time_ms;
    uint16_t ticks_left, ticks_right;
    uint16_t sonar_codes[8]; /* 12 bit: mm, FN_SONAR_NO_ECHO or FN_SONAR_INVALID */
    uint8_t ir_codes[8];     /* 4 mm units, FN_IR_NO_ECHO or FN_IR_INVALID */
    uint8_t pir_right, pir_left;
    uint16_t compass_cdeg;   /* 0..35999 or FN_COMPASS_NONE */
    uint8_t gps_fired;
    uint8_t gps_receivers;   /* G: 0..4, 0 unless gps_fired */
    uint16_t gps_counts[FN_GPS_MAX_RECEIVERS]; /* slots >= G are sent as FN_GPS_NONE */
} fn_sensor_frame_t;

typedef struct {
    int16_t left_mm_s, right_mm_s;
    uint8_t stop;
} fn_motion_t;

typedef struct {
    uint8_t flags, error_code;
    uint16_t battery_mv, rx_crc_errors;
} fn_status_t;

typedef struct {
    uint8_t type;
    uint8_t sequence;
    union {
        fn_hello_t hello;
        fn_sensor_frame_t sensor;
        fn_motion_t motion;
        fn_status_t status;
    } u;
} fn_message_t;

/* CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection): "123456789" -> 0x29B1. */
uint16_t fn_crc16(const uint8_t *data, uint8_t n, uint16_t crc);

/* The fixed payload length of a type, or -1 for an unknown type. */
int fn_payload_bytes(uint8_t type);

/* Each writes one whole frame into out (room for FN_MAX_FRAME) and returns its length. */
uint8_t fn_encode_hello(uint8_t *out, uint8_t seq, const fn_hello_t *m);
uint8_t fn_encode_sensor(uint8_t *out, uint8_t seq, const fn_sensor_frame_t *m);
uint8_t fn_encode_motion(uint8_t *out, uint8_t seq, const fn_motion_t *m);
uint8_t fn_encode_status(uint8_t *out, uint8_t seq, const fn_status_t *m);
uint8_t fn_encode_empty(uint8_t *out, uint8_t seq, uint8_t type); /* HEARTBEAT, STOP */

/* Payload -> message; 0 when the payload breaks the spec (reserved bits, ranges). */
uint8_t fn_decode_payload(uint8_t type, const uint8_t *payload, fn_message_t *out);

/* Streaming decoder with the resynchronisation of docs/protocol.md: scan for A5 5A; reject a
 * header with an unknown type or a wrong length at once; on a bad CRC or a malformed payload
 * count it and drop one byte (a real frame may start inside the bad one). */
typedef struct {
    uint8_t buf[FN_MAX_FRAME];
    uint8_t len;
    uint16_t frames_ok, crc_errors, malformed, bytes_discarded; /* wrap modulo 65536 */
} fn_decoder_t;

void fn_decoder_init(fn_decoder_t *d);
/* Append one received byte. Call fn_decoder_next until it returns 0 before the next push. */
void fn_decoder_push(fn_decoder_t *d, uint8_t byte);
/* 1 and *out filled for each valid frame the buffered bytes hold; 0 when more bytes are needed.
 * (After a drop, a rescan can find several short frames inside the bytes of a bad one.) */
uint8_t fn_decoder_next(fn_decoder_t *d, fn_message_t *out);

#endif
