# FusionNav: `make run` and `make test` are the only two commands a fresh machine needs.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup run test bench evaluate lint clean

setup: $(STAMP)

# Re-install when the project's metadata changes; otherwise setup is a no-op.
$(STAMP): pyproject.toml
	@if [ "$$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1 && ! ldconfig -p | grep -q libEGL.so.1; then \
		echo "installing Qt's system libraries (libegl1, libxkbcommon0, libgl1, libfontconfig1, libdbus-1-3)"; \
		(apt-get install -y -qq libegl1 libxkbcommon0 libgl1 libfontconfig1 libdbus-1-3 >/dev/null 2>&1 || \
		 (apt-get update -qq >/dev/null && apt-get install -y -qq libegl1 libxkbcommon0 libgl1 libfontconfig1 libdbus-1-3 >/dev/null)); \
	fi
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test,cluster,dev]'
	@touch $(STAMP)

run: setup
	$(VENV)/bin/fusionnav

test: setup
	QT_QPA_PLATFORM=offscreen $(PY) -m pytest -q

bench: setup
	QT_QPA_PLATFORM=offscreen $(PY) -m benchmarks

evaluate: setup
	QT_QPA_PLATFORM=offscreen $(PY) -m evaluation --out docs

lint: setup
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) build *.egg-info
