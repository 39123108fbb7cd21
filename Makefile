# Each target creates the virtual environment first if it is missing.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: setup run test bench lint clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e ".[dev,bench]"

setup: $(BIN)/python

run: $(BIN)/python
	$(BIN)/python experiments/rollout.py

test: $(BIN)/python
	$(BIN)/python -m pytest

bench: $(BIN)/python
	$(BIN)/python experiments/bench_env.py | tee results/bench_env.jsonl

lint: $(BIN)/python
	$(BIN)/ruff check giveway experiments tests
	$(BIN)/ruff format --check giveway experiments tests

clean:
	rm -rf $(VENV) outputs multirun
