# easdst: `make demo` and `make test` set up the virtual environment themselves.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
EXTRAS ?= dev,rl,notebooks,ros,docs
SITE ?= build/site

.PHONY: venv demo test test-fast lint format clean lab docs docs-serve

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[$(EXTRAS)]"
	touch $(STAMP)

venv: $(STAMP)

# The kernels compile first, with a line per solver (about a minute on a fresh machine, a
# second after); then the demo, whose references are deterministic (SPEC 13).
demo: $(STAMP)
	$(BIN)/easdst warmup
	$(BIN)/easdst demo

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy easdst formulation heuristics navigation benchmarks

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

# The documentation site, warnings as errors (a broken reference or docstring fails the build).
docs: $(STAMP)
	DISABLE_MKDOCS_2_WARNING=true $(BIN)/mkdocs build --strict --quiet --site-dir $(SITE)

docs-serve: $(STAMP)
	DISABLE_MKDOCS_2_WARNING=true $(BIN)/mkdocs serve

# JupyterLab on the notebooks (installed by the notebooks extra).
lab: $(STAMP)
	$(BIN)/jupyter lab notebooks/

test: $(STAMP) lint docs
	NUMBA_NUM_THREADS=1 $(BIN)/python -m pytest -q -p no:cacheprovider

test-fast: $(STAMP)
	NUMBA_NUM_THREADS=1 $(BIN)/python -m pytest -q -m "not slow" -x

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .mypy_cache .ruff_cache
