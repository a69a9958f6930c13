"""The package layering of the README's architecture section, checked on the source:
verification -> {fem, modal_model} -> solvers, all of them may use physics, which uses
none of them; and no import cycle between modules (lazy imports inside functions count).
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("physics", "solvers", "modal_model", "fem", "verification")
#: what each package may import (besides itself)
ALLOWED = {"physics": set(), "solvers": {"physics"}, "modal_model": {"physics", "solvers"},
           "fem": {"physics", "solvers"},
           "verification": {"physics", "solvers", "modal_model", "fem"}}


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


def test_packages_import_only_downwards(graph):
    """No module of physics, solvers, fem or modal_model imports a package above it."""
    wrong = [(mod, dep) for mod, deps in graph.items() for dep in deps
             if dep.split(".")[0] != mod.split(".")[0]
             and dep.split(".")[0] not in ALLOWED[mod.split(".")[0]]]
    assert wrong == []


def test_no_import_cycles(graph):
    """Depth-first search for a back edge in the module import graph."""
    state, cycles = {}, []

    def visit(mod, stack):
        state[mod] = "open"
        for dep in sorted(graph[mod]):
            if state.get(dep) == "open":
                cycles.append(stack[stack.index(dep):] + [dep])
            elif dep not in state:
                visit(dep, stack + [dep])
        state[mod] = "done"

    for mod in sorted(graph):
        if mod not in state:
            visit(mod, [mod])
    assert cycles == []
