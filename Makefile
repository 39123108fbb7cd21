# Each target creates the virtual environment first if it is missing.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: setup train test bench benchmark gallery demo lint clean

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
	$(BIN)/python experiments/bench_scene.py --compare bee0dcc | tee results/bench_scene.jsonl
	$(BIN)/python experiments/bench_scene.py --compare 086f608 --compare-geometry \
		--thickness-spread 0.2 | tee -a results/bench_scene.jsonl

benchmark: $(STAMP)  # every method through the one evaluation: results/table{1,2}.json, tables.md
	$(BIN)/python experiments/benchmark.py

gallery: $(STAMP)  # the behaviour scenarios and frequencies: results/behaviours/ (+ mappo once shipped)
	for p in prior brw rr; do $(BIN)/python experiments/behaviours.py policy=$$p scenario=all; done
	if [ -f checkpoints/giveway_mappo.pt ]; then \
	  $(BIN)/python experiments/behaviours.py policy=mappo scenario=all && \
	  $(BIN)/python experiments/behaviours.py stats.enabled=true "stats.policies=[mappo,prior,brw,rr]"; \
	else $(BIN)/python experiments/behaviours.py stats.enabled=true "stats.policies=[prior,brw,rr]"; fi

demo: $(STAMP)  # the shipped policy on the three gaps, and one episode drawn (no training)
	$(BIN)/python experiments/evaluate.py policy=mappo eval.trials=20
	$(BIN)/python experiments/behaviours.py policy=mappo scenario=A out_dir=outputs/demo

lint: $(STAMP)
	$(BIN)/ruff check giveway experiments tests
	$(BIN)/ruff format --check giveway experiments tests

clean:
	rm -rf $(VENV) outputs multirun runs
