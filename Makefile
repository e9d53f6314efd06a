# mplib — everything runs inside the project's own virtual environment (.venv).
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
STAMP   = $(VENV)/.installed-stamp
OUT    ?= out

.PHONY: demo test test-fast lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --disable-pip-version-check -e ".[dev]"
	touch $(STAMP)

## demo: the main job on the shipped defaults (trims of the default library, printed and drawn)
demo: $(STAMP)
	mkdir -p $(OUT)
	$(BIN)/mplib trims configs/trims/default.yaml --out $(OUT)/paper_car_mu055.h5 --png $(OUT)/trim_branches.png
	$(BIN)/mplib inspect $(OUT)/paper_car_mu055.h5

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

clean:
	rm -rf $(OUT) .pytest_cache .ruff_cache
