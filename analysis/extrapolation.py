"""Convergence under refinement, model-agnostic: observed orders, Richardson
extrapolation, limits with honest error bars, fitted error laws.

A quantity f computed at resolutions with step sizes h_1 > h_2 > ... is assumed to behave
as f(h) = f* + C h^p in its asymptotic range.

* Observed order from three consecutive points: for a geometric sequence (h_1/h_2 =
  h_2/h_3 = r) p = log(|d_1/d_2|) / log(r) with d_1 = f_1 - f_2, d_2 = f_2 - f_3;
  otherwise p solves (h_1^p - h_2^p) / (h_2^p - h_3^p) = d_1 / d_2 (the same relation,
  exact for f = f* + C h^p; its left side increases monotonically with p).
* Richardson extrapolation from the last three points: f* = f_3 + (f_3 - f_2) /
  ((h_2/h_3)^p - 1). The sequence counts as asymptotic when the orders of the last two
  triples agree within ``order_tol`` (relative) and the differences keep their sign;
  the error estimate of f* is then the change of the extrapolated value between the two
  triples. Otherwise the result says "not asymptotic: <why>" and gives no value.
* A least-squares fit of log|f - f_ref| against log h over all points (f_ref: the exact
  value when known, else the extrapolated value, else the finest value, which is then
  left out), i.e. error ~ C h^p (for the modal model: ~ C N^-p). For N and harmonics an
  exponential law error ~ C exp(-c n) is fitted too and the better fit named.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from physics.errors import BadInput

#: Relative agreement of successive order estimates for the asymptotic range.
ORDER_TOL = 0.05
#: Differences below this multiple of the values' magnitude count as round-off.
ROUNDOFF = 1e-12


def three_point_order(h, f) -> float | None:
    """Observed order p of f(h) = f* + C h^p from three points (h decreasing), or None
    when the differences change sign or vanish (no order can be defined)."""
    h1, h2, h3 = (float(x) for x in h)
    d1, d2 = f[0] - f[1], f[1] - f[2]
    if d1 == 0.0 or d2 == 0.0 or (d1 > 0) != (d2 > 0):
        return None
    ratio = d1 / d2
    r1, r2 = h1 / h2, h2 / h3
    if math.isclose(r1, r2, rel_tol=1e-9):
        return math.log(ratio) / math.log(r2) if ratio > 1.0 else None

    def g(p):  # (h1^p - h2^p) / (h2^p - h3^p) - ratio, scaled by h3^p
        return ((r1 * r2) ** p - r2**p) / (r2**p - 1.0) - ratio

    lo, hi = 1e-6, 60.0
    if g(lo) * g(hi) > 0:
        return None
    return float(scipy.optimize.brentq(g, lo, hi, xtol=1e-12))


def observed_orders(h, f) -> list:
    """Order of every consecutive triple (None where undefined)."""
    return [three_point_order(h[i : i + 3], f[i : i + 3]) for i in range(len(f) - 2)]


@dataclass(frozen=True)
class Extrapolation:
    """Richardson extrapolation of a refinement sequence.

    value, error_estimate : the extrapolated limit and its estimated error (None unless
        ``asymptotic``); finest_error : |value - f_finest|, the estimated error of the
        finest computation; order : the observed order of the last triple;
        orders : of every triple; asymptotic : whether the sequence passed the checks;
        message : what was found, "not asymptotic: <why>" when it failed.
    """

    value: float | None
    error_estimate: float | None
    finest_error: float | None
    order: float | None
    orders: tuple
    asymptotic: bool
    message: str

    def to_dict(self) -> dict:
        return {
            "value": self.value,
            "error_estimate": self.error_estimate,
            "finest_error": self.finest_error,
            "order": self.order,
            "orders": list(self.orders),
            "asymptotic": self.asymptotic,
            "message": self.message,
        }


def _extrapolate(h, f, p) -> float:
    return float(f[-1] + (f[-1] - f[-2]) / ((h[-2] / h[-1]) ** p - 1.0))


def richardson(h, f, order_tol: float = ORDER_TOL) -> Extrapolation:
    """Richardson extrapolation of f(h) (h strictly decreasing) with the checks of the
    module docstring; at least four points are needed to check the asymptotic range."""
    h = np.asarray(h, dtype=float)
    f = np.asarray(f, dtype=float)
    if h.size != f.size or h.size < 3 or np.any(np.diff(h) >= 0):
        raise BadInput(
            f"richardson needs >= 3 points with strictly decreasing h, got h = {h.tolist()}"
        )
    orders = tuple(observed_orders(h, f))
    p = orders[-1]
    d = np.diff(f)
    scale = max(float(np.max(np.abs(f))), 1e-300)
    if np.all(np.abs(d[-2:]) <= ROUNDOFF * scale):
        return Extrapolation(
            float(f[-1]),
            float(np.max(np.abs(d[-2:]))),
            0.0,
            None,
            orders,
            True,
            f"converged to round-off: the last differences are {d[-2]:.3g} and {d[-1]:.3g}",
        )
    if p is None:
        return Extrapolation(
            None,
            None,
            None,
            None,
            orders,
            False,
            "not asymptotic: the last differences "
            f"{-d[-2]:.3g}, {-d[-1]:.3g} change sign or do not decrease",
        )
    if h.size < 4:
        return Extrapolation(
            None,
            None,
            None,
            p,
            orders,
            False,
            f"not asymptotic: observed order {p:.3g} from 3 points; need at "
            "least 4 to check that successive orders agree",
        )
    q = orders[-2]
    if q is None or abs(p - q) > order_tol * abs(p):
        return Extrapolation(
            None,
            None,
            None,
            p,
            orders,
            False,
            f"not asymptotic: successive observed orders {q} and {p:.4g} "
            f"differ by more than {order_tol:.0%}",
        )
    value = _extrapolate(h, f, p)
    # the extrapolated values converge faster than h^p; their last change over
    # ((h_{n-1}/h_n)^p - 1) therefore bounds the error of the last one
    error = abs(value - _extrapolate(h[:-1], f[:-1], q)) / ((h[-2] / h[-1]) ** p - 1.0)
    return Extrapolation(
        value,
        float(error),
        abs(value - float(f[-1])),
        p,
        orders,
        True,
        f"asymptotic: orders {q:.4g}, {p:.4g}; extrapolated {value:.12g} +- {error:.2g}",
    )


@dataclass(frozen=True)
class Limit:
    """The limit of a refinement sequence with an error estimate meant to be honest
    outside the asymptotic range (:func:`limit`).

    value, error : the estimate and its error bar; status : "converged" (round-off),
    "extrapolated" (stable observed order), "formal" (too few points to check the order:
    Richardson with the method's formal order, the whole correction as the error) or
    "unresolved" (value = the finest, error = its last change; the sequence does not
    say where it goes; error = its last change, or the Richardson correction with the
    smallest recent positive order when larger); order, orders : observed orders;
    message : why.
    """

    value: float
    error: float
    status: str
    order: float | None
    orders: tuple
    message: str

    def to_dict(self) -> dict:
        return {
            "value": self.value,
            "error": self.error,
            "status": self.status,
            "order": self.order,
            "orders": list(self.orders),
            "message": self.message,
        }


def limit(
    h, f, formal_order: float | None = None, order_tol: float = 0.1, window: int = 3
) -> Limit:
    """Limit of f(h) (h strictly decreasing) with an error bar.

    With the observed orders p_i of the last ``window`` triples all defined and within
    ``order_tol`` (relative) of the last one, each triple's Richardson value f*_i is formed
    with its own order; the estimate is the last one and its error
    max(|f*_last - f_finest|, max f*_i - min f*_i): the whole extrapolation correction or
    the spread of the extrapolations, whichever is larger. With fewer than two triples the
    order cannot be checked: given ``formal_order`` the estimate is Richardson with it,
    error the whole correction (status "formal"; "unresolved" when a single observed order
    is more than ``order_tol`` off it). Otherwise "unresolved".
    """
    h = np.asarray(h, dtype=float)
    f = np.asarray(f, dtype=float)
    if h.size != f.size or h.size < 2 or np.any(np.diff(h) >= 0):
        raise BadInput(f"limit needs >= 2 points with strictly decreasing h, got h = {h.tolist()}")
    d = np.abs(np.diff(f))
    scale = max(float(np.max(np.abs(f))), 1e-300)
    orders = tuple(observed_orders(h, f))
    if d.size >= 2 and np.all(d[-2:] <= ROUNDOFF * scale):
        return Limit(
            float(f[-1]),
            float(max(d[-2:].max(), ROUNDOFF * scale)),
            "converged",
            None,
            orders,
            "converged to round-off",
        )
    recent = orders[-window:]
    if len(recent) >= 2:
        p = recent[-1]
        if all(q is not None for q in recent) and max(
            abs(q - p) for q in recent
        ) <= order_tol * abs(p):
            k = len(recent)
            values = [
                _extrapolate(h[: f.size - j], f[: f.size - j], recent[-1 - j]) for j in range(k)
            ]
            value = values[0]
            error = max(abs(value - float(f[-1])), max(values) - min(values))
            return Limit(
                value,
                float(error),
                "extrapolated",
                p,
                orders,
                f"orders {', '.join(f'{q:.3g}' for q in recent)} stable within {order_tol:.0%}",
            )
        shown = ", ".join("-" if q is None else f"{q:.3g}" for q in recent)
        return Limit(
            float(f[-1]),
            _unresolved_error(h, d, recent),
            "unresolved",
            p,
            orders,
            f"observed orders {shown} not stable within {order_tol:.0%}",
        )
    if formal_order is None:
        return Limit(
            float(f[-1]),
            _unresolved_error(h, d, recent),
            "unresolved",
            recent[-1] if recent else None,
            orders,
            f"{f.size} points: too few to check the order",
        )
    if recent and (recent[-1] is None or abs(recent[-1] - formal_order) > order_tol * formal_order):
        return Limit(
            float(f[-1]),
            _unresolved_error(h, d, recent),
            "unresolved",
            recent[-1],
            orders,
            f"observed order {recent[-1]} is not the formal order {formal_order:g}",
        )
    value = _extrapolate(h, f, formal_order)
    return Limit(
        value,
        abs(value - float(f[-1])),
        "formal",
        formal_order,
        orders,
        f"Richardson with the formal order {formal_order:g} (not checked: "
        f"{f.size} points); the error bar is the whole correction",
    )


def _unresolved_error(h, d, orders) -> float:
    """Error bar of the finest value of an unresolved sequence: its last change, or the
    Richardson correction with the smallest positive recent order when that is larger
    (the distance to the limit if the order does not fall below it)."""
    last = float(d[-1])
    positive = [q for q in orders if q is not None and q > 0]
    if not positive:
        return last
    return max(last, last / ((h[-2] / h[-1]) ** min(positive) - 1.0))


def fit_error_law(n, h, f, reference: float, kind: str, skip_last: bool = False) -> dict | None:
    """Least-squares fit of the error |f - reference| over the points.

    kind "algebraic": log|e| = log C + p log h (error ~ C h^p); "exponential":
    log|e| = log C - c n (error ~ C exp(-c n), n the resolution count). Returns the law,
    its parameters, the rms residual of log|e| and the points used, or None when fewer
    than two errors are above round-off.
    """
    n, h, f = (np.asarray(x, dtype=float) for x in (n, h, f))
    if skip_last:
        n, h, f = n[:-1], h[:-1], f[:-1]
    e = np.abs(f - reference)
    keep = e > ROUNDOFF * max(abs(reference), 1e-300)
    if keep.sum() < 2:
        return None
    x = np.log(h[keep]) if kind == "algebraic" else n[keep]
    slope, intercept = np.polyfit(x, np.log(e[keep]), 1)
    residual = float(np.sqrt(np.mean((np.polyval([slope, intercept], x) - np.log(e[keep])) ** 2)))
    out = {
        "kind": kind,
        "C": float(math.exp(intercept)),
        "rms_log_residual": residual,
        "points": int(keep.sum()),
    }
    if kind == "algebraic":
        out.update(p=float(slope), law=f"error ~ {out['C']:.3g} h^{slope:.3f}")
    else:
        out.update(c=float(-slope), law=f"error ~ {out['C']:.3g} exp(-{-slope:.3f} n)")
    return out


def analyse(axis: str, resolution, h, f, exact: float | None = None) -> dict:
    """Orders, extrapolation and fitted error laws of one quantity's sequence."""
    order = np.argsort(-np.asarray(h, dtype=float))
    n = np.asarray(resolution, dtype=float)[order]
    h = np.asarray(h, dtype=float)[order]
    f = np.asarray(f, dtype=float)[order]
    out = {"values": f.tolist()}
    if f.size < 3:
        out.update(
            observed_order=None,
            orders=[],
            extrapolated=None,
            fits=[],
            message=f"not asymptotic: {f.size} point(s); need at least 3 for an order",
        )
        return out
    ext = richardson(h, f)
    if exact is not None:
        reference, source = float(exact), "exact"
    elif ext.asymptotic:
        reference, source = ext.value, "extrapolated"
    else:
        reference, source = float(f[-1]), "finest"
    kinds = ("algebraic", "exponential") if axis in ("N", "n_harmonics") else ("algebraic",)
    fits = [
        fit
        for kind in kinds
        if (fit := fit_error_law(n, h, f, reference, kind, skip_last=source == "finest"))
    ]
    for fit in fits:
        fit["reference"] = source
    if exact is not None:
        out["finest_error_exact"] = abs(float(f[-1]) - float(exact))
    out.update(
        reference={"value": reference, "source": source},
        observed_order=ext.order,
        orders=list(ext.orders),
        extrapolated=ext.to_dict(),
        fits=sorted(fits, key=lambda fit: fit["rms_log_residual"]),
        message=ext.message,
    )
    return out


__all__ = [
    "Extrapolation",
    "Limit",
    "ORDER_TOL",
    "ROUNDOFF",
    "analyse",
    "fit_error_law",
    "limit",
    "observed_orders",
    "richardson",
    "three_point_order",
]
