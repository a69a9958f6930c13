"""The FE side of the cross-check: its quantities at one resolution (the frequencies, the
threshold, the branch values and their check at a higher H), registered as study groups,
the branch shared with the report through verification.branches."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from analysis.frc_hb import fold_window, solve_at_harmonics
from analysis.models import ModelSpec
from analysis.response import model_response
from fem.gll import MAX_ORDER
from physics.case import Case
from physics.errors import BadInput, ConvergenceFailure, NoSolution
from verification.branches import response_key, stored_response
from verification.crosscheck.settings import (
    BRANCH_NAMES,
    FE_HARMONICS,
    FE_HARMONICS_CHECK,
    FE_ORDER,
    FE_THRESHOLD_HARMONICS,
    FE_THRESHOLD_LEVELS,
    HCHECK,
    LINEAR_NAMES,
    QUANTITY_NAMES,
    STATIC_NAMES,
    quantity_names,
)
from verification.evaluations import (
    branch_values,
    fold_and_peaks,
    natural_frequency,
    point_values,
    static_tip,
)
from verification.quantities import QUANTITIES, Quantity
from verification.study import Study

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class FEResolution:
    """One FE resolution: elements, polynomial order of the element, harmonics H."""

    n_el: int
    order: int = FE_ORDER
    n_harmonics: int = FE_HARMONICS

    def __post_init__(self):
        for name, low, high in (
            ("n_el", 1, 4096),
            ("order", 1, MAX_ORDER),
            ("n_harmonics", 1, 200),
        ):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, np.integer))
                or not low <= value <= high
            ):
                raise BadInput(f"{name} must be an integer in [{low}, {high}], got {value!r}")

    def label(self) -> str:
        return f"{self.n_el} el. p={self.order} H={self.n_harmonics}"

    def spec(self) -> ModelSpec:
        """The FE model of this resolution (Simo-Reissner)."""
        return ModelSpec(model="fem", n_el=self.n_el, element="reissner", order=self.order)


def fem_quantities(
    case: Case, resolution: FEResolution, n_harmonics_check: int | None = FE_HARMONICS_CHECK
) -> dict:
    """The FE side of the cross-check at one resolution: omega1, omega1_no_gravity, the
    threshold (:func:`fem_threshold`) and the branch values
    (verification.evaluations.branch_values of the harmonic-balance frequency response of
    the mixed form, analysis.frc_hb), keyed by row name; with ``n_harmonics_check``
    also the branch rows at that H (:func:`h_check_values`), keyed ``name + HCHECK``."""
    return fem_branch_quantities(case, resolution, _branch(case, resolution), n_harmonics_check)


def _fem_linear(spec: ModelSpec, case: Case) -> dict:
    """omega1, omega1_no_gravity and, for a parametric case, the threshold (None, with a
    warning, when the tongue cannot be followed on this mesh: its row then lacks this
    resolution, the others keep their values), for a forced one the static tip values
    (verification.evaluations.static_tip)."""
    out = {
        "omega1": natural_frequency(spec, case, 1),
        "omega1_no_gravity": natural_frequency(spec, case.replace(gravity=False), 1),
    }
    if case.excitation == "forced":
        return out | static_tip(spec, case)
    try:
        out["threshold"] = fem_threshold(spec, case)
    except ArithmeticError as err:
        log.warning("FE threshold at %s: %s", spec.label(), err)
        out["threshold"] = None
    return out


def fem_threshold(spec: ModelSpec, case: Case) -> float:
    """a_x at the minimum of the FE tongue (analysis.curves.tongue: the branch-point
    curve of the straight solution's harmonic balance, mixed form, p = 2) over
    FE_THRESHOLD_LEVELS, with FE_THRESHOLD_HARMONICS (and the tongue's own tolerances,
    analysis.curves HB_TONGUE_OPTIONS)."""
    from analysis.curves import level_to_a_x, tongue

    a_x_range = tuple(level_to_a_x(case, v) for v in FE_THRESHOLD_LEVELS)
    result = tongue(
        spec.build(case.replace(a_x=a_x_range[1]), harmonic_balance=True),
        a_x_range,
        method="hb",
        n_harmonics=FE_THRESHOLD_HARMONICS,
    )
    minima = [sp for sp in result.special_points if sp["kind"] == "minimum" and sp["located"]]
    if not result.success or not minima:
        raise NoSolution(
            f"the FE tongue has no located minimum over {FE_THRESHOLD_LEVELS} g: {result.message}"
        )
    return float(minima[0]["a_x"])


def fem_branch_quantities(
    case: Case, resolution: FEResolution, frc, n_harmonics_check: int | None = FE_HARMONICS_CHECK
) -> dict:
    """:func:`fem_quantities` from a branch computed elsewhere: ``frc``, the successful
    harmonic-balance frequency response (analysis.frc_hb) of ``resolution.spec()`` at
    ``case`` with ``resolution.n_harmonics`` harmonics, i.e. the very computation
    :func:`fem_quantities` would make."""
    return {**_fem_linear(resolution.spec(), case), **_fem_branch_rows(frc, n_harmonics_check)}


def _fem_branch_rows(frc, n_harmonics_check: int | None) -> dict:
    """The branch rows of ``frc`` (verification.evaluations.branch_values) and, with
    ``n_harmonics_check``, their H-check values (:func:`h_check_values`)."""
    located = fold_and_peaks(frc.problem, frc.branch, frc.options)
    out = branch_values(frc, located)
    if n_harmonics_check:
        out.update(h_check_values(frc, *located, n_harmonics_check))
    return out


def h_check_values(frc, fold, peaks: dict, n_harmonics_check: int) -> dict:
    """The branch rows of ``frc`` again with ``n_harmonics_check`` harmonics, keyed
    ``name + HCHECK``: the fold located again on a short piece of the branch
    (analysis.frc_hb.fold_window), and each amplitude at the point of the new H's
    branch next to its peak (solve_at_harmonics), which is the new H's peak value to
    second order in the peak's shift, the amplitude being stationary there. None each,
    with a warning, when a solve fails (the rows then have no H-error, and stay
    unresolved)."""
    try:
        fine, fine_fold = fold_window(frc, fold, n_harmonics_check)
        at_peaks = {}
        for name, peak in peaks.items():
            at_peaks[name] = fine.observable_maxima(
                *solve_at_harmonics(frc, fine, peak.x, peak.lam)
            )[name]
        values = point_values(fine, fine_fold, at_peaks)
    except ArithmeticError as err:
        log.warning("FE H-check with H=%d: %s", n_harmonics_check, err)
        values = {}
    return {name + HCHECK: values.get(name) for name in BRANCH_NAMES}


def _fem_study(
    case: Case,
    fem_n_el,
    fem_n_harmonics: int,
    fem_order: int,
    n_harmonics_check: int | None = FE_HARMONICS_CHECK,
    name: str = "crosscheck-fem",
) -> Study:
    """The FE side's study: its quantities over the meshes (the H-check values only
    with ``n_harmonics_check``, which :func:`crosscheck_studies` asks of the finest mesh
    alone)."""
    rows = quantity_names(case) + (
        tuple(n + HCHECK for n in BRANCH_NAMES) if n_harmonics_check else ()
    )
    names = [f"fem_{n}" for n in rows]
    suffix = "-hcheck" if n_harmonics_check else ""
    return Study.from_dict(
        {
            "name": name + suffix,
            "quantities": names,
            "models": ["fem"],
            "resolution": {"n_el": list(fem_n_el)},
            "parameters": {
                "fem_n_harmonics": fem_n_harmonics,
                "order": fem_order,
                "n_harmonics_check": int(n_harmonics_check or 0),
            },
        },
        REGISTRY,
        source="<crosscheck>",
        cases=(case,),
    )


def _fem_branch_point(
    spec: ModelSpec,
    case: Case,
    fem_n_harmonics: int,
    order: int,
    n_harmonics_check: int,
    store=None,
) -> dict:
    """The branch rows of one FE resolution, its branch read from (or kept in) the stored
    responses under ``store`` (verification.branches), where the report's FE sections
    find it too."""
    resolution = FEResolution(spec.n_el, order, fem_n_harmonics)
    return _fem_branch_rows(_branch(case, resolution, store), n_harmonics_check or None)


def _branch(case: Case, resolution: "FEResolution", store=None):
    """The successful FE frequency response of ``resolution`` at ``case`` (stored under
    ``store`` when given; a forced case's, which only the cross-check reads, up to its
    peak's fold and the peaks and not stored); ConvergenceFailure when it did not
    close."""
    if case.excitation == "forced":
        frc = model_response(
            resolution.spec(),
            case,
            "hb",
            n_harmonics=resolution.n_harmonics,
            stability=False,
            to_peaks=True,
        )
    else:
        frc = stored_response(resolution.spec(), case, resolution.n_harmonics, store)
    if not frc.success:
        raise ConvergenceFailure(
            f"FE frequency response at {resolution.label()} failed: {frc.message}"
        )
    return frc


def stored_response_key(point) -> str | None:
    """The key of the stored response (verification.branches) a study point's task reads
    or writes, None for a point that reads none: the branch rows of the FE side."""
    if point.quantity.compute is not _fem_branch_point or point.case.excitation == "forced":
        return None
    return response_key(
        FEResolution(
            point.spec.n_el, point.parameters["order"], point.parameters["fem_n_harmonics"]
        ).spec(),
        point.case,
        point.parameters["fem_n_harmonics"],
    )


def _fem_linear_point(spec: ModelSpec, case: Case, order: int) -> dict:
    return _fem_linear(FEResolution(spec.n_el, order).spec(), case)


def _fem_quantity(key: str) -> Quantity:
    if key in LINEAR_NAMES + STATIC_NAMES:
        return Quantity(
            f"fem_{key}",
            _fem_linear_point,
            {"fem": ("n_el", "element")},
            key=key,
            defaults={"order": FE_ORDER},
            ignores=("a_x", "a_z", "Omega"),
            group="fem_crosscheck_linear",
            revision=3,
        )
    return Quantity(
        f"fem_{key}",
        _fem_branch_point,
        {"fem": ("n_el", "element")},
        key=key,
        defaults={
            "fem_n_harmonics": FE_HARMONICS,
            "order": FE_ORDER,
            "n_harmonics_check": FE_HARMONICS_CHECK,
        },
        ignores=("Omega",),
        group="fem_crosscheck",
        revision=3,
        uses_store=True,
    )


#: The FE quantities as study groups (per resolution one task for the linear rows and one
#: branch for the others, cached per point): the rows, and the branch rows at the check's H.
FEM_QUANTITIES = {
    f"fem_{key}": _fem_quantity(key)
    for key in QUANTITY_NAMES + STATIC_NAMES + tuple(n + HCHECK for n in BRANCH_NAMES)
}


REGISTRY = {**QUANTITIES, **FEM_QUANTITIES}


def stiffened(case: Case, factor: float) -> Case:
    """``case`` with the FE model's axial and shear stiffness EA, GA_s times ``factor``
    (both scale with the slenderness squared; EI and the modal model are unchanged)."""
    return case.replace(slenderness=case.slenderness * math.sqrt(factor))
