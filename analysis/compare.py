"""Comparing two frequency-response branches where their curves cover each other: the
difference along the stable branch at equal Omega."""

from __future__ import annotations

import numpy as np


def _stable_part(points: list, key: str) -> tuple[np.ndarray, np.ndarray]:
    """(Omega, key) of the stable points, sorted by Omega."""
    stable = [p for p in points if p.get("stable")]
    Omega = np.array([p["Omega"] for p in stable], dtype=float)
    y = np.array([p[key] for p in stable], dtype=float)
    order = np.argsort(Omega)
    return Omega[order], y[order]


def stable_difference(points_a: list, points_b: list, key: str) -> tuple[np.ndarray, np.ndarray]:
    """Branch a minus branch b in ``key`` at equal Omega on their stable parts.

    Parameters
    ----------
    points_a, points_b : branch points as records with "Omega", ``key`` and "stable"
        (``FrequencyResponse.to_json()["branch"]``). The stable part of a period-2 branch
        runs from the lower PD point up to the fold, single-valued in Omega.
    key : the compared record entry, e.g. "w_tip_max".

    Returns
    -------
    Omega, difference : ndarray (n,) each: the Omegas of a's stable points inside the
        Omega range of b's stable part, and a minus b there (b interpolated linearly).
    """
    Omega_a, y_a = _stable_part(points_a, key)
    Omega_b, y_b = _stable_part(points_b, key)
    if Omega_b.size < 2:
        return np.empty(0), np.empty(0)
    inside = (Omega_a >= Omega_b[0]) & (Omega_a <= Omega_b[-1])
    return Omega_a[inside], y_a[inside] - np.interp(Omega_a[inside], Omega_b, y_b)
