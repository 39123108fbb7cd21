# Each target creates the virtual environment first if it is missing.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: setup train test bench lint clean

STAMP := $(VENV)/.installed

# the stamp is written only after every install succeeded, and redone when pyproject changes
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e ".[dev,bench]"
	touch $(STAMP)

setup: $(STAMP)

train: $(STAMP)
	$(BIN)/python experiments/train.py

test: $(STAMP)
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/python experiments/bench_env.py | tee results/bench_env.jsonl
	$(BIN)/python experiments/bench_train.py | tee results/bench_train.jsonl

lint: $(STAMP)
	$(BIN)/ruff check giveway experiments tests
	$(BIN)/ruff format --check giveway experiments tests

clean:
	rm -rf $(VENV) outputs multirun runs
