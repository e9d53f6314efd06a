# mplib — everything runs inside the project's own virtual environment (.venv).
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
STAMP   = $(VENV)/.installed-stamp
OUT    ?= out

LIBRARY = libraries/paper_car_mu055.h5
LIBRARY_DRY = libraries/paper_car_mu090.h5

.PHONY: demo pipeline scenarios test test-fast lint bench library clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --disable-pip-version-check -e ".[dev,commonroad,cluster]"
	touch $(STAMP)

## demo: the main job on the shipped defaults, as a user runs it: an editable copy of the
## examples (mplib init), then the DP of corner_drift, its plan and its closed-loop run,
## with pictures, all in $(OUT)/demo
DEMO = $(OUT)/demo
MPLIB = $(abspath $(BIN))/mplib
demo: $(STAMP)
	rm -rf $(DEMO)
	$(MPLIB) init $(DEMO)
	cd $(DEMO) && $(MPLIB) solve-dp configs/scenarios/corner_drift.yaml
	cd $(DEMO) && $(MPLIB) plan configs/scenarios/corner_drift.yaml --png corner_drift_plan.png
	cd $(DEMO) && $(MPLIB) simulate configs/scenarios/corner_drift.yaml --out corner_drift_run.h5 --png corner_drift

## pipeline: the whole toolchain from the vehicle configs: trims, maneuvers, DP, simulation
pipeline: $(STAMP)
	mkdir -p $(OUT)
	$(BIN)/mplib trims configs/trims/default.yaml --out $(OUT)/built_mu055.h5 --force --png $(OUT)/trim_branches.png
	$(BIN)/mplib maneuvers configs/maneuvers/default.yaml --library $(OUT)/built_mu055.h5 --png $(OUT)/maneuvers
	$(BIN)/mplib solve-dp configs/scenarios/corner_drift.yaml --library $(OUT)/built_mu055.h5
	$(BIN)/mplib simulate configs/scenarios/corner_drift.yaml --library $(OUT)/built_mu055.h5 --png $(OUT)/corner_drift_built

## scenarios: solve and simulate every shipped scenario (ice and dry) on copies of the shipped
## libraries, pictures and run files in $(OUT)/runs; fails on the first scenario that misses its
## `expect:` (mplib simulate exit 4) or whose start cannot reach the target (solve-dp exit 3);
## then the overlays of Fig. 8 (the three lane changes) and Fig. 9 (attentive and distracted)
SCENARIOS_ICE = corner_drift lane_change_120 lane_change_140 lane_change_160 double_lane_change semi_attentive semi_distracted ice_mismatch_braking
SCENARIOS_DRY = dry_road
scenarios: $(STAMP)
	mkdir -p $(OUT)/runs
	cp $(LIBRARY) $(OUT)/runs/ice.h5
	cp $(LIBRARY_DRY) $(OUT)/runs/dry.h5
	set -e; for s in $(SCENARIOS_ICE:%=ice/%) $(SCENARIOS_DRY:%=dry/%); do \
	  lib=$(OUT)/runs/$${s%%/*}.h5; name=$${s#*/}; \
	  $(BIN)/mplib solve-dp configs/scenarios/$$name.yaml --library $$lib; \
	  $(BIN)/mplib simulate configs/scenarios/$$name.yaml --library $$lib \
	    --out $(OUT)/runs/$$name.h5 --png $(OUT)/runs; \
	done
	$(BIN)/mplib plot $(OUT)/runs/lane_change_120.h5 $(OUT)/runs/lane_change_140.h5 \
	  $(OUT)/runs/lane_change_160.h5 --png $(OUT)/runs
	$(BIN)/mplib plot $(OUT)/runs/semi_attentive.h5 $(OUT)/runs/semi_distracted.h5 --png $(OUT)/runs

## library: rebuild the shipped libraries (built in $(OUT)/library, then copied over the
## package data: mplib itself never writes shipped files; tests check they are reproducible)
library: $(STAMP)
	mkdir -p $(OUT)/library
	$(BIN)/mplib trims configs/trims/default.yaml --out $(OUT)/library/paper_car_mu055.h5 --force
	$(BIN)/mplib maneuvers configs/maneuvers/default.yaml --library $(OUT)/library/paper_car_mu055.h5
	$(BIN)/mplib trims configs/trims/dry.yaml --out $(OUT)/library/paper_car_mu090.h5 --force
	$(BIN)/mplib maneuvers configs/maneuvers/dry.yaml --library $(OUT)/library/paper_car_mu090.h5
	cp $(OUT)/library/paper_car_mu055.h5 $(LIBRARY)
	cp $(OUT)/library/paper_car_mu090.h5 $(LIBRARY_DRY)

## test: the whole test suite, slow end-to-end cases included (what CI runs)
test: $(STAMP)
	$(BIN)/pytest -q

## test-fast: skip the slow end-to-end cases
test-fast: $(STAMP)
	$(BIN)/pytest -q -m "not slow"

## lint: ruff; import-linter's contracts (the layers, adapters at the edge); mypy over mplib/
## (all three configured in pyproject.toml)
lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/lint-imports
	$(BIN)/mypy

bench: $(STAMP)
	$(BIN)/python bench/bench_trims.py
	$(BIN)/python bench/bench_clothoid.py
	$(BIN)/python bench/bench_library.py
	$(BIN)/python bench/bench_planning.py
	$(BIN)/python bench/bench_mpc.py

clean:
	rm -rf $(OUT) .pytest_cache .ruff_cache .mypy_cache .import_linter_cache
