# Each target creates the local virtual environment when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
EXTRAS := [test,report,distributed]

.PHONY: test test-all report bench clean

# The dependencies (1.1 GB, VTK alone 0.56 GB) are installed by uv, which fetches and
# unpacks them in parallel and does not byte-compile them (Python compiles what it imports
# on first use): 24 s instead of 55-62 s with pip on a 2-core machine, same versions.
# uv itself comes from pip into the venv, so nothing is installed outside it; where uv
# cannot be had, pip installs the same set.
$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	( $(BIN)/python -m pip install -q 'uv>=0.5' && \
	  $(BIN)/uv pip install -q --python $(BIN)/python -e '.$(EXTRAS)' ) || \
	$(BIN)/python -m pip install -q --no-compile -e '.$(EXTRAS)'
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
