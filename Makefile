# Two commands do all the set-up on a fresh machine with Python >= 3.11 and make:
#   make paper   - create .venv, install, reproduce the paper's simulations and write the report
#   make test    - create .venv with the dev tools, run lint, type check and tests
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
OUT ?= paper-out

.PHONY: paper test lint typecheck unit suite bench mutants clean clean-jit

$(BIN)/activate:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/activate
	$(BIN)/python -m pip install -q -e .
	touch $@

$(VENV)/.dev: pyproject.toml $(VENV)/.installed
	$(BIN)/python -m pip install -q -e '.[dev]'
	touch $@

paper: $(VENV)/.installed
	$(BIN)/hexavoid paper --out $(OUT)

lint: $(VENV)/.dev
	$(BIN)/ruff check src tests
	$(BIN)/ruff format --check src tests

typecheck: $(VENV)/.dev
	$(BIN)/mypy

unit: $(VENV)/.dev
	$(BIN)/pytest -m "not slow"

suite: $(VENV)/.dev
	$(BIN)/pytest

test: lint typecheck suite

bench: $(VENV)/.installed
	$(BIN)/hexavoid bench

# The mutation check (tools/mutants.py; not part of test): each mutant of tools/mutants.toml
# in a temporary copy, compiled cold, under the whole suite. Tens of minutes; e.g.
# make mutants MUTANTS_ARGS="--only prop-prune-at-t_a --json mutants.json"
MUTANTS_ARGS ?=
mutants: $(VENV)/.dev
	$(BIN)/python tools/mutants.py -j 2 --baseline $(MUTANTS_ARGS)

# frees the disk the compiled kernels take (no stale kernel can load: hexavoid keys numba's
# cache on the sources' fingerprint, hexavoid/jit.py)
clean-jit:
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete
	find src -type d -name 'kernels-*' -prune -exec rm -rf {} +

clean: clean-jit
	rm -rf $(VENV) $(OUT) .pytest_cache .mypy_cache .ruff_cache
