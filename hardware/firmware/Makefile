# FusionNav reference firmware (ATmega2560 / Arduino Mega 2560), its host codec build and the
# simavr harness. Outputs go to BUILD (default build/v<protocol version>/ here, so builds of
# two versions never mix; the tests pass their own).
#
#   make firmware   build/v2/fusionnav.hex (+ .elf, and the flash/RAM figures)
#   make host       build/v2/codec_cli: the firmware's codec compiled for the PC (tests)
#   make harness    build/v2/simavr_harness: runs the .elf in simavr with a pty on UART0
#   make flash PORT=/dev/ttyACM0   avrdude, the Arduino bootloader (docs/firmware.md)
#
# PROTOCOL_VERSION selects the protocol version the codec speaks (see src/protocol.h).

PROTOCOL_VERSION ?= 2
BUILD ?= build/v$(PROTOCOL_VERSION)
MCU := atmega2560
F_CPU := 16000000UL
AVR_CC ?= avr-gcc
AVR_OBJCOPY ?= avr-objcopy
AVR_SIZE ?= avr-size
HOST_CC ?= cc
PORT ?= /dev/ttyACM0

FW_SRC := src/main.c src/protocol.c src/motors.c src/sensors.c src/serial.c src/compass.c
FW_HDR := $(wildcard src/*.h)
AVR_CFLAGS := -mmcu=$(MCU) -DF_CPU=$(F_CPU) -DFN_PROTOCOL_VERSION=$(PROTOCOL_VERSION) \
	-std=gnu99 -Os -Wall -Wextra -ffunction-sections -fdata-sections -Wl,--gc-sections
# Tests only: TEST_HANG_AT_MS=N builds a firmware whose loop stalls N ms after reset.
ifneq ($(TEST_HANG_AT_MS),)
AVR_CFLAGS += -DFN_TEST_HANG_AT_MS=$(TEST_HANG_AT_MS)UL
endif
HOST_CFLAGS := -std=c99 -O2 -Wall -Wextra -DFN_PROTOCOL_VERSION=$(PROTOCOL_VERSION)
SIMAVR_CFLAGS := $(shell pkg-config --cflags simavr 2>/dev/null || echo -I/usr/include/simavr)
SIMAVR_LIBS := $(shell pkg-config --libs simavr 2>/dev/null || echo -lsimavr) -lelf -lutil -lm

.PHONY: firmware host harness all flash size clean

all: firmware host harness

firmware: $(BUILD)/fusionnav.hex

host: $(BUILD)/codec_cli

harness: $(BUILD)/simavr_harness

$(BUILD)/fusionnav.elf: $(FW_SRC) $(FW_HDR) Makefile
	@mkdir -p $(BUILD)
	$(AVR_CC) $(AVR_CFLAGS) -o $@ $(FW_SRC) -lm

$(BUILD)/fusionnav.hex: $(BUILD)/fusionnav.elf
	$(AVR_OBJCOPY) -O ihex -R .eeprom $< $@
	@$(AVR_SIZE) -A $< | awk '$$1==".text"||$$1==".data"{flash+=$$2} $$1==".data"||$$1==".bss"||$$1==".noinit"{ram+=$$2} \
		END{printf "firmware: %s  flash %d bytes (limit 65536)  static RAM %d bytes (limit 4096)\n", "$@", flash, ram}'

$(BUILD)/codec_cli: host/codec_cli.c src/protocol.c src/protocol.h Makefile
	@mkdir -p $(BUILD)
	$(HOST_CC) $(HOST_CFLAGS) -o $@ host/codec_cli.c src/protocol.c

$(BUILD)/simavr_harness: sim/harness.c src/board.h src/protocol.c src/protocol.h Makefile
	@mkdir -p $(BUILD)
	$(HOST_CC) -std=gnu99 -O2 -Wall $(SIMAVR_CFLAGS) -DFN_PROTOCOL_VERSION=$(PROTOCOL_VERSION) -o $@ sim/harness.c src/protocol.c $(SIMAVR_LIBS)

flash: $(BUILD)/fusionnav.hex
	avrdude -p m2560 -c wiring -P $(PORT) -b 115200 -D -U flash:w:$<:i

clean:
	rm -rf build
