# Quick start: `make demo` (set up, run the pipeline into ./build) and `make test`.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.aerobat-installed

.PHONY: demo test test-fast lint docs bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip "setuptools>=68" wheel
	$(PY) -m pip install --quiet -e ".[test]"
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/aerobat demo --out build

# pytest exits 5 when it collects no test: that is a failure here too
test: $(STAMP)
	$(PY) -m pytest; rc=$$?; if [ $$rc -eq 5 ]; then echo "make test: no tests collected" >&2; exit 1; fi; exit $$rc

# while editing a module: what needs no closed loop, SDP solver, cross-compiler or Dask
# (the marks are in pyproject.toml; under 2 minutes on two cores)
FAST := not (slow or closed_loop or solver or cross_compiler or dask)
test-fast: $(STAMP)
	$(PY) -m pytest -m "$(FAST)"; rc=$$?; if [ $$rc -eq 5 ]; then echo "make test-fast: no tests collected" >&2; exit 1; fi; exit $$rc

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy aerobat symbolic design codegen verify tools

# the API reference from the docstrings (Sphinx, numpy style; warnings are errors)
docs: $(STAMP)
	$(PY) -m sphinx -W --keep-going -b html docs/api build/docs
	@echo "make docs: build/docs/index.html"

bench: $(STAMP)
	$(PY) benchmarks/derive.py
	$(PY) benchmarks/aero.py
	$(PY) benchmarks/design.py
	$(PY) benchmarks/simulate.py
	$(PY) benchmarks/codegen.py
	$(PY) benchmarks/sweep.py

clean:
	rm -rf build .pytest_cache
