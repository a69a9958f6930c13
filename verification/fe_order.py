"""Accuracy of the finite-element beam per unknown: h-refinement at fixed order and
p-refinement on a fixed mesh, for four benchmarks with known limits.

Benchmarks (no gravity unless stated; L/h = 945):

* ``elastica``: tip of the cantilever under a dead transverse tip force P L^2/EI = 10
  (max over x, z and the tip slope);
* ``semicircle``: tip under the end moment M = pi EI/L, exactly (0, 2/pi) for any EA
  (no axial or shear force);
* ``greenhill``: self-weight buckling load Gamma_cr of the column without tip mass;
* ``omega1`` .. ``omega3``: natural frequencies with gravity and the tip mass.

Each value is compared with the same FE model's p-converged value (``reference_mesh``,
order ``REFERENCE_ORDER``) -- the discretisation error -- and with the inextensible,
unshearable limit where it is known in closed form (elliptic integrals, 2/pi, 7.837347,
heavy-column shooting), whose difference from the converged FE value is the physics of
extension and shear, O((h/L)^2), not an error.
"""

from __future__ import annotations

import math

import numpy as np

from fem import FEBeam, natural_frequencies
from fem.statics import critical_gravity, end_moment, tip_force
from physics.case import Case
from physics.errors import BadInput, ConvergenceFailure
from verification.elastica import end_loaded_cantilever
from verification.exact import greenhill_gamma, heavy_column_frequencies

NO_GRAVITY = Case.paper(gravity=False, tip_mass_ratio=0.0)
BENCHMARKS = ("elastica", "semicircle", "greenhill", "omega1", "omega2", "omega3")
REFERENCE_ORDER = 10
H_ORDERS = (1, 2, 4, 6)


def _tip(beam, result) -> np.ndarray:
    if not result.success:
        raise ConvergenceFailure(f"static solve failed: {result.message}")
    return np.array(beam.tip(result.q))


def evaluate(benchmark: str, n_el: int, order: int) -> np.ndarray:
    """The benchmark's value(s) on n_el elements of order p (arrays: tip (u, w, psi),
    Gamma_cr, or one frequency)."""
    if benchmark == "elastica":
        beam = FEBeam(NO_GRAVITY, n_el, order=order)
        return _tip(beam, tip_force(beam, 10.0, n_steps=10))
    if benchmark == "semicircle":
        beam = FEBeam(NO_GRAVITY, n_el, order=order)
        return _tip(beam, end_moment(beam, math.pi, n_steps=8))
    if benchmark == "greenhill":
        beam = FEBeam(NO_GRAVITY.replace(gravity=True), n_el, order=order)
        return np.array([critical_gravity(beam).Gamma_cr])
    if benchmark in ("omega1", "omega2", "omega3"):
        k = int(benchmark[-1])
        beam = FEBeam(Case.paper(), n_el, order=order)
        return np.array([natural_frequencies(beam, 3)[k - 1]])
    raise BadInput(f"benchmark must be one of {BENCHMARKS}, got {benchmark!r}")


def inextensible_limit(benchmark: str) -> np.ndarray:
    """The inextensible, unshearable value (closed form or independent shooting)."""
    if benchmark == "elastica":
        exact = end_loaded_cantilever(10.0)
        return np.array([1.0 - exact.x_tip, exact.z_tip, exact.theta_tip])
    if benchmark == "semicircle":
        return np.array([1.0, 2.0 / math.pi, math.pi])
    if benchmark == "greenhill":
        return np.array([greenhill_gamma(0.0)])  # 7.837347, (9/4) j^2
    case = Case.paper()
    return np.array(
        [heavy_column_frequencies(case.Gamma, case.tip_mass_ratio, 3)[int(benchmark[-1]) - 1]]
    )


def _error(value: np.ndarray, reference: np.ndarray) -> float:
    """Largest error, relative for one scalar (Gamma_cr, a frequency), absolute (over L,
    rad) for a tip."""
    if value.size == 1:
        return float(abs(value[0] / reference[0] - 1.0))
    return float(np.max(np.abs(value - reference)))


def observed_order(n_unknowns, errors) -> float:
    """Minus the slope of log error against log n_unknowns over the last three points."""
    n, e = np.asarray(n_unknowns, float)[-3:], np.asarray(errors, float)[-3:]
    if e.size < 2 or np.any(e <= 0):
        return math.nan
    return float(-np.polyfit(np.log(n), np.log(e), 1)[0])


def order_study(
    benchmark: str,
    reference_mesh: int = 4,
    h_meshes=(1, 2, 4, 8),
    p_orders=tuple(range(1, 9)),
    p_mesh: int = 2,
) -> dict:
    """Errors against the p-converged value versus the number of unknowns: h-refinement
    (``h_meshes`` elements) at each order of H_ORDERS, p-refinement (``p_orders``) on
    ``p_mesh`` elements; observed orders and the extension/shear difference."""
    reference = evaluate(benchmark, reference_mesh, REFERENCE_ORDER)
    limit = inextensible_limit(benchmark)

    def row(n_el, p):
        return {
            "n_el": n_el,
            "order": p,
            "n_unknowns": 3 * n_el * p,
            "error": _error(evaluate(benchmark, n_el, p), reference),
        }

    h_rows = {p: [row(n, p) for n in h_meshes if 3 * n * p > 3] for p in H_ORDERS}
    p_rows = [row(p_mesh, p) for p in p_orders]
    return {
        "benchmark": benchmark,
        "reference": reference.tolist(),
        "reference_resolution": {"n_el": reference_mesh, "order": REFERENCE_ORDER},
        "inextensible_limit": limit.tolist(),
        "extension_and_shear": _error(reference, limit),
        "h_refinement": {
            str(p): {
                "rows": rows,
                "observed_order": observed_order(
                    [r["n_unknowns"] for r in rows], [r["error"] for r in rows]
                ),
            }
            for p, rows in h_rows.items()
        },
        "p_refinement": p_rows,
    }
