"""Test-wide settings: one BLAS thread per process (two pytest workers share two cores;
threaded OpenBLAS turns the many tiny LAPACK calls of the solvers into milliseconds each)."""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

#: the accuracy table of ``pytest -m accuracy`` (and ``--accuracy-json PATH``)
pytest_plugins = ["tests.accuracy"]
