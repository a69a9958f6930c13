"""Observables: what a model lets the solvers record, maximise and locate.

The solvers know no quantity of a model by name (as BifurcationKit takes a user
``record_from_solution``). A model names its scalar outputs as :class:`Observable` records
and evaluates them; the periodic-orbit problems (solvers.shooting, solvers.hb) store the
maximum of each over an orbit under ``observable.key`` = ``f"{name}_max"``, and
solvers.extrema locates those maxima along a branch.

The contract (items of :class:`solvers.protocol.MechanicalSystem`):

1. ``observables`` : a tuple of :class:`Observable`, scalar functions of the coordinates.
2. ``observe(q) -> values``: all of them at q of shape ``(n_dof,)`` or ``(n_dof, n_t)``
   (time on the last axis), values of shape ``(n_obs,)`` or ``(n_obs, n_t)``, rows in the
   order of ``observables``.
3. ``orbit_observables`` (optional, default none): a tuple of :class:`Observable`, each a
   function of a whole periodic orbit rather than of one state (a quantity recovered from
   the equations of motion over the orbit).
4. ``observe_orbit(q, v, a, tau, omega) -> values`` (with item 3): their histories,
   ``(n_orbit_obs, n_t)``, from ``q, v, a`` of shape ``(n_dof, n_t)`` at n_t equispaced
   phases of one period, ``tau`` ``(n_t,)`` their times and ``omega`` the orbit's
   fundamental frequency (2 pi over its period). Harmonic balance records them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.errors import BadInput


@dataclass(frozen=True)
class Observable:
    """A named scalar output of a model.

    Parameters
    ----------
    name : an identifier; the solvers store the observable's maximum over an orbit under
        :attr:`key`.
    magnitude : True when the maximum sought is that of the absolute value (a quantity
        that changes sign under the system's mirror symmetry, whose two extremes over a
        symmetric orbit are equal and opposite), False for the signed value.

    Examples
    --------
    >>> Observable("x", magnitude=True).key
    'x_max'
    """

    name: str
    magnitude: bool = False

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise BadInput(f"name must be an identifier string, got {self.name!r}")
        if not isinstance(self.magnitude, bool):
            raise BadInput(f"magnitude must be True or False, got {self.magnitude!r}")

    @property
    def key(self) -> str:
        """The record key of the observable's maximum over an orbit."""
        return f"{self.name}_max"

    def measure(self, values):
        """What is maximised: |values| for a magnitude, else the values themselves."""
        return np.abs(values) if self.magnitude else values


def observables_of(system) -> tuple:
    """The system's pointwise observables (item 1), checked to be Observable records."""
    return _checked("observables", getattr(system, "observables", None), system)


def orbit_observables_of(system) -> tuple:
    """The system's orbit observables (item 3), () when it has none."""
    found = getattr(system, "orbit_observables", ())
    return _checked("orbit_observables", found, system) if found else ()


def observe(system, q) -> np.ndarray:
    """``system.observe(q)`` as a float array whose shape is checked against item 2."""
    values = np.asarray(system.observe(q), dtype=float)
    expected = (len(observables_of(system)),) + np.shape(q)[1:]
    if values.shape != expected:
        raise BadInput(
            f"{type(system).__name__}.observe must return shape {expected} for q "
            f"of shape {np.shape(q)}, got {values.shape}"
        )
    return values


def maximum_keys(system) -> tuple:
    """The record keys of the maxima of all the system's observables, pointwise first."""
    return tuple(ob.key for ob in observables_of(system) + orbit_observables_of(system))


def _checked(name: str, found, system) -> tuple:
    if (
        not isinstance(found, tuple)
        or not found
        or not all(isinstance(ob, Observable) for ob in found)
    ):
        raise BadInput(
            f"{type(system).__name__}.{name} must be a non-empty tuple of "
            f"solvers.observables.Observable, got {found!r}"
        )
    return found


__all__ = ["Observable", "maximum_keys", "observables_of", "observe", "orbit_observables_of"]
