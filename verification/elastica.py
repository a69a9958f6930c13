"""Closed-form elastica of the cantilever under a dead transverse tip force
(Bisshopp & Drucker 1945), in elliptic integrals.

Inextensible Euler-Bernoulli cantilever of length L = 1, EI = 1, clamped at S = 0 along
x, dead tip force P along +z. With theta(S) the tangent angle, theta_0 the tip angle and
k = P: theta'' = -k cos theta, theta(0) = 0, theta'(1) = 0, so
theta'^2 = 2 k (sin theta_0 - sin theta). The substitution 1 + sin theta = 2 p^2 sin^2 phi,
p^2 = (1 + sin theta_0) / 2, gives ds = dphi / (sqrt(k) sqrt(1 - p^2 sin^2 phi)) and

    sqrt(k)           = K(p) - F(phi_1, p),                    sin phi_1 = 1 / (p sqrt 2),
    sqrt(k) z_tip     = K(p) - F(phi_1, p) - 2 (E(p) - E(phi_1, p)),
    x_tip             = sqrt(2 sin theta_0 / k)

(F, E incomplete and K, E complete elliptic integrals of modulus p; SciPy takes the
parameter m = p^2). Valid for theta_0 < pi/2, which holds for every finite P.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import scipy.optimize
from scipy.special import ellipe, ellipeinc, ellipk, ellipkinc

from physics.errors import BadInput


@dataclass(frozen=True)
class ElasticaTip:
    """Tip of the end-loaded elastica: x_tip (along the undeformed axis, over L),
    z_tip (transverse deflection over L), theta_tip (tip slope, rad)."""

    x_tip: float
    z_tip: float
    theta_tip: float


def _phi_1(p: float) -> float:
    return math.asin(1.0 / (p * math.sqrt(2.0)))


def _length_equation(p: float, P: float) -> float:
    m = p * p
    return ellipk(m) - ellipkinc(_phi_1(p), m) - math.sqrt(P)


def end_loaded_cantilever(P: float) -> ElasticaTip:
    """Exact tip position and slope for the dimensionless tip force P = P L^2 / EI > 0."""
    if not math.isfinite(P) or P <= 0:
        raise BadInput(f"P must be a finite number in (0, inf), got {P!r}")
    p = scipy.optimize.brentq(
        _length_equation,
        1.0 / math.sqrt(2.0) + 1e-15,
        1.0 - 1e-15,
        args=(P,),
        xtol=1e-15,
        rtol=1e-15,
    )
    m = p * p
    phi_1 = _phi_1(p)
    sin_theta_0 = 2.0 * m - 1.0
    z = (ellipk(m) - ellipkinc(phi_1, m) - 2.0 * (ellipe(m) - ellipeinc(phi_1, m))) / math.sqrt(P)
    return ElasticaTip(
        x_tip=math.sqrt(2.0 * sin_theta_0 / P), z_tip=float(z), theta_tip=math.asin(sin_theta_0)
    )
