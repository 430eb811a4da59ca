# `.venv/bin/pre-commit install` once, then every commit runs ruff (format and lint, pyproject.toml's settings) from
# the project's own .venv: local hooks, so nothing is downloaded.
repos:
  - repo: local
    hooks:
      - id: ruff-format
        name: ruff format
        entry: .venv/bin/ruff format --force-exclude
        language: system
        types: [python]
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --fix --force-exclude
        language: system
        types: [python]
