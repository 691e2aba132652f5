# HAND pipeline. `make demo` runs the main job, `make test` the tests. Both bootstrap .venv.
SHELL := /bin/bash
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
HAND := $(BIN)/hand
EXTRAS ?= all,test
STORE ?= .hand/store
# `make benchmark`'s affordances half: a store of its own, since a store pretrains on one play set (its
# snapshot, `hand playset`), and the kitchen half's comes first
AFF_STORE ?= $(STORE)-affordances
# Empty: `hand` finds the project's config as a bare `hand` does (hand.toml, else configs/demo.toml;
# `hand --help`), so make and the commands typed by hand agree. CONFIG=FILE picks another.
CONFIG ?=
HANDC = $(HAND) --store $(STORE) $(if $(CONFIG),--config $(CONFIG))
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl

.PHONY: all install test demo benchmark bench smoke reprocess status clean-store help results check-readme \
        ingest groundtruth point track segment paths embed touch index retrieve pretrain tokens finetune evaluate reports

all: $(VENV)/.installed ## incremental rebuild of every stage (a no-op when nothing changed)
	@$(HANDC) run

help: ## list targets
	@grep -E '^[a-z_-]+:.*## ' $(MAKEFILE_LIST) | sed 's/:.*## /\t/'

$(VENV)/.installed: pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --disable-pip-version-check --upgrade pip 2>&1 | grep -v "^WARNING: Location" || true
	# The CPU build of torch first: a plain requirement would pull a CUDA build.
	$(BIN)/pip install -q torch==2.13.0 2>&1 | grep -v "^WARNING: Location" || true
	$(BIN)/pip install -q -e '.[$(EXTRAS)]' 2>&1 | grep -v "^WARNING: Location" || true
	$(BIN)/python -c "import torch, mujoco, rerun, mcap, rosbags, cv2, numba, safetensors"
	touch $@

install: $(VENV)/.installed ## create .venv with every extra

test: $(VENV)/.installed ## run the tests
	$(BIN)/python -m pytest

demo: $(VENV)/.installed ## the main job: world -> play logs -> all stages -> tables
	$(HANDC) demo

benchmark: $(VENV)/.installed ## the policy benchmarks on test seeds: the kitchen (configs/benchmark.toml) and the affordances world (configs/benchmark_affordances.toml), JSON in reports/benchmark*/
	$(HAND) --store $(STORE) --config configs/benchmark.toml demo --out reports/benchmark
	$(HAND) --store $(STORE) --config configs/benchmark.toml report policy --json --out reports/benchmark > reports/benchmark/policy_table.json
	$(HAND) --store $(AFF_STORE) --config configs/benchmark_affordances.toml demo --out reports/benchmark_affordances
	$(HAND) --store $(AFF_STORE) --config configs/benchmark_affordances.toml report policy --json --out reports/benchmark_affordances > reports/benchmark_affordances/policy_table.json

smoke: $(VENV)/.installed ## the real CLI end to end at toy sizes
	$(HAND) --store .hand/smoke --config configs/smoke.toml demo

bench: $(VENV)/.installed ## benchmarks: project vs baseline, printed as ratios, each into bench/bench_NAME.out
	@failed=""; for b in bench/bench_*.py; do echo "== $$b"; start=$$SECONDS; \
	  $(BIN)/python $$b 2>&1 | tee $${b%.py}.out; rc=$${PIPESTATUS[0]}; \
	  echo "== $$b: exit $$rc, $$((SECONDS - start)) s"; [ $$rc -eq 0 ] || failed="$$failed $$b"; done; \
	if [ -n "$$failed" ]; then echo "make bench: failed:$$failed"; exit 1; fi; echo "make bench: all ran"

reprocess: $(VENV)/.installed ## for cron: process raw logs that appeared since the last run
	$(HANDC) watch --once

status: $(VENV)/.installed ## per stage and log: done, stale, failed or pending
	@$(HANDC) status

# One target per stage; each runs that stage and whatever it needs.
ingest groundtruth point track segment paths embed touch index retrieve pretrain tokens finetune evaluate: $(VENV)/.installed
	@$(HANDC) run $@

reports: $(VENV)/.installed ## retrieval, tracking and policy tables
	@$(HANDC) run report_tracking report_retrieval report_policy

results: $(VENV)/.installed ## re-render each docs/results/NAME_REPORT.md from the JSON beside it
	@for j in docs/results/*_*.json; do r=$${j##*_}; r=$${r%.json}; \
	  $(HAND) report $$r --from $$j > $${j%.json}.md || exit 1; echo "$${j%.json}.md"; done

check-readme: $(VENV)/.installed ## run the README's quick commands (marked <!-- check -->) against the store
	$(BIN)/python docs/check_readme.py

clean-store: ## delete the demo store and the affordances benchmark's (AFF_STORE; raw logs stay)
	rm -rf $(STORE) $(AFF_STORE)
