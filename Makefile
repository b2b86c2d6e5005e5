# uuvlab: `make run` starts the main job, `make test` runs the test suite.
# Both create .venv in the repo root and install what they need first,
# system packages (scripts/system-packages.txt) included.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup system-packages run test bench datasets clean

setup: system-packages $(STAMP)

system-packages:
	@bash scripts/install-system-packages

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	@touch $(STAMP)

run: setup
	$(VENV)/bin/uuvlab demo

test: setup
	$(PY) -m pytest

datasets: setup
	$(PY) -m uuvlab.sim.datasets datasets

bench: setup
	@for f in bench/*.py; do echo "== $$f"; $(PY) $$f || exit 1; done

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info
