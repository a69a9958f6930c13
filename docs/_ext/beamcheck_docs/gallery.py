"""The examples gallery: every script of ``examples/`` shown whole and run at the small
settings of its ``main(...)`` (those of tests/test_examples.py), with the PNG files it
writes shown as its figures.

:func:`write_sources` copies each example into the gallery's source folder with its
docstring's first sentence as the title sphinx-gallery needs and, instead of the
``if __name__ == "__main__":`` block (which runs the full-size defaults), a last cell that
calls ``main`` with :data:`SMALL`. :func:`forget_outputs` (run before each example) and
the scraper :func:`png_scraper` pick up the PNG files an example
wrote while it ran: the examples save their figures and close them, so matplotlib's own
scraper sees none.
"""

from __future__ import annotations

import ast
import re
import shutil
import time
from pathlib import Path

#: main(...) arguments of each example in the gallery (keyword source text)
SMALL = {
    "modes_and_threshold": "N=4, elements=4, n_steps=32",
    "modal_frc": "level=0.20, N=4, plot='modal_frc.png'",
    "fe_vs_modal": "level=0.20, elements=2, harmonics=6, N=2, plot='fe_vs_modal.png'",
    "convergence_study": "Ns=(2, 3, 4), quantities=('omega1',), cache=tempfile.mkdtemp(), "
    "max_workers=1",
    "dask_study": "Ns='2:3', levels=(0.20,), n_workers=1, cache=tempfile.mkdtemp()",
    "fe_animation": "elements=4, periods=4, steps_per_period=20, out='fe_animation'",
    "fem_benchmarks": "elements=4, meshes=(2, 4), out='fem_benchmarks'",
}
HEADER = """Examples
========

Every script of ``examples/`` (``python examples/NAME.py`` runs it at its full-size
defaults). Here each one runs at the small settings of its last cell, the ones
``tests/test_examples.py`` runs it at, so that its output and figures are those of this
build.
"""
#: A longer first sentence is cut at its first colon for the title.
TITLE_LENGTH = 60
_MAIN_BLOCK = re.compile(r'\nif __name__ == "__main__":\n(?:[ \t]+.*\n?)+\s*\Z')


def titled_docstring(docstring: str) -> str:
    """The example's docstring with its first sentence as an underlined title (a long
    one cut at its first colon, the rest opening the text), its bars escaped: |mu| is no
    reST substitution."""
    first, _, rest = docstring.replace("|", "\\|").strip().partition("\n\n")
    title = " ".join(first.split())
    sentence, dot, more = title.partition(". ")
    if dot and more:
        title, rest = sentence, (more + "\n\n" + rest).strip()
    head, colon, tail = title.partition(": ")
    if colon and len(title) > TITLE_LENGTH:
        title, rest = head, (tail.rstrip(".") + ".\n\n" + rest).strip()
    title = title.rstrip(".:")
    return f"{title}\n{'=' * len(title)}\n\n{rest}\n"


def gallery_source(path: Path, arguments: str) -> str:
    """The gallery's copy of the example at ``path``: titled, run by a last cell that
    calls ``main(arguments)``."""
    text = path.read_text(encoding="utf-8")
    tree = ast.parse(text)
    docstring = ast.get_docstring(tree, clean=True)
    body = _MAIN_BLOCK.sub("\n", "\n".join(text.splitlines()[tree.body[0].end_lineno :]))
    imports = "import tempfile\n\n" if "tempfile." in arguments else ""
    return (
        f'r"""\n{titled_docstring(docstring)}"""\n{body.rstrip()}\n\n'
        "# %%\n# Run at the gallery's small settings\n"
        "# -----------------------------------\n"
        f"{imports}main({arguments})\n"
    )


def write_sources(examples: Path, target: Path) -> list[Path]:
    """Copy every example with a :data:`SMALL` entry into ``target`` (recreated), with the
    gallery header; a script without one is an error, so that no example is left out."""
    missing = sorted(p.stem for p in examples.glob("*.py") if p.stem not in SMALL)
    if missing:
        raise RuntimeError(f"examples without gallery settings in {__name__}.SMALL: {missing}")
    shutil.rmtree(target, ignore_errors=True)
    target.mkdir(parents=True)
    (target / "GALLERY_HEADER.rst").write_text(HEADER)
    written = []
    for stem, arguments in SMALL.items():
        path = target / f"{stem}.py"
        path.write_text(gallery_source(examples / f"{stem}.py", arguments))
        written.append(path)
    return written


_started: dict[str, float] = {}
_shown: set[Path] = set()


def forget_outputs(gallery_conf, fname) -> None:
    """Before an example runs: note the time, so that only the PNG files it writes are
    shown as its figures (sphinx-gallery's ``reset_modules`` hook)."""
    _started[str(fname)] = time.time()


def png_scraper(block, block_vars, gallery_conf) -> str:
    """The PNG files written under the example's folder since it started and not shown
    yet, copied to the gallery's image paths, as reST figures."""
    from sphinx_gallery.scrapers import figure_rst

    source = Path(block_vars["src_file"])
    started = _started.get(source.name, _started.get(str(source), 0.0))
    new = sorted(
        p
        for p in source.parent.rglob("*.png")
        if p.stat().st_mtime >= started - 1 and p.resolve() not in _shown
    )
    images = []
    for png, target in zip(new, block_vars["image_path_iterator"]):
        shutil.copyfile(png, target)
        _shown.add(png.resolve())
        images.append(target)
    return figure_rst(images, gallery_conf["src_dir"])
