# Entry points: `make demo` (the shipped robot, minutes), `make test`, and `make reproduce` (the paper's whole
# pipeline from scratch, hours), `make results` (results/ from the runs' outputs); each creates .venv and installs
# on first use.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test lint format reproduce results bench

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(PY) recipes/demo.py

reproduce: $(STAMP)
	$(PY) recipes/reproduce_paper.py

results: $(STAMP)
	$(PY) recipes/report_results.py

# The suite on one process a core, up to 4 (pytest-xdist, an idle one taking tests from a busy one), each at 1 torch
# thread: two processes at torch's default threads would slow each other's training steps several times over.
test: $(STAMP)
	OMP_NUM_THREADS=1 $(PY) -m pytest -q -n auto --maxprocesses 4 --dist worksteal tests

# ruff at line length 120 (pyproject.toml): `make lint` checks the format and the lint rules, `make format` fixes them.
lint: $(STAMP)
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/ruff check .

format: $(STAMP)
	$(VENV)/bin/ruff format .
	$(VENV)/bin/ruff check --fix .

bench: $(STAMP)
	$(PY) bench/env_speed.py
