# FusionNav: `make run` and `make test` are the only two commands a fresh machine needs.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# What Qt 6 needs from the system: offscreen rendering (EGL, GL, fonts) and the X11 plugin.
QT_SYSTEM_PACKAGES := libegl1 libgl1 libxkbcommon0 libxkbcommon-x11-0 libfontconfig1 libdbus-1-3 \
	libxcb-cursor0 libxcb-icccm4 libxcb-image0 libxcb-keysyms1 libxcb-randr0 libxcb-render-util0 \
	libxcb-shape0 libxcb-xinerama0
# What the reference firmware needs (hardware/firmware/): the AVR toolchain and simavr for its tests.
FIRMWARE_SYSTEM_PACKAGES := gcc-avr binutils-avr avr-libc simavr libsimavr-dev libelf-dev pkg-config

.PHONY: setup run test bench evaluate lint clean firmware

setup: $(STAMP)

# Re-install when the project's metadata changes; otherwise setup is a no-op.
$(STAMP): pyproject.toml Makefile
	@if [ "$$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then \
		missing=""; for p in $(QT_SYSTEM_PACKAGES) $(FIRMWARE_SYSTEM_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
		if [ -n "$$missing" ]; then \
			echo "installing system packages (Qt, AVR firmware tools):$$missing"; \
			apt-get install -y -qq $$missing >/dev/null 2>&1 || \
			(apt-get update -qq >/dev/null && apt-get install -y -qq $$missing >/dev/null); \
		fi; \
	fi
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test,cluster,dev]'
	$(PY) -m sim.warmup
	@touch $(STAMP)

run: setup
	$(VENV)/bin/fusionnav

test: setup
	QT_QPA_PLATFORM=offscreen $(PY) -m pytest -q

bench: setup
	QT_QPA_PLATFORM=offscreen $(PY) -m benchmarks

evaluate: setup
	QT_QPA_PLATFORM=offscreen $(PY) -m evaluation --out docs

# The reference firmware's .hex: hardware/firmware/build/v2/fusionnav.hex (docs/firmware.md: flashing).
# Needs only the AVR toolchain (installed here when missing), not the Python environment.
firmware:
	@if [ "$$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then \
		missing=""; for p in $(FIRMWARE_SYSTEM_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
		if [ -n "$$missing" ]; then \
			echo "installing the AVR firmware tools:$$missing"; \
			apt-get install -y -qq $$missing >/dev/null 2>&1 || \
			(apt-get update -qq >/dev/null && apt-get install -y -qq $$missing >/dev/null); \
		fi; \
	fi
	$(MAKE) -C hardware/firmware firmware

lint: setup
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) build *.egg-info
