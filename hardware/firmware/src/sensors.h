/* Sonar (staggered HC-SR04 pairs), IR (Sharp GP2Y0A21 on the ADC), PIR, encoders, indoor GPS. */
#ifndef FN_SENSORS_H
#define FN_SENSORS_H
#include <stdint.h>

#include "protocol.h"

void sensors_init(void);
/* The sensor schedule, called once per 1 ms tick with the position in the cycle [ms]:
 * fires sonar pair k at k x SLOT_MS, the GPS ping at 4 x SLOT_MS on GPS cycles, and closes
 * each slot's measurements when the next one starts. */
void sensors_tick(uint8_t ms_in_cycle, uint8_t gps_cycle);
/* Fill a frame with the cycle just completed (call at the cycle boundary, before the tick
 * that starts the next one). */
void sensors_fill_frame(fn_sensor_frame_t *frame, uint8_t gps_cycle);
uint16_t sensors_battery_mv(void);
/* GP2Y0A21 output [mV] -> IR code (4 mm units, FN_IR_NO_ECHO beyond 80 cm). */
uint8_t ir_code_from_mv(uint16_t mv);
#endif
