"""Peaks of smooth functions: of a periodic signal from its samples (shared by shooting,
harmonic balance and time integration so that every model reports maxima the same way),
and the extremum of a smooth function refined by successive parabolic interpolation."""

from __future__ import annotations

import math

import numpy as np


def periodic_peak(values: np.ndarray) -> float:
    """Maximum of a smooth periodic signal sampled over one period (last sample = first):
    the vertex of the parabola through the largest sample and its two neighbours (error
    O(spacing^4) for a smooth peak instead of O(spacing^2))."""
    samples = np.asarray(values, dtype=float)[:-1]
    i = int(np.argmax(samples))
    y = [samples[i - 1], samples[i], samples[(i + 1) % samples.size]]
    vertex, value, _ = _parabola((-1.0, 0.0, 1.0), [-v for v in y])
    if vertex is None:  # a kink (|.| through zero) or flat: no fit
        return float(y[1])
    return float(-value)


def _parabola(x, y):
    """(vertex, value there, curvature) of the parabola through three points (vertex and
    value None when it is not convex)."""
    (x0, x1, x2), (y0, y1, y2) = x, y
    if not x0 < x1 < x2:  # a repeated point: no parabola through them
        return None, None, math.nan
    d01, d12 = (y1 - y0) / (x1 - x0), (y2 - y1) / (x2 - x1)
    curvature = (d12 - d01) / (x2 - x0)
    if not curvature > 0:
        return None, None, curvature
    vertex = 0.5 * (x0 + x1) - d01 / (2.0 * curvature)
    return vertex, y0 + d01 * (vertex - x0) + curvature * (vertex - x0) * (vertex - x1), curvature


def parabolic_minimum(
    f,
    x,
    y,
    bounds: tuple,
    xtol: float,
    span_tol: float = math.inf,
    noise_span: float = 0.0,
    max_steps: int = 50,
) -> tuple:
    """Minimum of a smooth function, locally convex, by successive parabolic interpolation.

    Each step evaluates ``f(vertex, predicted)`` at the vertex of the parabola through the
    three current points (``predicted``, the parabola's value there, may serve f as a
    starting guess) and replaces the point farthest from the vertex: keeping a distant
    point would bias the vertex by the cubic term. The step count is that of the
    superlinear convergence (about 6 from a grid's three samples to 1e-9), where Brent's
    bounded search spends about 20 evaluations on its golden-section safeguards.

    Parameters
    ----------
    f : callable (x, predicted) -> value.
    x, y : three abscissae, increasing, and their values.
    bounds : (lo, hi) the vertex must stay in.
    xtol : converged when the vertex is within xtol of the best point ...
    span_tol : ... and the three points span less than this.
    noise_span : below this span a non-convex parabola is the noise of f, and the best
        point is the result.
    max_steps : most evaluations of f.

    Returns
    -------
    (x, value) : the best point.

    Raises
    ------
    ArithmeticError
        when the parabola is not convex (above ``noise_span``), its vertex leaves
        ``bounds`` or ``max_steps`` steps do not converge.
    """
    x, y = list(x), list(y)
    for _ in range(max_steps):
        vertex, predicted, curvature = _parabola(x, y)
        best, span = int(np.argmin(y)), x[2] - x[0]
        if vertex is None and span < noise_span:
            break
        if vertex is None or not bounds[0] < vertex < bounds[1]:
            raise ArithmeticError(
                f"the parabola through x = {x[0]:.10g}, {x[1]:.10g}, "
                f"{x[2]:.10g} is not convex (curvature {curvature:.3g}) or "
                f"its vertex left {bounds}"
            )
        if abs(vertex - x[best]) < xtol and span < span_tol:
            break
        farthest = int(np.argmax(np.abs(np.array(x) - vertex)))
        x[farthest], y[farthest] = vertex, f(vertex, predicted)
        order = np.argsort(x)
        x, y = [x[i] for i in order], [y[i] for i in order]
    else:
        raise ArithmeticError(f"no convergence after {max_steps} parabolic steps (last points {x})")
    best = int(np.argmin(y))
    return float(x[best]), float(y[best])
