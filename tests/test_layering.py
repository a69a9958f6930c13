"""The layering of the README's architecture table, checked on the source: six floors,
each importing only the floors below it,

    verification.cli -> verification.report -> verification -> analysis
        -> {fem, modal_model} -> solvers -> physics,

and no import cycle between modules (lazy imports inside functions count); and the solvers
name no quantity of the beam.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("physics", "solvers", "modal_model", "fem", "analysis", "verification")
#: the layers: a package, or a subpackage of verification that stands on a floor of its own
SUBLAYERS = ("verification.report", "verification.cli")
_MODELS = {"physics", "solvers", "modal_model", "fem"}
#: what each layer may import (besides itself)
ALLOWED = {
    "physics": set(),
    "solvers": {"physics"},
    "modal_model": {"physics", "solvers"},
    "fem": {"physics", "solvers"},
    "analysis": _MODELS,
    "verification": _MODELS | {"analysis"},
    "verification.report": _MODELS | {"analysis", "verification"},
    "verification.cli": _MODELS | {"analysis", "verification", "verification.report"},
}


def layer(module: str) -> str:
    """The layer of a module: its sublayer of verification, else its package."""
    return next(
        (s for s in SUBLAYERS if module == s or module.startswith(s + ".")), module.split(".")[0]
    )


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, modules: set) -> set:
    """First-party modules imported anywhere in ``path`` (top level or in functions):
    ``from a import b`` imports the module a.b when there is one, else a."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                found.add(sub if sub in modules else node.module)
    return {name for name in found if name in modules}


@pytest.fixture(scope="module")
def graph() -> dict:
    modules = {_module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}
    return {name: _imports(path, set(modules)) - {name} for name, path in modules.items()}


def test_layers_import_only_downwards(graph):
    """No module imports a layer above its own (the report no CLI module, the analyses no
    verification, the solvers no model)."""
    wrong = [
        (mod, dep)
        for mod, deps in graph.items()
        for dep in deps
        if layer(dep) != layer(mod) and layer(dep) not in ALLOWED[layer(mod)]
    ]
    assert wrong == []


def test_every_module_has_a_layer(graph):
    """The floors cover the whole library: every module's layer is one of ALLOWED."""
    assert {layer(mod) for mod in graph} == set(ALLOWED)


def test_no_import_cycles(graph):
    """Depth-first search for a back edge in the module import graph."""
    state, cycles = {}, []

    def visit(mod, stack):
        state[mod] = "open"
        for dep in sorted(graph[mod]):
            if state.get(dep) == "open":
                cycles.append(stack[stack.index(dep) :] + [dep])
            elif dep not in state:
                visit(dep, stack + [dep])
        state[mod] = "done"

    for mod in sorted(graph):
        if mod not in state:
            visit(mod, [mod])
    assert cycles == []


#: The beam's tip and its response (tip, w_tip, u_tip, psi_tip and the keys built from
#: them), as a word or a word's start ("multipliers" holds no such name).
_BEAM_OBSERVABLE = re.compile(r"(?<![A-Za-z0-9])(?:[uw]_|psi_)?tip(?![a-z])")


def test_solvers_name_no_beam_observable():
    """The solvers see a model's outputs only through its observables
    (solvers.observables): no line of solvers/ names the tip or its response."""
    hits = [
        f"{path.relative_to(ROOT)}:{number}: {line.strip()}"
        for path in sorted((ROOT / "solvers").rglob("*.py"))
        for number, line in enumerate(path.read_text().splitlines(), 1)
        if _BEAM_OBSERVABLE.search(line)
    ]
    assert hits == []
