# Each target creates the local virtual environment when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
EXTRAS := [test,report,distributed]

.PHONY: test test-all report bench docs docs-check docs-data clean

# The dependencies (1.1 GB, VTK alone 0.56 GB) are installed by uv, which fetches and
# unpacks them in parallel and does not byte-compile them (Python compiles what it imports
# on first use), the same versions as pip in about half its time. uv itself comes from pip
# into the venv, so nothing is installed outside it; where uv cannot be had, pip installs
# the same set.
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

# The documentation's own dependencies (the docs extra), into the same venv.
$(BIN)/.installed-docs: $(BIN)/.installed
	$(BIN)/uv pip install -q --python $(BIN)/python -e '.[docs]' || \
	$(BIN)/python -m pip install -q --no-compile -e '.[docs]'
	touch $@

# The site, docs/_build/html: Sphinx with warnings as errors (the gallery runs the examples
# at small settings; the results pages read the committed snapshot docs/_data), then a
# check of every link inside it.
docs: $(BIN)/.installed-docs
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
docs-data: $(BIN)/.installed
	$(BIN)/python docs/tools/snapshot_results.py

clean:
	rm -rf $(VENV) report results .pytest_cache docs/_build docs/_generated docs/_gallery_src \
	    docs/gallery docs/reference/generated docs/reference/api.rst
