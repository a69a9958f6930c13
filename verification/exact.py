"""Exact and independent reference values used by the report and the tests.

* ``tip_mass_frequencies``: roots of the clamped-free tip-mass frequency equation (SPEC 6)
  1 + cos b cosh b + gamma b (cos b sinh b - sin b cosh b) = 0, omega = b^2 (no gravity).
* ``heavy_column_frequencies``: the linear transverse frequencies of the vertical heavy
  column with tip mass, by shooting on the displacement form
      w'''' + (P w')' = omega^2 w,  P(S) = Gamma ((1 - S) + gamma)  (compressive weight),
      w(0) = w'(0) = 0,  w''(1) = 0,  w'''(1) + Gamma gamma w'(1) + gamma omega^2 w(1) = 0,
  which shares nothing with the rotation-based Galerkin model (another unknown, another
  discretisation, the tip mass in a boundary condition).
* ``greenhill_gamma``: self-weight buckling load m g L^3 / EI of the column with tip mass,
  the smallest Gamma with a zero-frequency mode of the same operator.
"""

from __future__ import annotations

import numpy as np
import scipy.integrate
import scipy.optimize


def tip_mass_frequencies(gamma: float, n: int = 3) -> np.ndarray:
    """First n roots omega = b^2 of the tip-mass frequency equation."""

    def f(b):
        # divided by cosh b so that it stays O(1) for large b
        return 1.0 / np.cosh(b) + np.cos(b) + gamma * b * (np.cos(b) * np.tanh(b) - np.sin(b))

    grid = np.linspace(1e-3, (n + 1) * np.pi, 4000 * (n + 1))
    vals = f(grid)
    roots = [
        scipy.optimize.brentq(f, grid[i], grid[i + 1], xtol=1e-15, rtol=1e-15)
        for i in np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0]
    ]
    return np.array(roots[:n]) ** 2


def _column_ode(S, y, omega2, Gamma, gamma):
    """y = (w, w1, w2, w3), the displacement and its first three S-derivatives."""
    P = Gamma * ((1.0 - S) + gamma)
    return np.array([y[1], y[2], y[3], omega2 * y[0] - P * y[2] + Gamma * y[1]])


def _tip_determinant(omega2: float, Gamma: float, gamma: float) -> float:
    """Determinant of the two tip conditions for the solutions with w(0) = w'(0) = 0."""
    cols = []
    for y0 in ((0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0)):
        sol = scipy.integrate.solve_ivp(
            _column_ode,
            (0.0, 1.0),
            y0,
            args=(omega2, Gamma, gamma),
            method="DOP853",
            rtol=1e-13,
            atol=1e-14,
        )
        w, w1, w2, w3 = sol.y[:, -1]
        cols.append((w2, w3 + Gamma * gamma * w1 + gamma * omega2 * w))
    return cols[0][0] * cols[1][1] - cols[0][1] * cols[1][0]


def heavy_column_frequencies(Gamma: float, gamma: float, n_modes: int = 3) -> np.ndarray:
    """Transverse frequencies about the straight, gravity-loaded equilibrium (shooting on
    omega^2 with DOP853 at rtol 1e-13; roots bracketed on a grid, refined by brentq)."""
    grid = np.linspace(1e-3, (n_modes + 0.5) * np.pi, 60 * n_modes) ** 4
    vals = np.array([_tip_determinant(o2, Gamma, gamma) for o2 in grid])
    roots = [
        scipy.optimize.brentq(
            _tip_determinant, grid[i], grid[i + 1], args=(Gamma, gamma), xtol=1e-14, rtol=1e-14
        )
        for i in np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0][:n_modes]
    ]
    return np.sqrt(np.array(roots))


def greenhill_gamma(gamma: float) -> float:
    """Critical self-weight Gamma_cr (7.837 for gamma = 0): the smallest Gamma for which
    omega = 0 solves the tip determinant (static buckling)."""
    grid = np.linspace(0.05, 8.0, 160)
    vals = np.array([_tip_determinant(0.0, G, gamma) for G in grid])
    i = np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0][0]
    return scipy.optimize.brentq(
        lambda G: _tip_determinant(0.0, G, gamma), grid[i], grid[i + 1], xtol=1e-14, rtol=1e-14
    )
