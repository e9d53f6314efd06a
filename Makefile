# mplib — everything runs inside the project's own virtual environment (.venv).
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
STAMP   = $(VENV)/.installed-stamp
OUT    ?= out

LIBRARY = libraries/paper_car_mu055.h5
LIBRARY_DRY = libraries/paper_car_mu090.h5

.PHONY: demo test test-fast lint bench library clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --disable-pip-version-check -e ".[dev]"
	touch $(STAMP)

## demo: the main job on the shipped defaults: build the default library (trims, maneuvers), print and draw it
demo: $(STAMP)
	mkdir -p $(OUT)
	$(BIN)/mplib trims configs/trims/default.yaml --out $(OUT)/paper_car_mu055.h5 --png $(OUT)/trim_branches.png
	$(BIN)/mplib maneuvers configs/maneuvers/default.yaml --library $(OUT)/paper_car_mu055.h5 --png $(OUT)/maneuvers
	$(BIN)/mplib inspect $(OUT)/paper_car_mu055.h5

## library: rebuild the shipped libraries in libraries/, ice (default) and dry road (tests check they are reproducible)
library: $(STAMP)
	$(BIN)/mplib trims configs/trims/default.yaml --out $(LIBRARY)
	$(BIN)/mplib maneuvers configs/maneuvers/default.yaml --library $(LIBRARY)
	$(BIN)/mplib trims configs/trims/dry.yaml --out $(LIBRARY_DRY)
	$(BIN)/mplib maneuvers configs/maneuvers/dry.yaml --library $(LIBRARY_DRY)

## test: the whole test suite, slow end-to-end cases included (what CI runs)
test: $(STAMP)
	$(BIN)/pytest -q

## test-fast: skip the slow end-to-end cases
test-fast: $(STAMP)
	$(BIN)/pytest -q -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(STAMP)
	$(BIN)/python bench/bench_trims.py
	$(BIN)/python bench/bench_clothoid.py
	$(BIN)/python bench/bench_library.py

clean:
	rm -rf $(OUT) .pytest_cache .ruff_cache
