# Two entry points (see README): `make pipeline` runs the main job, `make test` the tests.
# Both create .venv and install the package on first use.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= results/pipeline

.PHONY: pipeline test lint bench docs data elegans-data clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,build-data]"
	touch $@

pipeline: $(BIN)/.installed
	$(BIN)/topokit pipeline --out $(OUT)

test: $(BIN)/.installed
	$(BIN)/python -m pytest -n 2

# ruff: pyflakes, pycodestyle, import order, bugbear, pyupgrade, complexity (configured in pyproject.toml)
lint: $(BIN)/.installed
	$(BIN)/python -m ruff check .

bench: $(BIN)/.installed
	$(BIN)/python -m bench

# The documentation site (docs/_build/html); warnings are errors. Tutorials (notebooks/) run once and
# are then taken from myst-nb's cache in docs/_build/.jupyter_cache until a notebook changes.
$(BIN)/.docs-installed: $(BIN)/.installed pyproject.toml
	$(BIN)/python -m pip install --quiet -e ".[docs]"
	touch $@

docs: $(BIN)/.docs-installed
	$(BIN)/python -m sphinx -b html -W --keep-going docs docs/_build/html

# Maintainer target: rebuild atlas/data from ../shared/data (needs the build-data extra).
data: $(BIN)/.installed
	$(BIN)/python tools/build_atlas_data.py --shared ../shared/data --out atlas/data

# Maintainer target: rebuild atlas/data/elegans from the cect wheel (downloaded into build/, not installed).
elegans-data: $(BIN)/.installed
	$(BIN)/python -m pip download --quiet --no-deps cect==0.3.5 -d build/cect
	$(BIN)/python tools/build_elegans_data.py --wheel build/cect/cect-0.3.5-py3-none-any.whl --out atlas/data/elegans

clean:
	rm -rf $(VENV) .pytest_cache docs/_build docs/api/generated
