"""Sphinx extension of the beamcheck documentation: the pages that must not drift from the
code or the results are generated at every build, before Sphinx reads the sources.

* ``_generated/cli.md``: the command-line reference, from the CLI's own parsers;
* ``reference/api.rst``: the API reference's page, its autosummary tables from the
  packages' ``__all__`` (a page of its own, so that autosummary finds them);
* ``_generated/study.md``: the study file's keys and quantities, from the declaration
  and the quantity registry;
* ``_generated/crosscheck.md``, ``convergence.md``, ``fe_accuracy.md``: the results
  tables, from the report's saved sections (``_data/report.json``);
* ``_generated/performance.md``: the benchmarks' JSON files;
* ``_gallery_src/``: the examples as sphinx-gallery runs them (small settings).

The committed pages include these fragments; ``docs/_generated``, ``docs/_gallery_src``
and ``docs/reference/api.rst`` are build products.
"""

from __future__ import annotations

from pathlib import Path

from beamcheck_docs import (
    api_reference,
    cli_reference,
    docstrings,
    gallery,
    results,
    study_reference,
)

DOCS = Path(__file__).resolve().parents[2]
SNAPSHOT = DOCS / "_data" / "report.json"


def _write(path: Path, text: str) -> Path:
    """Write ``text`` unless the file already holds it (Sphinx then keeps the pages that
    include it)."""
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")
    return path


def generate(docs: Path = DOCS) -> list[Path]:
    """Write every generated fragment and the gallery's sources; the paths written."""
    out = docs / "_generated"
    out.mkdir(exist_ok=True)
    snapshot = results.load_snapshot(docs / "_data" / "report.json")
    pages = {
        "cli.md": cli_reference.markdown(),
        "study.md": study_reference.markdown(),
        "crosscheck.md": results.crosscheck_page(snapshot),
        "convergence.md": results.convergence_page(snapshot),
        "fe_accuracy.md": results.fe_accuracy_page(snapshot),
        "performance.md": results.performance_page(docs.parent, docs),
    }
    written = [_write(docs / "reference" / "api.rst", api_reference.rst())]
    written += [_write(out / name, text) for name, text in pages.items()]
    return written + gallery.write_sources(docs.parent / "examples", docs / "_gallery_src")


def setup(app):
    app.setup_extension("sphinx.ext.autodoc")
    app.connect("autodoc-process-docstring", docstrings.process_docstring)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
