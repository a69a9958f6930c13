"""Equations rendered at build time by matplotlib's mathtext (a TeX subset: fractions,
integrals, sums, Greek letters, accents, sub- and superscripts), embedded in the page as
SVG images: the site shows its equations without loading a script from the network.
Sphinx's ``html_math_renderer = "mathtext"`` selects it."""

from __future__ import annotations

import base64
import functools
import html
import io

from docutils import nodes

#: font size of the equations (points)
FONT_SIZE = {"inline": 12, "block": 14}


@functools.lru_cache(maxsize=None)
def svg_uri(latex: str, kind: str) -> str:
    """The equation as a data URI of an SVG image (ValueError when mathtext cannot
    parse it, naming the equation)."""
    import matplotlib
    from matplotlib import mathtext
    from matplotlib.font_manager import FontProperties

    buffer = io.BytesIO()
    try:
        with matplotlib.rc_context({"mathtext.fontset": "cm"}):  # Computer Modern glyphs
            mathtext.math_to_image(
                f"${latex.strip()}$",
                buffer,
                prop=FontProperties(size=FONT_SIZE[kind]),
                format="svg",
            )
    except ValueError as err:
        raise ValueError(f"mathtext cannot render {latex!r}: {err}") from None
    return "data:image/svg+xml;base64," + base64.b64encode(buffer.getvalue()).decode()


def _img(latex: str, kind: str) -> str:
    latex = " ".join(latex.split())
    alt = html.escape(latex, quote=True)
    return f'<img class="math-{kind}" src="{svg_uri(latex, kind)}" alt="{alt}">'


def visit_math(self, node) -> None:
    self.body.append(_img(node.astext(), "inline"))
    raise nodes.SkipNode


def visit_math_block(self, node) -> None:
    """A display equation; ``\\`` breaks it into lines, one image each."""
    lines = [line for line in node.astext().split(r"\\") if line.strip()]
    images = "<br>".join(_img(line, "block") for line in lines)
    self.body.append(f'<div class="math-block">{images}</div>\n')
    raise nodes.SkipNode


def setup(app) -> None:
    app.add_html_math_renderer("mathtext", (visit_math, None), (visit_math_block, None))
