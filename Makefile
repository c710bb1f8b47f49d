# Two commands do all the set-up on a fresh clone:
#   make demo   -- bootstrap .venv, run the oncoming scenario, write a bag and a plot
#   make test   -- bootstrap .venv, lint, and run the whole test suite
# Both are idempotent and work offline once .venv is installed.

SHELL := /bin/bash
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
OUT ?= out
# The first Python >= 3.10 on PATH, probed quietly (a pyenv shim of a version that is not
# selected prints "command not found" on stderr) and only once, when first needed
# (`make PYTHON=...` or PYTHON in the environment skips the probe).
PYTHON_PROBE := for p in python3.13 python3.12 python3.11 python3.10 python3; do \
	  if $$p -c 'import sys; sys.exit(sys.version_info < (3, 10))' >/dev/null 2>&1; \
	  then echo $$p; break; fi; done
ifeq ($(origin PYTHON),undefined)
PYTHON = $(eval PYTHON := $(shell $(PYTHON_PROBE)))$(PYTHON)
endif
PKGS := src/pcpg_msgs_py src/pcpg_planner src/pcpg_sim
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export PYTHONWARNINGS ?= ignore::DeprecationWarning

.PHONY: all venv demo test lint study clean bags

all: test

$(STAMP): requirements.txt constraints.txt $(foreach p,$(PKGS),$(p)/setup.py)
	@if [ -z "$(PYTHON)" ]; then echo "error: no Python >= 3.10 on PATH" >&2; exit 1; fi
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -r requirements.txt -c constraints.txt
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation $(foreach p,$(PKGS),-e $(p))
	@# ament_python's setup.cfg installs executables in lib/<pkg>/ (where ros2 run looks);
	@# link them into .venv/bin so a plain shell finds them too
	@for f in $(VENV)/lib/pcpg_*/*; do [ -f "$$f" ] && ln -sf "$$(realpath "$$f")" $(BIN)/; done; true
	@touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	@mkdir -p $(OUT)
	$(BIN)/pcpg demo --out $(OUT)

lint: $(STAMP)
	$(BIN)/ruff check src tests
	$(BIN)/mypy

test: $(STAMP) lint
	$(BIN)/python -m pytest -n 2 -q -m "not serial" tests
	$(BIN)/python -m pytest -q -m serial tests

# Re-record the golden runs of bags/ (after a deliberate behaviour change; prints what changed)
bags: $(STAMP)
	$(BIN)/python -m pcpg_sim.replay --regenerate-golden

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .ruff_cache .mypy_cache .hypothesis
