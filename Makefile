# The two quick-start commands: `make demo` and `make test` (each sets up .venv first).
# `make setup` installs the core and the test tools (what the tests need, 1.2 GB installed);
# `make setup-all` adds the optional extras: torch (CPU build), Ray and MuJoCo Warp (2.6 GB).
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
STAMP_ALL := $(VENV)/.installed-all
# Test processes: pytest-xdist, one per core (`make test WORKERS=1` for one process).
WORKERS ?= auto

.PHONY: setup setup-all demo test lint bench clean

$(STAMP): pyproject.toml requirements-dev.txt
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements-dev.txt
	$(PY) -m pip install --quiet --no-deps -e .
	touch $(STAMP)

$(STAMP_ALL): $(STAMP) requirements-nn.txt requirements-ray.txt requirements-gpu.txt
	$(PY) -m pip install --quiet -r requirements-nn.txt
	$(PY) -m pip install --quiet -r requirements-ray.txt
	$(PY) -m pip install --quiet -r requirements-gpu.txt
	touch $(STAMP_ALL)

setup: $(STAMP)

setup-all: $(STAMP_ALL)

demo: setup
	$(VENV)/bin/grasplens demo --out demo-out

test: setup
	$(PY) -m pytest -q -n $(WORKERS)

lint: setup
	$(VENV)/bin/ruff check src tests bench
	$(VENV)/bin/ruff format --check src tests bench
	$(VENV)/bin/lint-imports
	$(VENV)/bin/mypy

bench: setup
	$(PY) bench/sim_throughput.py

clean:
	rm -rf $(VENV) demo-out
