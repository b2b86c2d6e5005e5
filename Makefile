# uuvlab: `make run` starts the main job, `make test` runs the test suite.
# Both create .venv in the repo root and install what they need first,
# system packages (scripts/system-packages.txt) included.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

# Every Python package comes from uv.lock (versions and hashes): `uv sync --frozen` installs exactly
# that, nothing resolved at install time. uv itself comes in first through pip, pinned and
# hash-checked by scripts/uv-bootstrap.txt (written from the lock). `make lock` refreshes the lock
# on purpose (docs/development.md says when and how).
EXTRAS := --extra all --extra ros2 --extra test --extra dev
UV := UV_PROJECT_ENVIRONMENT=$(VENV) UV_PYTHON_DOWNLOADS=never $(VENV)/bin/uv
# pytest-xdist: one worker per core; tests that share a ROS master or a browser are grouped
# (xdist_group marks) and each group stays on one worker
XDIST := -n auto --dist loadgroup

.PHONY: setup system-packages run test test-fast lint lock format bench datasets clean

setup: system-packages $(STAMP)

system-packages:
	@bash scripts/install-system-packages

$(STAMP): pyproject.toml uv.lock scripts/uv-bootstrap.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check --require-hashes --no-deps -r scripts/uv-bootstrap.txt
	$(UV) sync --quiet --frozen --python $(PY) $(EXTRAS)
	@touch $(STAMP)

# Refresh the lock on purpose: every package to its newest release that pyproject.toml allows.
# Then run the whole gate (CI=true bash .ci/run) and commit uv.lock with the reason.
lock: setup
	$(UV) lock --upgrade --python $(PY)
	$(PY) scripts/uv_bootstrap.py

# The dashboard on http://127.0.0.1:8501, its library preloaded with datasets/ and its campaign
# database the embedded DuckDB file in the workspace (.uuvlab-workspace/, or $$UUVLAB_WORKSPACE).
run: setup
	$(VENV)/bin/streamlit run app/streamlit_app.py --server.address 127.0.0.1 --server.port 8501 --server.headless true

# --durations: every run, CI's included, ends with the 30 slowest steps (where the suite's time goes).
test: setup
	$(PY) -m pytest $(XDIST) --durations=30

# The inner loop: everything but the slow, ROS, browser and fuzz tests.
test-fast: setup
	$(PY) -m pytest $(XDIST) -m "not slow and not ros and not browser and not fuzz"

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
