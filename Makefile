# kanewt developer commands. The README's quick start is `make demo` and `make test`.
#
# Every target works from a fresh clone on a machine with Python >= 3.11 (and make): `venv` creates
# .venv and installs kanewt with its test extras; the stamp file keeps that from being redone until
# pyproject.toml changes.

# The first of python3.11, python3 that runs and is at least 3.11 (override: make PYTHON=/path/to/python).
ifndef PYTHON
PYTHON := $(shell for p in python3.11 python3; do \
	$$p -c 'import sys; sys.exit(sys.version_info < (3, 11))' >/dev/null 2>&1 && { command -v $$p; break; }; done)
endif
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.kanewt-installed

.PHONY: venv demo test lint nightly bench bench-suite

venv: $(STAMP)

$(STAMP): pyproject.toml Makefile
	@test -n "$(PYTHON)" || { echo "make: kanewt needs Python >= 3.11 (no python3.11 or python3 >= 3.11 found)" >&2; exit 1; }
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e '.[test]'
	# ROSCO's compiled controller only: the wheel ships rosco/lib/libdiscon.so (with its own Fortran runtime);
	# its Python toolbox's dependencies (wisdem, openmdao, ...) are not needed, hence --no-deps.
	$(BIN)/python -m pip install --no-deps rosco==2.10.6
	touch $(STAMP)

# The demo: the embedded NREL 5MW turbine's ElastoDyn summary, then the paper's rated-wind comparison
# (kane_native against the OpenFAST reference, Figs 6-11 layout) as a self-contained HTML report.
DEMO_BACKENDS ?= kane_native
demo: venv
	$(BIN)/kanewt spec show
	$(BIN)/kanewt report --case rated_steady --backends $(DEMO_BACKENDS)
	@echo "Open reports/rated_steady/index.html in a browser (index of all reports: reports/index.html)."

# The default test run (pyproject addopts: -q -m 'not nightly'), on TEST_WORKERS pytest-xdist worker processes
# (default: one per CPU; TEST_WORKERS=0 runs in one process). --dist loadgroup keeps the tests of a module that
# share an expensive module fixture on one worker (their xdist_group mark); the workers share the gates'
# simulations (tests/conftest.py).
TEST_WORKERS ?= auto
test: venv
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadgroup

lint: venv
	$(BIN)/ruff check .

# Long runs (full-length records, full derivation hierarchy).
nightly: venv
	$(BIN)/python -m pytest -m nightly

# Timing benchmarks: whole runs side by side with OpenFAST on this machine (results in reports/bench/), and the
# pytest-benchmark suite of benchmarks/ (bench-*.json in reports/bench/).
bench: venv
	$(BIN)/kanewt bench

bench-suite: venv
	$(BIN)/kanewt bench --suite
