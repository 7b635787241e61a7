# Two commands do all the set-up: `make run` and `make test`.
# torch is installed first and exactly (2.13.0, the CPU build); everything else comes from pyproject.toml.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.uwmarl-installed
TORCH  := torch==2.13.0

.PHONY: install run test test-slow lint bench clean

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

test: $(STAMP)
	$(PY) -m pytest -q -m "not slow"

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

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
