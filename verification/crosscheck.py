"""The converged cross-check: each model's limit with an error bar, and their agreement.

For one case (0.20 g by default) every quantity of ``QUANTITY_NAMES`` is computed

* by the modal model over the N-sequence ``MODAL_N`` (harmonic balance with
  ``MODAL_HARMONICS`` harmonics for the branch values, whose own H-error is measured at
  the finest N against ``MODAL_HARMONICS_CHECK`` and added to the error bar), and
  extrapolated to N -> infinity by :func:`verification.convergence.limit`;
* by the FE model over a mesh sequence of order-p elements at fixed H through
  :func:`fem_quantities` (an :class:`FEResolution` in, the quantities out; harmonic
  balance of the mixed form), extrapolated in the mesh with the observed order, or the
  formal 2p (measured on the static and frequency benchmarks, README) when the sequence
  is too short to check it; the H-error of its branch values, measured on the finest
  mesh by computing the fold and the peaks again with ``FE_HARMONICS_CHECK`` harmonics
  (:func:`h_check_values`), is added to its error bar; and, with ``FE_STIFFNESS_CHECK``,
  carried to the inextensible, unshearable limit that the modal model describes
  (:func:`add_extensibility`: the finest mesh again with EA and GA_s times k,
  extrapolated linearly in 1/EA), the correction kept as the physical effect of
  extension and shear;

and the two limits of the same physics are compared (:func:`verdict`). Everything runs as a cached study
(verification.study: every finished point is kept, an interrupted run resumes; local
processes or a dask scheduler).
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np

from fem.gll import MAX_ORDER
from solvers.provenance import provenance
from solvers.results import to_jsonable
from physics.case import Case
from analysis.extrapolation import limit
from analysis.models import ModelSpec
from analysis.frc_hb import fold_window, solve_at_harmonics
from verification.quantities import (QUANTITIES, Quantity, branch_values, fold_and_peaks,
                                     frequency_response_run, natural_frequency, point_values)
from verification.store import ResultStore
from verification.study import DEFAULT_CACHE, Study, run_studies, save_points

log = logging.getLogger(__name__)

#: The compared quantities (row names, as in the studies).
QUANTITY_NAMES = ("omega1", "omega1_no_gravity", "threshold", "pd_low", "pd_high",
                  "fold_Omega", "fold_w", "fold_psi", "fold_u", "peak_w", "peak_psi", "peak_u")
#: Quantities of the branch (they carry the harmonic-balance H-error).
BRANCH_NAMES = QUANTITY_NAMES[5:]
#: Relative tolerance of the agreement (issue 12 acceptance): 1e-5 for frequencies and
#: the threshold, 1e-4 for the tip values at the fold and the peaks.
TOLERANCE = {name: 1e-5 for name in QUANTITY_NAMES[:6]} | \
    {name: 1e-4 for name in QUANTITY_NAMES[6:]}
#: Modal N-sequence: even N only (with gravity the error of omega_1 alternates between
#: odd and even N, verification.convergence), up to the basis limit 20.
MODAL_N = (6, 8, 10, 12, 14, 16, 18, 20)
#: Harmonics of the modal branch, and of the check of its H-error at the finest N.
MODAL_HARMONICS = 40
MODAL_HARMONICS_CHECK = 50
#: Default FE sequence: 3 and 4 elements of order 4 (the default FE model is the finer),
#: H = 30 in the rotation with the centreline at 1.5 H (fem.model harmonics_per_dof): the
#: fold values of 3 and 4 elements differ by at most 5e-6, those of H = 30 and 40 by at
#: most 1.2e-5 (README, "FE harmonic balance").
FE_ELEMENTS = (3, 4)
FE_ORDER = 4
FE_HARMONICS = 30
#: H of the FE H-error check (0 or None: not run, and the branch rows of the FE side stay
#: unresolved): the fold and the peaks of every FE branch again with this H
#: (:func:`h_check_values`: a fraction of the whole H = 40 branch, which takes ~6 CPU
#: minutes at 4 elements of order 4).
FE_HARMONICS_CHECK = 40
#: Stiffness factor k of the FE extensibility check (0 or None: not run, and the FE side
#: keeps its finite axial and shear stiffness): every quantity again on the finest mesh
#: with EA and GA_s times k (slenderness times sqrt(k)), which the FE side's values are
#: extrapolated from, linearly in 1/EA, to the inextensible limit (:func:`add_extensibility`;
#: at 0.20 g the FE-minus-modal differences shrink ten- to fifteen-fold from EA to 10 EA,
#: README "What the cross-check shows").
FE_STIFFNESS_CHECK = 10.0
#: Suffix of the H-check values of the branch rows (``fold_Omega_hcheck``, ...).
HCHECK = "_hcheck"
#: The FE threshold (:func:`fem_threshold`): the tongue over these levels (g RMS), with
#: H = 6 (the straight solution converges in H at once: H = 6, 10, 14 give the same
#: minimum to 1e-12). The minimum lies at 0.123 g with gravity and 0.130 g without (modal
#: N = 6); 0.12-0.15 g gives the 0.12-0.20 g minimum to 6e-14 at 3 elements, in 14.3 s
#: instead of 16.9 s (11.7 s instead of 19.9 s without gravity).
FE_THRESHOLD_LEVELS = (0.12, 0.15)
FE_THRESHOLD_HARMONICS = 6
#: Modal registry quantity (and dict key) of each row: the tip-rotation rows take the tip
#: rotation recovered from the moment balance (modal_model.recovery), which converges in N
#: like the integrals (order 3) where the series value at the tip converges at order 1.7-2.
_MODAL_SOURCE = {name: (name, None) for name in QUANTITY_NAMES} | {
    "threshold": ("threshold", "a_x"), "fold_psi": ("fold_psi_balance", None),
    "peak_psi": ("peak_psi_balance", None)}


@dataclass(frozen=True)
class FEResolution:
    """One FE resolution: elements, polynomial order of the element, harmonics H."""

    n_el: int
    order: int = FE_ORDER
    H: int = FE_HARMONICS

    def __post_init__(self):
        for name, low, high in (("n_el", 1, 4096), ("order", 1, MAX_ORDER), ("H", 1, 200)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) \
                    or not low <= value <= high:
                raise ValueError(f"{name} must be an integer in [{low}, {high}], got {value!r}")

    def label(self) -> str:
        return f"{self.n_el} el. p={self.order} H={self.H}"

    def spec(self) -> ModelSpec:
        """The FE model of this resolution (Simo-Reissner)."""
        return ModelSpec(model="fem", elements=self.n_el, element="reissner", order=self.order)


def fem_quantities(case: Case, resolution: FEResolution,
                   harmonics_check: int | None = FE_HARMONICS_CHECK) -> dict:
    """The FE side of the cross-check at one resolution: omega1, omega1_no_gravity, the
    threshold (:func:`fem_threshold`) and the branch values
    (verification.quantities.branch_values of the harmonic-balance frequency response of
    the mixed form, analysis.frc_hb), keyed by row name; with ``harmonics_check``
    also the branch rows at that H (:func:`h_check_values`), keyed ``name + HCHECK``."""
    frc = frequency_response_run(resolution.spec(), case, "hb", harmonics=resolution.H)
    return fem_branch_quantities(case, resolution, frc, harmonics_check)


def _fem_linear(spec: ModelSpec, case: Case) -> dict:
    """omega1, omega1_no_gravity and the threshold (None, with a warning, when the tongue
    cannot be followed on this mesh: its row then lacks this resolution, the others keep
    their values)."""
    try:
        threshold = fem_threshold(spec, case)
    except (ValueError, ArithmeticError) as err:
        log.warning("FE threshold at %s: %s", spec.label(), err)
        threshold = None
    return {"omega1": natural_frequency(spec, case, 1),
            "omega1_no_gravity": natural_frequency(spec, case.replace(gravity=False), 1),
            "threshold": threshold}


def fem_threshold(spec: ModelSpec, case: Case) -> float:
    """a_x at the minimum of the FE tongue (analysis.curves.tongue: the branch-point
    curve of the straight solution's harmonic balance, mixed form, p = 2) over
    FE_THRESHOLD_LEVELS, with FE_THRESHOLD_HARMONICS (and the tongue's own tolerances,
    analysis.curves HB_TONGUE_OPTIONS)."""
    from analysis.curves import level_to_a_x, tongue
    a_x_range = tuple(level_to_a_x(case, v) for v in FE_THRESHOLD_LEVELS)
    result = tongue(spec.build(case.replace(a_x=a_x_range[1]), harmonic_balance=True),
                    a_x_range, method="hb", n_harmonics=FE_THRESHOLD_HARMONICS)
    minima = [sp for sp in result.special_points if sp["kind"] == "minimum" and sp["located"]]
    if not result.success or not minima:
        raise ValueError(f"the FE tongue has no located minimum over {FE_THRESHOLD_LEVELS} g: "
                         f"{result.message}")
    return float(minima[0]["a_x"])


def fem_branch_quantities(case: Case, resolution: FEResolution, frc,
                          harmonics_check: int | None = FE_HARMONICS_CHECK) -> dict:
    """:func:`fem_quantities` from a branch computed elsewhere: ``frc``, the successful
    harmonic-balance frequency response (analysis.frc_hb) of ``resolution.spec()`` at
    ``case`` with ``resolution.H`` harmonics, i.e. the very computation
    :func:`fem_quantities` would make."""
    return {**_fem_linear(resolution.spec(), case),
            **_fem_branch_rows(frc, harmonics_check)}


def _fem_branch_rows(frc, harmonics_check: int | None) -> dict:
    """The branch rows of ``frc`` (verification.quantities.branch_values) and, with
    ``harmonics_check``, their H-check values (:func:`h_check_values`)."""
    located = fold_and_peaks(frc.problem, frc.branch, frc.options)
    out = branch_values(frc, located)
    if harmonics_check:
        out.update(h_check_values(frc, *located, harmonics_check))
    return out


def h_check_values(frc, fold, peaks: dict, harmonics_check: int) -> dict:
    """The branch rows of ``frc`` again with ``harmonics_check`` harmonics, keyed
    ``name + HCHECK``: the fold located again on a short piece of the branch
    (analysis.frc_hb.fold_window), and each amplitude at the point of the new H's
    branch next to its peak (solve_at_harmonics), which is the new H's peak value to
    second order in the peak's shift, the amplitude being stationary there. None each,
    with a warning, when a solve fails (the rows then have no H-error, and stay
    unresolved)."""
    try:
        fine, fine_fold = fold_window(frc, fold, harmonics_check)
        at_peaks = {}
        for name, peak in peaks.items():
            at_peaks[name] = fine.observable_maxima(*solve_at_harmonics(frc, fine, peak.x,
                                                                 peak.lam))[name]
        values = point_values(fine, fine_fold, at_peaks)
    except (ValueError, ArithmeticError) as err:
        log.warning("FE H-check with H=%d: %s", harmonics_check, err)
        values = {}
    return {name + HCHECK: values.get(name) for name in BRANCH_NAMES}


def seed_fem_point(case: Case, resolution: FEResolution, values: dict, cache,
                   wall_time: float) -> None:
    """Write :func:`fem_branch_quantities` ``values`` into the cross-check's cache as
    :func:`run` would write them, so that a run with that resolution reads them instead of
    computing the branch again (the report's FE branch at 0.20 g)."""
    save_points(fem_points(case, resolution), values, wall_time,
                ResultStore(cache, allow_nan=False))


def fem_points(case: Case, resolution: FEResolution) -> list:
    """The study points of the FE side at one resolution (what :func:`seed_fem_point`
    writes)."""
    return _fem_study(case, [resolution.n_el], resolution.H, resolution.order).points(REGISTRY)


def _fem_study(case: Case, fem_elements, fem_harmonics: int, fem_order: int,
               harmonics_check: int | None = FE_HARMONICS_CHECK,
               name: str = "crosscheck-fem") -> Study:
    """The FE side's study: its quantities over the meshes (the H-check values only
    with ``harmonics_check``, which :func:`crosscheck_studies` asks of the finest mesh
    alone)."""
    names = [n for n in FEM_QUANTITIES if harmonics_check or not n.endswith(HCHECK)]
    suffix = "-hcheck" if harmonics_check else ""
    return Study.from_dict({"name": name + suffix, "quantities": names,
                            "models": ["fem"],
                            "resolution": {"elements": list(fem_elements)},
                            "parameters": {"fem_harmonics": fem_harmonics, "order": fem_order,
                                           "harmonics_check": int(harmonics_check or 0)}},
                           REGISTRY, source="<crosscheck>", cases=(case,))


def _fem_branch_point(spec: ModelSpec, case: Case, fem_harmonics: int, order: int,
                      harmonics_check: int) -> dict:
    resolution = FEResolution(spec.elements, order, fem_harmonics)
    frc = frequency_response_run(resolution.spec(), case, "hb", harmonics=resolution.H)
    return _fem_branch_rows(frc, harmonics_check or None)


def _fem_linear_point(spec: ModelSpec, case: Case, order: int) -> dict:
    return _fem_linear(FEResolution(spec.elements, order).spec(), case)


#: Rows that depend neither on H nor on the level (a_x): their own task per mesh, beside
#: the branch's (so the mesh's two tasks run in parallel), shared by every level and H.
LINEAR_NAMES = QUANTITY_NAMES[:3]


def _fem_quantity(key: str) -> Quantity:
    if key in LINEAR_NAMES:
        return Quantity(f"fem_{key}", _fem_linear_point, {"fem": ("elements", "element")},
                        key=key, defaults={"order": FE_ORDER}, ignores=("a_x", "Omega"),
                        group="fem_crosscheck_linear", revision=3)
    return Quantity(f"fem_{key}", _fem_branch_point, {"fem": ("elements", "element")},
                    key=key, defaults={"fem_harmonics": FE_HARMONICS, "order": FE_ORDER,
                                       "harmonics_check": FE_HARMONICS_CHECK},
                    ignores=("Omega",), group="fem_crosscheck", revision=3)


#: The FE quantities as study groups (per resolution one task for the linear rows and one
#: branch for the others, cached per point): the rows, and the branch rows at the check's H.
FEM_QUANTITIES = {f"fem_{key}": _fem_quantity(key)
                  for key in QUANTITY_NAMES + tuple(n + HCHECK for n in BRANCH_NAMES)}
REGISTRY = {**QUANTITIES, **FEM_QUANTITIES}


# --- running -----------------------------------------------------------------------------

def stiffened(case: Case, factor: float) -> Case:
    """``case`` with the FE model's axial and shear stiffness EA, GA_s times ``factor``
    (both scale with the slenderness squared; EI and the modal model are unchanged)."""
    return case.replace(slenderness=case.slenderness * math.sqrt(factor))


def crosscheck_studies(case: Case, modal_N=MODAL_N, fem_elements=FE_ELEMENTS,
                       fem_harmonics: int = FE_HARMONICS, fem_order: int = FE_ORDER,
                       fem_harmonics_check: int | None = FE_HARMONICS_CHECK,
                       modal_harmonics: int = MODAL_HARMONICS,
                       modal_harmonics_check: int | None = MODAL_HARMONICS_CHECK,
                       fem_stiffness_check: float | None = FE_STIFFNESS_CHECK) -> list:
    """The studies :func:`run` computes (the modal N-sequence, its H-check, the FE mesh
    sequence, its H-check and its stiffness check), validated: for a caller that runs
    their tasks elsewhere (the report's pool) before :func:`run` reads them from the
    cache."""
    modal_N = sorted(set(int(n) for n in modal_N))
    fem_elements = sorted(set(int(n) for n in fem_elements))
    if len(modal_N) < 2:
        raise ValueError(f"modal_N needs at least 2 values, got {modal_N}")
    FEResolution(fem_elements[0] if fem_elements else 1, fem_order, fem_harmonics)
    for name, check, H in (("fem_harmonics_check", fem_harmonics_check, fem_harmonics),
                           ("modal_harmonics_check", modal_harmonics_check, modal_harmonics)):
        if check and not (isinstance(check, (int, np.integer)) and H < check <= 200):
            raise ValueError(f"{name} must be 0 (none) or an integer in ({H}, 200], got "
                             f"{check!r}")
    if fem_stiffness_check and not (isinstance(fem_stiffness_check, (int, float, np.number))
                                    and 2.0 <= fem_stiffness_check <= 1e4):
        raise ValueError(f"fem_stiffness_check must be 0 (none) or a number in [2, 1e4], got "
                         f"{fem_stiffness_check!r}")
    modal_names = sorted({_MODAL_SOURCE[n][0] for n in QUANTITY_NAMES})
    studies = [Study.from_dict({"name": "crosscheck-modal", "quantities": modal_names,
                                "models": ["modal"],
                                "resolution": {"N": modal_N, "harmonics": [modal_harmonics]},
                                "parameters": {"method": "hb"}},
                               REGISTRY, source="<crosscheck>", cases=(case,))]
    if modal_harmonics_check:
        studies.append(Study.from_dict(
            {"name": "crosscheck-modal-H",
             "quantities": [_MODAL_SOURCE[n][0] for n in BRANCH_NAMES], "models": ["modal"],
             "resolution": {"N": [modal_N[-1]], "harmonics": [modal_harmonics_check]},
             "parameters": {"method": "hb"}}, REGISTRY, source="<crosscheck>", cases=(case,)))
    if len(fem_elements) > 1:     # the H-check only where it is used: the finest mesh
        studies.append(_fem_study(case, fem_elements[:-1], fem_harmonics, fem_order, None))
    if fem_elements:
        studies.append(_fem_study(case, fem_elements[-1:], fem_harmonics, fem_order,
                                  fem_harmonics_check))
    if fem_elements and fem_stiffness_check:
        studies.append(_fem_study(stiffened(case, fem_stiffness_check), fem_elements[-1:],
                                  fem_harmonics, fem_order, None, "crosscheck-fem-stiff"))
    return studies


def run(case: Case, modal_N=MODAL_N, fem_elements=FE_ELEMENTS, fem_harmonics: int = FE_HARMONICS,
        fem_order: int = FE_ORDER, fem_harmonics_check: int | None = FE_HARMONICS_CHECK,
        modal_harmonics: int = MODAL_HARMONICS,
        modal_harmonics_check: int | None = MODAL_HARMONICS_CHECK,
        fem_stiffness_check: float | None = FE_STIFFNESS_CHECK, scheduler: str | None = None,
        max_workers: int = 2, cache=DEFAULT_CACHE, progress: bool = True) -> dict:
    """Compute both sides as one cached study and compare them.

    Returns {"case", "rows", "modal", "fem", "success", "failures", "study", "timing",
    "settings", "provenance"}: ``rows`` one dict per quantity (:func:`verdict`),
    ``modal`` / ``fem`` the sequences and limits (a failed point leaves its resolution out
    of the sequence), ``failures`` the points that failed and why.
    """
    modal_N = sorted(set(int(n) for n in modal_N))
    fem_elements = sorted(set(int(n) for n in fem_elements))
    start = time.perf_counter()
    studies = crosscheck_studies(case, modal_N, fem_elements, fem_harmonics, fem_order,
                                 fem_harmonics_check, modal_harmonics, modal_harmonics_check,
                                 fem_stiffness_check)
    results = run_studies(studies, REGISTRY, scheduler=scheduler, max_workers=max_workers,
                          cache=cache, progress=progress, cost=expected_cost)
    rows = [row for res in results for row in res.rows]
    own = [row for row in rows if row["case"]["slenderness"] == case.slenderness]
    modal = modal_side(own, modal_N, modal_harmonics, modal_harmonics_check)
    fem = fem_side(own, fem_elements, fem_harmonics, fem_order, fem_harmonics_check)
    if fem_elements and fem_stiffness_check:
        stiff = [row for row in rows if row["case"]["slenderness"] != case.slenderness]
        add_extensibility(fem, stiff, fem_elements[-1], fem_stiffness_check)
    table = [verdict(name, modal[name], fem[name], TOLERANCE[name]) for name in QUANTITY_NAMES]
    timing = {"wall_time": time.perf_counter() - start,
              "computed_worker_time": _task_time(r for r in rows if not r["cached"]),
              "modal_worker_time": _task_time(r for r in rows if r.get("model") == "modal"),
              "fem_worker_time": _task_time(r for r in rows if r.get("model") == "fem")}
    failures = [{k: row.get(k) for k in ("quantity", "model", "N", "elements", "harmonics",
                                          "error")} for row in rows if row["value"] is None]
    return to_jsonable({
        "case": case.to_dict(), "rows": table, "modal": modal, "fem": fem,
        "success": not failures, "failures": failures,
        "settings": {"modal_N": modal_N, "modal_harmonics": modal_harmonics,
                     "modal_harmonics_check": modal_harmonics_check,
                     "fem_elements": fem_elements, "fem_harmonics": fem_harmonics,
                     "fem_order": fem_order, "fem_harmonics_check": fem_harmonics_check,
                     "fem_stiffness_check": fem_stiffness_check, "tolerance": TOLERANCE},
        "study": [{k: getattr(r, k) for k in ("name", "success", "message", "n_points",
                                              "n_computed", "n_cached", "n_failed")}
                  for r in results],
        "timing": timing, "provenance": provenance()})


def expected_cost(point) -> float:
    """A point's rough relative cost, so that the longest start first: FE branches
    (elements^3 H^3: the dense condensed LU; the linear rows' tongue at H = 6) before the
    modal ones (N^3 H^3; a linear
    quantity, without H, as H = 20: the N = 20 threshold costs about half the N = 20
    branch at H = 30)."""
    H = point.parameters.get("fem_harmonics", point.parameters.get("harmonics", 20))
    if point.spec.model == "fem" and "fem_harmonics" not in point.parameters:
        H = FE_THRESHOLD_HARMONICS                      # the linear rows: the H = 6 tongue
    if point.spec.model == "fem":
        return 1e6 * (point.spec.elements * H) ** 3
    return float(point.spec.N * H) ** 3


def _task_time(rows) -> float:
    """Worker seconds of the tasks behind ``rows`` (the points of one group and case
    share one task and its time)."""
    tasks = {(REGISTRY[r["quantity"]].group, r["key"] if REGISTRY[r["quantity"]].group ==
              r["quantity"] else r.get("N"), r.get("elements"), r.get("harmonics"), r["model"],
              r["case"]["slenderness"]): r["wall_time"] or 0.0 for r in rows}
    return float(sum(tasks.values()))


def _values(rows, quantity: str, key_name: str, key: str | None = None, **match) -> dict:
    """{resolution: value} of the rows of ``quantity`` that match."""
    out = {}
    for row in rows:
        if row["quantity"] != quantity or row["value"] is None:
            continue
        if any(row.get(k) != v for k, v in match.items()):
            continue
        value = row["value"][key] if key else row["value"]
        if value is not None:
            out[row[key_name]] = float(value)
    return out


def modal_side(rows, modal_N, harmonics: int, harmonics_check: int | None) -> dict:
    """Per quantity: the N-sequence, its limit in N (h = 1/N) and, for the branch values,
    the H-error at the finest N (|f(H_check) - f(H)|), added to the error bar."""
    out = {}
    for name in QUANTITY_NAMES:
        quantity, key = _MODAL_SOURCE[name]
        match = {"model": "modal"}
        if name in BRANCH_NAMES:
            match["harmonics"] = harmonics
        seq = _values(rows, quantity, "N", key, **match)
        entry = _side(seq, "N", None, f"modal N={max(seq) if seq else '-'}")
        if name in BRANCH_NAMES and harmonics_check and seq:
            check = _values(rows, quantity, "N", key, model="modal", harmonics=harmonics_check)
            entry["resolution"] += f", HB H={harmonics}"
            if not _add_h_error(entry, seq, check, harmonics_check, "N"):
                entry.update(H_error=None, error=None, status="unresolved")
                entry["resolution"] += f" (the H={harmonics_check} check failed: H-error unknown)"
        elif name in BRANCH_NAMES:
            entry["resolution"] += f", HB H={harmonics} (H-error not measured)"
        out[name] = entry
    return out


def fem_side(rows, fem_elements, fem_harmonics: int, order: int,
             harmonics_check: int | None = None) -> dict:
    """Per quantity: the mesh sequence at fixed H and its limit (h = 1/elements, the formal
    order 2p when too short to check); for the branch values the H-error on the finest
    mesh (|f(H_check) - f(H)|) is added to the error bar, or, without the check, they are
    unresolved."""
    out = {}
    for name in QUANTITY_NAMES:
        if not fem_elements:
            out[name] = {"value": None, "error": None, "status": "not computed",
                         "resolution": "not computed by the FE side", "sequence": {}}
            continue
        fem_rows = [r for r in rows if r.get("fem_harmonics", fem_harmonics) == fem_harmonics]
        seq = _values(fem_rows, f"fem_{name}", "elements", None, model="fem")
        label = f"FE reissner {max(seq) if seq else '-'} el. p={order} H={fem_harmonics}"
        entry = _side(seq, "elements", 2.0 * order, label)
        if name in BRANCH_NAMES:
            _add_fem_h_error(entry, rows, name, seq, fem_harmonics, harmonics_check)
        out[name] = entry
    return out


def _add_fem_h_error(entry: dict, rows, name: str, seq: dict, harmonics: int,
                     harmonics_check: int | None) -> None:
    """The FE branch value's H-error on the finest mesh, added to its error bar; without
    the check the row is unresolved (its error unknown)."""
    check = _values([r for r in rows if r.get("fem_harmonics") == harmonics],
                    f"fem_{name}{HCHECK}", "elements", None,
                    model="fem") if harmonics_check else {}
    if not _add_h_error(entry, seq, check, harmonics_check, "elements"):
        entry.update(H_error=None, error=None, status="unresolved")
        entry["resolution"] += " (H-error not estimated: --fem-harmonics-check)"


def _add_h_error(entry: dict, seq: dict, check: dict, harmonics_check, axis: str) -> bool:
    """Correct the entry's value by f(H_check) - f(H) at the finest resolution both
    sequences hold (the finer H is the better estimate; its H-error, taken to be that
    of every resolution), add its size to the error bar (conservative: it bounds the
    error of f(H), not only of f(H_check)) and say so in its resolution; False when
    there is no such resolution."""
    common = sorted(set(check) & set(seq))
    if not common:
        return False
    n = common[-1]
    correction = check[n] - seq[n]
    entry["H_error"] = abs(correction)
    entry["value"] += correction
    if entry["error"] is not None:
        entry["error"] += abs(correction)
    entry["resolution"] += (f" (H-correction {correction:+.2g} from H={harmonics_check} at "
                            f"{axis}={n}, its size added to the error bar)")
    return True


def add_extensibility(fem: dict, stiff_rows, finest: int, factor: float) -> None:
    """Carry each FE entry of :func:`fem_side` to the inextensible limit (EA, GA_s ->
    infinity) that the modal model describes: with f(1) its value on the finest mesh and
    f(k) that of the same mesh with the stiffness times k (``stiff_rows``), linear
    extrapolation in 1/EA adds the correction (f(k) - f(1)) k / (k - 1), kept as
    ``extensibility`` (the limit minus the FE value: the effect of extension and shear)
    beside ``finite_stiffness_value``. The error of the extrapolation, with
    f = f0 + a / EA + b / EA^2, is b / (k EA^2): at most |correction| / k where the
    quadratic term is no larger than the linear one (|b / EA| <= |a|), which is added to
    the error bar. Without f(k) the entry is unresolved."""
    for name, entry in fem.items():
        base = entry.get("sequence", {}).get(str(finest))
        if entry.get("value") is None or base is None:
            continue
        stiff = _values(stiff_rows, f"fem_{name}", "elements", None, model="fem").get(finest)
        if stiff is None:
            entry.update(error=None, status="unresolved", extensibility=None)
            entry["resolution"] += f" (the EA x {factor:g} check failed: not extrapolated)"
            continue
        correction = (stiff - base) * factor / (factor - 1.0)
        entry.update(finite_stiffness_value=entry["value"], extensibility=correction)
        entry["value"] += correction
        if entry["error"] is not None:
            entry["error"] += abs(correction) / factor
        entry["resolution"] += (f" (inextensible limit: {correction:+.2g} from EA x {factor:g} "
                                f"at elements={finest}, 1/{factor:g} of it added to the error "
                                f"bar)")


def extensibility_effect(row: dict) -> float | None:
    """The effect of extension and shear on the FE value of a :func:`verdict` row,
    relative to the modal limit: minus its ``extensibility`` correction over |modal|, or
    None without the stiffness check."""
    correction, modal = row["fem"].get("extensibility"), row["modal"]["value"]
    return None if correction is None or modal is None else -correction / abs(modal)


def _side(seq: dict, axis: str, formal_order, label: str) -> dict:
    """{"value", "error", "status", "resolution", "sequence", "limit"} of one sequence."""
    levels = sorted(seq)
    if not levels:
        return {"value": None, "error": None, "status": "failed", "resolution": label,
                "sequence": {}}
    if len(levels) == 1:
        return {"value": seq[levels[0]], "error": None, "status": "unresolved",
                "resolution": f"{label}: one resolution",
                "sequence": {str(levels[0]): seq[levels[0]]}}
    lim = limit(1.0 / np.array(levels, dtype=float), [seq[n] for n in levels], formal_order)
    return {"value": lim.value, "error": lim.error, "status": lim.status,
            "resolution": f"{label}, {lim.status} ({lim.message})",
            "sequence": {str(n): seq[n] for n in levels}, "limit": lim.to_dict()}


def verdict(name: str, modal: dict, fem: dict, tolerance: float) -> dict:
    """One row: both limits, their difference, the combined error (root sum of squares)
    and the verdict: "agree" when the difference is within the combined error and the
    combined error within the tolerance (relative to the modal value), "disagree" when
    the difference exceeds the combined error, else "unresolved" (a side without a
    resolved limit, or error bars wider than the tolerance)."""
    row = {"quantity": name,
           "modal": {k: modal.get(k) for k in ("value", "error", "resolution")},
           "fem": {k: fem.get(k) for k in ("value", "error", "resolution", "extensibility")},
           "difference": None, "relative_difference": None, "combined_error": None,
           "tolerance": tolerance, "verdict": "unresolved"}
    if modal.get("value") is None or fem.get("value") is None:
        return row
    difference = fem["value"] - modal["value"]
    row["difference"] = difference
    row["relative_difference"] = difference / abs(modal["value"])
    if modal.get("error") is None or fem.get("error") is None:
        return row
    combined = math.hypot(modal["error"], fem["error"])
    row["combined_error"] = combined
    resolved = modal["status"] != "unresolved" and fem["status"] != "unresolved"
    if abs(difference) > combined and resolved:
        row["verdict"] = "disagree"
    elif resolved and combined <= tolerance * abs(modal["value"]):
        row["verdict"] = "agree"
    return row


__all__ = ["BRANCH_NAMES", "FEResolution", "FEM_QUANTITIES", "add_extensibility",
           "extensibility_effect",
           "fem_branch_quantities", "stiffened",
           "seed_fem_point", "MODAL_N", "QUANTITY_NAMES",
           "REGISTRY", "TOLERANCE", "fem_quantities", "run", "verdict"]
