# Set-up and entry points. `make demo` and `make test` each do all set-up on a fresh machine.
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast install system-deps lint typecheck format format-check docs bench \
	clean

system-deps:
	@command -v dot >/dev/null 2>&1 || { \
	  echo "installing graphviz (Debian package)"; \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq graphviz >/dev/null) \
	  || echo "warning: could not install graphviz; tree.svg/tree.png will be skipped"; }
	@test -x /usr/bin/chromium -a -x /usr/bin/chromedriver || { \
	  echo "installing chromium and chromium-driver (Debian packages, for the report's browser test)"; \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null) \
	  || echo "warning: could not install chromium; tests/runner/test_report_html.py will be skipped"; }

$(STAMP): pyproject.toml
	@test -x $(PY) || python3 -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q -e '.[test]'
	@touch $(STAMP)

install: system-deps $(STAMP)

demo: install
	$(VENV)/bin/hybrid-nav show scenarios/lecture.yaml --out out/demo
	$(VENV)/bin/hybrid-nav run scenarios/lecture.yaml --episodes 3 --out out/demo
	$(VENV)/bin/hybrid-nav run scenarios/learned.yaml --episodes 2 --out out/demo_learned

# Two pytest workers (pytest-xdist): each test has its own tmp_path and out/ folder.
PYTEST_WORKERS ?= 2
LINT_PATHS := hybrid_nav tests bench examples docs/hooks

# CI (.ci/run) runs this: lint, the format check, type check, then every test.
test: lint format-check typecheck
	$(PY) -m pytest -n $(PYTEST_WORKERS)

# Everything but the tests marked slow (physics-heavy training and full episodes).
test-fast: install
	$(PY) -m pytest -n $(PYTEST_WORKERS) -m "not slow"

lint: install
	$(VENV)/bin/ruff check $(LINT_PATHS)

typecheck: install
	$(VENV)/bin/mypy hybrid_nav

# Rewrites files in place.
format: install
	$(VENV)/bin/ruff format $(LINT_PATHS)

# Fails on any file `make format` would change (CI's format check; pre-commit's ruff-format).
format-check: install
	$(VENV)/bin/ruff format --check $(LINT_PATHS)

DOCS_STAMP := $(VENV)/.docs-installed

$(DOCS_STAMP): pyproject.toml $(STAMP)
	$(PIP) install -q -e '.[docs]'
	@touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

clean:
	rm -rf $(VENV) out site .pytest_cache
