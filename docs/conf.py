"""Sphinx configuration of the beamcheck documentation (``make docs``)."""

from __future__ import annotations

import os
import sys
from importlib import metadata
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))
sys.path.insert(0, str(DOCS.parent))
# one BLAS thread: the gallery runs the solvers' many small LAPACK calls
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import beamcheck_docs  # noqa: E402
from beamcheck_docs import figures, results  # noqa: E402

beamcheck_docs.generate(DOCS)

project = "beamcheck"
copyright = "the beamcheck developers"
author = "the beamcheck developers"
try:
    release = metadata.version("beamcheck")
except metadata.PackageNotFoundError:
    release = "unknown"
version = release

extensions = [
    "beamcheck_docs",
    "myst_nb",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "beamcheck_docs.mathtext",
    "sphinx_gallery.gen_gallery",
]
# myst_nb parses the Markdown pages (MyST) and runs those that are notebooks
# (docs/tutorials: ``file_format: mystnb``) at every build, failing it on an error
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb"}
# sphinx-gallery's notebooks of its examples are downloads, not pages
exclude_patterns = [
    "_build",
    "_generated",
    "_gallery_src",
    "_data",
    "tools",
    "_ext",
    "gallery/*.ipynb",
]
nitpicky = False

myst_enable_extensions = ["dollarmath", "amsmath", "deflist", "substitution"]
# equations drawn at build time (no MathJax from the network)
html_math_renderer = "mathtext"
myst_substitutions = figures.substitutions(results.load_snapshot(beamcheck_docs.SNAPSHOT))
myst_heading_anchors = 3
nb_execution_mode = "force"
nb_execution_timeout = 600
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True

autosummary_generate = True
autodoc_default_options = {"members": False}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks = set()

sphinx_gallery_conf = {
    "examples_dirs": "_gallery_src",
    "gallery_dirs": "gallery",
    "filename_pattern": r".*\.py$",
    "image_scrapers": ("beamcheck_docs.gallery.png_scraper",),
    "reset_modules": ("matplotlib", "beamcheck_docs.gallery.forget_outputs"),
    "abort_on_example_error": True,
    "download_all_examples": False,
    "remove_config_comments": True,
    "min_reported_time": 1e9,
    "write_computation_times": False,
    "show_memory": False,
    "show_signature": False,
    "capture_repr": (),
}

html_theme = "pydata_sphinx_theme"
html_title = f"beamcheck {release}"
html_static_path = ["_static"]
html_css_files = ["beamcheck.css"]
html_favicon = "_static/favicon.png"
# an explicit default colour mode (the theme logs a console error without one)
html_context = {"default_mode": "light"}
html_show_sourcelink = False
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": [],
}
html_sidebars = {"index": [], "changelog": [], "results/*": []}
