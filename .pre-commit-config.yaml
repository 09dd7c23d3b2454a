# The checks CI runs (`make test`: ruff check, ruff format, mypy, the tests), before each commit:
# `pip install pre-commit && pre-commit install --hook-type pre-commit --hook-type pre-push`.
# Local hooks: they use the tools of the environment (make install puts them in .venv), so the
# versions are the ones pyproject.toml's test extra pins and no hook repository is fetched.
# The paths are the Makefile's LINT_PATHS. The fast tests (`make test-fast`, under a minute)
# run before a push, not on every commit.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --force-exclude
        language: system
        types_or: [python, pyi]
        files: ^(hybrid_nav|tests|bench|examples|docs/hooks)/
      - id: ruff-format
        name: ruff format --check
        entry: ruff format --check --force-exclude
        language: system
        types_or: [python, pyi]
        files: ^(hybrid_nav|tests|bench|examples|docs/hooks)/
      - id: mypy
        name: mypy
        entry: mypy hybrid_nav
        language: system
        types_or: [python, pyi]
        files: ^hybrid_nav/
        pass_filenames: false
      - id: pytest-fast
        name: pytest -m "not slow"
        entry: python -m pytest -n 2 -m "not slow"
        language: system
        pass_filenames: false
        always_run: true
        stages: [pre-push]
