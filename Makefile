# make test: create .venv if missing, install the project with its test deps, run ruff, mypy,
# the import contracts and pytest. make demo: the paper's Scenario 3 on the built-in simulator
# (rv-sitl, one rv-companion per rover, the station's TUI), all on loopback.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: test lint typecheck pytest demo demo-headless clean bench

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[dev]'
	touch $(STAMP)

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/lint-imports

typecheck: $(STAMP)
	$(BIN)/mypy

# pytest exits 5 when it collects no test: that is not a failure of the suite. The fleet
# tests (tests/conftest.py) run after the rest, one at a time, with both cores to themselves.
pytest: $(STAMP)
	$(BIN)/python -m pytest -n 2 -m "not fleet" -q; rc=$$?; [ $$rc -eq 5 ] && rc=0; [ $$rc -eq 0 ] || exit $$rc; \
	$(BIN)/python -m pytest -m fleet -q --durations=25; rc=$$?; [ $$rc -eq 5 ] && rc=0; exit $$rc

test: lint typecheck pytest

demo: $(STAMP)
	$(BIN)/gcs-rv demo --scenario paper-3 --speedup 5

demo-headless: $(STAMP)
	$(BIN)/gcs-rv demo --scenario paper-3 --speedup 10 --headless

clean:
	rm -rf $(VENV) .mypy_cache .ruff_cache .pytest_cache .hypothesis
