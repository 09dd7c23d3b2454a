# The checks CI runs, before each commit: `pip install pre-commit && pre-commit install`.
# Local hooks: they use the ruff of the environment (make install puts it in .venv), so the
# version is the one pyproject.toml's test extra pins and no hook repository is fetched.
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
        name: ruff format
        entry: ruff format --force-exclude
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
