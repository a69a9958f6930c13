"""Element formulations behind one interface (:class:`fem.elements.base.ElementType`)."""

from __future__ import annotations

from fem.elements.base import ElementType
from fem.elements.corotational import Corotational
from fem.elements.reissner import Reissner
from physics.errors import BadInput

ELEMENTS: dict[str, type[ElementType]] = {
    Reissner.name: Reissner,
    Corotational.name: Corotational,
}


def get_element(name: str, order: int = 1) -> ElementType:
    """The element formulation called ``name`` of polynomial order ``order``; ValueError
    lists the allowed names (and orders)."""
    if name not in ELEMENTS:
        raise BadInput(f"element must be one of {sorted(ELEMENTS)}, got {name!r}")
    return ELEMENTS[name](order)


__all__ = ["ELEMENTS", "ElementType", "get_element"]
