# Each target creates the local virtual environment when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: test test-all report bench clean

# Neither upgrading pip nor byte-compiling the 1.1 GB of dependencies (VTK alone 0.56 GB;
# Python compiles what it imports on first use): 62 s instead of 86 s on a 2-core
# machine. The pip of Python 3.11's venv (22.3 or later) installs the editable package
# (PEP 660).
$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --no-compile -e '.[test,report,distributed]'
	touch $@

# One BLAS thread per pytest worker: two workers on two cores, no oversubscription.
test: $(BIN)/.installed
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -q -m "not slow" -n 2

test-all: $(BIN)/.installed
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -q -n 2

report: $(BIN)/.installed
	$(BIN)/beamcheck report

bench: $(BIN)/.installed
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(VENV) report results .pytest_cache
