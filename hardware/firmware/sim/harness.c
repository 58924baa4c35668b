/* simavr harness for the FusionNav firmware: runs build/fusionnav.elf on a simulated
 * ATmega2560, bridges UART0 to a pseudo-terminal the PC's link opens, plays the robot's parts
 * (HC-SR04 echoes, Sharp IR voltages, PIR levels, encoder pulses from a motor model, a
 * QMC5883L on I2C, the indoor-GPS receivers' edges) and prints what the
 * firmware does, one event per line on stdout, times in simulated microseconds:
 *
 *   READY pty=<path>                         the PC may open <path> (or the --link symlink)
 *   PWM t_us=T left=D left_fwd=F right=D right_fwd=F   the effective duty (0..799) changed
 *   RX t_us=T type=N seq=S                   a PC frame's last byte reached the UART
 *   TX t_us=T type=N seq=S                   the firmware wrote a frame's last byte
 *   END t_us=T stack_bytes=N wdtcsr=W        at exit: deepest stack seen, watchdog control
 *
 * Usage: simavr_harness FIRMWARE.elf [--link PATH] [--speed X] [--duration-ms N]
 *   [--sonar-mm a,..,h (0 = no echo, -1 = echo stuck high)] [--ir-mv a,..,h] [--pir R,L]
 *   [--heading-cdeg N | --no-compass] [--gps-us a,b,c,d (0 = not heard)] [--flip-rx-byte N]
 *
 * --speed: simulated seconds per wall second (0 = as fast as possible); 1 by default so the
 * PC's wall-clock timeouts see a real robot. The UART's byte time is simavr's (11 bits at
 * 9615 bit/s = 1144 us), 10 % slower than a real 8N1 line: the figures err on the safe side.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "avr_adc.h"
#include "avr_ioport.h"
#include "avr_twi.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_elf.h"
#include "sim_time.h"

#include "../src/board.h"
#include "../src/protocol.h"

/* ATmega2560 data-space addresses (avr-libc iom2560.h). */
#define R_TCCR3A 0x90
#define R_OCR3AL 0x98
#define R_OCR3AH 0x99
#define R_OCR3CL 0x9C
#define R_OCR3CH 0x9D
#define R_PORTH 0x102
#define R_SPL 0x5D
#define R_WDTCSR 0x60
#define R_SPH 0x5E
#define COM3A1 7
#define COM3C1 3
#define RAM_END 0x21FF

static avr_t *avr;
static volatile sig_atomic_t stop_requested;

/* ---- configuration ---- */
static int sonar_mm[8] = {0};       /* 0 = no echo */
static int ir_mv[8] = {300, 300, 300, 300, 300, 300, 300, 300};
static int pir[2];
static int heading_cdeg = 0, compass_present = 1;
static int gps_us[4];
static double speed = 1.0;
static long flip_rx_byte;            /* flip a bit of the PC's byte number N (1-based): a line error */
static long duration_ms = 0;
static const char *link_path;

static uint64_t now_us(void) { return avr_cycles_to_usec(avr, avr->cycle); }

static avr_irq_t *pin_irq(char port, int bit)
{
    return avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(port), bit);
}

/* ---- HC-SR04: echo i on PBi, a round trip of sonar_mm[i] after the trigger falls ---- */
static avr_cycle_count_t echo_low(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a; (void)when;
    avr_raise_irq(pin_irq('B', (int)(intptr_t)param), 0);
    return 0;
}

static avr_cycle_count_t echo_high(avr_t *a, avr_cycle_count_t when, void *param)
{
    int i = (int)(intptr_t)param;
    (void)when;
    avr_raise_irq(pin_irq('B', i), 1);
    /* width = 2 d / c; no echo: the module gives up after 38 ms */
    uint32_t width_us = sonar_mm[i] > 0 ? (uint32_t)lround(sonar_mm[i] * 2000.0 / 343.0) : 38000;
    avr_cycle_timer_register_usec(a, width_us, echo_low, param);
    return 0;
}

static void trigger_hook(avr_irq_t *irq, uint32_t value, void *param)
{
    int i = (int)(intptr_t)param;
    if (value == 0 && irq->value == 1 && sonar_mm[i] >= 0) /* falling edge of the trigger */
        avr_cycle_timer_register_usec(avr, 250, echo_high, param); /* the burst: ~250 us */
}

/* ---- indoor GPS: receiver i's line rises gps_us[i] after the transmitter is triggered ---- */
static const char gps_port[4] = {'L', 'L', 'J', 'J'};
static const int gps_bit[4] = {0, 1, 0, 1};

/* simavr 1.6 has no PCINT1 (port J's pin changes raise nothing): the harness declares the
 * vector as the datasheet has it (PCIE1 in PCICR, PCIF1 in PCIFR, PCMSK1 bit n + 1 for PJn)
 * and raises it on the GPS lines of port J. */
#define R_PCICR 0x68
#define R_PCIFR 0x3B
#define R_PCMSK1 0x6C
#define PCINT1_VECTOR 10
static avr_int_vector_t pcint1 = {
    .vector = PCINT1_VECTOR,
    .enable = AVR_IO_REGBIT(R_PCICR, 1),
    .raised = AVR_IO_REGBIT(R_PCIFR, 1),
};

static void port_j_pin_change(int bit)
{
    if (avr->data[R_PCMSK1] & (1u << (bit + 1))) avr_raise_interrupt(avr, &pcint1);
}

static avr_cycle_count_t gps_low(avr_t *a, avr_cycle_count_t when, void *param)
{
    int i = (int)(intptr_t)param;
    (void)a; (void)when;
    avr_raise_irq(pin_irq(gps_port[i], gps_bit[i]), 0);
    if (gps_port[i] == 'J') port_j_pin_change(gps_bit[i]);
    return 0;
}

static avr_cycle_count_t gps_high(avr_t *a, avr_cycle_count_t when, void *param)
{
    int i = (int)(intptr_t)param;
    (void)when;
    avr_raise_irq(pin_irq(gps_port[i], gps_bit[i]), 1);
    if (gps_port[i] == 'J') port_j_pin_change(gps_bit[i]);
    avr_cycle_timer_register_usec(a, 200, gps_low, param);
    return 0;
}

static void gps_trigger_hook(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)param;
    if (value == 1 && irq->value == 0) /* the ping leaves at the trigger's rising edge */
        for (int i = 0; i < 4; i++)
            if (gps_us[i] > 0) avr_cycle_timer_register_usec(avr, (uint32_t)gps_us[i], gps_high, (void *)(intptr_t)i);
}

/* ---- motors and encoders: wheel speed = duty / (TOP + 1) x max speed (the firmware's
 * feed-forward, taken as exact); channel A toggles at the tick rate, B gives the direction. */
static int duty[2], forward[2];

static avr_cycle_count_t encoder_edge(avr_t *a, avr_cycle_count_t when, void *param)
{
    int side = (int)(intptr_t)param;
    static int level[2];
    double mm_s = duty[side] * (double)MAX_WHEEL_SPEED_MM_S / (PWM_TOP + 1);
    if (mm_s <= 0.0) return when + avr_usec_to_cycles(a, 1000); /* look again in 1 ms */
    double ticks_per_mm = ENCODER_PULSES_PER_REV * (GEAR_RATIO_X100 / 100.0)
                          / (2.0 * M_PI * WHEEL_RADIUS_MM100 / 100.0);
    double half_period_s = 0.5 / (mm_s * ticks_per_mm);
    int b_bit = side ? ENC_RIGHT_B_BIT : ENC_LEFT_B_BIT, a_bit = side ? 3 : 2;
    level[side] = !level[side];
    if (level[side]) avr_raise_irq(pin_irq('C', b_bit), forward[side] ? 0 : 1);
    avr_raise_irq(pin_irq('D', a_bit), (uint32_t)level[side]);
    return when + (avr_cycle_count_t)(half_period_s * avr->frequency);
}

static int last_pwm[4] = {-1, -1, -1, -1};

static void watch_pwm(void)
{
    uint8_t tccr = avr->data[R_TCCR3A], porth = avr->data[R_PORTH];
    int left = (tccr >> COM3A1) & 1 ? (avr->data[R_OCR3AL] | avr->data[R_OCR3AH] << 8) : 0;
    int right = (tccr >> COM3C1) & 1 ? (avr->data[R_OCR3CL] | avr->data[R_OCR3CH] << 8) : 0;
    int lf = (porth >> DIR_LEFT_BIT) & 1, rf = (porth >> DIR_RIGHT_BIT) & 1;
    if (left == last_pwm[0] && lf == last_pwm[1] && right == last_pwm[2] && rf == last_pwm[3]) return;
    last_pwm[0] = left; last_pwm[1] = lf; last_pwm[2] = right; last_pwm[3] = rf;
    duty[0] = left; forward[0] = lf; duty[1] = right; forward[1] = rf;
    printf("PWM t_us=%llu left=%d left_fwd=%d right=%d right_fwd=%d\n",
           (unsigned long long)now_us(), left, lf, right, rf);
}

/* ---- QMC5883L at 0x0D: registers 0..5 = X, Y, Z (LE), 6 = status (data ready) ---- */
static uint8_t qmc_regs[16], qmc_ptr, qmc_selected, qmc_index;

static void qmc_update(void)
{
    double a = (COMPASS_NORTH_CDEG - heading_cdeg) * M_PI / 18000.0;
    int16_t x = (int16_t)lround(1500 * cos(a)), y = (int16_t)lround(1500 * sin(a)), z = -2000;
    qmc_regs[0] = (uint8_t)x; qmc_regs[1] = (uint8_t)((uint16_t)x >> 8);
    qmc_regs[2] = (uint8_t)y; qmc_regs[3] = (uint8_t)((uint16_t)y >> 8);
    qmc_regs[4] = (uint8_t)z; qmc_regs[5] = (uint8_t)((uint16_t)z >> 8);
    qmc_regs[6] = 0x01;
}

/* Two fixes to simavr 1.6's TWI master, so that firmware written to the datasheet runs:
 * it reports an acknowledged SLA+W as 0x28 (data ACK) instead of 0x18, and writing 1 to TWINT
 * does not clear it (its vector is "sticky"), so a polling master would never wait. */
#define R_TWSR 0xB9
#define R_TWCR 0xBC
#define TWINT_BIT 7
static int twi_address_phase;

static void twcr_write_fix(avr_t *a, avr_io_addr_t addr, uint8_t v, void *param)
{
    (void)param;
    if (v & (1u << TWINT_BIT)) a->data[addr] &= (uint8_t)~(1u << TWINT_BIT);
}

static void twi_status_hook(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    if (twi_address_phase && value == 0x28)
        avr->data[R_TWSR] = (uint8_t)((avr->data[R_TWSR] & 0x07) | 0x18);
    twi_address_phase = 0;
}

static void twi_hook(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    avr_twi_msg_irq_t v;
    avr_irq_t *to_avr = avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT);
    v.u.v = value;
    if (v.u.twi.msg & TWI_COND_STOP) qmc_selected = 0;
    if (v.u.twi.msg & TWI_COND_START) {
        twi_address_phase = !(v.u.twi.addr & 1);
        qmc_selected = (v.u.twi.addr >> 1) == 0x0D;
        qmc_index = 0;
        if (qmc_selected) avr_raise_irq(to_avr, avr_twi_irq_msg(TWI_COND_ACK, v.u.twi.addr, 1));
    }
    if (!qmc_selected) return;
    if (v.u.twi.msg & TWI_COND_WRITE) {
        avr_raise_irq(to_avr, avr_twi_irq_msg(TWI_COND_ACK, v.u.twi.addr, 1));
        if (qmc_index++ == 0) qmc_ptr = v.u.twi.data;
        else qmc_regs[qmc_ptr++ & 0x0F] = v.u.twi.data;
    }
    if (v.u.twi.msg & TWI_COND_READ) {
        if (qmc_ptr == 0) qmc_update();
        avr_raise_irq(to_avr, avr_twi_irq_msg(TWI_COND_READ, v.u.twi.addr, qmc_regs[qmc_ptr++ & 0x0F]));
    }
}

/* ---- UART0 <-> pty ---- */
static int pty_master = -1;
static uint8_t to_pc[8192];
static size_t to_pc_len;
static uint8_t from_pc[4096];
static size_t from_pc_len, from_pc_done;
static int uart_xoff;
static fn_decoder_t tx_decoder, rx_decoder;
#define UART_BYTE_US 1144 /* simavr: 1e6 / (9615 / 11) */

static void uart_out_hook(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    fn_message_t m;
    if (to_pc_len < sizeof to_pc) to_pc[to_pc_len++] = (uint8_t)value;
    fn_decoder_push(&tx_decoder, (uint8_t)value);
    while (fn_decoder_next(&tx_decoder, &m))
        printf("TX t_us=%llu type=%d seq=%d\n", (unsigned long long)now_us(), m.type, m.sequence);
}

static void xon_hook(avr_irq_t *irq, uint32_t value, void *param) { (void)irq; (void)param; if (value) uart_xoff = 0; }
static void xoff_hook(avr_irq_t *irq, uint32_t value, void *param) { (void)irq; (void)param; if (value) uart_xoff = 1; }

static avr_cycle_count_t uart_feed(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)param;
    fn_message_t m;
    if (from_pc_done < from_pc_len && !uart_xoff) {
        static long count;
        uint8_t b = from_pc[from_pc_done++];
        if (++count == flip_rx_byte) b ^= 0x10;
        avr_raise_irq(avr_io_getirq(a, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT), b);
        fn_decoder_push(&rx_decoder, b);
        while (fn_decoder_next(&rx_decoder, &m)) /* the AVR has it one byte time later */
            printf("RX t_us=%llu type=%d seq=%d\n",
                   (unsigned long long)(now_us() + UART_BYTE_US), m.type, m.sequence);
    }
    return when + avr_usec_to_cycles(a, UART_BYTE_US);
}

static void open_pty(void)
{
    pty_master = posix_openpt(O_RDWR | O_NOCTTY);
    if (pty_master < 0 || grantpt(pty_master) || unlockpt(pty_master)) { perror("pty"); exit(2); }
    const char *name = ptsname(pty_master);
    int slave = open(name, O_RDWR | O_NOCTTY); /* kept open: reads never fail with EIO */
    struct termios t;
    tcgetattr(slave, &t);
    cfmakeraw(&t);
    tcsetattr(slave, TCSANOW, &t);
    fcntl(pty_master, F_SETFL, O_NONBLOCK);
    if (link_path) {
        unlink(link_path);
        if (symlink(name, link_path)) { perror("symlink"); exit(2); }
    }
    printf("READY pty=%s\n", link_path ? link_path : name);
}

static void service_pty(void)
{
    if (to_pc_len) {
        ssize_t n = write(pty_master, to_pc, to_pc_len);
        if (n > 0) { memmove(to_pc, to_pc + n, to_pc_len - (size_t)n); to_pc_len -= (size_t)n; }
    }
    if (from_pc_done == from_pc_len) from_pc_done = from_pc_len = 0;
    if (from_pc_len < sizeof from_pc) {
        ssize_t n = read(pty_master, from_pc + from_pc_len, sizeof from_pc - from_pc_len);
        if (n > 0) from_pc_len += (size_t)n;
    }
}

/* ---- command line ---- */
static void parse_list(const char *s, int *out, int n)
{
    for (int i = 0; i < n && s; i++) {
        out[i] = atoi(s);
        s = strchr(s, ',');
        if (s) s++;
    }
}

/* simavr's own sleep callback sleeps the process to keep real time; the harness paces itself
 * (--speed), so a sleeping AVR just skips ahead to its next timer event. */
static void skip_sleep(avr_t *a, avr_cycle_count_t how_long) { (void)a; (void)how_long; }

static void on_signal(int sig) { (void)sig; stop_requested = 1; }

int main(int argc, char **argv)
{
    if (argc < 2) { fprintf(stderr, "usage: %s FIRMWARE.elf [options]\n", argv[0]); return 2; }
    for (int i = 2; i < argc; i++) {
        const char *v = i + 1 < argc ? argv[i + 1] : "";
        if (!strcmp(argv[i], "--link")) link_path = argv[++i];
        else if (!strcmp(argv[i], "--speed")) { speed = atof(v); i++; }
        else if (!strcmp(argv[i], "--duration-ms")) { duration_ms = atol(v); i++; }
        else if (!strcmp(argv[i], "--sonar-mm")) { parse_list(v, sonar_mm, 8); i++; }
        else if (!strcmp(argv[i], "--ir-mv")) { parse_list(v, ir_mv, 8); i++; }
        else if (!strcmp(argv[i], "--pir")) { parse_list(v, pir, 2); i++; }
        else if (!strcmp(argv[i], "--heading-cdeg")) { heading_cdeg = atoi(v); i++; }
        else if (!strcmp(argv[i], "--no-compass")) compass_present = 0;
        else if (!strcmp(argv[i], "--flip-rx-byte")) { flip_rx_byte = atol(v); i++; }
        else if (!strcmp(argv[i], "--gps-us")) { parse_list(v, gps_us, 4); i++; }
        else { fprintf(stderr, "unknown option %s\n", argv[i]); return 2; }
    }
    setvbuf(stdout, NULL, _IOLBF, 0);
    signal(SIGTERM, on_signal);
    signal(SIGINT, on_signal);

    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(argv[1], &fw)) { fprintf(stderr, "cannot read %s\n", argv[1]); return 2; }
    avr = avr_make_mcu_by_name("atmega2560");
    if (!avr) { fprintf(stderr, "simavr has no atmega2560\n"); return 2; }
    avr_init(avr);
    avr->frequency = 16000000;
    avr->vcc = avr->avcc = avr->aref = 5000;
    avr->log = 0;
    avr_load_firmware(avr, &fw);
    avr->sleep = skip_sleep;

    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(uint32_t)(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POOL_SLEEP);
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), uart_out_hook, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), xon_hook, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), xoff_hook, NULL);
    avr_cycle_timer_register_usec(avr, UART_BYTE_US, uart_feed, NULL);
    fn_decoder_init(&tx_decoder);
    fn_decoder_init(&rx_decoder);

    for (int i = 0; i < 8; i++) {
        avr_irq_register_notify(pin_irq('A', i), trigger_hook, (void *)(intptr_t)i);
        avr_raise_irq(pin_irq('B', i), sonar_mm[i] < 0 ? 1 : 0); /* -1: echo stuck high */
        avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + i), (uint32_t)ir_mv[i]);
    }
    /* The battery divider on ADC8 is not fed: simavr 1.6 keeps values for ADC0..7 only. */
    avr_raise_irq(pin_irq('C', PIR_RIGHT_BIT), (uint32_t)pir[0]);
    avr_raise_irq(pin_irq('C', PIR_LEFT_BIT), (uint32_t)pir[1]);
    avr_register_vector(avr, &pcint1);
    avr_irq_register_notify(pin_irq('L', GPS_TRIGGER_BIT), gps_trigger_hook, NULL);
    for (int i = 0; i < 4; i++) avr_raise_irq(pin_irq(gps_port[i], gps_bit[i]), 0);
    for (int side = 0; side < 2; side++)
        avr_cycle_timer_register_usec(avr, 1000, encoder_edge, (void *)(intptr_t)side);
    if (compass_present) {
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT), twi_hook, NULL);
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_STATUS), twi_status_hook, NULL);
        avr_register_io_write(avr, R_TWCR, twcr_write_fix, NULL); /* runs after simavr's own */
    }

    open_pty();
    struct timespec t0;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    uint16_t min_sp = RAM_END;
    uint64_t next_service_us = 0;
    int state = cpu_Running;
    unsigned loops = 0;
    while (!stop_requested && state != cpu_Done && state != cpu_Crashed) {
        state = avr_run(avr);
        uint16_t sp = (uint16_t)(avr->data[R_SPL] | avr->data[R_SPH] << 8);
        if (sp < min_sp && sp > 0x200) min_sp = sp;
        watch_pwm();
        if (++loops & 0xFF) continue;
        uint64_t t = now_us();
        if (t < next_service_us) continue;
        next_service_us = t + 200;
        service_pty();
        /* An AVR reset (the watchdog) cancels every cycle timer: start the harness's again. */
        if (!avr_cycle_timer_status(avr, uart_feed, NULL))
            avr_cycle_timer_register_usec(avr, UART_BYTE_US, uart_feed, NULL);
        for (int side = 0; side < 2; side++)
            if (!avr_cycle_timer_status(avr, encoder_edge, (void *)(intptr_t)side))
                avr_cycle_timer_register_usec(avr, 1000, encoder_edge, (void *)(intptr_t)side);
        if (duration_ms && t >= (uint64_t)duration_ms * 1000) break;
        if (speed > 0) { /* hold simulated time to speed x wall time */
            struct timespec w;
            clock_gettime(CLOCK_MONOTONIC, &w);
            double wall_us = (w.tv_sec - t0.tv_sec) * 1e6 + (w.tv_nsec - t0.tv_nsec) / 1e3;
            double ahead_us = t / speed - wall_us;
            if (ahead_us > 500) usleep((useconds_t)ahead_us);
        }
    }
    service_pty();
    printf("END t_us=%llu stack_bytes=%u wdtcsr=%u state=%d\n", (unsigned long long)now_us(),
           (unsigned)(RAM_END - min_sp), avr->data[R_WDTCSR], state);
    if (link_path) unlink(link_path);
    return 0;
}
