"""Each side's limit with its error bar, assembled from the study rows: the modal
N-sequence and the FE mesh sequence extrapolated (analysis.extrapolation.limit), their
H-errors added, and the FE limit carried to the inextensible limit of the modal model."""

from __future__ import annotations

import numpy as np

from analysis.extrapolation import limit
from verification.crosscheck.settings import _MODAL_SOURCE, BRANCH_NAMES, HCHECK, QUANTITY_NAMES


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


def modal_side(
    rows, modal_N, harmonics: int, n_harmonics_check: int | None, names=QUANTITY_NAMES
) -> dict:
    """Per quantity of ``names`` (the configuration's rows, settings.quantity_names): the
    N-sequence, its limit in N (h = 1/N) and, for the branch values, the H-error at the
    finest N (|f(H_check) - f(H)|), added to the error bar."""
    out = {}
    for name in names:
        quantity, key = _MODAL_SOURCE[name]
        match = {"model": "modal"}
        if name in BRANCH_NAMES:
            match["n_harmonics"] = harmonics
        seq = _values(rows, quantity, "N", key, **match)
        entry = _side(seq, "N", None, f"modal N={max(seq) if seq else '-'}")
        if name in BRANCH_NAMES and n_harmonics_check and seq:
            check = _values(rows, quantity, "N", key, model="modal", n_harmonics=n_harmonics_check)
            entry["resolution"] += f", HB H={harmonics}"
            if not _add_h_error(entry, seq, check, n_harmonics_check, "N"):
                entry.update(H_error=None, error=None, status="unresolved")
                entry["resolution"] += f" (the H={n_harmonics_check} check failed: H-error unknown)"
        elif name in BRANCH_NAMES:
            entry["resolution"] += f", HB H={harmonics} (H-error not measured)"
        out[name] = entry
    return out


def fem_side(
    rows,
    fem_n_el,
    fem_n_harmonics: int,
    order: int,
    n_harmonics_check: int | None = None,
    names=QUANTITY_NAMES,
) -> dict:
    """Per quantity of ``names``: the mesh sequence at fixed H and its limit (h =
    1/elements, the formal order 2p when too short to check); for the branch values the
    H-error on the finest mesh (|f(H_check) - f(H)|) is added to the error bar, or,
    without the check, they are unresolved."""
    out = {}
    for name in names:
        if not fem_n_el:
            out[name] = {
                "value": None,
                "error": None,
                "status": "not computed",
                "resolution": "not computed by the FE side",
                "sequence": {},
            }
            continue
        fem_rows = [r for r in rows if r.get("fem_n_harmonics", fem_n_harmonics) == fem_n_harmonics]
        seq = _values(fem_rows, f"fem_{name}", "n_el", None, model="fem")
        label = f"FE reissner {max(seq) if seq else '-'} el. p={order} H={fem_n_harmonics}"
        entry = _side(seq, "n_el", 2.0 * order, label)
        if name in BRANCH_NAMES:
            _add_fem_h_error(entry, rows, name, seq, fem_n_harmonics, n_harmonics_check)
        out[name] = entry
    return out


def _add_fem_h_error(
    entry: dict, rows, name: str, seq: dict, harmonics: int, n_harmonics_check: int | None
) -> None:
    """The FE branch value's H-error on the finest mesh, added to its error bar; without
    the check the row is unresolved (its error unknown)."""
    check = (
        _values(
            [r for r in rows if r.get("fem_n_harmonics") == harmonics],
            f"fem_{name}{HCHECK}",
            "n_el",
            None,
            model="fem",
        )
        if n_harmonics_check
        else {}
    )
    if not _add_h_error(entry, seq, check, n_harmonics_check, "n_el"):
        entry.update(H_error=None, error=None, status="unresolved")
        entry["resolution"] += " (H-error not estimated: --fem-harmonics-check)"


def _add_h_error(entry: dict, seq: dict, check: dict, n_harmonics_check, axis: str) -> bool:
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
    entry["resolution"] += (
        f" (H-correction {correction:+.2g} from H={n_harmonics_check} at "
        f"{axis}={n}, its size added to the error bar)"
    )
    return True


def add_extensibility(fem: dict, stiff_rows, n_el: int, factor: float) -> None:
    """Carry each FE entry of :func:`fem_side` to the inextensible limit (EA, GA_s ->
    infinity) that the modal model describes: with f(1) its value on the mesh of ``n_el``
    elements (the finest, or a coarser one whose mesh error is negligible against the
    effect) and f(k) that of the same mesh with the stiffness times k (``stiff_rows``), linear
    extrapolation in 1/EA adds the correction (f(k) - f(1)) k / (k - 1), kept as
    ``extensibility`` (the limit minus the FE value: the effect of extension and shear)
    beside ``finite_stiffness_value``. The error of the extrapolation, with
    f = f0 + a / EA + b / EA^2, is b / (k EA^2): at most |correction| / k where the
    quadratic term is no larger than the linear one (|b / EA| <= |a|), which is added to
    the error bar. Without f(k) the entry is unresolved."""
    for name, entry in fem.items():
        base = entry.get("sequence", {}).get(str(n_el))
        if entry.get("value") is None or base is None:
            continue
        stiff = _values(stiff_rows, f"fem_{name}", "n_el", None, model="fem").get(n_el)
        if stiff is None:
            entry.update(error=None, status="unresolved", extensibility=None)
            entry["resolution"] += f" (the EA x {factor:g} check failed: not extrapolated)"
            continue
        correction = (stiff - base) * factor / (factor - 1.0)
        entry.update(finite_stiffness_value=entry["value"], extensibility=correction)
        entry["value"] += correction
        if entry["error"] is not None:
            entry["error"] += abs(correction) / factor
        entry["resolution"] += (
            f" (inextensible limit: {correction:+.2g} from EA x {factor:g} "
            f"at n_el={n_el}, 1/{factor:g} of it added to the error "
            f"bar)"
        )


def extensibility_effect(row: dict) -> float | None:
    """The effect of extension and shear on the FE value of a cross-check row,
    relative to the modal limit: minus its ``extensibility`` correction over |modal|, or
    None without the stiffness check."""
    correction, modal = row["fem"].get("extensibility"), row["modal"]["value"]
    return None if correction is None or modal is None else -correction / abs(modal)


def _side(seq: dict, axis: str, formal_order, label: str) -> dict:
    """{"value", "error", "status", "resolution", "sequence", "limit"} of one sequence."""
    levels = sorted(seq)
    if not levels:
        return {
            "value": None,
            "error": None,
            "status": "failed",
            "resolution": label,
            "sequence": {},
        }
    if len(levels) == 1:
        return {
            "value": seq[levels[0]],
            "error": None,
            "status": "unresolved",
            "resolution": f"{label}: one resolution",
            "sequence": {str(levels[0]): seq[levels[0]]},
        }
    lim = limit(1.0 / np.array(levels, dtype=float), [seq[n] for n in levels], formal_order)
    return {
        "value": lim.value,
        "error": lim.error,
        "status": lim.status,
        "resolution": f"{label}, {lim.status} ({lim.message})",
        "sequence": {str(n): seq[n] for n in levels},
        "limit": lim.to_dict(),
    }
