"""The converged cross-check: each model's limit with an error bar, and their agreement.

For one case (0.20 g by default) every quantity of its configuration (``QUANTITY_NAMES``
for the paper's parametric one; for a forced one, a transverse body acceleration, omega_1,
the static sag where there is one and the primary resonance's fold and peaks:
:func:`quantity_names`, with the default resolutions :func:`resolutions`) is computed

* by the modal model over the N-sequence ``MODAL_N`` (harmonic balance with
  ``MODAL_HARMONICS`` harmonics for the branch values, whose own H-error is measured at
  the finest N against ``MODAL_HARMONICS_CHECK`` and added to the error bar), and
  extrapolated to N -> infinity by :func:`verification.convergence.limit`;
* by the FE model over a mesh sequence of order-p elements at fixed H through
  :func:`fem_quantities` (an :class:`FEResolution` in, the quantities out; harmonic
  balance of the mixed form), extrapolated in the mesh with the observed order, or the
  formal 2p (measured on the static and frequency benchmarks, verification.fe_order) when the
  sequence
  is too short to check it; the H-error of its branch values, measured on the finest
  mesh by computing the fold and the peaks again with ``FE_HARMONICS_CHECK`` harmonics
  (:func:`h_check_values`), is added to its error bar; and, with ``FE_STIFFNESS_CHECK``,
  carried to the inextensible, unshearable limit that the modal model describes
  (:func:`add_extensibility`: the finest mesh again with EA and GA_s times k,
  extrapolated linearly in 1/EA), the correction kept as the physical effect of
  extension and shear;

and the two limits of the same physics are compared (verification.verdicts.crosscheck_row).
Everything runs as a cached study
(verification.study: every finished point is kept, an interrupted run resumes; local
processes or a dask scheduler).

Modules: ``settings`` (quantities, tolerances, default resolutions), ``fe_points`` (the FE
quantities as study groups), ``limits`` (each side's limit and error bar), ``run`` (the
studies and the rows), ``result`` (the result: its dict drawn and tabulated), ``refine``
(the rounds that raise the resolution dominating an unresolved row's error bar:
:func:`run_refined`), ``levels`` (the cross-check over a range of levels); the verdict rule
is verification.verdicts.crosscheck_row.
"""

from verification.crosscheck.fe_points import (
    FEM_QUANTITIES,
    REGISTRY,
    FEResolution,
    fem_branch_quantities,
    fem_quantities,
    fem_threshold,
    h_check_values,
    stiffened,
    stored_response_key,
)
from verification.crosscheck.limits import (
    add_extensibility,
    extensibility_effect,
    fem_side,
    modal_side,
)
from verification.crosscheck.refine import run_refined
from verification.crosscheck.result import CrosscheckResult
from verification.crosscheck.run import configuration, crosscheck_studies, expected_cost, run
from verification.crosscheck.settings import (
    BRANCH_NAMES,
    FE_ELEMENTS,
    FE_HARMONICS,
    FE_HARMONICS_CHECK,
    FE_ORDER,
    FE_STIFFNESS_CHECK,
    FORCED,
    HCHECK,
    LINEAR_NAMES,
    MODAL_HARMONICS,
    MODAL_HARMONICS_CHECK,
    MODAL_N,
    PARAMETRIC,
    QUANTITY_NAMES,
    STATIC_NAMES,
    TOLERANCE,
    Resolutions,
    quantity_names,
    resolutions,
)

__all__ = [
    "BRANCH_NAMES",
    "CrosscheckResult",
    "FEM_QUANTITIES",
    "FEResolution",
    "FE_ELEMENTS",
    "FE_HARMONICS",
    "FE_HARMONICS_CHECK",
    "FE_ORDER",
    "FE_STIFFNESS_CHECK",
    "FORCED",
    "HCHECK",
    "LINEAR_NAMES",
    "MODAL_HARMONICS",
    "MODAL_HARMONICS_CHECK",
    "MODAL_N",
    "PARAMETRIC",
    "QUANTITY_NAMES",
    "REGISTRY",
    "Resolutions",
    "STATIC_NAMES",
    "TOLERANCE",
    "add_extensibility",
    "configuration",
    "crosscheck_studies",
    "expected_cost",
    "extensibility_effect",
    "fem_branch_quantities",
    "fem_quantities",
    "fem_side",
    "fem_threshold",
    "h_check_values",
    "modal_side",
    "quantity_names",
    "resolutions",
    "run",
    "run_refined",
    "stiffened",
    "stored_response_key",
]
