# The same gate as `make lint`, run on each commit: `.venv/bin/pre-commit install` once after `make setup`.
# Local hooks on the project's own virtual environment, so the versions are those pyproject.toml pins
# and nothing is fetched at commit time.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: mypy
        name: mypy
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        types_or: [python, pyi]
      - id: import-linter
        name: import-linter (layers)
        entry: .venv/bin/lint-imports
        language: system
        pass_filenames: false
        types_or: [python]
