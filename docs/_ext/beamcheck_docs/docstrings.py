"""The package docstrings as reST. They are written as plain text in the NumPy style:
``name : what it is`` entries whose text after the colon is the description (not a type),
display formulas as indented blocks, |x| for an absolute value. Before numpydoc and
autodoc render a docstring (Sphinx's ``autodoc-process-docstring`` event) each entry's
text moves to its description, every indented block that follows a paragraph becomes a
literal block, so that a formula keeps its lines, and every bar outside a literal is
escaped (reST would read |x| as a substitution)."""

from __future__ import annotations

import re

_LITERAL = re.compile(r"(``.*?``)")
_ITEM = re.compile(r"^\s*([-*+]|\d+[.)]|\(\w+\))\s")
_UNDERLINE = re.compile(r"^\s*([-=~^])\1+\s*$")
#: numpydoc sections whose entries read ``name : description``
FIELD_SECTIONS = {"Parameters", "Other Parameters", "Returns", "Yields", "Attributes"}
_ENTRY = re.compile(r"^(\s*)([\w*][\w*, .\[\]]*?)\s+:\s+(\S.*)$")


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def _escape(line: str) -> str:
    parts = _LITERAL.split(line)
    return "".join(p if p.startswith("``") else p.replace("|", r"\|") for p in parts)


def _opens_formula(paragraph: list[str], line: str) -> bool:
    """Whether ``line``, the first after a blank line following ``paragraph``, starts an
    indented block to keep literally (not a list item's next paragraph, not a doctest,
    not after a section underline or an explicit ``::``)."""
    if not paragraph or _indent(line) <= _indent(paragraph[-1]):
        return False
    last, first = paragraph[-1].rstrip(), paragraph[0]
    if last.endswith("::") or _UNDERLINE.match(last) or line.lstrip().startswith(">>>"):
        return False
    return not _ITEM.match(first) or _indent(line) > _ITEM.match(first).end()


def field_descriptions(lines: list[str]) -> list[str]:
    """``lines`` with every ``name : text`` entry of a field section written as ``name``
    followed by ``text`` as the first line of its (indented) description."""
    out, section, indent = [], None, 0
    for i, line in enumerate(lines):
        below = lines[i + 1] if i + 1 < len(lines) else ""
        if line.strip() and _UNDERLINE.match(below) and not _UNDERLINE.match(line):
            section, indent = line.strip(), _indent(line)
        elif line.strip() and not _UNDERLINE.match(line) and _indent(line) < indent:
            section = None
        match = _ENTRY.match(line) if section in FIELD_SECTIONS else None
        if match and len(match.group(1)) == indent:
            out += [match.group(1) + match.group(2), match.group(1) + "    " + match.group(3)]
        else:
            out.append(line)
    return out


def literal_formulas(lines: list[str]) -> list[str]:
    """``lines`` with a ``::`` paragraph inserted before every indented formula block."""
    out, paragraph, blank, block = [], [], False, None
    for line in lines:
        if not line.strip():
            out.append(line)
            blank = True
            continue
        if block is not None and _indent(line) <= block:
            block = None
        if block is None and blank and _opens_formula(paragraph, line):
            block = _indent(paragraph[-1])
            out += [" " * block + "::", ""]
        if block is None:
            paragraph = [line] if blank else paragraph + [line]
        out.append(line)
        blank = False
    return out


def escape_bars(lines: list[str]) -> list[str]:
    """``lines`` with the bars escaped, except in inline literals and literal blocks
    (the indented lines after a paragraph ending in ``::``)."""
    out, block = [], None
    for line in lines:
        if block is not None and line.strip() and _indent(line) <= block:
            block = None
        out.append(line if block is not None else _escape(line))
        if block is None and line.rstrip().endswith("::"):
            block = _indent(line)
    return out


def process_docstring(app, what, name, obj, options, lines) -> None:
    lines[:] = escape_bars(literal_formulas(field_descriptions(lines)))
