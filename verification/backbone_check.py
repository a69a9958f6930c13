"""The backbone cross-check: the first mode's backbone of both models, each converged with an
error bar, compared at given tip rotations.

Rows (BACKBONE_NAMES): the frequency Omega of the orbit whose amplitude (max |psi_tip|) is
each of BACKBONE_AMPLITUDES. Each model computes the backbone (harmonic balance, the
excitation and damping removed) up to BACKBONE_END, or its first fold if that comes
before:

* the modal model over the N-sequence BACKBONE_MODAL_N at BACKBONE_MODAL_HARMONICS, its
  amplitude the tip rotation recovered from the moment balance (modal_model.recovery:
  order 3 in N), extrapolated in N (analysis.extrapolation.limit), the H-error at the
  finest N (against BACKBONE_MODAL_HARMONICS_CHECK) added to the error bar;
* the FE model over the meshes BACKBONE_FE_ELEMENTS of order BACKBONE_FE_ORDER at
  BACKBONE_FE_HARMONICS, extrapolated in the mesh (the formal order 2p when too short to
  check it), the H-error on the finest mesh added, and carried to the inextensible,
  unshearable limit of the modal model (EA, GA_s times BACKBONE_FE_STIFFNESS, linear in
  1/EA: verification.crosscheck.add_extensibility);

and each row's verdict is verification.verdicts.crosscheck_row's. The first fold of the
family (an internal resonance j:1 with a higher mode) is no row: it is not a converged
quantity of a harmonic-balance backbone. With H harmonics the family meets the
resonances with j <= H only, and the first of them lies between psi_tip = 2.2 and 2.4
depending on N and H (modal N = 6 to 12, H = 30 and 40: 2.23, 2.37, 2.21, 2.37; H = 40
moves it by 0.13), where the continuous family has resonances of every order. The
backbones run as cached study points (verification.study); a backbone asked for by the
command line is kept on disk by its inputs (:func:`stored_backbone`).
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

from analysis.backbone import RECOVERED_AMPLITUDE, Backbone, backbone
from analysis.models import ModelSpec
from physics.case import Case
from physics.errors import BadInput, ConvergenceFailure
from solvers.options import check_integer, check_number
from solvers.provenance import provenance
from solvers.results import to_jsonable
from verification.crosscheck import add_extensibility, stiffened
from verification.crosscheck.limits import _add_h_error, _side, _values
from verification.quantities import QUANTITIES, Quantity, case_dict
from verification.study import DEFAULT_CACHE, Study, run_studies
from verification.study.declaration import input_hash
from verification.verdicts import BACKBONE_TOLERANCE, crosscheck_row

log = logging.getLogger(__name__)

#: The compared tip rotations [rad] and the rows.
BACKBONE_AMPLITUDES = (0.5, 1.0, 1.5, 2.0)
BACKBONE_NAMES = tuple(f"backbone_Omega_{a:g}" for a in BACKBONE_AMPLITUDES)
#: Where the backbones end: past the last compared amplitude, before the first fold (an
#: internal resonance, module docstring).
BACKBONE_END = 2.1
#: The step along the family [rad of amplitude]: the rows are located, not interpolated,
#: so it sets the cost, not the accuracy.
BACKBONE_STEP = 0.05
#: Resolutions. H = 30: the modal frequency at psi_tip = 2 changes by 1e-5 from H = 20
#: to 30 and by 9e-7 from 30 to 40 (N = 6).
BACKBONE_MODAL_N = (6, 8, 10, 12)
BACKBONE_MODAL_HARMONICS = 30
BACKBONE_MODAL_HARMONICS_CHECK = 40
BACKBONE_FE_ELEMENTS = (3, 4)
BACKBONE_FE_ORDER = 4
BACKBONE_FE_HARMONICS = 30
BACKBONE_FE_HARMONICS_CHECK = 40
BACKBONE_FE_STIFFNESS = 10.0
#: Bumped when the stored backbones' layout or computation changes (part of every key).
REVISION = 1


def stored_backbone(spec: ModelSpec, case: Case, root: str | Path | None, **kwargs) -> Backbone:
    """:func:`analysis.backbone.backbone` of ``spec`` at ``case`` (``kwargs`` its other
    arguments but ``progress``, which is passed through), from ``root/backbones/<key>``
    when saved there for the same inputs, else computed and, when it succeeded, saved
    (``root`` None: computed, not saved)."""
    progress = kwargs.pop("progress", None)
    if root is None:
        return backbone(spec, case, progress=progress, **kwargs)
    inputs = to_jsonable(
        {
            "model": spec.to_dict(),
            "case": case_dict(case, ("Omega",)),
            **{k: list(v) if isinstance(v, tuple) else v for k, v in sorted(kwargs.items())},
            "revision": REVISION,
        }
    )
    directory = Path(root) / "backbones" / input_hash(inputs)
    marker = directory / "inputs.json"
    if marker.exists() and json.loads(marker.read_text()) == inputs:
        log.info("backbone of %s read from %s", spec.label(), directory)
        return Backbone.load(directory)
    res = backbone(spec, case, progress=progress, **kwargs)
    if res.success:
        res.save(directory)
        marker.write_text(json.dumps(inputs, indent=1))
    return res


# --- the study quantities -----------------------------------------------------------------


def backbone_values(
    spec: ModelSpec,
    case: Case,
    method: str,
    n_harmonics: int,
    amplitude_step: float = BACKBONE_STEP,
) -> dict:
    """The rows of one model at one resolution: Omega at each of BACKBONE_AMPLITUDES (None
    beyond a fold that ends the family before it). ConvergenceFailure when the family
    stops for another reason."""
    amplitude = RECOVERED_AMPLITUDE if spec.model == "modal" else "psi_tip"
    res = backbone(
        spec,
        case,
        amplitude_range=(0.0, BACKBONE_END),
        method=method,
        n_harmonics=n_harmonics,
        targets=BACKBONE_AMPLITUDES,
        stability=False,
        amplitude=amplitude,
        amplitude_step=amplitude_step,
        stop_at_fold=True,
    )
    if not res.success:
        raise ConvergenceFailure(
            f"the backbone of {spec.label()} at H={n_harmonics}: {res.message}"
        )
    found = {row["amplitude"]: row["Omega"] for row in res.at_amplitudes()}
    out = {f"backbone_Omega_{a:g}": found.get(a) for a in BACKBONE_AMPLITUDES}
    out.update(n_points=len(res.branch.points), omega_k=res.omega_k)
    return out


def _quantity(name: str) -> Quantity:
    return Quantity(
        name,
        backbone_values,
        {"modal": ("N",), "fem": ("n_el", "element", "order")},
        key=name,
        defaults={"n_harmonics": BACKBONE_MODAL_HARMONICS, "amplitude_step": BACKBONE_STEP},
        methods={"modal": ("hb",), "fem": ("hb",)},
        ignores=("Omega", "a_x", "c_d", "eta_d"),
        group="backbone",
        revision=1,
        description=f"{name} of the first mode's backbone (harmonic balance)",
    )


#: The rows as study quantities (one backbone per resolution), and the registry of the
#: backbone studies.
BACKBONE_QUANTITIES = {name: _quantity(name) for name in BACKBONE_NAMES}
REGISTRY = {**QUANTITIES, **BACKBONE_QUANTITIES}


def backbone_studies(
    case: Case,
    modal_N=BACKBONE_MODAL_N,
    fem_n_el=BACKBONE_FE_ELEMENTS,
    modal_n_harmonics: int = BACKBONE_MODAL_HARMONICS,
    modal_n_harmonics_check: int | None = BACKBONE_MODAL_HARMONICS_CHECK,
    fem_order: int = BACKBONE_FE_ORDER,
    fem_n_harmonics: int = BACKBONE_FE_HARMONICS,
    fem_n_harmonics_check: int | None = BACKBONE_FE_HARMONICS_CHECK,
    fem_stiffness_check: float | None = BACKBONE_FE_STIFFNESS,
) -> list:
    """The studies :func:`run` computes: the modal N-sequence and its H-check at the finest
    N, the FE mesh sequence, its H-check and its stiffness check on the finest mesh."""
    modal_N, fem_n_el = sorted(set(modal_N)), sorted(set(fem_n_el))
    if len(modal_N) < 2:
        raise BadInput(f"modal_N needs at least 2 values, got {modal_N}")
    for name, check, H in (
        ("modal_n_harmonics_check", modal_n_harmonics_check, modal_n_harmonics),
        ("fem_n_harmonics_check", fem_n_harmonics_check, fem_n_harmonics),
    ):
        if check:  # the check must refine H
            check_integer(name, check, H + 1, 200)
    if fem_stiffness_check:
        check_number("fem_stiffness_check", fem_stiffness_check, 2.0, 1e4)

    def study(name, model, resolution, H, on=case):
        return Study.from_dict(
            {
                "name": name,
                "quantities": list(BACKBONE_NAMES),
                "models": [model],
                "resolution": {**resolution, "n_harmonics": [H]},
                "parameters": {"method": "hb", "amplitude_step": BACKBONE_STEP},
            },
            REGISTRY,
            source="<backbone cross-check>",
            cases=(on,),
        )

    out = [study("backbone-modal", "modal", {"N": modal_N}, modal_n_harmonics)]
    if modal_n_harmonics_check:
        out.append(study("backbone-modal-H", "modal", {"N": modal_N[-1:]}, modal_n_harmonics_check))
    if fem_n_el:
        fe = {"n_el": fem_n_el, "order": [fem_order]}
        finest = {"n_el": fem_n_el[-1:], "order": [fem_order]}
        out.append(study("backbone-fem", "fem", fe, fem_n_harmonics))
        if fem_n_harmonics_check:
            out.append(study("backbone-fem-H", "fem", finest, fem_n_harmonics_check))
        if fem_stiffness_check:
            out.append(
                study(
                    "backbone-fem-stiff",
                    "fem",
                    finest,
                    fem_n_harmonics,
                    stiffened(case, fem_stiffness_check),
                )
            )
    return out


def run(
    case: Case,
    modal_N=BACKBONE_MODAL_N,
    fem_n_el=BACKBONE_FE_ELEMENTS,
    modal_n_harmonics: int = BACKBONE_MODAL_HARMONICS,
    modal_n_harmonics_check: int | None = BACKBONE_MODAL_HARMONICS_CHECK,
    fem_order: int = BACKBONE_FE_ORDER,
    fem_n_harmonics: int = BACKBONE_FE_HARMONICS,
    fem_n_harmonics_check: int | None = BACKBONE_FE_HARMONICS_CHECK,
    fem_stiffness_check: float | None = BACKBONE_FE_STIFFNESS,
    scheduler: str | None = None,
    max_workers: int = 2,
    cache=DEFAULT_CACHE,
    progress: bool = True,
) -> dict:
    """Both sides' backbones as one cached study, their limits and the rows.

    Returns {"case", "rows", "modal", "fem", "success", "failures", "settings", "timing",
    "provenance"}, the layout of verification.crosscheck.run.
    """
    start = time.perf_counter()
    modal_N, fem_n_el = sorted(set(modal_N)), sorted(set(fem_n_el))
    studies = backbone_studies(
        case,
        modal_N,
        fem_n_el,
        modal_n_harmonics,
        modal_n_harmonics_check,
        fem_order,
        fem_n_harmonics,
        fem_n_harmonics_check,
        fem_stiffness_check,
    )
    results = run_studies(
        studies,
        REGISTRY,
        scheduler=scheduler,
        max_workers=max_workers,
        cache=cache,
        progress=progress,
    )
    rows = [row for res in results for row in res.rows]
    own = [row for row in rows if row["case"]["slenderness"] == case.slenderness]
    modal = _modal_side(own, modal_N, modal_n_harmonics, modal_n_harmonics_check)
    fem = _fem_side(own, fem_n_el, fem_order, fem_n_harmonics, fem_n_harmonics_check)
    if fem_n_el and fem_stiffness_check:
        stiff = [row for row in rows if row["case"]["slenderness"] != case.slenderness]
        add_extensibility(
            fem,
            [{**r, "quantity": f"fem_{r['quantity']}"} for r in stiff if r.get("model") == "fem"],
            fem_n_el[-1],
            fem_stiffness_check,
        )
    table = [
        crosscheck_row(name, modal[name], fem[name], BACKBONE_TOLERANCE[name])
        for name in BACKBONE_NAMES
    ]
    failures = [
        {k: row.get(k) for k in ("quantity", "model", "N", "n_el", "n_harmonics", "error")}
        for row in rows
        if row["value"] is None and row.get("error")
    ]
    return to_jsonable(
        {
            "case": case.to_dict(),
            "rows": table,
            "modal": modal,
            "fem": fem,
            "success": not failures,
            "failures": failures,
            "settings": {
                "amplitudes": list(BACKBONE_AMPLITUDES),
                "end": BACKBONE_END,
                "step": BACKBONE_STEP,
                "modal_N": modal_N,
                "modal_n_harmonics": modal_n_harmonics,
                "modal_n_harmonics_check": modal_n_harmonics_check,
                "fem_n_el": fem_n_el,
                "fem_order": fem_order,
                "fem_n_harmonics": fem_n_harmonics,
                "fem_n_harmonics_check": fem_n_harmonics_check,
                "fem_stiffness_check": fem_stiffness_check,
                "tolerance": BACKBONE_TOLERANCE,
            },
            "timing": _timing(rows, time.perf_counter() - start),
            "provenance": provenance(),
        }
    )


def _timing(rows, wall: float) -> dict:
    """The wall time and the worker time of the backbones (one per resolution: the rows
    of one share its task), computed in this run and all, by model."""
    tasks = [r for r in rows if r["quantity"] == BACKBONE_NAMES[0]]

    def total(selected):
        return float(sum(r["wall_time"] or 0.0 for r in selected))

    return {
        "wall_time": wall,
        "computed_worker_time": total(r for r in tasks if not r["cached"]),
        "modal_worker_time": total(r for r in tasks if r["model"] == "modal"),
        "fem_worker_time": total(r for r in tasks if r["model"] == "fem"),
    }


def _modal_side(rows, modal_N, H: int, H_check: int | None) -> dict:
    """Per row: the N-sequence at H, its limit in 1/N and the H-error at the finest N."""
    out = {}
    for name in BACKBONE_NAMES:
        seq = _values(rows, name, "N", None, model="modal", n_harmonics=H)
        entry = _side(seq, "N", None, f"modal N={max(seq) if seq else '-'}, HB H={H}")
        _h_error(
            entry,
            seq,
            _values(rows, name, "N", None, model="modal", n_harmonics=H_check) if H_check else {},
            H_check,
            "N",
        )
        out[name] = entry
    return out


def _fem_side(rows, fem_n_el, order: int, H: int, H_check: int | None) -> dict:
    """Per row: the mesh sequence at H, its limit (the formal order 2p when too short to
    check it) and the H-error on the finest mesh; keyed for add_extensibility."""
    out = {}
    for name in BACKBONE_NAMES:
        if not fem_n_el:
            out[name] = {
                "value": None,
                "error": None,
                "status": "not computed",
                "resolution": "not computed by the FE side",
                "sequence": {},
            }
            continue
        seq = _values(rows, name, "n_el", None, model="fem", n_harmonics=H)
        entry = _side(
            seq, "n_el", 2.0 * order, f"FE reissner {max(seq) if seq else '-'} el. p={order} H={H}"
        )
        _h_error(
            entry,
            seq,
            _values(rows, name, "n_el", None, model="fem", n_harmonics=H_check) if H_check else {},
            H_check,
            "n_el",
        )
        out[name] = entry
    return out


def _h_error(entry: dict, seq: dict, check: dict, H_check, axis: str) -> None:
    """The H-correction of verification.crosscheck (its size added to the error bar), or
    the row unresolved without the check."""
    if not seq:
        return
    if not H_check or not _add_h_error(entry, seq, check, H_check, axis):
        entry.update(H_error=None, error=None, status="unresolved")
        entry["resolution"] += " (H-error not measured)"


__all__ = [
    "BACKBONE_AMPLITUDES",
    "BACKBONE_NAMES",
    "BACKBONE_QUANTITIES",
    "REGISTRY",
    "backbone_studies",
    "backbone_values",
    "run",
    "stored_backbone",
]
