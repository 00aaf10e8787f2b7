# The two commands a new user types: `make demo` and `make test`. Both set themselves up.
SHELL := /bin/bash
.DEFAULT_GOAL := help
export UV_PYTHON_DOWNLOADS := never
export UV_PROJECT_ENVIRONMENT := $(CURDIR)/backend/.venv
PYTHON ?= python3
UV := $(PYTHON) -m uv
VENV := backend/.venv
SYNCED := $(VENV)/.synced
EARSHOT := $(VENV)/bin/earshot
NODE_SYNCED := frontend/node_modules/.synced
CONSOLE_BUILT := frontend/dist/index.html
CONSOLE_SOURCES := $(shell find frontend/src frontend/index.html frontend/vite.config.ts \
	shared-schema/parameters.schema.json -type f 2>/dev/null)

.PHONY: help setup demo test lint typecheck unit console-check e2e chromium portaudio espeak bench \
	bench-accuracy bench-accuracy-speech bench-accuracy-moving schema console clean

help:
	@echo "make demo    run the demo mission (sets itself up)"
	@echo "make test    lint, types, contracts and all tests (sets itself up)"
	@echo "make bench   benchmarks: delay estimation, fusion, store, station latency, console drawing"
	@echo "make bench-accuracy  localisation accuracy over the scenario suite, per sensor model"
	@echo "make bench-accuracy-speech  the same with every voice saying real speech (espeak-ng)"
	@echo "make bench-accuracy-moving  the random rooms with robots that make their own noise and listen on drives"
	@echo "make schema  regenerate shared-schema/ from the backend's models"
	@echo "make console build the operator console (Node.js): the station serves it at /"
	@echo "make e2e     the console's browser tests (Chromium) against a live demo station"

# Bytecode compiled once at install: where Python may not write it (PYTHONDONTWRITEBYTECODE),
# every process (each test's station, the CLI) would compile numpy, scipy and numba again.
$(SYNCED): backend/pyproject.toml backend/uv.lock
	@$(UV) --version >/dev/null 2>&1 || $(PYTHON) -m pip install --quiet --disable-pip-version-check uv
	cd backend && $(UV) sync --frozen --all-extras --compile-bytecode --python $(PYTHON) --quiet
	@touch $@

setup: $(SYNCED)

$(NODE_SYNCED): frontend/package.json frontend/package-lock.json
	@command -v npm >/dev/null || { echo "the console needs Node.js 20+ and npm (https://nodejs.org)"; exit 2; }
	cd frontend && npm ci --no-audit --no-fund --loglevel=error
	@touch $@

$(CONSOLE_BUILT): $(NODE_SYNCED) $(CONSOLE_SOURCES)
	cd frontend && npm run --silent build -- --logLevel warn

console: $(CONSOLE_BUILT)

demo: setup console
	$(EARSHOT) demo --db var/demo.db

lint: setup
	cd backend && $(UV) run --frozen ruff check src ../tests ../bench ../frontend/tests/e2e
	cd backend && $(UV) run --frozen ruff format --check src ../tests ../bench ../frontend/tests/e2e

typecheck: setup
	cd backend && $(UV) run --frozen mypy src

# The tests run side by side, one worker per core (pytest-xdist): most of their time is
# subprocesses and servers started and waited for.
unit: setup portaudio
	cd backend && $(UV) run --frozen pytest -q -n auto

# The console: its generated types are current, ESLint, tsc (strict), Vitest.
console-check: $(NODE_SYNCED)
	cd frontend && npm run --silent types:check
	cd frontend && npm run --silent lint
	cd frontend && npm run --silent typecheck
	cd frontend && npm run --silent test

# Debian's Chromium for the browser tests (Playwright's own download is not used).
# `earshot listen` captures through PortAudio; its tests feed it from a virtual ALSA input.
portaudio:
	@ldconfig -p | grep -q libportaudio.so.2 || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null && \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libportaudio2 >/dev/null; } || \
		{ echo "live capture needs PortAudio (apt-get install libportaudio2)"; exit 2; }

chromium:
	@command -v chromium >/dev/null || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null && \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; } || \
		{ echo "the browser tests need Chromium at /usr/bin/chromium (apt-get install chromium)"; exit 2; }

e2e: setup console chromium
	cd frontend && npx playwright test

test: lint typecheck unit console-check e2e

espeak:
	@command -v espeak-ng >/dev/null || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null && \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq espeak-ng >/dev/null; } || \
		echo "espeak-ng unavailable: the speech curve falls back to the synthetic voice"

bench: setup console chromium espeak
	cd backend && $(UV) run --frozen python ../bench/bench_delay.py --out ../bench/out
	cd backend && $(UV) run --frozen python ../bench/bench_fusion.py
	cd backend && $(UV) run --frozen python ../bench/bench_store.py
	cd backend && $(UV) run --frozen python ../bench/bench_station.py
	cd frontend && npx playwright test tests/e2e/perf.spec.ts --reporter=line

bench-accuracy: setup
	cd backend && $(UV) run --frozen python ../bench/bench_accuracy.py --held-out 12 --random-rooms 100

bench-accuracy-speech: setup espeak
	cd backend && $(UV) run --frozen python ../bench/bench_accuracy.py --held-out 12 --random-rooms 100 \
		--models log-odds --real-speech

bench-accuracy-moving: setup
	cd backend && $(UV) run --frozen python ../bench/bench_accuracy.py --random-rooms 100 \
		--models log-odds --moving-robots

schema: setup
	$(EARSHOT) schema --write

clean:
	rm -rf $(VENV) bench/out
