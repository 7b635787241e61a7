# Two commands do all the set-up: `make run` and `make test`.
# torch is installed first and exactly (2.13.0, the CPU build); everything else comes from pyproject.toml.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.uwmarl-installed
TORCH  := torch==2.13.0

.PHONY: install run test test-slow lint bench figures clean

install: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet $(TORCH)
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# The main job: the fusion pipeline (train the tracking-site localizer, train MASAC, evaluate the
# fused policy). Pass overrides with ARGS, e.g. `make run ARGS=profile=quick`.
run: $(STAMP)
	$(VENV)/bin/uwmarl-pipeline $(ARGS)

# The fast suite, one pytest-xdist worker per core of the 2-core CI machine (TEST_WORKERS=0: one process).
TEST_WORKERS ?= 2
test: $(STAMP)
	$(PY) -m pytest -q -m "not slow" -n $(TEST_WORKERS)

test-slow: $(STAMP)
	$(PY) -m pytest -q -m slow

lint: $(STAMP)
	$(VENV)/bin/ruff check .

bench: $(STAMP)
	$(PY) -m pip install --quiet -e '.[bench]'
	$(PY) benchmarks/bench_efield.py --threads 1
	$(PY) benchmarks/bench_env.py --localizer
	$(PY) benchmarks/bench_localizer.py --threads 1
	$(PY) benchmarks/bench_train.py

# README's figures, drawn again from run folders into docs/figures/ (uwmarl/cli/figures.py). Each
# input is a run folder or a folder of them (its newest run is used); a missing one is skipped,
# e.g. `make figures TRAIN_RUNS=outputs/multirun/train/<time> SUITE_RUN=outputs/eval/<time>`;
# ALGO_EPOCHS=N draws the algorithm comparison (ALGO_RUNS) over every run's first N epochs.
FIG_OUT       ?= docs/figures
PIPELINE_RUN  ?= outputs/pipeline
TRAIN_RUNS    ?= outputs/multirun/train
ALGO_RUNS     ?= outputs/multirun/train
SUITE_RUN     ?= outputs/eval
HEURISTIC_RUN ?= outputs/eval
LOC_RUNS      ?= outputs/multirun/localize
FIELD_RUN     ?= outputs/field
ALGO_EPOCHS   ?=

figures: $(STAMP)
	$(PY) -m uwmarl.cli.figures "FIG_OUT=$(FIG_OUT)" "PIPELINE_RUN=$(PIPELINE_RUN)" \
	    "TRAIN_RUNS=$(TRAIN_RUNS)" "ALGO_RUNS=$(ALGO_RUNS)" "SUITE_RUN=$(SUITE_RUN)" "HEURISTIC_RUN=$(HEURISTIC_RUN)" \
	    "LOC_RUNS=$(LOC_RUNS)" "FIELD_RUN=$(FIELD_RUN)" "ALGO_EPOCHS=$(ALGO_EPOCHS)"

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
