"""Element formulations behind one interface (:class:`fem.elements.base.ElementType`)."""
from __future__ import annotations

from fem.elements.base import ElementType
from fem.elements.corotational import Corotational
from fem.elements.reissner import ReissnerLinear

ELEMENTS: dict[str, type[ElementType]] = {
    ReissnerLinear.name: ReissnerLinear,
    Corotational.name: Corotational,
}


def get_element(name: str) -> ElementType:
    """The element formulation called ``name``; ValueError lists the allowed names."""
    if name not in ELEMENTS:
        raise ValueError(f"element must be one of {sorted(ELEMENTS)}, got {name!r}")
    return ELEMENTS[name]()


__all__ = ["ELEMENTS", "ElementType", "get_element"]
