# Two commands do everything on a fresh machine:
#   make demo   set up, then open the door in simulation (headless) and report
#   make test   set up, type-check adl_exec/ (mypy, [tool.mypy] in pyproject.toml), then run the
#               test suite (slow tests excluded; `make test-all` runs them)
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SEED ?= 1

.PHONY: setup demo test test-all lint bench clean

$(STAMP): pyproject.toml scripts/setup.sh
	VENV=$(VENV) bash scripts/setup.sh

setup: $(STAMP)

demo: $(STAMP)
	$(BIN)/adl-exec run "open the door" --seed $(SEED)

test: $(STAMP)
	$(BIN)/mypy
	$(BIN)/python -m pytest -m "not slow" -q -n auto

test-all: $(STAMP)
	$(BIN)/python -m pytest -q -n auto

lint: $(STAMP)
	$(BIN)/ruff check adl_exec skills tests benchmarks
	$(BIN)/mypy

bench: $(STAMP)
	$(BIN)/python benchmarks/door_seeds.py --seeds 100-149

clean:
	rm -rf $(VENV) build *.egg-info
