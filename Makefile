# uuvlab: `make run` starts the main job, `make test` runs the test suite.
# Both create .venv in the repo root and install what they need first,
# system packages (scripts/system-packages.txt) included.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup system-packages run test lint format bench datasets clean

setup: system-packages $(STAMP)

system-packages:
	@bash scripts/install-system-packages

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[all,test,dev]'
	@touch $(STAMP)

# The dashboard on http://127.0.0.1:8501, its library preloaded with datasets/ and its campaign
# database the embedded DuckDB file in the workspace (.uuvlab-workspace/, or $$UUVLAB_WORKSPACE).
run: setup
	$(VENV)/bin/streamlit run app/streamlit_app.py --server.address 127.0.0.1 --server.port 8501 --server.headless true

test: setup
	$(PY) -m pytest

# The quality gate: lint, format, types and the layers contract (pyproject.toml). CI runs it first.
lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy
	$(VENV)/bin/lint-imports

format: setup
	$(VENV)/bin/ruff check --fix .
	$(VENV)/bin/ruff format .

datasets: setup
	$(PY) -m uuvlab.datasets datasets

bench: setup
	@for f in bench/[!_]*.py; do echo "== $$f"; $(PY) $$f || exit 1; done

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info
