"""Running the cross-check: both sides as one cached study, their limits and the
verdict of every row."""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from physics.case import Case
from physics.errors import BadInput
from solvers.provenance import provenance
from solvers.results import to_jsonable
from verification.crosscheck.fe_points import REGISTRY, FEResolution, _fem_study, stiffened
from verification.crosscheck.limits import add_extensibility, fem_side, modal_side
from verification.crosscheck.result import CrosscheckResult
from verification.crosscheck.settings import (
    _MODAL_SOURCE,
    BRANCH_NAMES,
    FE_THRESHOLD_HARMONICS,
    TOLERANCE,
    Resolutions,
    quantity_names,
    resolutions,
)
from verification.study import DEFAULT_CACHE, NOT_STARTED, Study, run_studies
from verification.verdicts import crosscheck_row


def configuration(case: Case, **overrides) -> Resolutions:
    """The resolutions of ``case``'s cross-check: its configuration's defaults
    (settings.resolutions) with ``overrides`` (Resolutions fields) replaced, validated.
    A check of 0 or None is not run; the stiffness check runs on ``fem_stiffness_n_el``
    when that is one of the meshes, else on the finest."""
    unknown = set(overrides) - {f.name for f in dataclasses.fields(Resolutions)}
    if unknown:
        raise BadInput(f"unknown cross-check setting(s) {sorted(unknown)}")
    res = dataclasses.replace(resolutions(case), **overrides)
    modal_N = tuple(sorted(set(int(n) for n in res.modal_N)))
    fem_n_el = tuple(sorted(set(int(n) for n in res.fem_n_el)))
    if len(modal_N) < 2:
        raise BadInput(f"modal_N needs at least 2 values, got {list(modal_N)}")
    FEResolution(fem_n_el[0] if fem_n_el else 1, res.fem_order, res.fem_n_harmonics)
    for name, check, H in (
        ("fem_n_harmonics_check", res.fem_n_harmonics_check, res.fem_n_harmonics),
        ("modal_n_harmonics_check", res.modal_n_harmonics_check, res.modal_n_harmonics),
    ):
        if check and not (isinstance(check, (int, np.integer)) and H < check <= 200):
            raise BadInput(f"{name} must be 0 (none) or an integer in ({H}, 200], got {check!r}")
    k = res.fem_stiffness_check
    if k and not (isinstance(k, (int, float, np.number)) and 2.0 <= k <= 1e4):
        raise BadInput(f"fem_stiffness_check must be 0 (none) or a number in [2, 1e4], got {k!r}")
    stiff_mesh = (
        res.fem_stiffness_n_el
        if res.fem_stiffness_n_el in fem_n_el
        else (fem_n_el[-1] if fem_n_el else None)
    )
    return dataclasses.replace(
        res,
        modal_N=modal_N,
        fem_n_el=fem_n_el,
        fem_checked_n_el=tuple(n for n in fem_n_el[:-1] if n in set(res.fem_checked_n_el)),
        fem_n_harmonics_check=res.fem_n_harmonics_check or None,
        modal_n_harmonics_check=res.modal_n_harmonics_check or None,
        fem_stiffness_check=k or None,
        fem_stiffness_n_el=stiff_mesh,
    )


def crosscheck_studies(case: Case, **overrides) -> list:
    """The studies :func:`run` computes (the modal N-sequence, its H-check, the FE mesh
    sequence, its H-check and its stiffness check) for ``case`` with the resolutions of
    :func:`configuration` (``overrides``: Resolutions fields), validated: for a caller
    that runs their tasks elsewhere (the report's pool) before :func:`run` reads them
    from the cache."""
    res = configuration(case, **overrides)
    names = quantity_names(case)
    branch = [n for n in names if n in BRANCH_NAMES]
    modal_names = sorted({_MODAL_SOURCE[n][0] for n in names})
    studies = [
        Study.from_dict(
            {
                "name": "crosscheck-modal",
                "quantities": modal_names,
                "models": ["modal"],
                "resolution": {"N": list(res.modal_N), "n_harmonics": [res.modal_n_harmonics]},
                "parameters": {"method": "hb"},
            },
            REGISTRY,
            source="<crosscheck>",
            cases=(case,),
        )
    ]
    if res.modal_n_harmonics_check:
        studies.append(
            Study.from_dict(
                {
                    "name": "crosscheck-modal-H",
                    "quantities": [_MODAL_SOURCE[n][0] for n in branch],
                    "models": ["modal"],
                    "resolution": {
                        "N": [res.modal_N[-1]],
                        "n_harmonics": [res.modal_n_harmonics_check],
                    },
                    "parameters": {"method": "hb"},
                },
                REGISTRY,
                source="<crosscheck>",
                cases=(case,),
            )
        )
    fem_n_el = res.fem_n_el
    # the H-check only where it is used, the finest mesh (and where refinement keeps it)
    checked = res.fem_checked_n_el + fem_n_el[-1:]
    unchecked = [n for n in fem_n_el if n not in checked]
    if unchecked:
        studies.append(_fem_study(case, unchecked, res.fem_n_harmonics, res.fem_order, None))
    if fem_n_el:
        studies.append(
            _fem_study(case, checked, res.fem_n_harmonics, res.fem_order, res.fem_n_harmonics_check)
        )
    if fem_n_el and res.fem_stiffness_check:
        studies.append(
            _fem_study(
                stiffened(case, res.fem_stiffness_check),
                (res.fem_stiffness_n_el,),
                res.fem_n_harmonics,
                res.fem_order,
                None,
                "crosscheck-fem-stiff",
            )
        )
    return studies


def run(
    case: Case,
    *,
    scheduler: str | None = None,
    max_workers: int = 2,
    cache=DEFAULT_CACHE,
    progress: bool = True,
    deadline: float | None = None,
    **overrides,
) -> CrosscheckResult:
    """Compute both sides as one cached study and compare them.

    Parameters
    ----------
    case : the case; its configuration (settings.quantity_names, settings.resolutions)
        sets the rows and the default resolutions.
    scheduler, max_workers, cache, progress : how the studies run (verification.study).
    deadline : a time.monotonic() value after which no point starts (verification.study
        run_studies); the points not started are counted in ``not_started``, not failed.
    **overrides : Resolutions fields (modal_N, fem_n_el, fem_n_harmonics, ...; a check
        of 0 or None is not run).

    Returns a :class:`~verification.crosscheck.result.CrosscheckResult`, the dict
    {"case", "rows", "modal", "fem", "success", "failures", "not_started", "study",
    "timing", "settings", "provenance"}: ``rows`` one dict per quantity
    (verification.verdicts.crosscheck_row),
    ``modal`` / ``fem`` the sequences and limits (a failed point leaves its resolution out
    of the sequence), ``failures`` the points that failed and why.
    """
    res = configuration(case, **overrides)
    names = quantity_names(case)
    start = time.perf_counter()
    studies = crosscheck_studies(case, **dataclasses.asdict(res))
    results = run_studies(
        studies,
        REGISTRY,
        scheduler=scheduler,
        max_workers=max_workers,
        cache=cache,
        progress=progress,
        cost=expected_cost,
        deadline=deadline,
    )
    rows = [row for r in results for row in r.rows]
    own = [row for row in rows if row["case"]["slenderness"] == case.slenderness]
    modal = modal_side(own, res.modal_N, res.modal_n_harmonics, res.modal_n_harmonics_check, names)
    fem = fem_side(
        own, res.fem_n_el, res.fem_n_harmonics, res.fem_order, res.fem_n_harmonics_check, names
    )
    if res.fem_n_el and res.fem_stiffness_check:
        stiff = [row for row in rows if row["case"]["slenderness"] != case.slenderness]
        add_extensibility(fem, stiff, res.fem_stiffness_n_el, res.fem_stiffness_check)
    table = [crosscheck_row(name, modal[name], fem[name], TOLERANCE[name]) for name in names]
    timing = {
        "wall_time": time.perf_counter() - start,
        "computed_worker_time": _task_time(r for r in rows if not r["cached"]),
        "modal_worker_time": _task_time(r for r in rows if r.get("model") == "modal"),
        "fem_worker_time": _task_time(r for r in rows if r.get("model") == "fem"),
    }
    failures = [
        {k: row.get(k) for k in ("quantity", "model", "N", "n_el", "n_harmonics", "error")}
        for row in rows
        if row["value"] is None and row["error"] != NOT_STARTED
    ]
    not_started = len({row["key"] for row in rows if row["error"] == NOT_STARTED})
    settings = {k: v for k, v in dataclasses.asdict(res).items() if k != "level"}
    if case.excitation == "parametric":  # the paper's record, as it always read
        settings.pop("fem_stiffness_n_el")
    if not res.fem_checked_n_el:
        settings.pop("fem_checked_n_el")
    return CrosscheckResult(
        to_jsonable(
            {
                "case": case.to_dict(),
                "rows": table,
                "modal": modal,
                "fem": fem,
                "success": not failures,
                "failures": failures,
                "not_started": not_started,
                "settings": {
                    **settings,
                    "modal_N": list(res.modal_N),
                    "fem_n_el": list(res.fem_n_el),
                    "tolerance": {n: TOLERANCE[n] for n in names},
                },
                "study": [
                    {
                        k: getattr(r, k)
                        for k in (
                            "name",
                            "success",
                            "message",
                            "n_points",
                            "n_computed",
                            "n_cached",
                            "n_failed",
                        )
                    }
                    for r in results
                ],
                "timing": timing,
                "provenance": provenance(),
            }
        )
    )


def expected_cost(point) -> float:
    """A point's rough relative cost, so that the longest start first: FE branches
    (elements^3 H^3: the dense condensed LU; the linear rows' tongue at H = 6) before the
    modal ones (N^3 H^3; a linear
    quantity, without H, as H = 20: the N = 20 threshold costs about half the N = 20
    branch at H = 30)."""
    H = point.parameters.get("fem_n_harmonics", point.parameters.get("n_harmonics", 20))
    if point.spec.model == "fem" and "fem_n_harmonics" not in point.parameters:
        H = FE_THRESHOLD_HARMONICS  # the linear rows: the H = 6 tongue
    if point.spec.model == "fem":
        return 1e6 * (point.spec.n_el * H) ** 3
    return float(point.spec.N * H) ** 3


def _task_time(rows) -> float:
    """Worker seconds of the tasks behind ``rows`` (the points of one group and case
    share one task and its time)."""
    tasks = {
        (
            REGISTRY[r["quantity"]].group,
            r["key"] if REGISTRY[r["quantity"]].group == r["quantity"] else r.get("N"),
            r.get("n_el"),
            r.get("n_harmonics"),
            r["model"],
            r["case"]["slenderness"],
        ): r["wall_time"] or 0.0
        for r in rows
    }
    return float(sum(tasks.values()))
