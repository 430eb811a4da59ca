# Entry points: `make demo` (the shipped robot, minutes), `make test`, and `make reproduce` (the paper's whole
# pipeline from scratch, hours), `make results` (results/ from the runs' outputs); each creates .venv and installs
# on first use.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

# uv installs the pins that pip would, several times faster (it unpacks wheels in parallel into one shared cache);
# it is given the extra indexes pip is configured with, so a machine with local package mirrors uses them.
PIP_INDEXES := $(shell $(PYTHON) -m pip config get global.extra-index-url 2>/dev/null)
UV := $(VENV)/bin/uv
UV_INSTALL = $(UV) pip install -q --python $(PY) --index-strategy unsafe-best-match \
	$(addprefix --index ,$(PIP_INDEXES))

# uv writes no compiled files; Python writes each module's on its first import, unless the environment turns that
# off, which would make every test process compile the stack anew.
export PYTHONDONTWRITEBYTECODE =

.PHONY: demo test lint format reproduce results bench distributed

$(UV):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q uv==0.13.15

$(STAMP): pyproject.toml | $(UV)
	$(UV_INSTALL) -e '.[test]'
	touch $(STAMP)

# Ray and hydra's submitit launcher, for collector.backend=ray and hydra/launcher=submitit_* (and their tests)
distributed: $(STAMP)
	$(UV_INSTALL) -e '.[test,distributed]'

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
