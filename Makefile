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

.PHONY: help setup demo test lint typecheck unit bench bench-accuracy schema console clean

help:
	@echo "make demo    run the demo mission (sets itself up)"
	@echo "make test    lint, types, contracts and all tests (sets itself up)"
	@echo "make bench   benchmarks: delay estimation against SNR and its throughput, fusion speed"
	@echo "make bench-accuracy  localisation accuracy over the scenario suite, per sensor model"
	@echo "make schema  regenerate shared-schema/ from the backend's models"
	@echo "make console build the operator console (Node.js): the station serves it at /"

$(SYNCED): backend/pyproject.toml backend/uv.lock
	@$(UV) --version >/dev/null 2>&1 || $(PYTHON) -m pip install --quiet --disable-pip-version-check uv
	cd backend && $(UV) sync --frozen --all-extras --python $(PYTHON) --quiet
	@touch $@

setup: $(SYNCED)

demo: setup
	$(EARSHOT) demo --db var/demo.db

lint: setup
	cd backend && $(UV) run --frozen ruff check src ../tests ../bench
	cd backend && $(UV) run --frozen ruff format --check src ../tests ../bench

typecheck: setup
	cd backend && $(UV) run --frozen mypy src

unit: setup
	cd backend && $(UV) run --frozen pytest -q

test: lint typecheck unit

bench: setup
	@command -v espeak-ng >/dev/null || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null && \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq espeak-ng >/dev/null; } || \
		echo "espeak-ng unavailable: the speech curve falls back to the synthetic voice"
	cd backend && $(UV) run --frozen python ../bench/bench_delay.py --out ../bench/out
	cd backend && $(UV) run --frozen python ../bench/bench_fusion.py
	cd backend && $(UV) run --frozen python ../bench/bench_store.py
	cd backend && $(UV) run --frozen python ../bench/bench_station.py

bench-accuracy: setup
	cd backend && $(UV) run --frozen python ../bench/bench_accuracy.py

schema: setup
	$(EARSHOT) schema --write

console:
	@command -v npm >/dev/null || { echo "make console needs Node.js and npm (https://nodejs.org)"; exit 2; }
	cd frontend && npm ci && npm run build

clean:
	rm -rf $(VENV) bench/out
