# Set-up and the two jobs of the README. Each target builds its own virtual environment.
# PyTorch is pinned to a CPU build here only; override with e.g.
#   make test TORCH_SPEC="torch==2.13.0 --index-url https://download.pytorch.org/whl/cu126"
PYTHON ?= python3
VENV ?= .venv
TORCH_SPEC ?= torch==2.13.0
PY := $(VENV)/bin/python
PIP := $(PY) -m pip

.PHONY: main test lint docs bench clean

$(VENV)/.installed: pyproject.toml Makefile
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip
	$(PIP) install --quiet $(TORCH_SPEC)
	$(PIP) install --quiet -e ".[all]"
	touch $@

## main: the main job (see README)
main: $(VENV)/.installed
	$(PY) examples/bandit_over_advisors.py --episodes 20 --seed 0

## test: lint, then the test suite with doctests
test: $(VENV)/.installed
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(PY) -m pytest -q

docs: $(VENV)/.installed
	$(VENV)/bin/mkdocs build --strict

bench: $(VENV)/.installed
	$(PY) benchmarks/guided_env_overhead.py

clean:
	rm -rf $(VENV) site .pytest_cache
