/* Host build of the firmware's codec, driven line by line by tests/hardware/test_firmware_codec.py.
 *
 * Commands on stdin, one per line, answers on stdout:
 *   V                      -> "V <protocol version> <HELLO payload bytes>"
 *   E <type> <seq> <ints>  -> "F <frame hex>"   (encode; the ints are the message's fields in
 *                             wire order, tuples flattened, booleans 0/1, as the test flattens
 *                             hardware.protocol's dataclasses)
 *   D <hex bytes>          -> one "M <type> <seq> <ints>" per decoded frame, then
 *                             "S <frames ok> <crc errors> <malformed> <bytes discarded>"
 *                             (one decoder for the whole session, fed byte by byte)
 *   C <hex bytes>          -> "C <crc16 of the bytes, decimal>"
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../src/protocol.h"

#define MAX_INTS 64

static int parse_ints(char *s, long *v)
{
    int n = 0;
    for (char *tok = strtok(s, " \t\n"); tok && n < MAX_INTS; tok = strtok(NULL, " \t\n"))
        v[n++] = strtol(tok, NULL, 0);
    return n;
}

static int parse_hex(const char *s, uint8_t *out, int cap)
{
    int n = 0;
    unsigned int b;
    while (*s && n < cap) {
        while (*s == ' ' || *s == '\n') s++;
        if (!*s || sscanf(s, "%2x", &b) != 1) break;
        out[n++] = (uint8_t)b;
        s += 2;
    }
    return n;
}

static void print_frame(const uint8_t *f, uint8_t n)
{
    printf("F ");
    for (uint8_t i = 0; i < n; i++) printf("%02x", f[i]);
    printf("\n");
}

static void encode(long type, long seq, const long *v, int n)
{
    uint8_t frame[FN_MAX_FRAME];
    uint8_t len = 0;
    if (type == FN_TYPE_HELLO) {
        fn_hello_t h;
        int k = 0;
        h.protocol_version = (uint8_t)v[k++];
        h.robot_radius_mm = (uint16_t)v[k++];
        h.wheel_radius_mm100 = (uint16_t)v[k++];
        h.wheelbase_mm10 = (uint16_t)v[k++];
        h.encoder_pulses_per_rev = (uint16_t)v[k++];
        h.gear_ratio_x100 = (uint16_t)v[k++];
        h.encoder_counter_bits = (uint8_t)v[k++];
        for (int i = 0; i < 8; i++) h.sonar_angles_cdeg[i] = (int16_t)v[k++];
        for (int i = 0; i < 8; i++) h.ir_angles_cdeg[i] = (int16_t)v[k++];
        for (int i = 0; i < 2; i++) h.pir_angles_cdeg[i] = (int16_t)v[k++];
        h.sonar_max_range_mm = (uint16_t)v[k++];
        h.ir_max_range_mm = (uint16_t)v[k++];
#if FN_PROTOCOL_VERSION >= 2
        h.max_wheel_speed_mm_s = (uint16_t)v[k++];
        h.max_angular_speed_mrad_s = (uint16_t)v[k++];
        h.max_accel_mm_s2 = (uint16_t)v[k++];
        h.gps_counter_clock_hz = (uint32_t)v[k++];
#endif
        if (k != n) { printf("ERR hello needs %d fields, got %d\n", k, n); return; }
        len = fn_encode_hello(frame, (uint8_t)seq, &h);
    } else if (type == FN_TYPE_SENSOR_FRAME) {
        fn_sensor_frame_t s;
        int k = 0;
        if (n < 23) { printf("ERR sensor needs at least 23 fields, got %d\n", n); return; }
        s.time_ms = (uint32_t)v[k++];
        s.ticks_left = (uint16_t)v[k++];
        s.ticks_right = (uint16_t)v[k++];
        for (int i = 0; i < 8; i++) s.sonar_codes[i] = (uint16_t)v[k++];
        for (int i = 0; i < 8; i++) s.ir_codes[i] = (uint8_t)v[k++];
        s.pir_right = (uint8_t)v[k++];
        s.pir_left = (uint8_t)v[k++];
        s.compass_cdeg = (uint16_t)v[k++];
        s.gps_fired = (uint8_t)v[k++];
        s.gps_receivers = (uint8_t)(n - k);
        for (int i = 0; i < FN_GPS_MAX_RECEIVERS; i++) s.gps_counts[i] = k + i < n ? (uint16_t)v[k + i] : 0;
        len = fn_encode_sensor(frame, (uint8_t)seq, &s);
    } else if (type == FN_TYPE_MOTION_COMMAND) {
        fn_motion_t m = {(int16_t)v[0], (int16_t)v[1], (uint8_t)v[2]};
        len = fn_encode_motion(frame, (uint8_t)seq, &m);
    } else if (type == FN_TYPE_STATUS) {
        fn_status_t m = {(uint8_t)v[0], (uint8_t)v[1], (uint16_t)v[2], (uint16_t)v[3]};
        len = fn_encode_status(frame, (uint8_t)seq, &m);
    } else {
        len = fn_encode_empty(frame, (uint8_t)seq, (uint8_t)type);
    }
    print_frame(frame, len);
}

static void print_message(const fn_message_t *m)
{
    printf("M %d %d", m->type, m->sequence);
    if (m->type == FN_TYPE_HELLO) {
        const fn_hello_t *h = &m->u.hello;
        printf(" %d %d %d %d %d %d %d", h->protocol_version, h->robot_radius_mm,
               h->wheel_radius_mm100, h->wheelbase_mm10, h->encoder_pulses_per_rev,
               h->gear_ratio_x100, h->encoder_counter_bits);
        for (int i = 0; i < 8; i++) printf(" %d", h->sonar_angles_cdeg[i]);
        for (int i = 0; i < 8; i++) printf(" %d", h->ir_angles_cdeg[i]);
        for (int i = 0; i < 2; i++) printf(" %d", h->pir_angles_cdeg[i]);
        printf(" %d %d", h->sonar_max_range_mm, h->ir_max_range_mm);
#if FN_PROTOCOL_VERSION >= 2
        printf(" %d %d %d %lu", h->max_wheel_speed_mm_s, h->max_angular_speed_mrad_s,
               h->max_accel_mm_s2, (unsigned long)h->gps_counter_clock_hz);
#endif
    } else if (m->type == FN_TYPE_SENSOR_FRAME) {
        const fn_sensor_frame_t *s = &m->u.sensor;
        printf(" %lu %u %u", (unsigned long)s->time_ms, s->ticks_left, s->ticks_right);
        for (int i = 0; i < 8; i++) printf(" %u", s->sonar_codes[i]);
        for (int i = 0; i < 8; i++) printf(" %u", s->ir_codes[i]);
        printf(" %u %u %u %u", s->pir_right, s->pir_left, s->compass_cdeg, s->gps_fired);
        for (int i = 0; i < s->gps_receivers; i++) printf(" %u", s->gps_counts[i]);
    } else if (m->type == FN_TYPE_MOTION_COMMAND) {
        printf(" %d %d %u", m->u.motion.left_mm_s, m->u.motion.right_mm_s, m->u.motion.stop);
    } else if (m->type == FN_TYPE_STATUS) {
        printf(" %u %u %u %u", m->u.status.flags, m->u.status.error_code,
               m->u.status.battery_mv, m->u.status.rx_crc_errors);
    }
    printf("\n");
}

int main(void)
{
    static char line[1 << 16];
    static uint8_t bytes[1 << 15];
    fn_decoder_t dec;
    fn_message_t msg;
    long v[MAX_INTS];
    fn_decoder_init(&dec);
    while (fgets(line, sizeof line, stdin)) {
        if (line[0] == 'V') {
            printf("V %d %d\n", FN_PROTOCOL_VERSION, FN_HELLO_PAYLOAD);
        } else if (line[0] == 'E') {
            int n = parse_ints(line + 1, v);
            if (n < 2) { printf("ERR E needs type and sequence\n"); continue; }
            encode(v[0], v[1], v + 2, n - 2);
        } else if (line[0] == 'D') {
            int n = parse_hex(line + 1, bytes, (int)sizeof bytes);
            for (int i = 0; i < n; i++) {
                fn_decoder_push(&dec, bytes[i]);
                while (fn_decoder_next(&dec, &msg)) print_message(&msg);
            }
            printf("S %u %u %u %u\n", dec.frames_ok, dec.crc_errors, dec.malformed,
                   dec.bytes_discarded);
        } else if (line[0] == 'C') {
            int n = parse_hex(line + 1, bytes, 255);
            printf("C %u\n", fn_crc16(bytes, (uint8_t)n, 0xFFFF));
        } else {
            printf("ERR unknown command\n");
        }
        fflush(stdout);
    }
    return 0;
}
