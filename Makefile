# Set-up and the two jobs of the README. Each target builds its own virtual environment.
# PyTorch is pinned to a CPU build here only; override with e.g.
#   make test TORCH_SPEC="torch==2.13.0 --index-url https://download.pytorch.org/whl/cu126"
PYTHON ?= python3
VENV ?= .venv
TORCH_SPEC ?= torch==2.13.0
PY := $(VENV)/bin/python
PIP := $(PY) -m pip

.PHONY: main test test-fast lint docs bench clean

$(VENV)/.installed: pyproject.toml Makefile
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip
	$(PIP) install --quiet $(TORCH_SPEC)
	$(PIP) install --quiet -e ".[all]"
	touch $@

MAIN_SPEC ?= experiments/main-lea-p.yaml
MAIN_OUT ?= runs/$(basename $(notdir $(MAIN_SPEC)))
## main: the main job (see README): TD3 against LEA-P with a strong and with a random advisor
## on Hopper-v5, 5 seeds each, two runs at a time; then the report with the verdicts of its
## pre-registered claims (resumable: run it again to go on). Its folder is named after its
## spec (runs/main-lea-p), so a folder of another main job is never mixed into it
main: $(VENV)/.installed
	$(VENV)/bin/advice-gym sweep $(MAIN_SPEC) --out $(MAIN_OUT) --jobs 2
	$(VENV)/bin/advice-gym report $(MAIN_OUT)
	@cat $(MAIN_OUT)/report.md

## test: lint, the test suite with doctests, and the documentation site
test: $(VENV)/.installed
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy advice_gym adapters experiments benchmarks examples
	$(PY) -m pytest -q
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --quiet --site-dir $(VENV)/site

## test-fast: the test suite without the tests marked slow (learning thresholds, Ray)
test-fast: $(VENV)/.installed
	$(PY) -m pytest -q -m "not slow"

docs: $(VENV)/.installed
	$(VENV)/bin/mkdocs build --strict

bench: $(VENV)/.installed
	$(PY) benchmarks/train_throughput.py
	$(PY) benchmarks/update_variants.py
	$(PY) benchmarks/acting_path.py
	$(PY) benchmarks/guided_env_overhead.py
	$(PY) benchmarks/vector_overhead.py
	$(PY) benchmarks/stacked_seeds.py
	$(PY) benchmarks/targets.py

clean:
	rm -rf $(VENV) site .pytest_cache
