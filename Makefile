# Each target creates the local virtual environment when it is missing and installs the
# extras it needs into it, at the versions of requirements/lock.txt.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
LOCK := requirements/lock.txt
# The extras of the tests: the tests of the report's renders, of dask clusters and of the
# documentation's generators are skipped, with their reason, without theirs; CI passes
# TEST_EXTRAS=test,report,distributed,docs so that none is skipped.
TEST_EXTRAS ?= test

.PHONY: test test-all report bench lint lock docs docs-check docs-data clean

# The venv, with uv (from pip, into the venv: nothing is installed outside it), which
# fetches and unpacks the packages in parallel.
$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q 'uv>=0.5' || true

# One stamp per set of extras (the part after the dash); where uv cannot be had, pip
# installs the same set. Everything is byte-compiled at install, the project's packages
# too: where PYTHONDONTWRITEBYTECODE is set (containers, CI) Python would otherwise
# compile numpy, scipy, numba and the project from source at every start, in every
# command.
PACKAGES := physics solvers fem modal_model analysis verification
$(BIN)/.installed-%: pyproject.toml $(LOCK) | $(BIN)/python
	$(BIN)/uv pip install -q --compile-bytecode --python $(BIN)/python -c $(LOCK) -e '.[$*]' || \
	$(BIN)/python -m pip install -q -c $(LOCK) -e '.[$*]'
	$(BIN)/python -m compileall -q -j 0 $(PACKAGES) > /dev/null
	touch $@

# One BLAS thread per pytest worker: two workers on two cores, no oversubscription.
test: $(BIN)/.installed-$(TEST_EXTRAS)
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -q -m "not slow" -n 2

test-all: $(BIN)/.installed-$(TEST_EXTRAS)
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -q -n 2

# AUTO-07p, the report's third solver of the modal model, from Debian's packages where apt
# can install it (else its section says it was skipped, and why).
report: $(BIN)/.installed-report
	@[ -d /usr/lib/auto-07p ] && command -v gfortran >/dev/null || \
	  (apt-get install -y -qq auto-07p gfortran >/dev/null 2>&1 || \
	   echo "AUTO-07p not installed (apt-get install auto-07p gfortran): its section is skipped")
	$(BIN)/beamcheck report

bench: $(BIN)/.installed-test,report,bench
	$(BIN)/python benchmarks/run_all.py

# ruff (lint and format) on everything, mypy on physics, solvers and the public API.
lint: $(BIN)/.installed-lint
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

# The pinned versions of every extra (after a change of pyproject.toml's dependencies).
lock: | $(BIN)/python
	$(BIN)/uv pip compile pyproject.toml --all-extras --python-version 3.11 \
	    -c requirements/constraints.txt -q -o $(LOCK)

# The site, docs/_build/html: Sphinx with warnings as errors (the gallery runs the examples
# at small settings; the results pages read the committed snapshot docs/_data), then a
# check of every link inside it.
docs: $(BIN)/.installed-docs,report,distributed
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 $(BIN)/sphinx-build -W --keep-going -q -b html docs docs/_build/html
	$(BIN)/python docs/tools/check_links.py docs/_build/html

# The built site in headless Chromium: the index, an API page, a results page and a
# gallery page render, their images load, no console error.
docs-check: docs
	$(BIN)/python docs/tools/browser_check.py docs/_build/html index.html \
	    reference/generated/analysis.frequency_response.html results/crosscheck.html \
	    gallery/modal_frc.html

# The results snapshot and the figures of the docs, from the report's saved results
# (run make report first).
docs-data: $(BIN)/.installed-report
	$(BIN)/python docs/tools/snapshot_results.py

clean:
	rm -rf $(VENV) report results .pytest_cache docs/_build docs/_generated docs/_gallery_src \
	    docs/gallery docs/reference/generated docs/reference/api.rst
