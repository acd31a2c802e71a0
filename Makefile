# windscout: `make run` and `make test` bootstrap a local .venv from a fresh clone, idempotently.
# Every step says what it does before it starts (pip runs --quiet: its own output would bury
# them); once the venv is installed, a second run goes straight to its job.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
MAVSDK_STAMP := $(VENV)/.installed-mavsdk
# pytest-xdist workers for `make test`: a worker per core (the cores this process may use)
WORKERS ?= $(shell nproc 2>/dev/null || getconf _NPROCESSORS_ONLN 2>/dev/null || echo 2)

# `make test-deep`: the deep-RL extra (sb3-contrib, torch) in its own venv, kept apart from
# .venv (torch is large). TORCH_PIP says where torch comes from: the default takes the CPU
# build where pip finds one locally; elsewhere point it at PyTorch's CPU wheel index, e.g.
# make test-deep TORCH_PIP="torch --index-url <PyTorch's CPU index>".
DEEP_VENV := .venv-deep
TORCH_PIP ?= torch==2.13.0

.PHONY: run test test-deep lint demo bench clean mavsdk

$(STAMP): pyproject.toml
	@if test -x $(BIN)/python; then echo "make: updating $(VENV) (pyproject.toml is newer than its install, or that did not finish)"; \
	else echo "make: creating the virtual environment $(VENV) ($(PYTHON) -m venv)"; \
	$(PYTHON) -m venv $(VENV); fi
	@echo "make: upgrading pip in $(VENV)"
	@$(BIN)/python -m pip install --quiet --upgrade pip
	@echo "make: installing windscout and its test extra into $(VENV) (pip install -e '.[test]'; a few minutes the first time)"
	@$(BIN)/python -m pip install --quiet -e '.[test]'
	@touch $(STAMP)

# The mavsdk extra (MAVSDK's mission importers, a compiled library in the wheel): the mission
# tests load every written .plan and .waypoints with it, so `make test` brings it in.
$(MAVSDK_STAMP): $(STAMP)
	@echo "make: installing the mavsdk extra into $(VENV) (pip install -e '.[mavsdk]': MAVSDK's mission importers, for the mission tests)"
	@$(BIN)/python -m pip install --quiet -e '.[mavsdk]'
	@touch $(MAVSDK_STAMP)

mavsdk: $(MAVSDK_STAMP)

run: $(STAMP)
	@echo "make: running reproduce --quick → runs/reproduce-quick"
	@$(BIN)/windscout reproduce --quick --out runs/reproduce-quick

test: $(STAMP) $(MAVSDK_STAMP)
	@echo "make: running the linter (ruff check src tests benchmarks examples)"
	@$(BIN)/ruff check src tests benchmarks examples
	@echo "make: running the tests on $(WORKERS) workers (pytest -n $(WORKERS); WORKERS=N to change)"
	@$(BIN)/python -m pytest -n $(WORKERS) --dist worksteal

test-deep:
	@if ! test -x $(DEEP_VENV)/bin/python; then \
	echo "make: creating the virtual environment $(DEEP_VENV) ($(PYTHON) -m venv)"; \
	$(PYTHON) -m venv $(DEEP_VENV); fi
	@echo "make: upgrading pip in $(DEEP_VENV)"
	@$(DEEP_VENV)/bin/python -m pip install --quiet --upgrade pip
	@echo "make: installing $(TORCH_PIP) into $(DEEP_VENV) (large: minutes the first time)"
	@$(DEEP_VENV)/bin/python -m pip install --quiet $(TORCH_PIP)
	@echo "make: installing windscout and its deep and test extras into $(DEEP_VENV)"
	@$(DEEP_VENV)/bin/python -m pip install --quiet -e '.[deep,test]'
	@echo "make: running the deep tests (pytest -m deep)"
	@$(DEEP_VENV)/bin/python -m pytest -m deep
	@echo "make: running examples/train_maskable_ppo.py --steps 2048"
	@$(DEEP_VENV)/bin/python examples/train_maskable_ppo.py --steps 2048

lint: $(STAMP)
	@echo "make: running the linter (ruff check src tests benchmarks examples)"
	@$(BIN)/ruff check src tests benchmarks examples

demo: $(STAMP)
	@echo "make: running demo → runs/demo"
	@$(BIN)/windscout demo --out runs/demo

bench: $(STAMP)
	@echo "make: running the benchmarks (benchmarks/bench_all.py)"
	@$(BIN)/python benchmarks/bench_all.py

clean:
	rm -rf $(VENV) $(DEEP_VENV) runs .pytest_cache
